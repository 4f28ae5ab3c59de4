//! The largest 8-connected component of a mask: the object in focus.
//!
//! The paper's hand camera looks at one part at a time, but neighbouring
//! parts can reach into the image. Keeping only the largest 8-connected
//! component removes them, and any speck the 8-neighbour cleanup left.
//!
//! Labelling works on runs, not pixels: each row's runs are united with the
//! runs of the row above that touch them (columns overlap, or meet at a
//! corner), in a union-find forest whose root is always the component's
//! first run in row-major order. That makes the tie rule free: of equally
//! large components, the one that starts first wins.

use super::Mask;
use super::runs::runs;

struct Run {
    y: usize,
    start: usize,
    end: usize,
}

/// See [`Mask::largest_component`].
pub(super) fn largest(mask: &Mask) -> Mask {
    let w = mask.width() as usize;
    let mut all: Vec<Run> = Vec::new();
    let mut parent: Vec<usize> = Vec::new();
    let mut previous = 0..0;
    for (y, row) in mask.as_slice().chunks_exact(w).enumerate() {
        let first = all.len();
        let mut j = previous.start;
        for (start, end) in runs(row) {
            let index = all.len();
            all.push(Run { y, start, end });
            parent.push(index);
            // Runs above that end left of this run's left neighbour cannot
            // touch this run or any later one in the row.
            while j < previous.end && all[j].end < start {
                j += 1;
            }
            let mut k = j;
            while k < previous.end && all[k].start <= end {
                union(&mut parent, index, k);
                k += 1;
            }
        }
        previous = first..all.len();
    }
    let mut area = vec![0usize; all.len()];
    for (i, run) in all.iter().enumerate() {
        let root = find(&mut parent, i);
        area[root] += run.end - run.start;
    }
    let mut out = vec![0u8; mask.as_slice().len()];
    // `max_by_key` would keep the last of equal maxima; the first is wanted.
    let best = (0..all.len()).fold(None, |best: Option<usize>, i| match best {
        Some(b) if area[b] >= area[i] => Some(b),
        _ => Some(i),
    });
    if let Some(best) = best {
        for (i, run) in all.iter().enumerate() {
            if find(&mut parent, i) == best {
                out[run.y * w + run.start..run.y * w + run.end].fill(1);
            }
        }
    }
    Mask::from_binary(mask.width(), mask.height(), out)
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    let mut root = i;
    while parent[root] != root {
        root = parent[root];
    }
    while parent[i] != root {
        let next = parent[i];
        parent[i] = root;
        i = next;
    }
    root
}

/// Unites the trees of `a` and `b` under the smaller root, which is the
/// earlier run in row-major order.
fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (lo, hi) = (ra.min(rb), ra.max(rb));
    parent[hi] = lo;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_neighbours_are_connected() {
        let mask = Mask::from_fn(4, 4, |x, y| x == y).unwrap();
        assert_eq!(mask.largest_component(), mask);
    }

    #[test]
    fn u_shape_merges_late_and_beats_a_later_blob() {
        // A U whose arms join only in the bottom row, then a 3-pixel blob.
        let rows = ["1.1...", "1.1.11", "111.1.", "......"];
        let mask =
            Mask::from_fn(6, 4, |x, y| rows[y as usize].as_bytes()[x as usize] == b'1').unwrap();
        let largest = mask.largest_component();
        assert_eq!(largest.count(), 7);
        assert!(!largest.get(4, 1));
    }

    #[test]
    fn tie_goes_to_the_first_component() {
        let mask = Mask::from_fn(5, 1, |x, _| x != 2).unwrap();
        let largest = mask.largest_component();
        assert!(largest.get(0, 0) && largest.get(1, 0) && !largest.get(3, 0));
    }
}

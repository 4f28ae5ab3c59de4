//! 8-connected components of a mask: the largest (the object in focus),
//! the one nearest an expected place, or all of them.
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

/// The runs of `mask` and, for each, the index of its component's root
/// run (the component's first run in row-major order).
fn label(mask: &Mask) -> (Vec<Run>, Vec<usize>) {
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
    let roots = (0..all.len()).map(|i| find(&mut parent, i)).collect();
    (all, roots)
}

/// The mask of the runs whose root is `keep`.
fn keep_root(mask: &Mask, all: &[Run], roots: &[usize], keep: Option<usize>) -> Mask {
    let w = mask.width() as usize;
    let mut out = vec![0u8; mask.as_slice().len()];
    if let Some(keep) = keep {
        for (run, &root) in all.iter().zip(roots) {
            if root == keep {
                out[run.y * w + run.start..run.y * w + run.end].fill(1);
            }
        }
    }
    Mask::from_binary(mask.width(), mask.height(), out)
}

/// See [`Mask::largest_component`].
pub(super) fn largest(mask: &Mask) -> Mask {
    let (all, roots) = label(mask);
    let mut area = vec![0usize; all.len()];
    for (run, &root) in all.iter().zip(&roots) {
        area[root] += run.end - run.start;
    }
    // `max_by_key` would keep the last of equal maxima; the first is wanted.
    let best = (0..all.len()).fold(None, |best: Option<usize>, i| match best {
        Some(b) if area[b] >= area[i] => Some(b),
        _ => Some(i),
    });
    keep_root(mask, &all, &roots, best)
}

/// See [`Mask::nearest_component`].
pub(super) fn nearest(mask: &Mask, x: f64, y: f64) -> Mask {
    let (all, roots) = label(mask);
    // Squared distance from (x, y) to the nearest pixel centre of each
    // component, and its area (the tie break: the larger wins).
    let mut best = vec![(f64::INFINITY, 0usize); all.len()];
    for (run, &root) in all.iter().zip(&roots) {
        let cx = x.clamp(run.start as f64, (run.end - 1) as f64);
        let d2 = (cx - x).powi(2) + (run.y as f64 - y).powi(2);
        let b = &mut best[root];
        b.0 = b.0.min(d2);
        b.1 += run.end - run.start;
    }
    let keep = (0..all.len())
        .filter(|&i| roots[i] == i)
        .fold(None, |keep: Option<usize>, i| match keep {
            Some(k)
                if best[k].0 < best[i].0 || (best[k].0 == best[i].0 && best[k].1 >= best[i].1) =>
            {
                Some(k)
            }
            _ => Some(i),
        });
    keep_root(mask, &all, &roots, keep)
}

/// Every 8-connected component, as one mask each, in the row-major order
/// of their first pixels.
pub(super) fn all(mask: &Mask) -> Vec<Mask> {
    let (all, roots) = label(mask);
    (0..all.len())
        .filter(|&i| roots[i] == i)
        .map(|root| keep_root(mask, &all, &roots, Some(root)))
        .collect()
}

/// The 8-connected components of `mask` that hold a pixel of `seeds` (of
/// the same size): the step-by-step form of the front end's hysteresis
/// ([`super::hysteresis`]).
pub(super) fn touching(mask: &Mask, seeds: &Mask) -> Mask {
    let (all, roots) = label(mask);
    let w = mask.width() as usize;
    let mut seeded = vec![false; all.len()];
    for (run, &root) in all.iter().zip(&roots) {
        let row = &seeds.as_slice()[run.y * w..(run.y + 1) * w];
        seeded[root] |= row[run.start..run.end].iter().any(|&v| v != 0);
    }
    let mut out = vec![0u8; mask.as_slice().len()];
    for (run, &root) in all.iter().zip(&roots) {
        if seeded[root] {
            out[run.y * w + run.start..run.y * w + run.end].fill(1);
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
    fn the_nearest_component_is_the_one_at_or_closest_to_the_point() {
        // A big blob at the left, a small one at the right.
        let mask = Mask::from_fn(20, 5, |x, _| x < 8 || (15..17).contains(&x)).unwrap();
        assert_eq!(mask.nearest_component(15.5, 2.0).count(), 10);
        assert_eq!(mask.nearest_component(12.0, 2.0).count(), 10);
        assert_eq!(mask.nearest_component(10.0, -30.0).count(), 40);
        assert_eq!(mask.components().len(), 2);
        let empty = Mask::new(4, 4).unwrap();
        assert_eq!(empty.nearest_component(1.0, 1.0).count(), 0);
        assert!(empty.components().is_empty());
    }

    #[test]
    fn tie_goes_to_the_first_component() {
        let mask = Mask::from_fn(5, 1, |x, _| x != 2).unwrap();
        let largest = mask.largest_component();
        assert!(largest.get(0, 0) && largest.get(1, 0) && !largest.get(3, 0));
    }
}

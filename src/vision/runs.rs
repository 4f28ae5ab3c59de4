//! Runs of foreground pixels in one mask row, found eight bytes at a time.
//!
//! A silhouette row is mostly background with one or two runs of
//! foreground. Moments and connected components only need the runs, and
//! scanning a 0/1 byte row as `u64` words skips eight background pixels per
//! step instead of one.

const ONES: u64 = u64::from_ne_bytes([1; 8]);

/// The runs of a row of 0/1 bytes, as half-open column ranges
/// `(start, end)`, left to right.
pub(super) fn runs(row: &[u8]) -> Runs<'_> {
    Runs { row, at: 0 }
}

/// Iterator over the runs of one row, see [`runs`].
pub(super) struct Runs<'a> {
    row: &'a [u8],
    at: usize,
}

impl Iterator for Runs<'_> {
    type Item = (usize, usize);

    fn next(&mut self) -> Option<(usize, usize)> {
        let start = find(self.row, self.at, 0)?;
        let end = find(self.row, start, ONES).unwrap_or(self.row.len());
        self.at = end;
        Some((start, end))
    }
}

/// The first index at or after `from` whose byte differs from the byte in
/// every lane of `same` (0 or 1); `None` where there is none.
fn find(row: &[u8], from: usize, same: u64) -> Option<usize> {
    let mut i = from;
    // Background (and the inside of a long run) is most of a row: 32-byte
    // blocks all equal to `same` are passed with one test, one vector
    // compare once vectorised.
    while let Some(block) = row.get(i..i + 32) {
        let differs = block
            .chunks_exact(8)
            .map(|w| u64::from_le_bytes(w.try_into().expect("eight bytes")) ^ same)
            .fold(0, |acc, w| acc | w);
        if differs != 0 {
            break;
        }
        i += 32;
    }
    while i + 8 <= row.len() {
        let word = u64::from_le_bytes(row[i..i + 8].try_into().expect("eight bytes")) ^ same;
        if word != 0 {
            return Some(i + (word.trailing_zeros() / 8) as usize);
        }
        i += 8;
    }
    let tail = (same & 1) as u8;
    row[i..].iter().position(|&v| v != tail).map(|k| i + k)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(row: &[u8]) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut x = 0;
        while x < row.len() {
            if row[x] == 1 {
                let s = x;
                while x < row.len() && row[x] == 1 {
                    x += 1;
                }
                out.push((s, x));
            } else {
                x += 1;
            }
        }
        out
    }

    #[test]
    fn runs_match_a_byte_by_byte_scan() {
        // Every 0/1 row up to 12 long, so each word boundary case occurs.
        for len in 0..=12usize {
            for bits in 0u32..(1 << len) {
                let row: Vec<u8> = (0..len).map(|k| ((bits >> k) & 1) as u8).collect();
                assert_eq!(runs(&row).collect::<Vec<_>>(), naive(&row), "{row:?}");
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, failure_persistence: None, ..Default::default() })]

        /// Rows of long runs and gaps, so that the 32-byte block skip meets
        /// every offset of a run's ends within and across blocks.
        #[test]
        fn runs_of_long_rows_match_a_byte_by_byte_scan(
            lengths in proptest::collection::vec(1usize..80, 0..12),
            first in 0u8..2,
        ) {
            let mut row = Vec::new();
            for (k, &n) in lengths.iter().enumerate() {
                row.extend(std::iter::repeat_n((first + k as u8) % 2, n));
            }
            proptest::prop_assert_eq!(runs(&row).collect::<Vec<_>>(), naive(&row));
        }
    }

    #[test]
    fn long_runs_across_words() {
        let mut row = vec![0u8; 100];
        row[3..70].fill(1);
        row[99] = 1;
        assert_eq!(runs(&row).collect::<Vec<_>>(), vec![(3, 70), (99, 100)]);
    }
}

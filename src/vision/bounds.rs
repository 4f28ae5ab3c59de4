//! The bounding box of a mask's foreground, found in a scan that reads
//! whole blocks of each row at once.
//!
//! The state encoder asks for it twice per frame (the hole filling and the
//! sub-pixel outline's window), on a hand-camera image whose part fills a
//! few percent of the frame: a byte-by-byte search of every row for its
//! first and last foreground pixel was most of the thresholded encoding's
//! instructions (issue 37).

use super::Mask;

/// The foreground's bounding box, inclusive, in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Bounds {
    /// The leftmost foreground column.
    pub(crate) x0: usize,
    /// The rightmost foreground column.
    pub(crate) x1: usize,
    /// The topmost foreground row.
    pub(crate) y0: usize,
    /// The bottom foreground row.
    pub(crate) y1: usize,
}

/// Bytes ORed together before a row's scalar search: 32, a vector of the
/// widest route, and short enough that the search within a block is cheap.
const BLOCK: usize = 32;

impl Mask {
    /// The bounding box of the foreground; `None` for an empty mask.
    #[inline(always)]
    pub(crate) fn bounds(&self) -> Option<Bounds> {
        let w = self.width() as usize;
        let mut bounds: Option<Bounds> = None;
        // ORs over blocks of a row, which vectorise, before the scalar
        // search within the first and the last block with foreground.
        let any = |block: &[u8]| block.iter().fold(0, |a, &v| a | v) != 0;
        for (y, row) in self.as_slice().chunks_exact(w).enumerate() {
            let Some(first) = row.chunks(BLOCK).position(any) else {
                continue;
            };
            // The last block counted from the row's end, as `rchunks` cuts.
            let last = row.rchunks(BLOCK).position(any).unwrap_or(0);
            let end = row.len() - last * BLOCK;
            let (a, b) = (first * BLOCK, end.saturating_sub(BLOCK));
            let (Some(a), Some(b)) = (
                row[a..].iter().position(|&v| v != 0).map(|i| a + i),
                row[b..end].iter().rposition(|&v| v != 0).map(|i| b + i),
            ) else {
                continue;
            };
            bounds = Some(match bounds {
                None => Bounds {
                    x0: a,
                    x1: b,
                    y0: y,
                    y1: y,
                },
                Some(o) => Bounds {
                    x0: o.x0.min(a),
                    x1: o.x1.max(b),
                    y0: o.y0,
                    y1: y,
                },
            });
        }
        bounds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The definition: the extreme coordinates of the set pixels.
    fn naive(mask: &Mask) -> Option<Bounds> {
        let mut b: Option<Bounds> = None;
        for y in 0..mask.height() {
            for x in 0..mask.width() {
                if mask.get(x, y) {
                    let (x, y) = (x as usize, y as usize);
                    b = Some(match b {
                        None => Bounds {
                            x0: x,
                            x1: x,
                            y0: y,
                            y1: y,
                        },
                        Some(o) => Bounds {
                            x0: o.x0.min(x),
                            x1: o.x1.max(x),
                            y0: o.y0.min(y),
                            y1: o.y1.max(y),
                        },
                    });
                }
            }
        }
        b
    }

    proptest! {
        #![proptest_config(crate::proptest_cases::cases(512))]

        /// Widths across several blocks, with rows whose first and last
        /// foreground pixels fall anywhere in a block.
        #[test]
        fn equals_the_definition(
            w in 1u32..100,
            h in 1u32..12,
            pixels in proptest::collection::vec((0u32..100, 0u32..12), 0..6),
        ) {
            let mask = Mask::from_fn(w, h, |x, y| pixels.contains(&(x, y))).expect("size");
            prop_assert_eq!(mask.bounds(), naive(&mask));
        }
    }

    #[test]
    fn degenerate_masks() {
        for (w, h) in [(1, 1), (1, 7), (7, 1), (33, 2), (64, 3), (65, 1)] {
            let empty = Mask::new(w, h).expect("size");
            assert_eq!(empty.bounds(), None, "{w}×{h}");
            let full = Mask::from_fn(w, h, |_, _| true).expect("size");
            let all = Bounds {
                x0: 0,
                x1: w as usize - 1,
                y0: 0,
                y1: h as usize - 1,
            };
            assert_eq!(full.bounds(), Some(all), "{w}×{h}");
            let last = Mask::from_fn(w, h, |x, y| (x, y) == (w - 1, h - 1)).expect("size");
            assert_eq!(last.bounds(), naive(&last), "{w}×{h}");
        }
    }
}

//! Hole filling: a silhouette with its holes counted as foreground.
//!
//! Through a part's holes the table shows, and how much of it shows changes
//! with the view direction; the outline does not. So the state encoder
//! codes the filled silhouette ([`Mask::fill_holes`]) and the recogniser
//! measures a region's share of holes against it. A hole is background that
//! no 4-connected background path joins to the outside of the part's
//! bounding box; 4-connected, so that a diagonal gap in a rim drawn with
//! 8-connected pixels still closes a hole.
//!
//! The fill touches only the bounding box, padded by one pixel on every
//! side so that one seed reaches the whole outside: on a hand-camera image
//! that is a few thousand pixels, not the whole frame.

use super::Mask;
use std::borrow::Cow;

/// Marks background that the flood from the rim reached.
const OUTSIDE: u8 = 2;

impl Mask {
    /// This mask with its holes filled: every background pixel that no
    /// 4-connected path of background pixels joins to the image's outside
    /// becomes foreground.
    ///
    /// ```
    /// use eyeinhand::vision::Mask;
    ///
    /// // A 5 × 5 block with a one-pixel hole, and a speck beside it.
    /// let mask = Mask::from_fn(9, 7, |x, y| {
    ///     (1..6).contains(&x) && (1..6).contains(&y) && (x, y) != (3, 3) || (x, y) == (7, 1)
    /// })?;
    /// assert_eq!(mask.count(), 25);
    /// let filled = mask.fill_holes();
    /// assert_eq!(filled.count(), 26);
    /// assert!(filled.get(3, 3) && !filled.get(7, 3));
    /// # Ok::<(), eyeinhand::vision::VisionError>(())
    /// ```
    pub fn fill_holes(&self) -> Mask {
        self.with_holes_filled().into_owned()
    }

    /// [`fill_holes`](Self::fill_holes), borrowing this mask where it has
    /// no hole: the state encoder fills every frame's silhouette, and a
    /// copy of the whole image for a part without holes was most of what
    /// the filling cost.
    pub(crate) fn with_holes_filled(&self) -> Cow<'_, Mask> {
        let w = self.width() as usize;
        let Some(super::bounds::Bounds { x0, x1, y0, y1 }) = self.bounds() else {
            return Cow::Borrowed(self);
        };
        let (inner, bw) = (x1 - x0 + 1, x1 - x0 + 3);
        let mut boxed = vec![0; bw * (y1 - y0 + 3)];
        for y in y0..=y1 {
            let at = (y - y0 + 1) * bw + 1;
            boxed[at..at + inner].copy_from_slice(&self.as_slice()[y * w + x0..][..inner]);
        }
        let ones = |b: &[u8]| b.iter().map(|&v| usize::from(v)).sum::<usize>();
        let before = ones(&boxed);
        fill_padded(&mut boxed, bw);
        if ones(&boxed) == before {
            return Cow::Borrowed(self);
        }
        let mut filled = self.clone();
        for y in y0..=y1 {
            let at = (y - y0 + 1) * bw + 1;
            filled.as_mut_slice()[y * w + x0..][..inner].copy_from_slice(&boxed[at..at + inner]);
        }
        Cow::Owned(filled)
    }
}

/// Fills the holes of a `bw`-wide box of 0/1 bytes whose outermost rows and
/// columns are background: afterwards a pixel is 1 unless a 4-connected
/// background path joins it to the rim.
pub(crate) fn fill_padded(boxed: &mut [u8], bw: usize) {
    if boxed.is_empty() || bw == 0 {
        return;
    }
    let bh = boxed.len() / bw;
    let mut stack = vec![0usize];
    boxed[0] = OUTSIDE;
    while let Some(i) = stack.pop() {
        let (x, y) = (i % bw, i / bw);
        let neighbours = [
            (x > 0, i.wrapping_sub(1)),
            (x + 1 < bw, i + 1),
            (y > 0, i.wrapping_sub(bw)),
            (y + 1 < bh, i + bw),
        ];
        for (inside, j) in neighbours {
            if inside && boxed[j] == 0 {
                boxed[j] = OUTSIDE;
                stack.push(j);
            }
        }
    }
    for v in boxed {
        *v = u8::from(*v != OUTSIDE);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::VecDeque;

    /// The definition, over the whole image: breadth-first from outside a
    /// one-pixel frame around it, every background pixel not reached is a
    /// hole.
    fn naive(mask: &Mask) -> Mask {
        let (w, h) = (mask.width() as i64, mask.height() as i64);
        let background = |x: i64, y: i64| {
            !(0..w).contains(&x) || !(0..h).contains(&y) || !mask.get(x as u32, y as u32)
        };
        let cell = |x: i64, y: i64| ((y + 1) * (w + 2) + x + 1) as usize;
        let mut reached = vec![false; ((w + 2) * (h + 2)) as usize];
        let mut queue = VecDeque::from([(-1, -1)]);
        reached[cell(-1, -1)] = true;
        while let Some((x, y)) = queue.pop_front() {
            for (nx, ny) in [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)] {
                if (-1..=w).contains(&nx)
                    && (-1..=h).contains(&ny)
                    && background(nx, ny)
                    && !reached[cell(nx, ny)]
                {
                    reached[cell(nx, ny)] = true;
                    queue.push_back((nx, ny));
                }
            }
        }
        Mask::from_fn(mask.width(), mask.height(), |x, y| {
            !reached[cell(i64::from(x), i64::from(y))]
        })
        .expect("same size")
    }

    proptest! {
        #[test]
        fn equals_the_definition_on_random_masks(
            w in 1u32..24,
            h in 1u32..24,
            density in 0.0f64..1.0,
            bits in proptest::collection::vec(0.0f64..1.0, 24 * 24),
        ) {
            let mask = Mask::from_fn(w, h, |x, y| bits[(y * 24 + x) as usize] < density)
                .expect("size");
            let filled = mask.with_holes_filled();
            prop_assert_eq!(matches!(filled, Cow::Borrowed(_)), naive(&mask) == mask);
            prop_assert_eq!(filled.into_owned(), naive(&mask));
        }
    }

    #[test]
    fn a_ring_is_filled_and_an_open_ring_is_not() {
        let ring = |open: bool| {
            Mask::from_fn(12, 10, |x, y| {
                let on_rim = (2..9).contains(&x) && (y == 2 || y == 7)
                    || (2..8).contains(&y) && (x == 2 || x == 8);
                on_rim && !(open && (x, y) == (8, 4))
            })
            .expect("size")
        };
        assert_eq!(ring(false).fill_holes().count(), 7 * 6);
        assert_eq!(ring(true).fill_holes(), ring(true));
        let empty = Mask::new(5, 5).expect("size");
        assert_eq!(empty.fill_holes(), empty);
    }
}

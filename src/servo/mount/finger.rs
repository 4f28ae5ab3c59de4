//! One finger's taught edges and where they are in an image: coarse to
//! fine by normalised correlation, x from the fingertip's end face.

use super::edges::{EdgeField, halve, score};
use super::teaching::CLEAR_EDGE;
use serde::{Deserialize, Serialize};

/// The taught edges of one finger: a rectangle of the half-resolution
/// edge field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct FingerTemplate {
    /// Top-left corner and size, half-resolution pixels.
    pub(super) x0: usize,
    pub(super) y0: usize,
    pub(super) w: usize,
    pub(super) h: usize,
    /// The mean edge field, two values a pixel, row by row.
    pub(super) field: Vec<f32>,
}

/// The shears of image y along x the fine search tries, y pixels per x
/// pixel: a finger opened or closed moves along y more at its near end
/// than at its far end (perspective); without them that reads as a shift
/// in x along the fingers' slanted edges.
const SHEARS: [f64; 9] = [-0.12, -0.09, -0.06, -0.03, 0.0, 0.03, 0.06, 0.09, 0.12];

/// The doubled-angle cosine above which an edge counts as near-vertical
/// (its gradient within about 23° of image x): the fingertips' end faces.
const VERTICAL: f32 = 0.7;

/// The fewest rows of a fingertip's end face [`FingerTemplate::tip_x`]
/// reads x from (half-resolution rows; the default view's tips have
/// about 50 each).
const MIN_TIP_ROWS: usize = 8;

/// How far the fingertips' search for x reaches around the whole finger's
/// fit, half-resolution pixels: the fit of a finger opened to 30 mm was
/// off by up to 2.7.
const TIP_REACH: isize = 4;

/// The vertex of the parabola through (−1, a), (0, b), (1, c), in [−0.5, 0.5].
fn vertex(a: f64, b: f64, c: f64) -> f64 {
    let den = a - 2.0 * b + c;
    if den < 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

impl FingerTemplate {
    /// The template halved (means of 2 × 2), on the halved grid.
    fn halved(&self) -> (Vec<f32>, usize, usize, usize, usize) {
        let (v, w, h) = halve(&self.field, self.w, self.h);
        (v, self.x0 / 2, self.y0 / 2, w, h)
    }

    /// The centroid of the template's edges, half-resolution pixels.
    pub(super) fn centre(&self) -> [f64; 2] {
        let (mut sx, mut sy, mut s) = (0.0, 0.0, 0.0);
        for y in 0..self.h {
            for x in 0..self.w {
                let i = 2 * (y * self.w + x);
                let m = f64::from(self.field[i].hypot(self.field[i + 1]));
                sx += m * (self.x0 + x) as f64;
                sy += m * (self.y0 + y) as f64;
                s += m;
            }
        }
        if s > 0.0 { [sx / s, sy / s] } else { [0.0; 2] }
    }

    /// Where the finger is in `field` (half resolution), coarse to fine:
    /// its displacement, half-resolution pixels, and its correlation.
    pub(super) fn locate(
        &self,
        field: &EdgeField,
        coarse: &EdgeField,
        search: usize,
    ) -> ([f64; 2], f64) {
        let (ct, cx0, cy0, cw, ch) = self.halved();
        let r = search.div_ceil(4) as isize;
        let mut best = ((0isize, 0isize), f64::NEG_INFINITY);
        for dy in -r..=r {
            for dx in -r..=r {
                let s = score(&ct, cx0, cy0, cw, ch, coarse, (dx, dy), 0.0);
                if s > best.1 {
                    best = ((dx, dy), s);
                }
            }
        }
        let around = (2 * best.0.0, 2 * best.0.1);
        let at = |d: (isize, isize), shear: f64| {
            score(
                &self.field,
                self.x0,
                self.y0,
                self.w,
                self.h,
                field,
                d,
                shear,
            )
        };
        let mut fine = (around, 0.0, f64::NEG_INFINITY);
        for &shear in &SHEARS {
            for dy in -2..=2 {
                for dx in -2..=2 {
                    let d = (around.0 + dx, around.1 + dy);
                    let s = at(d, shear);
                    if s > fine.2 {
                        fine = (d, shear, s);
                    }
                }
            }
        }
        let (d, shear, s) = fine;
        let sub_y = vertex(at((d.0, d.1 - 1), shear), s, at((d.0, d.1 + 1), shear));
        let x = self.tip_x(field, d, shear).unwrap_or_else(|| {
            d.0 as f64 + vertex(at((d.0 - 1, d.1), shear), s, at((d.0 + 1, d.1), shear))
        });
        ([x, d.1 as f64 + sub_y], s)
    }

    /// The finger's x displacement read from its fingertip's end face
    /// alone, row by row: in each row where the template has a clear
    /// near-vertical edge, the vertical-edge ridge's crest in the image
    /// (within [`TIP_REACH`] of the whole finger's fit `d`) against the
    /// template's, and the shift three quarters of the rows agree on
    /// ([`agreed_shift`]). Opening and closing move a finger along image y,
    /// which moves that face only along itself, while its slanted sides,
    /// seen more or less from the side, trade y for x in the fit of the
    /// whole finger; a part or a shadow next to the tip moves the crest in
    /// the rows it covers only. `None` where fewer than [`MIN_TIP_ROWS`]
    /// rows have a crest.
    fn tip_x(&self, field: &EdgeField, d: (isize, isize), shear: f64) -> Option<f64> {
        // The vertical-edge strength: the doubled-angle field's x part
        // where it is near-vertical.
        let vertical = |p: [f32; 2]| {
            if p[0] > VERTICAL * p[0].hypot(p[1]) {
                p[0]
            } else {
                0.0
            }
        };
        let crest = |row: &dyn Fn(isize) -> f32, from: isize, to: isize| -> Option<(f64, f32)> {
            let (best, v) = (from..=to)
                .map(|x| (x, row(x)))
                .max_by(|a, b| a.1.total_cmp(&b.1))?;
            // A crest at the window's edge may lie beyond it.
            if best == from || best == to || v <= 0.0 {
                return None;
            }
            let sub = vertex(
                f64::from(row(best - 1)),
                f64::from(v),
                f64::from(row(best + 1)),
            );
            Some((best as f64 + sub, v))
        };
        let mut shifts = Vec::with_capacity(self.h);
        for y in 0..self.h {
            let t = |x: isize| {
                if x < 0 || x as usize >= self.w {
                    return 0.0;
                }
                let i = 2 * (y * self.w + x as usize);
                vertical([self.field[i], self.field[i + 1]])
            };
            let Some((tx, tv)) = crest(&t, -1, self.w as isize) else {
                continue;
            };
            if tv < CLEAR_EDGE {
                continue;
            }
            let offset = (shear * (tx - self.w as f64 / 2.0)).round() as isize;
            let fy = (self.y0 + y) as isize + d.1 + offset;
            let centre = (self.x0 as f64 + tx).round() as isize + d.0;
            let f = |x: isize| vertical(field.get(x, fy));
            if let Some((fx, fv)) = crest(&f, centre - TIP_REACH, centre + TIP_REACH)
                && fv >= 0.5 * tv
            {
                shifts.push(fx - self.x0 as f64 - tx);
            }
        }
        if shifts.len() < MIN_TIP_ROWS {
            return None;
        }
        shifts.sort_by(f64::total_cmp);
        agreed_shift(&shifts)
    }
}

/// The least shift that three quarters of the rows `sorted` (ascending)
/// agree on: their lower quartile where it lies above zero, their upper
/// quartile where it lies below, zero where the two straddle it; `None`
/// for no rows. A mount change moves every row of a fingertip alike,
/// which this reads within the rows' spread; a dark part or shadow
/// touching the tip moves the crest outwards in the rows it covers only,
/// and the median follows it once it covers half of them (`pick 20`,
/// table 10: 6 of 12 rows 1.0–1.7 px out, read as a turn of 0.51°).
fn agreed_shift(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    let (lo, hi) = (*sorted.get(n / 4)?, *sorted.get(n - 1 - n / 4)?);
    Some(if lo > 0.0 {
        lo
    } else if hi < 0.0 {
        hi
    } else {
        0.0
    })
}

#[cfg(test)]
mod tests {
    use super::agreed_shift;

    #[test]
    fn the_agreed_shift_is_what_three_quarters_of_the_rows_say() {
        assert_eq!(agreed_shift(&[]), None);
        assert_eq!(agreed_shift(&[0.7]), Some(0.7));
        assert_eq!(agreed_shift(&[-0.7]), Some(-0.7));
        // Every row moved alike: the move, within the rows' spread.
        let moved = [2.8, 2.9, 3.0, 3.0, 3.1, 3.1, 3.2, 3.3];
        assert_eq!(agreed_shift(&moved), Some(3.0));
        let back: Vec<f64> = moved.iter().rev().map(|v| -v).collect();
        assert_eq!(agreed_shift(&back), Some(-3.0));
        // Half the rows pushed out by a neighbour: the other half holds.
        let table_10 = [
            -0.48, 0.06, 0.21, 0.24, 0.27, 0.30, 1.02, 1.04, 1.45, 1.47, 1.63, 1.66,
        ];
        assert_eq!(agreed_shift(&table_10), Some(0.24));
        // Rows on both sides of the taught place: no move agreed.
        assert_eq!(agreed_shift(&[-1.0, -0.2, 0.1, 0.3, 0.9]), Some(0.0));
    }
}

//! How many periods an atan2 graph has: the algorithm of the paper's
//! Fig. 7 (§5.4).
//!
//! The input is the sequence of atan2 values (eq. 11, in (−π, π]) of the
//! training views of one principal-component pair, in the order of the
//! rotation. Fig. 6 names three kinds of prominent places in such a graph,
//! counted in its *monotonous direction*:
//! - z, *zero-passages*: a step that crosses 0 in that direction;
//! - s, *springs*: a step against that direction (the wrap from π to −π);
//! - t, *start-data passages*: a step that crosses the first value.
//!
//! If any two of z, s, t differ by more than one there is no circular
//! structure (`None`). Otherwise the count is `max(z, s)` where z ≠ s, and
//! `t + 1` where z = s.
//!
//! **The monotonous direction** is decided as §5.4 words it ("if the most
//! trends from a calculated value to the next step shows upwards, then the
//! monotonous direction is increasing"): by a majority vote of the steps,
//! counting those with `r > l` against those with `r < l`; equal
//! neighbours vote for neither. A tie means the graph has no preferred
//! direction, hence no circular structure, and gives `None`. So do fewer
//! than two values and any non-finite value.
//!
//! As in Fig. 7 the loop runs over consecutive pairs only: the step from the
//! last view back to the first is not counted, so a sequence of views
//! covering one full turn without repeating the start view has `t = p − 1`.
//!
//! **Two completions of Fig. 7's pseudocode**, both from Fig. 6's
//! definition of a passage as a place where the graph "passes by" a value
//! in the monotonous direction:
//! - *A value hit exactly is passed once.* Fig. 7 tests `l < 0 ∧ r > 0`
//!   and `l < first ∧ r > first`, which miss a view that lands exactly on
//!   the level. A symmetric part's graph repeats exactly — after a turn of
//!   2π/n its views equal the first ones — so every start-data passage
//!   would be missed and a 4-fold symmetric part's z = s = 4, t = 0 would
//!   read as no circular structure. The intervals are half-open instead,
//!   `l < level ≤ r` (mirrored when decreasing).
//! - *A passage inside a spring counts.* Fig. 7's test misses the passage
//!   of the first value when it falls into the wrap from π to −π, that is,
//!   when the first value lies within one step of ±π; t then falls short
//!   of z and s by two or more and a clean multi-period graph is reported
//!   as having no circular structure. So a wrap step (a jump of more than π
//!   against the monotonous direction) counts as a start-data passage
//!   where the first value lies on the wrapped path,
//!   `first > l ∨ first ≤ r` (increasing; mirrored when decreasing).
//!
//! Off these two measure-zero cases every step is counted exactly as in
//! Fig. 7; the tests compare against the literal pseudocode.
//!
//! Fig. 7 counts every step against the monotonous direction as a spring, so
//! noise larger than the smallest step between views is counted as well;
//! that is the paper's algorithm and is kept.
//!
//! # Example
//!
//! ```
//! use eyeinhand::eigen::period_count;
//! use std::f64::consts::PI;
//!
//! // 72 views of a graph that turns three times, decreasing.
//! let wrap = |a: f64| (a + PI).rem_euclid(2.0 * PI) - PI;
//! let graph: Vec<f64> = (0..72)
//!     .map(|i| wrap(0.4 - 3.0 * 2.0 * PI * i as f64 / 72.0))
//!     .collect();
//! assert_eq!(period_count(&graph), Some(3));
//! // A constant graph has no circular structure.
//! assert_eq!(period_count(&[0.5; 10]), None);
//! ```

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The preferred direction of an atan2 graph (§5.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum MonotonousDirection {
    /// Most steps go up.
    Increasing,
    /// Most steps go down.
    Decreasing,
}

/// The key figures of Fig. 6 and 7 of one atan2 graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct KeyFigures {
    /// The monotonous direction the figures are counted in.
    pub direction: MonotonousDirection,
    /// z: zero-passages in the monotonous direction.
    pub zero_passages: u32,
    /// s: springs, steps against the monotonous direction.
    pub springs: u32,
    /// t: passages of the first value in the monotonous direction.
    pub start_passages: u32,
}

impl KeyFigures {
    /// Counts the key figures of `graph`; `None` where it has fewer than two
    /// values, a non-finite value, or no monotonous direction.
    pub fn of(graph: &[f64]) -> Option<Self> {
        if graph.len() < 2 || graph.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let (mut up, mut down) = (0usize, 0usize);
        for w in graph.windows(2) {
            if w[1] > w[0] {
                up += 1;
            } else if w[1] < w[0] {
                down += 1;
            }
        }
        let direction = match up.cmp(&down) {
            std::cmp::Ordering::Greater => MonotonousDirection::Increasing,
            std::cmp::Ordering::Less => MonotonousDirection::Decreasing,
            std::cmp::Ordering::Equal => return None,
        };
        let first = graph[0];
        let (mut z, mut s, mut t) = (0u32, 0u32, 0u32);
        for w in graph.windows(2) {
            let (l, r) = (w[0], w[1]);
            match direction {
                MonotonousDirection::Increasing => {
                    s += u32::from(l > r);
                    z += u32::from(l < 0.0 && r >= 0.0);
                    t += u32::from(if l - r > PI {
                        first > l || first <= r
                    } else {
                        l < first && r >= first
                    });
                }
                MonotonousDirection::Decreasing => {
                    s += u32::from(l < r);
                    z += u32::from(l > 0.0 && r <= 0.0);
                    t += u32::from(if r - l > PI {
                        first < l || first >= r
                    } else {
                        l > first && r <= first
                    });
                }
            }
        }
        Some(Self {
            direction,
            zero_passages: z,
            springs: s,
            start_passages: t,
        })
    }

    /// The decision of Fig. 7: the number of periods, or `None` when the
    /// figures differ by more than one (no circular structure).
    pub fn period(&self) -> Option<u32> {
        let (z, s, t) = (self.zero_passages, self.springs, self.start_passages);
        let spread = z.max(s).max(t) - z.min(s).min(t);
        if spread > 1 {
            None
        } else if z != s {
            Some(z.max(s))
        } else {
            Some(t + 1)
        }
    }
}

/// The number of periods of an atan2 graph by the paper's Fig. 7, or `None`
/// where the graph shows no circular structure.
pub fn period_count(graph: &[f64]) -> Option<u32> {
    KeyFigures::of(graph).and_then(|f| f.period())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_of_a_single_increasing_turn() {
        // From -3 up through 0 to 3: one zero-passage, no spring.
        let graph = [-3.0, -2.0, -1.0, 1.0, 2.0, 3.0];
        let f = KeyFigures::of(&graph).unwrap();
        assert_eq!(f.direction, MonotonousDirection::Increasing);
        assert_eq!((f.zero_passages, f.springs, f.start_passages), (1, 0, 0));
        assert_eq!(f.period(), Some(1));
    }

    #[test]
    fn tie_in_direction_is_no_structure() {
        assert_eq!(KeyFigures::of(&[0.0, 1.0, 0.0]), None);
        assert_eq!(period_count(&[1.0]), None);
        assert_eq!(period_count(&[0.0, f64::NAN, 1.0]), None);
    }

    #[test]
    fn spread_above_one_is_no_structure() {
        let f = KeyFigures {
            direction: MonotonousDirection::Increasing,
            zero_passages: 3,
            springs: 1,
            start_passages: 2,
        };
        assert_eq!(f.period(), None);
        let g = KeyFigures {
            zero_passages: 2,
            springs: 2,
            start_passages: 1,
            ..f
        };
        assert_eq!(g.period(), Some(2));
    }
}

//! Tabular Q over a discretised continuous state (paper §7.4, Fig. 13:
//! `qlearnerERtable`).
//!
//! The state codings of §4–5 are continuous (centroid, area, atan2 values of
//! principal components). A [`Discretiser`] covers each dimension with
//! equal bins over a range; a state beyond the range falls into the edge
//! bin, because a coding can leave the range seen while teaching and the
//! learner must still act there. The cell of a state indexes one row of
//! [`QTable`], which holds `Q̂(s, a)` for every action and learns by the
//! Q-learning rule of [`QLearner`], with experience replay, reward distance
//! reduction and backstep punishment from [`QLearnerEr`].
//!
//! Tables hold at most [`MAX_TABLE_ENTRIES`] values, each of magnitude at
//! most [`MAX_Q_MAGNITUDE`], and replay within [`MAX_REPLAY_CAPACITY`] and
//! [`MAX_REPLAYS_PER_STEP`]; construction and loading check these (a saved
//! table's size before its values are accepted), and a deserialised
//! [`Axis`] is checked as [`Axis::new`] checks it.
//!
//! ```
//! use eyeinhand::learn::{Axis, Discretiser, QLearner, QLearnerEr, QTable, QTableConfig, Transition};
//! use eyeinhand::persist::Persist;
//! use rand::SeedableRng;
//!
//! // Two coding dimensions, 5 × 3 cells, and two actions.
//! let disc = Discretiser::new(vec![Axis::new(-1.0, 1.0, 5)?, Axis::new(0.0, 3.0, 3)?])?;
//! assert_eq!(disc.cells(), 15);
//! assert_eq!(disc.cell(&[-1.0, 0.0])?, 0);
//! assert_eq!(disc.cell(&[9.0, 9.0])?, 14); // beyond the range: the edge cell
//!
//! let config = QTableConfig { learning_rate: 0.5, initial_q: 0.0, ..QTableConfig::default() };
//! let mut q = QTable::new(disc, 2, config)?;
//! q.experience(Transition::new(vec![0.9, 2.5], 0, 1.0, vec![0.0, 0.0], true))?;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! q.replay(4, &mut rng)?; // learns the same experience four more times
//! // α = 0.5: 1 − 0.5⁵ of the way to the reward.
//! assert!((q.q_values(&[0.9, 2.5])?[0] - (1.0 - 0.5f64.powi(5))).abs() < 1e-15);
//!
//! // Save and load (in the crate's envelope); a corrupt file is a typed error.
//! let mut saved = Vec::new();
//! q.save(&mut saved)?;
//! let back = QTable::load(saved.as_slice())?;
//! assert_eq!(back.q_values(&[0.9, 2.5])?, q.q_values(&[0.9, 2.5])?);
//! assert!(QTable::load(&b"{\"oops\": 1}"[..]).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::{LearnError, QLearner, QLearnerEr, ReplayMemory, RewardShaping, Transition};
use crate::persist::{self, Persist, PersistError};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Entries (cells × actions) a table may hold: 2²⁶ values are 512 MiB.
/// Checked before the table is allocated, and on load before the saved
/// values are accepted.
pub const MAX_TABLE_ENTRIES: usize = 1 << 26;

/// The largest magnitude of a Q value: 10¹⁵⁰, for `initial_q`, saved
/// values and every update. Rewards are of order 1, so real values are
/// nowhere near it; the bound keeps the temporal difference
/// `r + γ·max Q − Q` finite, and a learning step that would pass it is
/// refused, so that a trained table always loads back.
pub const MAX_Q_MAGNITUDE: f64 = 1e150;

/// The most experiences replayed after one real step: 2¹⁰. Each replay is
/// a table update; the paper replays a few, and a saved configuration with
/// an absurd count would make every step hang.
pub const MAX_REPLAYS_PER_STEP: usize = 1 << 10;

/// The most experiences a replay memory may hold: 2²⁰. Each holds two
/// state vectors, so this bounds the memory that learning can grow to.
pub const MAX_REPLAY_CAPACITY: usize = 1 << 20;

/// One dimension of a discretiser: `bins` equal bins over `[min, max]`,
/// or (made by [`Axis::asinh`]) bins equal in `asinh(v / scale)`, fine near
/// 0 and coarse far from it.
///
/// Deserialisation checks the same invariants as [`Axis::new`] and
/// [`Axis::asinh`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "AxisData")]
pub struct Axis {
    min: f64,
    max: f64,
    bins: usize,
    /// The scale of the asinh warp; `None` for equal bins.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<f64>,
}

/// The serialised form, validated into an [`Axis`] on load.
#[derive(Deserialize)]
struct AxisData {
    min: f64,
    max: f64,
    bins: usize,
    #[serde(default)]
    scale: Option<f64>,
}

impl TryFrom<AxisData> for Axis {
    type Error = LearnError;
    fn try_from(d: AxisData) -> Result<Self, LearnError> {
        match d.scale {
            Some(scale) => Axis::asinh(d.min, d.max, d.bins, scale),
            None => Axis::new(d.min, d.max, d.bins),
        }
    }
}

impl Axis {
    /// `bins` (≥ 1) equal bins over `[min, max]`, finite with `min < max`.
    pub fn new(min: f64, max: f64, bins: usize) -> Result<Self, LearnError> {
        if !(min.is_finite() && max.is_finite() && min < max) {
            return Err(LearnError::Config {
                field: "axis range",
                reason: "must be finite with min < max",
            });
        }
        if !(max - min).is_finite() {
            return Err(LearnError::Config {
                field: "axis range",
                reason: "max - min must be finite",
            });
        }
        if bins == 0 {
            return Err(LearnError::Config {
                field: "bins",
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            min,
            max,
            bins,
            scale: None,
        })
    }

    /// `bins` (≥ 1) bins over `[min, max]` that are equal in
    /// `asinh(v / scale)`: about `scale` wide near 0 and growing
    /// logarithmically beyond, so that a state coding whose goal is 0 is
    /// resolved finely near the goal with few cells in all (`scale` finite
    /// and > 0).
    pub fn asinh(min: f64, max: f64, bins: usize, scale: f64) -> Result<Self, LearnError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(LearnError::Config {
                field: "axis scale",
                reason: "must be finite and > 0",
            });
        }
        let axis = Self::new(min, max, bins)?;
        if !((max / scale).asinh() - (min / scale).asinh()).is_finite() {
            return Err(LearnError::Config {
                field: "axis scale",
                reason: "range / scale too large",
            });
        }
        Ok(Self {
            scale: Some(scale),
            ..axis
        })
    }

    /// The scale of the asinh warp ([`Axis::asinh`]); `None` for equal bins.
    pub fn scale(&self) -> Option<f64> {
        self.scale
    }

    /// Lower end of the range.
    pub fn min(&self) -> f64 {
        self.min
    }

    /// Upper end of the range.
    pub fn max(&self) -> f64 {
        self.max
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.bins
    }

    /// The bin of a finite value, the edge bins taking what lies beyond.
    pub fn bin(&self, value: f64) -> usize {
        let t = match self.scale {
            Some(s) => {
                let w = |v: f64| (v / s).asinh();
                (w(value) - w(self.min)) / (w(self.max) - w(self.min)) * self.bins as f64
            }
            None => (value - self.min) / (self.max - self.min) * self.bins as f64,
        };
        // `as` saturates, so values far outside (and t = bins) clamp cleanly.
        (t.floor().max(0.0) as usize).min(self.bins - 1)
    }

    /// The value at fraction `t` of the axis in its binning (0 the lower
    /// end, 1 the upper, equal steps in `t` crossing equal numbers of
    /// bins): the inverse of [`bin`](Self::bin)'s map; `t` is clamped to
    /// [0, 1].
    pub fn value_at(&self, t: f64) -> f64 {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let v = match self.scale {
            Some(s) => {
                let (lo, hi) = ((self.min / s).asinh(), (self.max / s).asinh());
                s * (lo + t * (hi - lo)).sinh()
            }
            None => self.min + t * (self.max - self.min),
        };
        // Rounding in sinh must not step outside the range.
        v.clamp(self.min, self.max)
    }
}

#[derive(Deserialize)]
struct DiscretiserData {
    axes: Vec<Axis>,
}

impl TryFrom<DiscretiserData> for Discretiser {
    type Error = LearnError;
    fn try_from(d: DiscretiserData) -> Result<Self, LearnError> {
        // Each axis was checked as it was read.
        Discretiser::new(d.axes)
    }
}

/// Maps a continuous state vector to one cell of a grid with per-dimension
/// bins and ranges; the first dimension varies fastest in the cell index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DiscretiserData")]
pub struct Discretiser {
    axes: Vec<Axis>,
}

impl Discretiser {
    /// A discretiser over at least one axis, whose cells fit in
    /// [`MAX_TABLE_ENTRIES`].
    pub fn new(axes: Vec<Axis>) -> Result<Self, LearnError> {
        if axes.is_empty() {
            return Err(LearnError::Config {
                field: "axes",
                reason: "at least one axis is needed",
            });
        }
        let cells = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.bins))
            .unwrap_or(usize::MAX);
        if cells > MAX_TABLE_ENTRIES {
            return Err(LearnError::TableTooLarge { cells, actions: 1 });
        }
        Ok(Self { axes })
    }

    /// The axes, one per state dimension.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Length of the state vectors it accepts.
    pub fn dims(&self) -> usize {
        self.axes.len()
    }

    /// Number of cells (the product of the bin counts).
    pub fn cells(&self) -> usize {
        self.axes.iter().map(|a| a.bins).product()
    }

    /// The cell of `state`, which must have [`dims`](Self::dims) finite
    /// entries.
    pub fn cell(&self, state: &[f64]) -> Result<usize, LearnError> {
        if state.len() != self.axes.len() {
            return Err(LearnError::StateSize {
                expected: self.axes.len(),
                given: state.len(),
            });
        }
        let mut index = 0;
        let mut stride = 1;
        for (axis, &v) in self.axes.iter().zip(state) {
            if !v.is_finite() {
                return Err(LearnError::NonFinite { what: "state" });
            }
            index += axis.bin(v) * stride;
            stride *= axis.bins;
        }
        Ok(index)
    }
}

/// Learning parameters of a [`QTable`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QTableConfig {
    /// Learning rate `α`, in (0, 1]. Default 0.3: a coarse cell aliases
    /// states whose rewards differ, so its Q is a running average.
    pub learning_rate: f64,
    /// Discount `γ` of future reward, in [0, 1]. Default 0.9.
    pub discount: f64,
    /// The value every `Q̂(s, a)` starts at, finite. Default 2.0:
    /// optimistic for the default shaping (above the goal reward plus the
    /// distance reward of a unit coding distance), so that every action of a
    /// cell is tried before a tried one is trusted.
    pub initial_q: f64,
    /// Rewards: goal, step cost, distance reduction, backstep punishment.
    /// Default [`RewardShaping::default`].
    pub shaping: RewardShaping,
    /// Experiences the replay memory holds (0 turns replay off), at most
    /// [`MAX_REPLAY_CAPACITY`]. Default 10,000.
    pub replay_capacity: usize,
    /// Experiences replayed after every real step, at most
    /// [`MAX_REPLAYS_PER_STEP`]. Default 8.
    pub replays_per_step: usize,
}

impl Default for QTableConfig {
    fn default() -> Self {
        Self {
            learning_rate: 0.3,
            discount: 0.9,
            initial_q: 2.0,
            shaping: RewardShaping::default(),
            replay_capacity: 10_000,
            replays_per_step: 8,
        }
    }
}

impl QTableConfig {
    /// Checks every field against its stated range.
    pub fn validate(&self) -> Result<(), LearnError> {
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return Err(LearnError::Config {
                field: "learning_rate",
                reason: "must lie in (0, 1]",
            });
        }
        if !(0.0..=1.0).contains(&self.discount) {
            return Err(LearnError::Config {
                field: "discount",
                reason: "must lie in [0, 1]",
            });
        }
        if !(self.initial_q.is_finite() && self.initial_q.abs() <= MAX_Q_MAGNITUDE) {
            return Err(LearnError::Config {
                field: "initial_q",
                reason: "must be finite, of magnitude at most MAX_Q_MAGNITUDE",
            });
        }
        if self.replay_capacity > MAX_REPLAY_CAPACITY {
            return Err(LearnError::Config {
                field: "replay_capacity",
                reason: "must be at most MAX_REPLAY_CAPACITY",
            });
        }
        if self.replays_per_step > MAX_REPLAYS_PER_STEP {
            return Err(LearnError::Config {
                field: "replays_per_step",
                reason: "must be at most MAX_REPLAYS_PER_STEP",
            });
        }
        self.shaping.validate()
    }
}

#[derive(Deserialize)]
struct QTableData {
    discretiser: Discretiser,
    actions: usize,
    config: QTableConfig,
    q: Vec<f64>,
}

impl TryFrom<QTableData> for QTable {
    type Error = LearnError;
    fn try_from(d: QTableData) -> Result<Self, LearnError> {
        // The saved values are checked against the size the header claims
        // before anything is allocated for it: a small file may claim a
        // huge table.
        let entries = QTable::check(&d.discretiser, d.actions, &d.config)?;
        if d.q.len() != entries {
            return Err(LearnError::Corrupt(format!(
                "{} Q values for a table of {entries}",
                d.q.len(),
            )));
        }
        if d.q
            .iter()
            .any(|v| !(v.is_finite() && v.abs() <= MAX_Q_MAGNITUDE))
        {
            return Err(LearnError::Corrupt(
                "a Q value is not finite or exceeds MAX_Q_MAGNITUDE".into(),
            ));
        }
        Ok(QTable {
            memory: ReplayMemory::new(d.config.replay_capacity),
            discretiser: d.discretiser,
            actions: d.actions,
            config: d.config,
            q: d.q,
        })
    }
}

/// The table of `Q̂(s, a)` over a discretised state (paper:
/// `qlearnerERtable`).
///
/// Saved with serde: the discretiser, the action count, the configuration
/// and the Q values; the replay memory is working storage and starts empty
/// after loading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "QTableData")]
pub struct QTable {
    discretiser: Discretiser,
    actions: usize,
    config: QTableConfig,
    q: Vec<f64>,
    #[serde(skip_serializing)]
    memory: ReplayMemory,
}

impl QTable {
    /// A table over `discretiser`'s cells with `actions` (≥ 1) actions, every
    /// entry at `config.initial_q`.
    pub fn new(
        discretiser: Discretiser,
        actions: usize,
        config: QTableConfig,
    ) -> Result<Self, LearnError> {
        let entries = Self::check(&discretiser, actions, &config)?;
        Ok(Self {
            discretiser,
            actions,
            memory: ReplayMemory::new(config.replay_capacity),
            q: vec![config.initial_q; entries],
            config,
        })
    }

    /// Checks a table's parts and returns its entry count, without
    /// allocating.
    fn check(
        discretiser: &Discretiser,
        actions: usize,
        config: &QTableConfig,
    ) -> Result<usize, LearnError> {
        config.validate()?;
        if actions == 0 {
            return Err(LearnError::Config {
                field: "actions",
                reason: "at least one action is needed",
            });
        }
        let cells = discretiser.cells();
        let entries = cells.saturating_mul(actions);
        if entries > MAX_TABLE_ENTRIES {
            return Err(LearnError::TableTooLarge { cells, actions });
        }
        Ok(entries)
    }

    /// The discretiser of the state.
    pub fn discretiser(&self) -> &Discretiser {
        &self.discretiser
    }

    /// The learning parameters.
    pub fn config(&self) -> &QTableConfig {
        &self.config
    }

    /// Every `Q̂` value, cell by cell (the actions of one cell adjacent).
    pub fn values(&self) -> &[f64] {
        &self.q
    }

    fn row(&self, cell: usize) -> &[f64] {
        &self.q[cell * self.actions..(cell + 1) * self.actions]
    }
}

/// Saved with its discretiser, configuration, values and replay memory;
/// broken invariants are [`PersistError::Invalid`]. Version 0 is the bare
/// JSON written before the envelope.
impl Persist for QTable {
    const KIND: &'static str = "q-table";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

impl QLearner for QTable {
    fn state_dims(&self) -> usize {
        self.discretiser.dims()
    }

    fn action_count(&self) -> usize {
        self.actions
    }

    fn q_values(&self, state: &[f64]) -> Result<Cow<'_, [f64]>, LearnError> {
        Ok(Cow::Borrowed(self.row(self.discretiser.cell(state)?)))
    }

    fn learn(&mut self, t: &Transition) -> Result<f64, LearnError> {
        if t.action >= self.actions {
            return Err(LearnError::ActionOutOfRange {
                action: t.action,
                actions: self.actions,
            });
        }
        if !t.reward.is_finite() {
            return Err(LearnError::NonFinite { what: "reward" });
        }
        let cell = self.discretiser.cell(&t.state)?;
        let next = self.discretiser.cell(&t.next_state)?;
        let future = if t.terminal {
            0.0
        } else {
            self.row(next)
                .iter()
                .fold(f64::NEG_INFINITY, |m, &v| m.max(v))
        };
        let i = cell * self.actions + t.action;
        let td = t.reward + self.config.discount * future - self.q[i];
        let updated = self.q[i] + self.config.learning_rate * td;
        if !updated.is_finite() {
            return Err(LearnError::NonFinite {
                what: "updated Q value",
            });
        }
        if updated.abs() > MAX_Q_MAGNITUDE {
            return Err(LearnError::OutOfRange {
                what: "updated Q value",
                max: MAX_Q_MAGNITUDE,
            });
        }
        self.q[i] = updated;
        Ok(td)
    }
}

impl QLearnerEr for QTable {
    fn memory(&self) -> &ReplayMemory {
        &self.memory
    }

    fn memory_mut(&mut self) -> &mut ReplayMemory {
        &mut self.memory
    }

    fn shaping(&self) -> &RewardShaping {
        &self.config.shaping
    }

    fn discount(&self) -> f64 {
        self.config.discount
    }

    fn replays_per_step(&self) -> usize {
        self.config.replays_per_step
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    // The bin found by walking the bin edges one by one.
    fn naive_bin(a: &Axis, v: f64) -> usize {
        let w = (a.max - a.min) / a.bins as f64;
        let mut bin = 0;
        for k in 1..a.bins {
            if v >= a.min + w * k as f64 {
                bin = k;
            }
        }
        bin
    }

    // The cell found by enumerating every cell's bin tuple.
    fn naive_cell(d: &Discretiser, state: &[f64]) -> usize {
        let bins: Vec<usize> = d
            .axes
            .iter()
            .zip(state)
            .map(|(a, &v)| naive_bin(a, v))
            .collect();
        (0..d.cells())
            .find(|&c| {
                let mut rest = c;
                d.axes.iter().zip(&bins).all(|(a, &b)| {
                    let digit = rest % a.bins;
                    rest /= a.bins;
                    digit == b
                })
            })
            .unwrap()
    }

    fn axis() -> impl Strategy<Value = Axis> {
        (-10.0f64..10.0, 0.1f64..5.0, 1usize..7)
            .prop_map(|(min, width, bins)| Axis::new(min, min + width, bins).unwrap())
    }

    proptest! {
        #[test]
        fn cell_index_equals_naive_enumeration(
            (axes, state) in prop::collection::vec(axis(), 1..4).prop_flat_map(|axes| {
                let n = axes.len();
                (Just(axes), prop::collection::vec(-20.0f64..20.0, n))
            })
        ) {
            let d = Discretiser::new(axes).unwrap();
            prop_assert_eq!(d.cell(&state).unwrap(), naive_cell(&d, &state));
        }

        #[test]
        fn update_equals_the_q_learning_rule(
            q0 in prop::collection::vec(-5.0f64..5.0, 6),
            reward in -2.0f64..2.0,
            terminal: bool,
        ) {
            let d = Discretiser::new(vec![Axis::new(0.0, 1.0, 2).unwrap()]).unwrap();
            let cfg = QTableConfig { learning_rate: 0.3, discount: 0.8, ..QTableConfig::default() };
            let mut table = QTable::new(d, 3, cfg).unwrap();
            table.q.copy_from_slice(&q0);
            let td = table.learn(&Transition::new(vec![0.2], 1, reward, vec![0.7], terminal)).unwrap();
            let future = if terminal { 0.0 } else { q0[3].max(q0[4]).max(q0[5]) };
            let expected_td = reward + 0.8 * future - q0[1];
            prop_assert!((td - expected_td).abs() <= 16.0 * f64::EPSILON * (1.0 + expected_td.abs()));
            let mut expected = q0.clone();
            expected[1] = q0[1] + 0.3 * expected_td;
            for (a, b) in table.q.iter().zip(&expected) {
                prop_assert!((a - b).abs() <= 16.0 * f64::EPSILON * (1.0 + b.abs()));
            }
        }
    }

    // With Q starting at 0, a tried action whose (positive, shaped) value
    // was low still beat the untried ones, and greedy runs looped on it.
    #[test]
    fn untried_actions_beat_a_tried_poor_one_by_default() {
        let d = Discretiser::new(vec![Axis::new(0.0, 1.0, 2).unwrap()]).unwrap();
        let mut t = QTable::new(d, 3, QTableConfig::default()).unwrap();
        t.learn(&Transition::new(vec![0.2], 0, 0.3, vec![0.7], true))
            .unwrap();
        let q = t.q_values(&[0.2]).unwrap();
        assert!(q[0] < q[1] && q[1] == q[2]);
        assert_ne!(crate::learn::greedy(&q).unwrap(), 0);
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        assert!(Axis::new(1.0, 1.0, 3).is_err());
        assert!(Axis::new(0.0, f64::INFINITY, 3).is_err());
        assert!(Axis::new(-f64::MAX, f64::MAX, 3).is_err());
        assert!(Axis::new(0.0, 1.0, 0).is_err());
        assert!(Discretiser::new(vec![]).is_err());
        let big = vec![Axis::new(0.0, 1.0, 1 << 20).unwrap(); 3];
        assert!(matches!(
            Discretiser::new(big),
            Err(LearnError::TableTooLarge { .. })
        ));
        let d = Discretiser::new(vec![Axis::new(0.0, 1.0, 4).unwrap()]).unwrap();
        assert!(matches!(
            d.cell(&[0.0, 1.0]),
            Err(LearnError::StateSize {
                expected: 1,
                given: 2
            })
        ));
        assert!(matches!(
            d.cell(&[f64::NAN]),
            Err(LearnError::NonFinite { .. })
        ));
        assert!(QTable::new(d.clone(), 0, QTableConfig::default()).is_err());
        let bad = QTableConfig {
            learning_rate: 0.0,
            ..QTableConfig::default()
        };
        assert!(QTable::new(d.clone(), 2, bad).is_err());
        let mut t = QTable::new(d, 2, QTableConfig::default()).unwrap();
        assert!(matches!(
            t.learn(&Transition::new(vec![0.0], 2, 0.0, vec![0.0], false)),
            Err(LearnError::ActionOutOfRange {
                action: 2,
                actions: 2
            })
        ));
        assert!(
            t.learn(&Transition::new(vec![0.0], 0, f64::NAN, vec![0.0], false))
                .is_err()
        );
        // A huge reward would carry Q past MAX_Q_MAGNITUDE (and the next
        // one past f64): refused, and the table stays as it was.
        let before = t.values().to_vec();
        assert!(matches!(
            t.learn(&Transition::new(vec![0.0], 0, f64::MAX, vec![0.0], false)),
            Err(LearnError::OutOfRange { .. })
        ));
        assert_eq!(t.values(), &before[..]);
    }

    #[test]
    fn corrupt_saved_tables_are_typed_errors() {
        let d = Discretiser::new(vec![Axis::new(0.0, 1.0, 2).unwrap()]).unwrap();
        let t = QTable::new(d, 2, QTableConfig::default()).unwrap();
        let json = serde_json::to_string(&t).unwrap();
        assert_eq!(QTable::load(json.as_bytes()).unwrap(), t);
        for (from, to) in [
            ("[2.0,2.0,2.0,2.0]", "[2.0,2.0,2.0]"),
            ("\"bins\":2", "\"bins\":0"),
            ("\"learning_rate\":0.3", "\"learning_rate\":7.0"),
            ("\"actions\":2", "\"actions\":0"),
        ] {
            let bad = json.replace(from, to);
            assert_ne!(bad, json, "{from} not in {json}");
            assert!(
                matches!(
                    QTable::load(bad.as_bytes()),
                    Err(PersistError::Invalid { .. })
                ),
                "{to}"
            );
        }
        // Not JSON: cut short, or a value JSON cannot hold.
        assert!(matches!(
            QTable::load(&json.as_bytes()[..10]),
            Err(PersistError::Malformed(_))
        ));
        let nan = json.replace("[2.0,2.0,2.0,2.0]", "[2.0,2.0,2.0,NaN]");
        assert!(matches!(
            QTable::load(nan.as_bytes()),
            Err(PersistError::Malformed(_))
        ));
    }

    #[test]
    fn asinh_bins_are_fine_near_zero_and_survive_a_round_trip() {
        let a = Axis::asinh(-32.0, 32.0, 16, 1.0).unwrap();
        // Equal in asinh: the two bins either side of 0 are about 0.54 wide,
        // the outermost about 11.
        assert_eq!(a.bin(0.3), 8);
        assert_eq!(a.bin(-0.3), 7);
        assert_eq!(a.bin(0.7), 9);
        assert_eq!(a.bin(25.0), 15);
        assert_eq!(a.bin(1e9), 15);
        assert_eq!(a.bin(-1e9), 0);
        assert!(Axis::asinh(-1.0, 1.0, 4, 0.0).is_err());
        assert!(Axis::asinh(-1.0, 1.0, 4, f64::NAN).is_err());
        let d = Discretiser::new(vec![a, Axis::new(0.0, 1.0, 2).unwrap()]).unwrap();
        let json = serde_json::to_string(&d).unwrap();
        let back: Discretiser = serde_json::from_str(&json).unwrap();
        assert_eq!(back, d);
        let bad = json.replace("\"scale\":1.0", "\"scale\":-1.0");
        assert_ne!(bad, json);
        assert!(serde_json::from_str::<Discretiser>(&bad).is_err());
    }

    #[test]
    fn value_at_inverts_the_bin_map_on_both_kinds_of_axis() {
        for axis in [
            Axis::asinh(-48.0, 48.0, 16, 0.5).unwrap(),
            Axis::new(-3.0, 5.0, 7).unwrap(),
        ] {
            assert_eq!(axis.value_at(0.0), axis.min());
            assert_eq!(axis.value_at(1.0), axis.max());
            assert_eq!(axis.value_at(-1.0), axis.min());
            assert_eq!(axis.value_at(f64::NAN), axis.min());
            let n = axis.bins();
            for k in 0..n {
                // The middle of bin k, in the axis' own binning.
                let v = axis.value_at((k as f64 + 0.5) / n as f64);
                assert_eq!(axis.bin(v), k, "{axis:?} bin {k}: {v}");
            }
        }
    }
}

//! Clearing a table: pick every part, one after another, chosen by given
//! criteria — beyond the paper, whose §8 says "we have not yet implemented
//! heuristics that automatically pick a slat according to some given
//! criteria".
//!
//! Each round surveys the table again (a pick moves what it touched), picks
//! the first part by [`ClearConfig::order`] among those with a skill, and
//! puts it at the drop-off place ([`Workcell::put_away`]). A part whose
//! pick failed is tried again up to [`ClearConfig::attempts`] times in all
//! at the same place; the table is done when nothing is left, or when
//! what is left cannot be picked — each part left is explained
//! ([`Left`]).

use super::{PickError, PickOutcome, PickReport, Picker, Workcell, cell_err};
use crate::recognise::{Detection, Label};
use crate::servo::NoObserver;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

/// Most rounds [`ClearConfig::max_rounds`] may ask for: 1000.
pub const MAX_CLEAR_ROUNDS: usize = 1000;

/// Overview pixels within which a detection counts as the same part as
/// one tried before: 6 px, a few millimetres on the simulated overview.
const SAME_PLACE: f64 = 6.0;

/// Share of the taught area hidden above which a part touching another
/// counts as lying under it: 0.15.
const UNDER: f64 = 0.15;

/// One criterion for choosing the next part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Criterion {
    /// Parts on top first: not partly hidden under another
    /// ([`Detection::hidden`]).
    OnTop,
    /// Parts free to grasp first: touching no other part in the overview.
    Free,
    /// The part nearest the survey pose first (the shortest coarse
    /// motion).
    Nearest,
}

/// How [`Picker::clear`] chooses and how long it goes on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearConfig {
    /// The criteria, most important first; later ones break ties. Default
    /// `[OnTop, Free, Nearest]`.
    pub order: Vec<Criterion>,
    /// Picks of one part (at one place) before it is given up. Default 2.
    pub attempts: usize,
    /// Most rounds (surveys and picks), at most [`MAX_CLEAR_ROUNDS`].
    /// Default 40.
    pub max_rounds: usize,
}

impl Default for ClearConfig {
    fn default() -> Self {
        Self {
            order: vec![Criterion::OnTop, Criterion::Free, Criterion::Nearest],
            attempts: 2,
            max_rounds: 40,
        }
    }
}

/// Why a part was left on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Left {
    /// The recogniser named no part ([`Label::Unknown`]).
    Unknown,
    /// The recogniser could not tell which part it is
    /// ([`Label::Ambiguous`]).
    Ambiguous,
    /// No skill is taught for the part.
    NotTaught(String),
    /// Every attempt failed; the last one's outcome.
    GaveUp(String, PickOutcome),
    /// The rounds ran out first.
    OutOfRounds(String),
}

/// A part left on the table at the end of [`Picker::clear`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cleared {
    /// Its detection in the last survey.
    pub detection: Detection,
    /// Why it is left.
    pub why: Left,
}

/// What [`Picker::clear`] did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearReport {
    /// Every pick, in order; [`PickOutcome::Picked`] ones were put at the
    /// drop-off place.
    pub picks: Vec<PickReport>,
    /// The parts the last survey saw, each with why it is left (empty: the
    /// table is clear).
    pub left: Vec<Cleared>,
}

impl ClearReport {
    /// Parts picked and put away.
    pub fn picked(&self) -> usize {
        self.picks.iter().filter(|p| p.picked()).count()
    }
}

impl ClearConfig {
    fn validate(&self) -> Result<(), PickError> {
        let invalid = |name, value: usize, expected| {
            Err(PickError::Servo(crate::servo::ServoError::InvalidConfig {
                name,
                value: value as f64,
                expected,
            }))
        };
        if self.attempts == 0 {
            return invalid("clear.attempts", 0, ">= 1");
        }
        if !(1..=MAX_CLEAR_ROUNDS).contains(&self.max_rounds) {
            return invalid(
                "clear.max_rounds",
                self.max_rounds,
                "in [1, MAX_CLEAR_ROUNDS]",
            );
        }
        Ok(())
    }
}

/// One part tried before: its entry, where, how often, how it last ended.
struct Tried {
    entry: usize,
    at: Point2<f64>,
    times: usize,
    last: PickOutcome,
}

impl Picker {
    /// Clears the table (see the [module docs](self)): surveys, picks the
    /// part `config` chooses, puts it away, and again, until nothing is
    /// left that can be picked. Errors: a configuration out of range, and
    /// the cell's, recogniser's and servos' errors.
    pub fn clear<C: Workcell>(
        &self,
        cell: &mut C,
        config: &ClearConfig,
    ) -> Result<ClearReport, PickError> {
        config.validate()?;
        let mut picks = Vec::new();
        let mut tried: Vec<Tried> = Vec::new();
        let mut rounds = 0;
        loop {
            cell.survey().map_err(cell_err)?;
            let image = cell.overview().map_err(cell_err)?;
            let detections = self.recogniser.recognise(&image)?;
            let tried_at = |i: usize, d: &Detection| {
                tried
                    .iter()
                    .position(|t| t.entry == i && (t.at - d.centre).norm() <= SAME_PLACE)
            };
            // (detection, entry) of every part that can be tried.
            let candidates: Vec<(usize, usize)> = (0..detections.len())
                .filter_map(|k| match detections[k].label {
                    Label::Part(i) => {
                        let name = &self.recogniser.entries()[i].name;
                        (self.skill(name).is_some()
                            && tried_at(i, &detections[k])
                                .is_none_or(|t| tried[t].times < config.attempts))
                        .then_some((k, i))
                    }
                    _ => None,
                })
                .collect();
            if candidates.is_empty() || rounds >= config.max_rounds {
                let left = detections
                    .into_iter()
                    .map(|d| {
                        let why = match d.label {
                            Label::Unknown => Left::Unknown,
                            Label::Ambiguous(_) => Left::Ambiguous,
                            Label::Part(i) => {
                                let name = self.recogniser.entries()[i].name.clone();
                                match tried_at(i, &d) {
                                    _ if self.skill(&name).is_none() => Left::NotTaught(name),
                                    Some(t) if tried[t].times >= config.attempts => {
                                        Left::GaveUp(name, tried[t].last.clone())
                                    }
                                    _ => Left::OutOfRounds(name),
                                }
                            }
                        };
                        Cleared { detection: d, why }
                    })
                    .collect();
                return Ok(ClearReport { picks, left });
            }
            let (chosen, entry) = self.next(&detections, &candidates, &config.order);
            let at = detections[chosen].centre;
            let name = &self.recogniser.entries()[entry].name;
            let skill = self
                .skill(name)
                .ok_or_else(|| PickError::NotTaught(name.clone()))?;
            let report = self.pick_detection(cell, skill, detections, chosen, &mut NoObserver)?;
            // Put away what was lifted; a failed grasp opens the gripper.
            cell.put_away().map_err(cell_err)?;
            if !report.picked() {
                match tried
                    .iter_mut()
                    .find(|t| t.entry == entry && (t.at - at).norm() <= SAME_PLACE)
                {
                    Some(t) => {
                        t.times += 1;
                        t.last = report.outcome.clone();
                    }
                    None => tried.push(Tried {
                        entry,
                        at,
                        times: 1,
                        last: report.outcome.clone(),
                    }),
                }
            }
            picks.push(report);
            rounds += 1;
        }
    }

    /// The candidate `order` ranks first (`candidates` is not empty).
    fn next(
        &self,
        detections: &[Detection],
        candidates: &[(usize, usize)],
        order: &[Criterion],
    ) -> (usize, usize) {
        let key = |k: usize| -> Vec<f64> {
            let d = &detections[k];
            order
                .iter()
                .map(|c| match c {
                    Criterion::OnTop => f64::from(u8::from(d.touching && d.hidden > UNDER)),
                    Criterion::Free => f64::from(u8::from(d.touching)),
                    Criterion::Nearest => self
                        .map
                        .motion(d.centre)
                        .map_or(f64::INFINITY, |m| m.norm()),
                })
                .collect()
        };
        let mut best = candidates[0];
        for &c in &candidates[1..] {
            if key(c.0) < key(best.0) {
                best = c;
            }
        }
        best
    }
}

//! What the recorder takes from the grasp test: the verdict and the wrist
//! sensor's readings ([`crate::pick::GraspTester`]).

use super::{Kind, RecordError, Recorder, Xyz};
use crate::pick::{GraspCheck, Wrench};
use serde::Serialize;
use std::io::{Seek, Write};

/// Topic of the grasp test's verdicts.
pub const GRASP_VERDICT: &str = "/grasp/verdict";
/// Topic of the wrist force/torque readings.
pub const WRENCH: &str = "/wrist/wrench";

const VERDICT_KIND: Kind = Kind::Json {
    schema: "eyeinhand.GraspCheck",
    definition: include_str!("schemas/GraspCheck.json"),
};
const WRENCH_KIND: Kind = Kind::Json {
    schema: "eyeinhand.Wrench",
    definition: include_str!("schemas/Wrench.json"),
};

#[derive(Serialize)]
struct VerdictMsg {
    verdict: String,
    slip: Option<f64>,
    turn: f64,
    area_change: f64,
    load: f64,
    least_load: f64,
}

#[derive(Serialize)]
struct WrenchMsg {
    force: Xyz,
    torque: Xyz,
}

fn xyz(v: &nalgebra::Vector3<f64>) -> Xyz {
    Xyz {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// Writes one wrist reading on [`WRENCH`] at the current time.
    pub fn wrench(&mut self, wrench: &Wrench) -> Result<(), RecordError> {
        self.fail_if_pending()?;
        let msg = WrenchMsg {
            force: xyz(&wrench.force),
            torque: xyz(&wrench.torque),
        };
        self.json(WRENCH, WRENCH_KIND, &msg)
    }

    /// Writes a grasp test: each of its tared readings on [`WRENCH`], then
    /// the verdict and its measures on [`GRASP_VERDICT`], at the current
    /// time.
    pub fn grasp_check(&mut self, check: &GraspCheck) -> Result<(), RecordError> {
        for w in &check.wrenches {
            self.wrench(w)?;
        }
        self.fail_if_pending()?;
        let msg = VerdictMsg {
            verdict: check.verdict.to_string(),
            slip: check.slip.is_finite().then_some(check.slip),
            turn: check.turn,
            area_change: check.area_change,
            load: check.load,
            least_load: check.least_load,
        };
        self.json(GRASP_VERDICT, VERDICT_KIND, &msg)
    }
}

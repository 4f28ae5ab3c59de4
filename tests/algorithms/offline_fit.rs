//! A servo fitted offline from a recorded teaching sweep equals the one
//! taught online, on the planar test cell (see `common/offline_fit.rs`).

use crate::offline_fit_check::fitted_offline_equals_taught_online;
use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig};

#[test]
fn a_servo_fitted_from_its_recorded_teaching_equals_the_one_taught_online() {
    // The cell starts at the goal.
    let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
    fitted_offline_equals_taught_online(&mut cell);
}

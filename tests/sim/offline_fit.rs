//! A servo fitted offline from a recorded teaching sweep equals the one
//! taught online, on the rendered cell (see `common/offline_fit.rs`).

use crate::offline_fit_check::fitted_offline_equals_taught_online;
use crate::six_dof_starts::approach;
use eyeinhand::prelude::*;
use eyeinhand::sim::parts::catalogue;

#[test]
fn a_servo_fitted_from_its_recorded_teaching_equals_the_one_taught_online() {
    // The 3-hole slat's cell of the six-DOF tests, the tool at the goal.
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(100)
        .build()
        .unwrap();
    let mut cell = Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    );
    Truth::place_tool(cell.testbed_mut(), &approach([0.0; 6])).unwrap();
    fitted_offline_equals_taught_online(&mut cell);
}

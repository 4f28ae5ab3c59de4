//! A servo fitted offline from a recorded teaching sweep equals the one
//! taught online, on the rendered cell (see `common/offline_fit.rs`).

use crate::offline_fit_check::fitted_offline_equals_taught_online;
use crate::six_dof_starts::slat_cell_at_goal;

#[test]
fn a_servo_fitted_from_its_recorded_teaching_equals_the_one_taught_online() {
    fitted_offline_equals_taught_online(&mut slat_cell_at_goal());
}

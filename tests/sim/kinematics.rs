//! Forward kinematics from the URDF against the DH table, and inverse
//! kinematics round trips, limits and unreachable poses.

use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::sim::SimError;
use eyeinhand::sim::puma::{DhTable, Puma};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_q(puma: &Puma, rng: &mut impl Rng) -> [f64; 6] {
    std::array::from_fn(|i| {
        let l = puma.limits()[i];
        rng.random_range(l.lower..=l.upper)
    })
}

fn pose_gap(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

#[test]
fn urdf_forward_kinematics_equals_the_dh_table_at_1000_configurations() {
    let puma = Puma::puma260().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..1000 {
        let q = random_q(&puma, &mut rng);
        let (dp, dr) = pose_gap(&puma.flange_pose(&q), &DhTable::PUMA260.forward(&q));
        assert!(dp < 1e-9 && dr < 1e-9, "q {q:?}: {dp} m, {dr} rad");
    }
}

#[test]
fn the_dh_table_is_model_a_in_metres() {
    let r = DhTable::PUMA260.rows;
    assert!((r[0].d - 0.3302).abs() < 1e-12);
    assert!((r[1].a - 0.2032).abs() < 1e-12);
    assert!((r[1].d + r[2].d + 0.127).abs() < 1e-12);
    assert!((r[3].d - 0.2032).abs() < 1e-12);
    assert!((r[5].d - 0.0635).abs() < 1e-12);
    assert!((r[4].theta_offset - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
}

#[test]
fn ik_round_trips_at_1000_configurations_and_respects_limits() {
    let puma = Puma::puma260().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..1000 {
        let q = random_q(&puma, &mut rng);
        let current = random_q(&puma, &mut rng);
        let pose = puma.tool_pose(&q);
        let sol = puma.ik_tool(&pose, &current).unwrap();
        assert!(puma.within_limits(&sol), "{sol:?}");
        let (dp, dr) = pose_gap(&puma.tool_pose(&sol), &pose);
        assert!(
            dp < 1e-6 && dr < 1e-6,
            "q {q:?} -> {sol:?}: {dp} m {dr} rad"
        );
    }
}

#[test]
fn ik_picks_the_configuration_nearest_the_current_one() {
    let puma = Puma::puma260().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut checked = 0;
    while checked < 300 {
        let q = random_q(&puma, &mut rng);
        // Away from the wrist singularity (θ5 = 90°), where θ4/θ6 are not unique.
        if (q[4] - std::f64::consts::FRAC_PI_2).abs() < 0.05 {
            continue;
        }
        let sol = puma.ik_tool(&puma.tool_pose(&q), &q).unwrap();
        let gap = q
            .iter()
            .zip(&sol)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(gap < 1e-6, "{q:?} -> {sol:?}");
        checked += 1;
    }
}

#[test]
fn a_small_tool_motion_moves_the_joints_a_little() {
    let puma = Puma::puma260().unwrap();
    let q0 = Puma::HOME;
    let goal = puma.tool_pose(&q0) * Isometry3::translation(0.001, 0.0, 0.0);
    let q1 = puma.ik_tool(&goal, &q0).unwrap();
    let gap = q0
        .iter()
        .zip(&q1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap < 0.05, "{q0:?} -> {q1:?}");
}

#[test]
fn poses_out_of_reach_are_unreachable() {
    let puma = Puma::puma260().unwrap();
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    for t in [
        Translation3::new(1.5, 0.0, 0.2),
        Translation3::new(0.0, 0.0, 1.5),
    ] {
        let e = puma.ik_tool(&Isometry3::from_parts(t, down), &Puma::HOME);
        assert!(
            matches!(e, Err(SimError::Unreachable { .. })),
            "{t:?}: {e:?}"
        );
    }
    // Wrist centre on the base axis: inside the 0.127 m shoulder offset.
    let flange = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.45),
        UnitQuaternion::identity(),
    );
    let e = puma.ik_flange(&flange, &Puma::HOME);
    assert!(matches!(e, Err(SimError::Unreachable { .. })), "{e:?}");
}

#[test]
fn poses_reachable_only_outside_the_limits_are_refused() {
    let puma = Puma::puma260().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut refused = 0;
    for _ in 0..300 {
        let mut q = random_q(&puma, &mut rng);
        // Waist beyond its upper limit of 110°, shoulder beyond 240°: only
        // some poses have another branch within limits.
        q[0] = rng.random_range(2.0..3.1);
        q[1] = rng.random_range(4.25..4.9);
        let pose = puma.tool_pose(&q);
        match puma.ik_tool(&pose, &Puma::HOME) {
            Ok(sol) => {
                assert!(puma.within_limits(&sol));
                let (dp, dr) = pose_gap(&puma.tool_pose(&sol), &pose);
                assert!(dp < 1e-6 && dr < 1e-6);
            }
            Err(SimError::OutsideJointLimits { .. }) => refused += 1,
            Err(e) => panic!("{e:?}"),
        }
    }
    assert!(refused > 10, "only {refused} refusals");
}

#[test]
fn non_finite_targets_are_typed_errors() {
    let puma = Puma::puma260().unwrap();
    let bad = Isometry3::translation(f64::NAN, 0.0, 0.3);
    assert!(matches!(
        puma.ik_tool(&bad, &Puma::HOME),
        Err(SimError::InvalidInput { .. })
    ));
    let good = puma.tool_pose(&Puma::HOME);
    let cur = [f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert!(matches!(
        puma.ik_tool(&good, &cur),
        Err(SimError::InvalidInput { .. })
    ));
}

proptest! {
    /// The closed form against the reference: FK(IK(FK(q))) = FK(q) by the
    /// plain DH product.
    #[test]
    fn closed_form_ik_inverts_the_dh_product(
        u in proptest::collection::vec(0.0f64..1.0, 6),
        c in proptest::collection::vec(0.0f64..1.0, 6),
    ) {
        let puma = Puma::puma260().unwrap();
        let lerp = |v: &[f64]| -> [f64; 6] {
            std::array::from_fn(|i| {
                let l = puma.limits()[i];
                l.lower + v[i] * (l.upper - l.lower)
            })
        };
        let (q, cur) = (lerp(&u), lerp(&c));
        let pose = DhTable::PUMA260.forward(&q);
        let sol = puma.ik_flange(&pose, &cur).unwrap();
        let (dp, dr) = pose_gap(&DhTable::PUMA260.forward(&sol), &pose);
        prop_assert!(dp < 1e-9 && dr < 1e-8, "{} m {} rad", dp, dr);
    }
}

use super::*;

#[test]
fn decoupling_takes_the_other_stages_share_out_of_each_coding() {
    // An oblique view: a unit of scale change is 0.1 m of height and
    // also reads as 0.04 m of x; a reference pixel of x is 0.5 mm of x
    // and 0.3 mm of height; θ is coded one to one.
    #[rustfmt::skip]
    let j = Matrix4::new(
        -0.5e-3, 0.0, 0.0, -0.04,
        0.0, -0.5e-3, 0.0, 0.0,
        -0.3e-3, 0.0, 0.0, -0.1,
        0.0, 0.0, 1.0, 0.0,
    );
    let d = Decoupling::from_jacobian(j).unwrap();
    // A scale change of 0.01 with the centroid 0.8 reference pixel off
    // in x: the shift is the height's own (J reads no x), and the
    // height reads 0.76 mm, the scale change 0.0076.
    let (planar, height) = d.decouple([-0.8, 0.0, 0.0], 0.01);
    assert!(planar.iter().all(|v| v.abs() < 1e-12), "{planar:?}");
    assert!((height - 0.0076).abs() < 1e-12, "{height}");
    // θ keeps its own coding where nothing couples into it.
    let (planar, _) = d.decouple([0.0, 0.0, 0.01], 0.0);
    assert!((planar[2] - 0.01).abs() < 1e-12);
    // A Jacobian that cannot tell x from y is refused.
    let mut singular = j;
    singular[(1, 1)] = 0.0;
    assert!(Decoupling::from_jacobian(singular).is_err());
}

#[test]
fn configs_out_of_range_are_refused() {
    let d = ReinforceCascadeConfig::default();
    assert!(d.validate().is_ok());
    let cascade = d.learners().unwrap();
    let names: Vec<_> = cascade.stages().iter().map(|s| s.name()).collect();
    assert_eq!(names, SUBTASKS);
    let mode_ids: Vec<_> = modes(&cascade).map(|m| m.task_mode()).collect();
    assert_eq!(mode_ids, [TILT_X, TILT_Y, TRANSLATION, ROTATION, HEIGHT]);
    assert!(modes(&cascade).all(|m| m.max_steps() == 6));
    for bad in [
        ReinforceCascadeConfig {
            tilt_tolerance: 0.0,
            ..d
        },
        ReinforceCascadeConfig {
            height_bins: 1,
            ..d
        },
        ReinforceCascadeConfig { max_passes: 0, ..d },
        ReinforceCascadeConfig {
            height_step: VariableStep {
                min: f64::NAN,
                ..d.height_step
            },
            ..d
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
        assert!(bad.learners().is_err());
    }
}

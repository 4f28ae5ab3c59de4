//! A part cut by the hand image's border, rendered: the goal view is
//! refused at teaching ([`ServoError::GoalAtBorder`]) and a run that meets
//! it ends there ([`Outcome::AtBorder`]) without a motion, for the
//! thresholded and the sub-pixel outline alike; the same part whole in
//! view is taught and servoed as ever.

use crate::coarse_start::approach;
use eyeinhand::nalgebra::{Isometry3, Point3};
use eyeinhand::prelude::*;
use eyeinhand::servo::{
    EncoderConfig, Outcome, Outline, ServoError, SupervisedConfig, SupervisedServo,
};
use eyeinhand::sim::parts::{PartColour, PartSpec};
use eyeinhand::sim::render::project;

fn cell() -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![PartSpec::slat(3, PartColour::Red)])
        .seed(100)
        .build()
        .unwrap();
    Cell::new(
        Testbed::new(scenario).unwrap(),
        Renderer::new(RenderConfig::default()).unwrap(),
    )
}

fn config(outline: Outline) -> SupervisedConfig {
    SupervisedConfig {
        encoder: EncoderConfig {
            outline,
            ..EncoderConfig::default()
        },
        ..SupervisedConfig::default()
    }
}

/// The first tool pose, moving from the goal across the table in 1 mm
/// steps, at which the part's centre (its grasp point, by the truth)
/// projects onto the hand image's edge: half the part is out of view.
fn cut_in_half(cell: &mut Cell) -> Isometry3<f64> {
    let grasp = cell.testbed().scenario().parts[0].grasp;
    let camera = cell.testbed().scenario().camera;
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    (0..=80)
        .map(|mm| approach(f64::from(mm) * 1e-3, 0.0, 0.0, 0.0))
        .find(|pose| {
            Truth::place_tool(cell.testbed_mut(), pose).unwrap();
            let t = cell.testbed();
            let centre = (Truth::part_pose(t, 0).unwrap() * grasp).translation.vector;
            let at = project(&t.hand_snapshot().camera, &Point3::from(centre)).unwrap();
            at.x <= 0.0 || at.y <= 0.0 || at.x >= w - 1.0 || at.y >= h - 1.0
        })
        .expect("the part reaches the edge within 80 mm")
}

#[test]
fn a_goal_view_cut_by_the_border_is_refused_at_teaching() {
    let mut cell = cell();
    let cut = cut_in_half(&mut cell);
    Truth::place_tool(cell.testbed_mut(), &cut).unwrap();
    let front_end = Preprocessor::default();
    let mask = front_end.silhouette(&cell.grab().unwrap()).unwrap();
    assert!(mask.count() > 500, "the part's half in view");
    // Regression: the check read this ring, which the cleanup empties.
    assert!(!mask.touches_border(0));
    for outline in [Outline::Thresholded, Outline::Subpixel] {
        let taught = SupervisedServo::teach(&mut cell, front_end.clone(), &config(outline));
        assert!(
            matches!(taught, Err(ServoError::GoalAtBorder)),
            "{outline:?}: {:?}",
            taught.map(|s| s.teaching_images())
        );
    }
}

#[test]
fn a_run_that_meets_the_border_ends_there() {
    let mut cell = cell();
    let cut = cut_in_half(&mut cell);
    for outline in [Outline::Thresholded, Outline::Subpixel] {
        Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
        let servo =
            SupervisedServo::teach(&mut cell, Preprocessor::default(), &config(outline)).unwrap();
        // Whole in view, 3 mm and 5° off: servoed to the goal.
        Truth::place_tool(
            cell.testbed_mut(),
            &approach(3e-3, -2e-3, 0.0, 5f64.to_radians()),
        )
        .unwrap();
        let report = servo.run(&mut cell).unwrap();
        assert_eq!(report.outcome, Outcome::Converged, "{outline:?}");
        // Cut in half by the border: no correction from the half in view.
        Truth::place_tool(cell.testbed_mut(), &cut).unwrap();
        let report = servo.run(&mut cell).unwrap();
        assert_eq!(report.outcome, Outcome::AtBorder, "{outline:?}");
        assert_eq!((report.images, report.motions), (1, 0), "{outline:?}");
        assert!(report.last_state.is_some_and(|s| s.touches_border));
    }
}

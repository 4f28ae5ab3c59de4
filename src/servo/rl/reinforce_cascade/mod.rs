//! Six degrees of freedom by reinforcement learning: the cascade of
//! Fig. 10 as a `graspLearnerCascade` of Q-learners (paper §6.2, §7.4).
//!
//! The [`CascadeServo`](crate::servo::CascadeServo) applies one taught B-spline
//! fuzzy controller per stage. The [`ReinforceCascadeServo`] runs the same
//! four stages, in the same order, as a [`GraspLearnerCascade`] whose
//! policies are learned on the arm, episode after episode, from rewards
//! judged on the images alone. Each learner of Fig. 10 is a mode (one
//! Q table, its actions, its state coding) of a [`GraspLearner`]:
//!
//! 1. **perspective** ([`SUBTASKS`]`[0]`): the modes [`TILT_X`] and
//!    [`TILT_Y`], two actions each (`±r_x`, `±r_y`, a tilt about the tool
//!    point); the state of each is its component of the remaining tilt the
//!    taught perspective reading gives (radians, 0 at the goal view);
//! 2. **x/y, θ, height** ([`SUBTASKS`]`[1]`): the translation-learner
//!    ([`TRANSLATION`], `±x`, `±y`) and the rotation-learner ([`ROTATION`],
//!    `±θ`) with the states of [`ReinforceServo`](crate::servo::ReinforceServo),
//!    and the height-learner ([`HEIGHT`], `±z` along the tool axis) whose
//!    state is the scale change √(area / goal area) − 1 of the silhouette
//!    (§4.2, "Height Perception"); each of these decoupled from the others
//!    by the taught image Jacobian (see "Decoupled codings" below).
//!
//! The images are the cost, not the actions, so the modes of a learner act
//! together ([`Turns::Together`]): on every image each mode not at its goal
//! takes its own action, from its own table and coding, and the actions go
//! to the arm as one motion (their degrees of freedom are disjoint); the
//! next image judges each mode by its own coding, and each table learns
//! only its own action. Height is a mode of the second learner rather than
//! a stage of its own because the hand camera looks obliquely past the
//! fingers: a height error shifts the centroid and scales the eigenspace
//! crop, so a θ-learner run at the wrong height can chase its tolerance
//! without end, and only steps that include the height converge
//! (measured: with height as a fourth stage, the cube and the nut ended a
//! quarter of their runs cycling in θ or height). The first pass runs the
//! two learners in the order of Fig. 10, the perspective first, since the
//! x/y, θ and height codings only mean what they were taught to at the
//! goal's perspective; a later stage may disturb the perspective, so
//! passes repeat, and the re-checks after the first pass act on all five
//! modes at once ([`GraspLearnerCascade::run_together`]), until one image
//! shows every mode at its goal without a motion — the only
//! [`Outcome::Converged`] — or the image budget runs out.
//!
//! # Where the images went
//!
//! With the modes taking turns (§6.1), each mode until its goal or its step
//! budget, the cascade needed a median of 16 (slat, cube) to 24 (nut)
//! images, where the supervised cascade needs 5–8. Per stage on the slat:
//! perspective 4 images (tilt x and tilt y one image each per correction),
//! x/y 7, θ 1, height 3. The steps were not too short — the projected steps
//! land near the goal along their own axis — but every action had an image
//! of its own, and every height step shifted the oblique view so that x/y
//! ran again, and the fine tilt reading then asked one more tilt step and
//! x/y once more (`p x p x` at the end of most runs). Acting together cut
//! the medians to 9–11, and acting on all stages at once in the re-checks
//! turns most of that tail into one or two images. Per stage on the slat
//! then (images on which the stage acted; they overlap): perspective 3,
//! x/y 6, θ 2, height 4; with the decoupled codings (below) 3, 4, 1 and 1.
//! The rest is x/y: its learner has one action per image (`±x` or `±y`,
//! §6.1).
//!
//! Acting together exposed one cycle the turns had hidden behind their
//! step budgets: the cube's θ code is steeper near the goal than its mean
//! measured effect, so the projected step jumped across the goal and back
//! (−0.6° to +0.7° of reading, without end). A mode that steps back takes
//! at most the secant step its overshoot measured
//! ([`StepSize::after_backstep`]), which lands near the goal's centre
//! rather than at the edge of its tolerance.
//!
//! # Decoupled codings
//!
//! The hand camera looks obliquely past the fingers, so no raw image cue
//! belongs to one degree of freedom: a height error shifts the centroid,
//! an x offset changes the camera's distance to the part and with it the
//! silhouette's area. Measured on the taught image Jacobians (640 × 480,
//! default mount): a reference pixel of x offset reads as 0.16–0.30 mm
//! of height, and a scale change of 0.001 as 0.11 mm of height and
//! 0.04–0.05 mm of x. With the raw codings as states, each mode's goal
//! test let the others' share through: the scale change within its
//! tolerance of 0.003 (0.33 mm of height) plus an x offset within its
//! own (0.7 image pixel, up to another 0.1 mm) ended a cube run 0.53 mm
//! off in height on an image that every coding read as the goal. With the
//! decoupled codings (and the tolerances below) none of the 120 measured
//! runs ended outside tolerance.
//!
//! So each stage's state is its coding with the other stages' share taken
//! out, by the taught planar servo's image Jacobian J (motion ≈ J · Δs,
//! [`SupervisedServo::remaining`](crate::servo::SupervisedServo::remaining)),
//! and expressed in the raw coding's own units, so that the tables, step
//! gains and tolerances keep their meaning: x/y is J's x/y reading mapped
//! back through the inverse of J's x/y block (reference pixels), height is
//! J's height reading over J's height-per-scale entry (a scale change), θ
//! J's rotation reading over its rotation-per-code entry. A stage is at
//! its goal when its decoupled coding is within tolerance; the cascade
//! converges only on an image where all are (with the fine tilt reading).
//! Tilt is not in J (the planar servo is taught perpendicular); its reading
//! is already decoupled by its regression over all six degrees of freedom.
//!
//! # Learning fast: planning from the measured effects
//!
//! After every learning episode each mode plans ([`Mode::plan`], Dyna-Q):
//! it imagines steps from states drawn over its table's range, predicting
//! their codings from the mean effect each action was seen to have on the
//! arm, and learns from them as from real ones. The rewards are the plain
//! distance reduction ([`RewardShaping::distance_discount`] `Some(1.0)`):
//! the discounted form favours moving away where far cells alias wide
//! ranges of distance. Measured on the slat (with height as a stage of its
//! own): the paper's discounted reward without planning, 15 of 20 frozen
//! runs within tolerance after 100 learning episodes (median 27 images);
//! planning with the discounted reward, 0 of 20 after 40 (the translation
//! policy turned away from the goal); planning with the plain distance
//! reduction, 20 of 20 after 60 (median 15).
//!
//! # What is taught and what is learned
//!
//! The states need codings: centroid, area and the orientation code of the
//! [`StateEncoder`], and a reading of the tilt. Tilt has no simple image
//! cue (a tilt and a translation move the part's image alike), so the
//! perspective state is the reading of a taught
//! [`CascadeServo`](crate::servo::CascadeServo) (its normalised silhouette moments
//! and table-texture gradient, projected by a regression taught from the
//! arm's own tilt perturbations, coarse-to-fine; see
//! [`crate::servo::cascade`]). [`teach`](ReinforceCascadeServo::teach) teaches it
//! (at most 200 images per part, all stages); its controllers are not used
//! to move the arm — which action to take, and how far, is only learned:
//! from fresh tables (Q values starting at 0), by Boltzmann exploration on a temperature
//! schedule, experience replay, reward distance reduction and backstep
//! punishment, with [`StepSize::Projected`] variable steps (the step along
//! what the chosen action was seen to do to the coding, §7.3). The choice
//! between the fine and the coarse tilt reading is the taught cascade's:
//! fine where its planar map reads the view within the fine design's
//! ranges.
//!
//! # When the camera moves
//!
//! After a camera-mount change the goal view and the perspective reading
//! change with it. [`reteach`](ReinforceCascadeServo::reteach) teaches the
//! codings again at the goal (at most 200 images, no calibration) and keeps
//! the tables, their measured effects and replay memories, so learning goes
//! on from the policies learned so far.
//! [`set_goal_view`](ReinforceCascadeServo::set_goal_view) takes only one
//! image (the goal state and the reading's goal features) and keeps the
//! taught projection. That projection no longer reads zero at the goal's
//! tilt on the new mount: measured after mount seed 5, most misses claimed
//! convergence 0.5–2° of tilt away, and only 4 of 20 nut runs and 13 of 20
//! slat runs were within tolerance. Use it only for small changes.
//!
//! # Choices where the paper is vague
//!
//! - **Tolerances**, on the decoupled codings: the perspective stage is
//!   at its goal within 0.15° of fine reading per axis (0.8° of coarse
//!   reading while another stage is not yet at its goal); the height stage
//!   within a scale change of 0.003 (about 0.33 mm: J reads 0.11 mm per
//!   0.001 for the slat, cube and nut); x/y within 0.3 reference pixel
//!   (about 0.16 mm); θ within 0.15°. Measured (20 runs per part and
//!   mount, default and seed 5): the cube's runs end up to 0.47 mm off in
//!   height. With 0.002 of scale they ended nearer (up to 0.38 mm), but
//!   the changed learning ended 3 of the 60 runs after the mount change
//!   outside tolerance (the slat 0.55 mm off in x/y, the nut 0.58° and
//!   0.60° in θ; medians 8, 11, 12 and 15, 8, 12 images): how far 20 runs
//!   of one learning history say anything about the next. With 0.35 pixel the slat after the mount
//!   change ended 2 of 20 runs 0.51 mm off: its fine tilt reading barely
//!   tells a tilt about the tool's x axis from the y offset that keeps the
//!   part in the same place in the image (its runs there end 0.1–0.35° of
//!   tilt and 0.1–0.5 mm off along that trade-off, readings all within;
//!   the supervised cascade ends along the same line, 0.05–0.3° off), and
//!   the tighter x/y goal holds the ends nearer the goal (0.25 pixel:
//!   x/y then chased its noise on the slat, 3 of 20 runs unconverged at
//!   40 images). With 0.25° and 0.2° of θ the nut's eigenspace code ended
//!   1–3 of 20 runs 0.53–0.66° off in θ, every coding within; 0.15° costs
//!   the nut a median of one or two images (see "The nut's θ code" below)
//!   and none of its runs missed. The tilt tolerance was 0.2°:
//!   after a mount change the slat's runs then ended with up to 0.46° of
//!   tilt (16 of 20 within); 0.1° ended no nearer (17 of 20), since the
//!   reading's trade-off above, not its tolerance, sets where they end.
//! - **The nut's θ code** near the goal is a staircase with glitches, not
//!   a line: its eigenspace crop reads a thresholded silhouette, whose
//!   pixels flip only as the outline crosses their centres. Measured at
//!   the goal (default mount, θ in steps of 0.03°): the code stands still
//!   over 0.1–0.3° of turn, then jumps, by up to 0.3° and in places back,
//!   and a y offset of 0.2 mm moves it by ±0.3°; over 40 views within
//!   ±0.25 mm, ±0.3 mm of height, ±0.6° of θ and ±0.15° of tilt of the
//!   goal it strays 0.29° (rms) from 0.8 of the turn (its mean gain),
//!   0.22° after mount seed 5, 0.41° after seed 3. Two
//!   settings follow from it:
//!   - **θ steps** of at least 0.05° (`planar.rotation_step.min`; the
//!     planar servo's 0.15°). With 0.15° the secant step after a backstep
//!     ([`StepSize::after_backstep`]) was clamped to the minimum, and where
//!     one 0.15° turn jumps the code across the goal (+0.22° to −0.27°
//!     and back, measured) the θ mode stepped to and fro on the same two
//!     images until its joint-step budget ran out, 6–14 images of the
//!     nut's longest runs. With 0.05° the secant closes in.
//!   - **A crop of 96 samples a side** ([`teaching`](ReinforceCascadeConfig::teaching);
//!     the default 48): the crop spans 2.5 goal radii, so at 48 a nut
//!     (radius about 28 pixels) is sampled every 1.5 pixels and half the
//!     pixels its outline crosses go unread; at 96, every 0.7 pixels. The
//!     code's rms straying above fell to 0.23° (default), 0.23° (seed 5),
//!     0.34° (seed 3), and from 0.20° to 0.12° after seed 8; 72 a side gave
//!     about the same. A part with a long axis (the slat) is coded by
//!     its moment axis and reads no crop.
//!
//!   Tried and dropped (nut, 20 runs, default mount / seed 5, seed-0
//!   learning unless said): the minimal step alone, medians 12 / 12 but
//!   16 of 20 within after the mount change (runs ended 0.55–0.83° off in
//!   θ, every coding within); 0.1°, 19/20 (median 12) and 18/20 (14);
//!   0.05° with θ within 0.1°, 20/20 (14) and 14/20 (12); the outline
//!   placed to a fraction of a pixel ([`Outline::Subpixel`](crate::servo::Outline::Subpixel),
//!   the crop reading the coverage: rms straying 0.18° on the default
//!   mount but 0.34° after seed 5) with crop 48, 20/20 (11) and 17/20
//!   (12), and with crop 96 and the 0.05° step, 20/20 (10) and 20/20 (12)
//!   but 18 and 19 of 20 after seed 5 with learning seeds 1 and 2, and the
//!   slat after seed 5 19/20 (13; its area and centroid move with the
//!   outline); the goal's orientation taken as the consensus of the
//!   rotation sweep rather than of the goal view alone (it moved the
//!   goal by only 0.02–0.04°). The learning history matters as much as
//!   any of these: with the old settings the nut after seed 5 was 19/20
//!   and 16/20 within with learning seeds 1 and 2 ([`ReinforceConfig::seed`]),
//!   with the new ones 20/20 and 20/20 (medians 9 and 12).
//! - **The perspective projection's ridge**: 0.01 of the normal
//!   matrix's mean diagonal ([`teaching`](ReinforceCascadeConfig::teaching);
//!   the supervised cascade's default 0.001). The fine tilt reading
//!   projects 22 features fitted on the fine design's 50 views, and a
//!   tilt about the tool point moves the part in the image as a
//!   translation would (0.4° about the tool's x axis reads as 0.47 mm of
//!   y), so a reading that fits its views' noise barely tells a tilt
//!   from the pivot about the part that keeps the part in place. With
//!   0.001 the slat after mount seed 5 ended its runs 0.2–0.5° tilted and
//!   0.3–0.6 mm off along that line, every reading within: 19, 17 and 20
//!   of 20 within over learning seeds 0, 1, 2 (medians 14, 12, 13). With
//!   0.01, 20, 19 and 20 (medians 11, 13, 11; seed 1's miss 0.52 mm off
//!   with 0.29° of tilt), the tilt after the perspective stage's last
//!   visit a median 0.16–0.19° rather than 0.27°. With 0.02 the slat was
//!   20, 20 and 20 (medians 11, 12, 12; at most 0.38 mm and 0.26° off)
//!   and the other rows of "Measured" 20/20 (medians 8, 9, 12 and 8)
//!   except the nut after the mount change, 18/20 (median 11; two runs
//!   0.51° off in θ, its θ code, see below); with 0.015 the slat with
//!   seed 1 was 18/20 (two runs unconverged at 40 images, median 14) and
//!   the nut after the mount change 20/20 (median 10), so between 0.01
//!   and 0.02 the learning history, not the ridge, decides the last run
//!   or two; with 0.03 the reading got too stiff (slat, seed 1: 17/20,
//!   three runs unconverged at 40 images). Tried and dropped (slat, mount seed 5): unmixing the x/y
//!   coding and the fine reading by a 4 × 4 map measured with four more
//!   images at the goal (pure translations and tilts, or tilts and the
//!   pivots that keep the part in place; no calibration). The measured
//!   map was well conditioned (a 0.6° pivot read as 0.5–0.8° of tilt)
//!   where the runs' ends are not, so it did not help: with ridge 0.001
//!   19 and 20 of 20 (learning seeds 0, 1; medians 12, 15), with 0.01 20
//!   and 18 of 20 (two runs unconverged at 40 images). The fine design
//!   at 0.1 of the ranges rather than 0.2: 20/20 but a median of 17
//!   images (seed 0).
//! - **Discount** `γ` = 0.5 for every table. Under the plain distance
//!   reduction a far state is worth the distance still to be reduced, so
//!   a step away is paid back by that worth, discounted once; with
//!   `γ` = 0.9 the step towards the goal won by only a tenth of the
//!   difference, which the coarse far cells' aliasing swamped (measured:
//!   the cube's height-learner stepped away from the goal in cells beyond
//!   ±0.1 of scale, ending runs 10–20 mm off; 16 of 20 within). With 0.5,
//!   20 of 20.
//! - **Discretisation**: asinh-spaced bins (see
//!   [`Axis::asinh`]), 16 × 16 for tilt (±12°, 0.2° wide at the goal) and
//!   16 for height (±0.3).
//! - **Passes**: at most [`ReinforceCascadeConfig::max_passes`] passes of
//!   the cascade; within a pass each learner has at most 8 joint steps
//!   (`max_rounds`; in the alternating turns of [`Turns::Alternating`],
//!   8 rounds of its modes, each at most 6 steps per turn), so that a
//!   learner that does not converge hands over to the re-check of the
//!   earlier stage soon (measured: without that bound, a nut run whose
//!   perspective was 1.4° off after a coarse-reading hand-over spent its
//!   budget in θ).
//!
//! # Measured
//!
//! `cargo run --release --example six_dof -- 20 --variant reinforce
//! [--part slat3|cube|nut] [--mount 5]` (2-core machine, llvmpipe, the
//! default 640 × 480 camera; 60 learning episodes from seeded starts, then
//! frozen; 20 seeded starts off in all six DOFs, ±5 mm x/y, ±15 mm height,
//! ±12° θ, ±8° tilt; *within* is 0.5 mm in x/y and z, 0.5° in θ and 0.5°
//! of tilt, by `Truth`). After the mount change the codings were re-taught
//! ([`reteach`](ReinforceCascadeServo::reteach)) and the tables learned
//! 60 more episodes:
//!
//! | mount | part | teaching images | within | converged | grasped | median images | most images |
//! |---|---|---|---|---|---|---|---|
//! | default | slat3 | 162 | 20/20 | 20/20 | 20/20 | 8 | 10 |
//! | default | cube | 198 | 20/20 | 20/20 | 20/20 | 10 | 17 |
//! | default | nut | 198 | 20/20 | 20/20 | 20/20 | 11 | 18 |
//! | seed 5, re-taught | slat3 | 162 + 162 | 20/20 | 20/20 | 20/20 | 11 | 19 |
//! | seed 5, re-taught | cube | 198 + 198 | 20/20 | 20/20 | 20/20 | 8 | 12 |
//! | seed 5, re-taught | nut | 198 + 198 | 20/20 | 20/20 | 20/20 | 10 | 20 |
//!
//! With the perspective projection's ridge 0.001 (before "The
//! perspective projection's ridge" above) the same runs had given 9, 10
//! and 12 images (most 11, 13, 21) on the default mount and 14, 8 and 10
//! (most 19, 11, 17) after the mount change, 119 of 120 within (the
//! slat after the mount change 19/20, 0.58 mm off in x/y with 0.34° of
//! tilt, every reading within). Over learning seeds 0, 1 and 2
//! (`--learn-seed`, [`ReinforceConfig::seed`]) the slat after the mount
//! change is now 20, 19 and 20 of 20 within (medians 11, 13, 11; most
//! 19, 34, 22): seed 1's miss ended 0.52 mm off with 0.29° of tilt, and
//! one of its runs spent 20 images on x/y alone.
//!
//! With θ steps of at least 0.15° and the crop 48 a side (before "The
//! nut's θ code" above) the same runs had given 8, 11 and 13 images
//! (most 13, 30, 31) on the default mount and 12, 8 and 13 (most 23, 14,
//! 17) after the mount change, all 120 within; the nut's longest runs
//! then spent 10–20 images on θ alone, and its θ stage acted on a median
//! of 8 and 7 images per run, then 5 and 5. The slat reads no crop and
//! takes one θ step in most runs, so what changed for it is the learning
//! history: over learning seeds 0, 1 and 2 the slat after seed 5 was 20,
//! 19 and 16 of 20 within with the old settings and 19, 17 and 20 with
//! the new ones (medians 12, 12, 12 and 14, 12, 13).
//!
//! With the raw codings (θ within 0.25°, x/y within 0.35 pixel) the same
//! runs had given 57 of 60 within on the default mount (medians 11, 10,
//! 12; the three misses converged 0.53 mm off in height and 0.52° and
//! 0.55° off in θ) and 60 of 60 after the mount change (medians 17, 9,
//! 12). The decoupled codings alone, with those tolerances, gave 60 of 60
//! on the default mount (medians 8, 10, 10) and 55 of 60 after the mount
//! change (the slat 18/20, median 15; the nut 17/20, θ 0.53–0.66° off).
//! Per stage on the slat (default mount; images on which the stage acted,
//! they overlap): perspective 3, x/y 4, θ 1, height 1.
//!
//! What remains: the nut's θ code, which strays about a quarter of a
//! degree from the turn near the goal (see "The nut's θ code"), so that
//! its runs end up to 0.43° off in θ with every coding within; the slat's
//! tilt–translation trade-off after the mount change (`p x p x` at the end
//! of its runs; with learning seed 1 one of 20 runs 0.52 mm off and a
//! median of 13 images, see the ridge above); and the spread between
//! learning histories (see the tolerances above).
//!
//! # Example
//!
#![cfg_attr(feature = "sim", doc = "```no_run")]
#![cfg_attr(not(feature = "sim"), doc = "```ignore")]
//! use eyeinhand::nalgebra::Isometry3;
//! use eyeinhand::prelude::*;
//! use eyeinhand::servo::reinforce_cascade::{ReinforceCascadeConfig, ReinforceCascadeServo};
//! use eyeinhand::sim::{parts::catalogue, DEFAULT_APPROACH};
//!
//! let scenario = Scenario::builder().parts(vec![catalogue()[6].clone()]).seed(100).build()?;
//! let mut cell = Cell::new(Testbed::new(scenario)?, Renderer::new(RenderConfig::default())?);
//! let goal = Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH);
//! Truth::place_tool(cell.testbed_mut(), &goal)?;
//! let mut servo = ReinforceCascadeServo::teach(
//!     &mut cell,
//!     Preprocessor::default(),
//!     &ReinforceCascadeConfig::teaching(),
//!     ReinforceCascadeConfig::default(),
//! )?;
//! let tilted = Isometry3::new([0.003, 0.0, 0.01].into(), [0.1, -0.05, 0.1].into());
//! Truth::place_tool(cell.testbed_mut(), &(goal * tilted))?;
//! let report = servo.run(&mut cell)?; // learns from this episode too
//! println!("{}: {} images", report.outcome, report.images);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::checked_serde::checked_serde;
use crate::learn::{
    Axis, Discretiser, GraspLearner, GraspLearnerCascade, LearnError, Mode, MultiModeLearner,
    QTable, QTableConfig, RewardShaping, StepSize, Transition, Turns, VariableStep,
};
use crate::persist::{self, Persist, PersistError};
use crate::servo::cascade::{PerspectiveFeatures, TiltReading};
use crate::servo::engine::Guards;
use crate::servo::rl::arm_task::{ArmTask, Coder};
use crate::servo::rl::reinforce::{
    REFERENCE_WIDTH, ROTATION, TRANSLATION, action_motion, codings, reached,
};
use crate::servo::rl::saved_learners;
use crate::servo::safety::rebase_mount;
use crate::servo::{
    Arm, CascadeConfig, CascadeServo, HandCamera, MAX_EPISODES, NoObserver, Observer, Outcome,
    ReinforceConfig, ServoError, ServoReport, State, StateEncoder, ToolMotion, camera_err,
};
use crate::vision::{Mask, Preprocessor};
use image::RgbImage;
use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};
use serde::{Deserialize, Serialize};

mod coder;
mod config;
mod saved;

use coder::*;
pub use config::*;

/// The task mode of the perspective-learner's first mode (actions `+r_x`,
/// `−r_x`, a tilt about the tool's x axis; state the remaining tilt about
/// it the perspective reading gives, radians).
pub const TILT_X: usize = 2;
/// The task mode of the perspective-learner's second mode (`±r_y`, about
/// the tool's y axis).
pub const TILT_Y: usize = 3;
/// The task mode of the height-learner (actions `+z`, `−z` along the tool
/// axis; state the scale change √(area / goal area) − 1).
pub const HEIGHT: usize = 4;

/// The names of the two subtasks, in the order they run.
pub const SUBTASKS: [&str; 2] = ["perspective", "x/y/θ/height"];

/// The discount `γ` of the cascade's tables (see the module docs).
const DISCOUNT: f64 = 0.5;

checked_serde! {
    /// The reinforcement-learning six-DOF cascade (see the [module
    /// docs](self)).
    #[derive(Debug, Clone, PartialEq)]
    pub struct ReinforceCascadeServo saved SavedCascade {
        perspective: CascadeServo,
        goal: State,
        learners: GraspLearnerCascade,
        config: ReinforceCascadeConfig,
        episodes: usize,
        frozen: bool,
        /// The checks of every episode.
        #[serde(default, skip_serializing_if = "Guards::is_empty")]
        pub(crate) guards: Guards,
    }
    extra
    /// Every mode's replay memory, in stage and mode order.
    #[serde(default)]
    memories: Vec<Vec<Transition>> = saved::memories;
}

fn modes(c: &GraspLearnerCascade) -> impl Iterator<Item = &Mode> {
    c.stages().iter().flat_map(|s| s.learner().modes())
}

fn modes_mut(c: &mut GraspLearnerCascade) -> impl Iterator<Item = &mut Mode> {
    c.stages_mut()
        .iter_mut()
        .flat_map(|s| s.learner_mut().modes_mut())
}

impl ReinforceCascadeServo {
    /// A servo reading its states with the taught `perspective` cascade
    /// (its goal view is the goal state) and learning with fresh tables.
    pub fn new(
        perspective: CascadeServo,
        config: ReinforceCascadeConfig,
    ) -> Result<Self, ServoError> {
        let learners = config.learners()?;
        let goal = *perspective.planar().encoder().goal();
        goal.check_goal()?;
        Decoupling::of(&perspective)?;
        // The cascade's guards, its mount check included: a new goal view
        // rebases or drops it ([`Self::set_goal_view`]).
        let guards = perspective.guards.clone();
        Ok(Self {
            perspective,
            goal,
            learners,
            config,
            episodes: 0,
            frozen: false,
            guards,
        })
    }

    /// Teaches the state codings at the current pose, which must be the
    /// goal ([`CascadeServo::teach`] with `teaching`;
    /// [`ReinforceCascadeConfig::teaching`] is the one the module docs
    /// measure), and starts with fresh tables.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        teaching: &CascadeConfig,
        config: ReinforceCascadeConfig,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        Self::new(CascadeServo::teach(robot, front_end, teaching)?, config)
    }

    /// The taught cascade whose readings are the states.
    pub fn perspective(&self) -> &CascadeServo {
        &self.perspective
    }

    /// Images grabbed to teach the codings, all stages.
    pub fn teaching_images(&self) -> usize {
        self.perspective.teaching_images()
    }

    /// The goal state.
    pub fn goal(&self) -> &State {
        &self.goal
    }

    /// The configuration.
    pub fn config(&self) -> &ReinforceCascadeConfig {
        &self.config
    }

    /// The learners, one per subtask ([`SUBTASKS`]).
    pub fn learners(&self) -> &GraspLearnerCascade {
        &self.learners
    }

    /// Learning episodes run so far.
    pub fn episodes(&self) -> usize {
        self.episodes
    }

    /// Whether runs only apply the tables.
    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Freezes the tables (greedy runs that learn nothing) or thaws them.
    pub fn set_frozen(&mut self, frozen: bool) {
        self.frozen = frozen;
    }

    /// Takes the current view as the goal view (one image, no motion)
    /// after the camera was moved: the goal state and the perspective
    /// reading's goal features; tables and taught readings are kept.
    ///
    /// A new goal view is enough when only the goal's image moved: the
    /// camera's mount shifted or turned a little (a bump of up to 10 mm and
    /// 0.1 rad per axis, `docs/results/reinforce.md`) and the part's image
    /// still changes with each motion as it did when taught. Re-teach (a
    /// new `teach`) when the view of the part itself changed beyond its
    /// codings: a turn of the camera after which the eigenspace code no
    /// longer tracks yaw one to one (the cube after a large rotation gave
    /// false successes, issue 38), another part, another approach height.
    ///
    /// Where the new goal view's fingers say the mount held, the mount
    /// check is [rebased](crate::servo::MountCheck::rebase) on it; where
    /// they say it changed, the check is dropped (its template is the old
    /// mount's) and the servo runs with its other guards until
    /// [`reteach`](Self::reteach), which takes the new cascade's check.
    /// The supervised servos' mount check is taught with their sweep, so
    /// they are re-taught after any mount change it reports.
    pub fn set_goal_view<C: HandCamera>(&mut self, camera: &mut C) -> Result<State, ServoError> {
        let image = camera.grab().map_err(camera_err)?;
        let (mask, state) = self.perspective.planar().encoder().observe(&image)?;
        let state = state.ok_or(ServoError::OutOfView)?;
        state.check_goal()?;
        let features = PerspectiveFeatures::of(&image, &mask).ok_or(ServoError::OutOfView)?;
        let guards = rebase_mount(&self.guards, &image)?;
        self.perspective.set_goal_features(&features);
        self.guards = guards;
        self.goal = state;
        Ok(state)
    }

    /// Re-teaches the state codings at the current pose, which must be the
    /// goal ([`CascadeServo::teach`] with `teaching`), keeping the tables,
    /// their measured effects and replay memories and the episode count:
    /// after a camera-mount change, the goal view and the perspective
    /// reading are taught again (at most 200 images) and learning goes on
    /// from the policies learned so far.
    pub fn reteach<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
        front_end: Preprocessor,
        teaching: &CascadeConfig,
    ) -> Result<(), ServoError> {
        let perspective = CascadeServo::teach(robot, front_end, teaching)?;
        let goal = *perspective.planar().encoder().goal();
        goal.check_goal()?;
        Decoupling::of(&perspective)?;
        self.guards = perspective.guards.clone();
        self.perspective = perspective;
        self.goal = goal;
        Ok(())
    }

    /// One episode from the current pose (see
    /// [`run_observed`](Self::run_observed)).
    pub fn run<R: Arm + HandCamera>(&mut self, robot: &mut R) -> Result<ServoReport, ServoError> {
        self.run_observed(robot, &mut NoObserver)
    }

    /// One episode from the current pose: passes of the cascade until one
    /// image shows every stage at its goal, learning from every step unless
    /// frozen. [`Outcome::Converged`] only when the last image's codings
    /// are all within their tolerances (with the fine tilt reading); a lost
    /// part, a silhouette at the border and a view beyond the coded ranges
    /// stop the run before any further motion. `observer` sees every cycle
    /// and learner action ([`crate::servo::LearnerEvent::mode`] names the
    /// learner: [`TILT_X`], [`TILT_Y`], [`TRANSLATION`], [`ROTATION`],
    /// [`HEIGHT`]).
    pub fn run_observed<R: Arm + HandCamera>(
        &mut self,
        robot: &mut R,
        observer: &mut dyn Observer,
    ) -> Result<ServoReport, ServoError> {
        let p = &self.config.planar;
        let (options, temperature, mut rng) =
            p.episode(self.config.turns, self.episodes, self.frozen)?;
        let coder = CascadeCoder {
            perspective: &self.perspective,
            goal: &self.goal,
            config: &self.config,
            decoupling: Decoupling::of(&self.perspective)?,
        };
        let mut task = ArmTask::new(
            robot,
            &coder,
            observer,
            self.episodes,
            temperature,
            p.max_images,
            &self.guards,
        );
        let mut result = Ok(());
        for pass in 0..self.config.max_passes {
            // The first pass runs the stages in order; the re-checks after
            // it, under `Turns::Together`, act on every stage at once.
            let run = if pass > 0 && self.config.turns == Turns::Together {
                self.learners
                    .run_together(&mut task, &options, &mut rng)
                    .map(|r| (r.success, r.steps))
            } else {
                self.learners
                    .run(&mut task, &options, &mut rng)
                    .map(|r| (r.success, r.steps))
            };
            match run {
                // Every stage at its goal on one image, nothing moved.
                Ok((true, 0)) => break,
                Ok(_) => {}
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        let report = task.end(
            result,
            options.learn,
            modes_mut(&mut self.learners),
            p.lost_penalty,
            &mut rng,
        )?;
        if options.learn {
            let config = self.config;
            for m in modes_mut(&mut self.learners) {
                let mode = m.task_mode();
                let goal = vec![0.0; m.table().discretiser().dims()];
                m.plan(
                    &goal,
                    config.planning_sweeps,
                    &|c| config.within(mode, c),
                    &mut rng,
                )?;
            }
            self.episodes = (self.episodes + 1).min(MAX_EPISODES);
        }
        Ok(report)
    }
}

#[cfg(test)]
mod tests;

//! The appearance changes after teaching that the default configuration
//! must hold under (issue 37; the paper's §9: "robust even when the camera
//! focus is not correctly adjusted or objects are soiled"), shared by
//! `examples/catalogue.rs -- --appearance` and `tests/sim/appearance.rs`
//! (each includes this file with `#[path]`): the light's intensity, colour
//! and angle, sensor noise, defocus, soiling, and all but soiling at once.
//! Each starts from the default renderer and the default light.

use eyeinhand::nalgebra::Vector3;
use eyeinhand::sim::Lighting;
use eyeinhand::sim::render::{Defocus, RenderConfig, SensorNoise, Soiling};

/// One appearance after teaching: the light and the camera's rendering.
pub struct Appearance {
    /// Short name, for tables and messages.
    pub name: &'static str,
    /// The light in the cell.
    pub lighting: Lighting,
    /// How the hand camera renders.
    pub render: RenderConfig,
}

/// A light colour far from white: warm, as of a halogen lamp.
const WARM: [f32; 3] = [1.0, 0.8, 0.55];

/// Every appearance, in the order of the tables.
pub fn appearances() -> Vec<Appearance> {
    let nominal = Lighting::default();
    let light = |name, lighting| Appearance {
        name,
        lighting,
        render: RenderConfig::default(),
    };
    let camera = |name, render| Appearance {
        name,
        lighting: Lighting::default(),
        render,
    };
    let noise = |levels: f32| SensorNoise {
        sigma: levels / 255.0,
        ..SensorNoise::default()
    };
    vec![
        light(
            "intensity ×0.5",
            Lighting {
                intensity: 0.5,
                ..nominal
            },
        ),
        light(
            "intensity ×1.6",
            Lighting {
                intensity: 1.6,
                ..nominal
            },
        ),
        light(
            "warm light",
            Lighting {
                colour: WARM,
                ..nominal
            },
        ),
        light(
            "low light angle",
            Lighting {
                // About 16° above the table.
                direction: Vector3::new(1.0, 0.3, -0.3),
                ..nominal
            },
        ),
        camera(
            "noise 8/255",
            RenderConfig {
                noise: Some(noise(8.0)),
                ..RenderConfig::default()
            },
        ),
        camera(
            "defocus 2 px",
            RenderConfig {
                defocus: Some(Defocus { sigma: 2.0 }),
                ..RenderConfig::default()
            },
        ),
        camera(
            "soiling",
            RenderConfig {
                soiling: Some(Soiling::default()),
                ..RenderConfig::default()
            },
        ),
        Appearance {
            name: "combined",
            lighting: Lighting {
                colour: WARM,
                intensity: 0.7,
                ..nominal
            },
            render: RenderConfig {
                defocus: Some(Defocus { sigma: 1.5 }),
                noise: Some(noise(6.0)),
                ..RenderConfig::default()
            },
        },
    ]
}

//! Renderer settings that are not part of the scene: which adapter, how many
//! samples per pixel, shadows, and the optical and sensor disturbances of
//! the robustness tests.

use super::adapter::AdapterPreference;
use super::error::RenderError;
use serde::{Deserialize, Serialize};

/// Soft shadows of the one directional light, by a shadow map filtered with
/// percentage-closer filtering.
///
/// The map is fitted each frame to the part of the scene in view (see the
/// renderer's `shadow` module), so its texels shrink as the camera closes
/// in; the penumbra is therefore set in metres, not texels, and the
/// shadows look the same from every height.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shadows {
    /// Side of the square shadow map, texels, in 64..=4096. Of it, a frame
    /// uses along each side as many texels as keep each at least a third
    /// of the penumbra long (all of them for a hard shadow), so the map's
    /// size only bounds the cost of wide views. Default 512: the hand
    /// camera 0.2 m above the table uses about 260 along the window's
    /// longer side, the overview camera 0.5 m above all 512.
    pub map_size: u32,
    /// Width of the soft edge of a shadow, metres, in [0, 0.05], by four
    /// bilinear taps a pixel, taken as the nine texels they fall on; never
    /// narrower than two shadow-map texels. 0 takes one bilinear lookup, an
    /// edge one texel wide, and draws faster on a CPU rasteriser. Default 0.003 (a lamp of a few degrees'
    /// angular size over parts a few centimetres tall).
    pub penumbra: f32,
}

impl Default for Shadows {
    fn default() -> Self {
        Self {
            map_size: 512,
            penumbra: 0.003,
        }
    }
}

impl Shadows {
    /// Hard shadows: no penumbra, one lookup a pixel, the default map size.
    pub fn hard() -> Self {
        Self {
            penumbra: 0.0,
            ..Self::default()
        }
    }
}

/// Defocus blur: the image of a point is a Gaussian of this spread, applied
/// in linear light (the paper's §9 robustness claim: "even when the camera
/// focus is not correctly adjusted").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Defocus {
    /// Standard deviation of the blur, pixels, in (0, 20]. Default 1.0.
    pub sigma: f32,
}

impl Default for Defocus {
    fn default() -> Self {
        Self { sigma: 1.0 }
    }
}

/// Additive Gaussian sensor noise on the 8-bit image, independent per pixel
/// and channel, seeded: frame k of a renderer built with seed s has the same
/// noise on every run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Standard deviation as a fraction of full scale, in (0, 1]. Default
    /// 0.02 (about 5 of 255 levels).
    pub sigma: f32,
    /// Seed of the noise. Default 0.
    pub seed: u64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            sigma: 0.02,
            seed: 0,
        }
    }
}

/// How the [`super::Renderer`] draws, beyond the scene itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RenderConfig {
    /// Which kind of adapter to prefer. Default [`AdapterPreference::Auto`]
    /// (a real GPU where there is one). The environment variables
    /// `WGPU_BACKEND`, `WGPU_ADAPTER_NAME` and `WGPU_POWER_PREF` override it.
    pub adapter: AdapterPreference,
    /// Use only an adapter whose name contains this (case-insensitive).
    /// Default `None` (any).
    pub adapter_name: Option<String>,
    /// Multisamples per pixel, 1 or 4. Default 1. With 4 a pixel integrates
    /// the light over its area as a sensor pixel does; that costs about
    /// twice the time on a CPU rasteriser and, after the front end's
    /// threshold, does not change the servo's result: the main job
    /// positions within 0.07 mm on average with either (40 trials each).
    pub samples: u32,
    /// Soft shadows, or `None` for none. Default `Some(Shadows::default())`.
    pub shadows: Option<Shadows>,
    /// Defocus blur, or `None` for a sharp image. Default `None`.
    pub defocus: Option<Defocus>,
    /// Sensor noise, or `None` for a noise-free image. Default `None`.
    pub noise: Option<SensorNoise>,
    /// Colour where nothing is drawn, linear RGB in [0, 1]. Default black.
    pub background: [f32; 3],
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            adapter: AdapterPreference::Auto,
            adapter_name: None,
            samples: 1,
            shadows: Some(Shadows::default()),
            defocus: None,
            noise: None,
            background: [0.0; 3],
        }
    }
}

impl RenderConfig {
    /// A builder starting from [`RenderConfig::default`].
    pub fn builder() -> RenderConfigBuilder {
        RenderConfigBuilder {
            config: RenderConfig::default(),
        }
    }

    /// Checks every setting against its documented range.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |reason: String| Err(RenderError::InvalidConfig { reason });
        if self.samples != 1 && self.samples != 4 {
            return bad(format!("samples must be 1 or 4, not {}", self.samples));
        }
        if let Some(s) = &self.shadows {
            if !(64..=4096).contains(&s.map_size) {
                return bad(format!("shadow map size {} not in 64..=4096", s.map_size));
            }
            if !(0.0..=0.05).contains(&s.penumbra) {
                return bad(format!("shadow penumbra {} m not in [0, 0.05]", s.penumbra));
            }
        }
        if let Some(d) = &self.defocus
            && !(d.sigma > 0.0 && d.sigma <= 20.0)
        {
            return bad(format!("defocus sigma {} not in (0, 20]", d.sigma));
        }
        if let Some(n) = &self.noise
            && !(n.sigma > 0.0 && n.sigma <= 1.0)
        {
            return bad(format!("noise sigma {} not in (0, 1]", n.sigma));
        }
        if !self.background.iter().all(|c| (0.0..=1.0).contains(c)) {
            return bad(format!("background {:?} not in [0, 1]", self.background));
        }
        Ok(())
    }
}

/// Builds a [`RenderConfig`] option by option; [`RenderConfigBuilder::build`]
/// validates.
#[derive(Debug, Clone)]
pub struct RenderConfigBuilder {
    config: RenderConfig,
}

impl RenderConfigBuilder {
    /// Sets [`RenderConfig::adapter`].
    pub fn adapter(mut self, preference: AdapterPreference) -> Self {
        self.config.adapter = preference;
        self
    }

    /// Sets [`RenderConfig::adapter_name`].
    pub fn adapter_name(mut self, name: impl Into<String>) -> Self {
        self.config.adapter_name = Some(name.into());
        self
    }

    /// Sets [`RenderConfig::samples`].
    pub fn samples(mut self, samples: u32) -> Self {
        self.config.samples = samples;
        self
    }

    /// Sets [`RenderConfig::shadows`].
    pub fn shadows(mut self, shadows: Option<Shadows>) -> Self {
        self.config.shadows = shadows;
        self
    }

    /// Sets [`RenderConfig::defocus`].
    pub fn defocus(mut self, defocus: Option<Defocus>) -> Self {
        self.config.defocus = defocus;
        self
    }

    /// Sets [`RenderConfig::noise`].
    pub fn noise(mut self, noise: Option<SensorNoise>) -> Self {
        self.config.noise = noise;
        self
    }

    /// Sets [`RenderConfig::background`].
    pub fn background(mut self, background: [f32; 3]) -> Self {
        self.config.background = background;
        self
    }

    /// The configuration, or the first setting out of range.
    pub fn build(self) -> Result<RenderConfig, RenderError> {
        self.config.validate()?;
        Ok(self.config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid() {
        assert_eq!(RenderConfig::default().validate(), Ok(()));
    }

    #[test]
    fn out_of_range_settings_are_typed_errors() {
        let cases = [
            RenderConfig::builder().samples(3).build(),
            RenderConfig::builder()
                .shadows(Some(Shadows {
                    map_size: 16,
                    penumbra: 0.003,
                }))
                .build(),
            RenderConfig::builder()
                .defocus(Some(Defocus { sigma: f32::NAN }))
                .build(),
            RenderConfig::builder()
                .noise(Some(SensorNoise {
                    sigma: -0.1,
                    seed: 1,
                }))
                .build(),
            RenderConfig::builder().background([2.0, 0.0, 0.0]).build(),
        ];
        for case in cases {
            assert!(
                matches!(case, Err(RenderError::InvalidConfig { .. })),
                "{case:?}"
            );
        }
    }
}

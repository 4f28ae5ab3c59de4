//! Renderer settings that are not part of the scene: which adapter, how many
//! samples per pixel, shadows, and the optical, sensor and soiling
//! disturbances of the robustness tests.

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

/// Soiling (the paper's §9: "robust even when ... objects are soiled"):
/// dark and light stains on the parts and dust specks on the table, seeded,
/// fixed to the bodies so that they move with them.
///
/// It dirties only the instances whose [`Material::soiled`] is set: a
/// [`Surface::Smooth`] surface gets stains, a textured one
/// ([`Surface::Granular`], [`Surface::Image`]) gets dust. The stains are a
/// two-octave value noise in the body frame, its lattice turned obliquely
/// to the body axes so that every flat face cuts it alike; where the noise
/// is in its lowest `coverage / 2` quantile the face is darkened, in its
/// highest lightened. They are fixed by the seed and the instance's mesh
/// id (instances of one mesh share them). Dust lies on a square lattice of
/// side `speck_size` in the body x–y plane: a `dust` fraction of its cells
/// holds one round speck, a quarter cell in radius, dark or light alike
/// often. A dark stain or speck multiplies the diffuse colour by
/// `1 − contrast` at its core, a light one moves it that fraction of the
/// way to the light grey of [`SOIL_LIGHT`](super::SOIL_LIGHT).
///
/// [`Material::soiled`]: crate::sim::Material::soiled
/// [`Surface::Smooth`]: crate::sim::Surface::Smooth
/// [`Surface::Granular`]: crate::sim::Surface::Granular
/// [`Surface::Image`]: crate::sim::Surface::Image
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Soiling {
    /// Seed of the stains and the dust. Default 0.
    pub seed: u64,
    /// Fraction of a soiled smooth surface under a stain (half of it dark,
    /// half light), in [0, 1]. Default 0.3.
    pub coverage: f32,
    /// Strength of a stain's or speck's core, in (0, 1]. Default 0.3.
    pub contrast: f32,
    /// Lattice spacing of the stains' noise, metres, in [0.0005, 0.05]:
    /// stains are about this wide. Default 0.004.
    pub stain_size: f32,
    /// Fraction of the dust lattice's cells that hold a speck, in [0, 1]
    /// (a speck covers π/16 of its cell). Default 0.2.
    pub dust: f32,
    /// Side of a dust lattice cell, metres, in [0.0002, 0.01]: a speck is
    /// half of it across. Default 0.0015.
    pub speck_size: f32,
}

impl Default for Soiling {
    fn default() -> Self {
        Self {
            seed: 0,
            coverage: 0.3,
            contrast: 0.3,
            stain_size: 0.004,
            dust: 0.2,
            speck_size: 0.0015,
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
    /// Multisamples per pixel, 1 or 4. Default 4: a pixel integrates the
    /// light over its area, as a sensor's pixel does, so an edge that
    /// crosses it gives a level between the two sides rather than an
    /// aliased step, which defocus would then blur as no camera does. 1
    /// draws faster on a CPU rasteriser (`benches/render.rs`,
    /// `docs/results/benchmarks.md`).
    pub samples: u32,
    /// Soft shadows, or `None` for none. Default `Some(Shadows::default())`.
    pub shadows: Option<Shadows>,
    /// Defocus blur, or `None` for a sharp image. Default `None`.
    pub defocus: Option<Defocus>,
    /// Sensor noise, or `None` for a noise-free image. Default `None`.
    pub noise: Option<SensorNoise>,
    /// Soiling of the parts and the table, or `None` for clean ones.
    /// Default `None`. Absent from a saved configuration: `None`.
    #[serde(default)]
    pub soiling: Option<Soiling>,
    /// Colour where nothing is drawn, linear RGB in [0, 1]. Default black.
    pub background: [f32; 3],
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            adapter: AdapterPreference::Auto,
            adapter_name: None,
            samples: 4,
            shadows: Some(Shadows::default()),
            defocus: None,
            noise: None,
            soiling: None,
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
        if let Some(s) = &self.soiling {
            let within = |v: f32, lo: f32, hi: f32| (lo..=hi).contains(&v);
            if !within(s.coverage, 0.0, 1.0) {
                return bad(format!("soiling coverage {} not in [0, 1]", s.coverage));
            }
            if !(s.contrast > 0.0 && s.contrast <= 1.0) {
                return bad(format!("soiling contrast {} not in (0, 1]", s.contrast));
            }
            if !within(s.stain_size, 0.0005, 0.05) {
                return bad(format!(
                    "soiling stain size {} m not in [0.0005, 0.05]",
                    s.stain_size
                ));
            }
            if !within(s.dust, 0.0, 1.0) {
                return bad(format!("soiling dust {} not in [0, 1]", s.dust));
            }
            if !within(s.speck_size, 0.0002, 0.01) {
                return bad(format!(
                    "soiling speck size {} m not in [0.0002, 0.01]",
                    s.speck_size
                ));
            }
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

    /// Sets [`RenderConfig::soiling`].
    pub fn soiling(mut self, soiling: Option<Soiling>) -> Self {
        self.config.soiling = soiling;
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

    /// Each soiling setting is accepted at the ends of its documented
    /// range and refused just outside them.
    #[test]
    fn soiling_ranges_are_the_documented_ones() {
        type Set = fn(&mut Soiling, f32);
        let fields: [(Set, f32, f32, bool); 5] = [
            (|s, v| s.coverage = v, 0.0, 1.0, true),
            (|s, v| s.contrast = v, 0.0, 1.0, false),
            (|s, v| s.stain_size = v, 0.0005, 0.05, true),
            (|s, v| s.dust = v, 0.0, 1.0, true),
            (|s, v| s.speck_size = v, 0.0002, 0.01, true),
        ];
        let check = |set: Set, v: f32| {
            let mut soiling = Soiling::default();
            set(&mut soiling, v);
            RenderConfig::builder()
                .soiling(Some(soiling))
                .build()
                .is_ok()
        };
        for (set, lo, hi, closed_below) in fields {
            assert_eq!(check(set, lo), closed_below, "{lo}");
            assert!(check(set, hi), "{hi}");
            assert!(!check(set, hi * 1.001 + 1e-6), "above {hi}");
            assert!(!check(set, lo * 0.999 - 1e-6), "below {lo}");
            assert!(!check(set, f32::NAN));
        }
        assert_eq!(RenderConfig::default().soiling, None);
        let d = Soiling::default();
        assert_eq!(
            (
                d.seed,
                d.coverage,
                d.contrast,
                d.stain_size,
                d.dust,
                d.speck_size
            ),
            (0, 0.3, 0.3, 0.004, 0.2, 0.0015)
        );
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
            RenderConfig::builder()
                .soiling(Some(Soiling {
                    coverage: f32::NAN,
                    ..Soiling::default()
                }))
                .build(),
        ];
        for case in cases {
            assert!(
                matches!(case, Err(RenderError::InvalidConfig { .. })),
                "{case:?}"
            );
        }
    }
}

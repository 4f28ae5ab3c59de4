//! The stains and dust of [`Soiling`]: the CPU reference of what the
//! fragment shader (`shaders/scene.wgsl`) computes, and the stain
//! thresholds the renderer hands it.

use super::config::Soiling;
use super::granular::{lattice, seed_words, value_noise};
use crate::sim::snapshot::MeshId;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The light grey, linear RGB, that a light stain or speck moves a surface
/// towards (dried residue, dust).
pub const SOIL_LIGHT: f32 = 0.7;

/// The turn applied to body-frame points before the stains' noise: about
/// the axis (1, 2, 3) by 1 rad, so that no flat face of a body lies in a
/// lattice plane (the noise's spread differs on those) and every face
/// shows the documented coverage. Rows; scene.wgsl has the same values.
const TURN: [[f32; 3]; 3] = [
    [0.573_138, -0.609_007, 0.548_292],
    [0.740_349, 0.671_645, -0.027_879],
    [-0.351_279, 0.421_906, 0.835_822],
];

/// Half the width, in noise values, of a stain's soft edge.
pub(crate) const STAIN_EDGE: f32 = 0.02;

/// Points of the noise sampled for its quantiles.
const QUANTILE_SAMPLES: usize = 4096;

fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The two-octave noise of the stains at the body point `p`, in [0, 1).
fn stain_noise(p: [f32; 3], size: f32, seed: [u32; 2]) -> f32 {
    let q: [f32; 3] = std::array::from_fn(|i| (0..3).map(|j| TURN[i][j] * p[j]).sum());
    let fine = [seed[0] ^ 0x68e3_1da4, seed[1] ^ 0xb529_7a4d];
    (value_noise(q, size, seed) + 0.5 * value_noise(q, 0.5 * size, fine)) / 1.5
}

impl Soiling {
    /// The seed words of the stains and dust on the mesh `mesh`.
    pub(crate) fn mesh_seed(&self, mesh: MeshId) -> [u32; 2] {
        seed_words(self.seed ^ mesh.0.wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }

    /// The stain noise's values below which a surface is stained dark and
    /// above which light: its `coverage / 2` and `1 − coverage / 2`
    /// quantiles, estimated from 4096 points of a fixed sample (the
    /// noise's distribution does not depend on the seed).
    pub fn stain_thresholds(&self) -> [f32; 2] {
        if self.coverage <= 0.0 {
            // Beyond the noise's range on both sides: no stain at all.
            return [-1.0, 2.0];
        }
        let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
        let span = 64.0 * self.stain_size;
        let mut values: Vec<f32> = (0..QUANTILE_SAMPLES)
            .map(|_| {
                let p = [0; 3].map(|_| rng.random::<f32>() * span);
                stain_noise(p, self.stain_size, [0x5eed, 0])
            })
            .collect();
        values.sort_by(f32::total_cmp);
        let at =
            |q: f32| values[((q * QUANTILE_SAMPLES as f32) as usize).min(QUANTILE_SAMPLES - 1)];
        let half = 0.5 * self.coverage;
        [at(half), at(1.0 - half)]
    }

    /// The stain at the body point `p` (metres) of a smooth surface of the
    /// mesh `mesh`, given [`Soiling::stain_thresholds`]: −1 at a dark
    /// stain's core, +1 at a light one's, 0 clean, soft in between.
    pub fn stain_at(&self, thresholds: [f32; 2], mesh: MeshId, p: [f32; 3]) -> f32 {
        let v = stain_noise(p, self.stain_size, self.mesh_seed(mesh));
        let [dark, light] = thresholds;
        smoothstep(light - STAIN_EDGE, light + STAIN_EDGE, v)
            - (1.0 - smoothstep(dark - STAIN_EDGE, dark + STAIN_EDGE, v))
    }

    /// The dust speck at the body point `p` (metres) of a textured surface
    /// of the mesh `mesh`: −1 at a dark speck's core, +1 at a light one's,
    /// 0 between specks.
    pub fn speck_at(&self, mesh: MeshId, p: [f32; 3]) -> f32 {
        let seed = self.mesh_seed(mesh);
        let (u, v) = (p[0] / self.speck_size, p[1] / self.speck_size);
        let (cu, cv) = (u.floor(), v.floor());
        let (i, j) = (cu as i32, cv as i32);
        if lattice(i, j, 0, seed) >= self.dust {
            return 0.0;
        }
        let centre = [1, 2].map(|k| 0.3 + 0.4 * lattice(i, j, k, seed));
        let distance = (u - cu - centre[0]).hypot(v - cv - centre[1]);
        let core = 1.0 - smoothstep(0.2, 0.3, distance);
        if lattice(i, j, 3, seed) < 0.5 {
            -core
        } else {
            core
        }
    }

    /// The diffuse colour `colour` under a stain or speck of signed strength
    /// `amount` (as [`Soiling::stain_at`] and [`Soiling::speck_at`] give).
    pub fn soiled_colour(&self, colour: [f32; 3], amount: f32) -> [f32; 3] {
        let dark = self.contrast * (-amount).max(0.0);
        let light = self.contrast * amount.max(0.0);
        colour.map(|c| c * (1.0 - dark) + (SOIL_LIGHT - c) * light)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fraction of points of the face z = `z` of mesh `mesh` that a
    /// stain covers (its strength past one half).
    fn stained_fraction(soiling: &Soiling, mesh: MeshId, z: f32) -> f32 {
        let thresholds = soiling.stain_thresholds();
        let n = 120;
        let step = 0.25 * soiling.stain_size;
        let stained = (0..n * n)
            .filter(|k| {
                let p = [(k % n) as f32 * step, (k / n) as f32 * step, z];
                soiling.stain_at(thresholds, mesh, p).abs() > 0.5
            })
            .count();
        stained as f32 / (n * n) as f32
    }

    #[test]
    fn stains_cover_the_documented_fraction_of_any_face() {
        for coverage in [0.1, 0.3, 0.6] {
            let soiling = Soiling {
                coverage,
                ..Soiling::default()
            };
            // Faces at several heights, on lattice planes and between.
            for (mesh, z) in [(3, 0.0), (4, 0.0125), (1003, 0.002), (9, 0.0071)] {
                let f = stained_fraction(&soiling, MeshId(mesh), z);
                assert!((f - coverage).abs() < 0.1, "{coverage}: {f} at {z}");
            }
        }
        let clean = Soiling {
            coverage: 0.0,
            ..Soiling::default()
        };
        assert_eq!(stained_fraction(&clean, MeshId(1), 0.0), 0.0);
    }

    #[test]
    fn stains_are_dark_and_light_alike_and_fixed_by_seed_and_mesh() {
        let soiling = Soiling::default();
        let t = soiling.stain_thresholds();
        let points: Vec<[f32; 3]> = (0..2000)
            .map(|k| [k as f32 * 0.00071, (k % 37) as f32 * 0.0013, 0.004])
            .collect();
        let at = |s: &Soiling, mesh: u64| -> Vec<f32> {
            points
                .iter()
                .map(|p| s.stain_at(t, MeshId(mesh), *p))
                .collect()
        };
        let a = at(&soiling, 5);
        let dark = a.iter().filter(|v| **v < -0.5).count() as f32;
        let light = a.iter().filter(|v| **v > 0.5).count() as f32;
        assert!(dark > 0.0 && light > 0.0);
        assert!(
            (dark / light).ln().abs() < 0.7,
            "{dark} dark, {light} light"
        );
        assert_eq!(a, at(&soiling, 5));
        let other_seed = Soiling { seed: 1, ..soiling };
        assert_ne!(a, at(&other_seed, 5));
        assert_ne!(a, at(&soiling, 6));
    }

    #[test]
    fn specks_take_their_share_of_the_table() {
        let soiling = Soiling::default();
        let n = 400;
        let step = soiling.speck_size / 7.0;
        let amounts: Vec<f32> = (0..n * n)
            .map(|k| {
                let p = [(k % n) as f32 * step, (k / n) as f32 * step, 0.0];
                soiling.speck_at(MeshId(1), p)
            })
            .collect();
        let covered =
            amounts.iter().filter(|a| a.abs() > 0.5).count() as f32 / amounts.len() as f32;
        // A quarter-cell radius covers π/16 of a cell.
        let expected = soiling.dust * std::f32::consts::PI / 16.0;
        assert!(
            (covered - expected).abs() < 0.3 * expected,
            "{covered} vs {expected}"
        );
        assert!(amounts.iter().any(|a| *a < -0.99) && amounts.iter().any(|a| *a > 0.99));
        let none = Soiling {
            dust: 0.0,
            ..soiling
        };
        assert_eq!(none.speck_at(MeshId(1), [0.0123, 0.0456, 0.0]), 0.0);
    }

    #[test]
    fn soiled_colours_stay_between_the_colour_and_its_stains() {
        let soiling = Soiling {
            contrast: 0.5,
            ..Soiling::default()
        };
        let c = [0.8, 0.1, 0.02];
        assert_eq!(soiling.soiled_colour(c, 0.0), c);
        let dark = soiling.soiled_colour(c, -1.0);
        let light = soiling.soiled_colour(c, 1.0);
        for k in 0..3 {
            assert!((dark[k] - c[k] * 0.5).abs() < 1e-6);
            assert!((light[k] - (c[k] + SOIL_LIGHT) * 0.5).abs() < 1e-6);
        }
    }
}

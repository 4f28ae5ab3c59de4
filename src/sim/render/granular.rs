//! The procedural granular texture of the paper's table (§2, Fig. 1: the
//! grey, grainy assembly table is the background the silhouette extraction
//! of §4.1 must reject).
//!
//! Value noise: every point of an integer lattice of spacing `grain` (in
//! the body frame of the textured mesh, so the texture moves with it) gets
//! a pseudo-random value in [0, 1) from a hash of its coordinates and the
//! seed; between lattice points the value is interpolated with smoothstep
//! weights. The colour is modulated by `1 + contrast·(2·value − 1)`.
//!
//! The fragment shader (`shaders/scene.wgsl`) computes exactly this; this
//! file is its CPU reference, against which the tests check rendered
//! pixels.

use serde::{Deserialize, Serialize};

/// One seeded granular texture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GranularTexture {
    /// Seed of the noise.
    pub seed: u64,
    /// Lattice spacing, metres.
    pub grain: f32,
    /// Relative brightness variation in [0, 1].
    pub contrast: f32,
}

/// The PCG output permutation on one 32-bit word (Jarzynski & Olano 2020,
/// "Hash functions for GPU rendering"): integer-exact on every adapter.
pub(crate) fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// The seed split into the two words the shader receives.
pub(crate) fn seed_words(seed: u64) -> [u32; 2] {
    [seed as u32, (seed >> 32) as u32]
}

/// Value in [0, 1) of one lattice point: the coordinates mixed by the
/// spatial hash of Teschner et al. (2003, large odd multipliers and xor),
/// then two PCG rounds with the seed words, which is half the cost of one
/// PCG round per coordinate with no visible pattern.
pub(crate) fn lattice(x: i32, y: i32, z: i32, seed: [u32; 2]) -> f32 {
    let mix = (x as u32).wrapping_mul(0x8da6_b343)
        ^ (y as u32).wrapping_mul(0xd816_3841)
        ^ (z as u32).wrapping_mul(0xcb1a_b31f);
    let h = pcg(pcg(mix ^ seed[0]) ^ seed[1]);
    // 24 bits convert to f32 exactly.
    (h >> 8) as f32 / 16_777_216.0
}

fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// The value noise in [0, 1) at `p` on a lattice of spacing `grain`.
pub(crate) fn value_noise(p: [f32; 3], grain: f32, seed: [u32; 2]) -> f32 {
    let q = p.map(|c| c / grain);
    let cell = q.map(f32::floor);
    let f: [f32; 3] = std::array::from_fn(|i| smooth(q[i] - cell[i]));
    let c = cell.map(|c| c as i32);
    let mut value = 0.0;
    for corner in 0..8 {
        let d = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
        let w: f32 = (0..3)
            .map(|i| if d[i] == 1 { f[i] } else { 1.0 - f[i] })
            .product();
        value += w * lattice(c[0] + d[0], c[1] + d[1], c[2] + d[2], seed);
    }
    value
}

impl GranularTexture {
    /// The noise value in [0, 1) at `p`, body frame, metres.
    pub fn value_at(&self, p: [f32; 3]) -> f32 {
        value_noise(p, self.grain, seed_words(self.seed))
    }

    /// The factor the diffuse colour is multiplied by at `p`:
    /// `1 + contrast·(2·value − 1)`, in [1 − contrast, 1 + contrast].
    pub fn modulation(&self, p: [f32; 3]) -> f32 {
        1.0 + self.contrast * (2.0 * self.value_at(p) - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(seed: u64) -> GranularTexture {
        GranularTexture {
            seed,
            grain: 0.002,
            contrast: 0.3,
        }
    }

    #[test]
    fn lattice_points_take_their_hashed_value() {
        let t = texture(7);
        let v = t.value_at([0.004, -0.006, 0.0]);
        assert!((v - lattice(2, -3, 0, seed_words(7))).abs() < 1e-6);
    }

    #[test]
    fn values_are_in_range_with_mean_near_a_half() {
        let t = texture(3);
        let n = 4000;
        let values: Vec<f32> = (0..n)
            .map(|i| t.value_at([i as f32 * 0.00137, (i % 61) as f32 * 0.0011, 0.0]))
            .collect();
        assert!(values.iter().all(|v| (0.0..1.0).contains(v)));
        let mean = values.iter().sum::<f32>() / n as f32;
        assert!((mean - 0.5).abs() < 0.05, "mean {mean}");
    }

    #[test]
    fn the_seed_changes_the_texture_and_fixes_it() {
        let p = [0.0123, 0.0456, 0.0];
        assert_eq!(texture(1).value_at(p), texture(1).value_at(p));
        let differ = (0..32)
            .filter(|&i| {
                let p = [i as f32 * 0.0031, 0.001, 0.0];
                (texture(1).value_at(p) - texture(2).value_at(p)).abs() > 1e-3
            })
            .count();
        assert!(differ > 24, "{differ}");
    }

    #[test]
    fn noise_is_continuous_across_cells() {
        let t = texture(5);
        let a = t.value_at([0.002 - 1e-7, 0.001, 0.0]);
        let b = t.value_at([0.002 + 1e-7, 0.001, 0.0]);
        assert!((a - b).abs() < 1e-3);
    }

    #[test]
    fn modulation_stays_within_the_contrast() {
        let t = texture(9);
        for i in 0..500 {
            let m = t.modulation([i as f32 * 0.0007, i as f32 * 0.0003, 0.0]);
            assert!((0.7..=1.3).contains(&m));
        }
    }
}

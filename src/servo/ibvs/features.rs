//! The moment features and their interaction matrices (Tahri &
//! Chaumette 2005).

use super::*;

/// The normalisation of a<sub>n</sub>: depth and area at the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalisation {
    /// a\*, the area at the goal, normalised units.
    pub goal_area: f64,
    /// Z\*, the depth at the goal, metres.
    pub goal_depth: f64,
}

/// The four moment features of Tahri & Chaumette (2005).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentFeatures {
    /// x<sub>n</sub> = a<sub>n</sub> x<sub>g</sub>, metres.
    pub xn: f64,
    /// y<sub>n</sub> = a<sub>n</sub> y<sub>g</sub>, metres.
    pub yn: f64,
    /// a<sub>n</sub> = Z\*√(a\*/a), metres.
    pub an: f64,
    /// α = ½ atan2(2μ₁₁, μ₂₀ − μ₀₂), radians in [−π/2, π/2].
    pub alpha: f64,
}

impl MomentFeatures {
    /// The features of `m`.
    pub fn of(m: &ImageMoments, norm: &Normalisation) -> Self {
        let an = norm.goal_depth * (norm.goal_area / m.area).sqrt();
        let [mu20, mu11, mu02, ..] = m.central;
        Self {
            xn: an * m.xg,
            yn: an * m.yg,
            an,
            alpha: 0.5 * (2.0 * mu11).atan2(mu20 - mu02),
        }
    }

    /// (x<sub>n</sub>, y<sub>n</sub>, a<sub>n</sub>, α).
    pub fn to_vector(&self) -> Vector4<f64> {
        Vector4::new(self.xn, self.yn, self.an, self.alpha)
    }

    /// s − s\*, with α's difference wrapped into [−π/2, π/2).
    pub fn error(&self, goal: &MomentFeatures) -> Vector4<f64> {
        let mut e = self.to_vector() - goal.to_vector();
        e[3] = wrap(e[3], PI);
        e
    }
}

/// The interaction matrix of a central moment μ<sub>ij</sub>, i + j = 2 (Chaumette
/// 2004, eq. 17), for the plane `plane`.
pub(super) fn central_row(m: &ImageMoments, i: u32, j: u32, plane: &Plane) -> RowVector6<f64> {
    let (a_, b_, c_) = (plane.a, plane.b, plane.c);
    let (fi, fj) = (f64::from(i), f64::from(j));
    let mu = |p: i64, q: i64| {
        if p < 0 || q < 0 {
            0.0
        } else {
            m.mu(p as u32, q as u32)
        }
    };
    let (i_, j_) = (i64::from(i), i64::from(j));
    let a = m.area;
    let (n20, n11, n02) = (m.mu(2, 0) / a, m.mu(1, 1) / a, m.mu(0, 2) / a);
    let (xg, yg) = (m.xg, m.yg);
    let order = fi + fj;
    let vx = -(fi + 1.0) * a_ * mu(i_, j_) - fi * b_ * mu(i_ - 1, j_ + 1);
    let vy = -fj * a_ * mu(i_ + 1, j_ - 1) - (fj + 1.0) * b_ * mu(i_, j_);
    let wx = (order + 3.0) * mu(i_, j_ + 1)
        + fi * xg * mu(i_ - 1, j_ + 1)
        + (fi + 2.0 * fj + 3.0) * yg * mu(i_, j_)
        - 4.0 * fi * n11 * mu(i_ - 1, j_)
        - 4.0 * fj * n02 * mu(i_, j_ - 1);
    let wy = -(order + 3.0) * mu(i_ + 1, j_)
        - (2.0 * fi + fj + 3.0) * xg * mu(i_, j_)
        - fj * yg * mu(i_ + 1, j_ - 1)
        + 4.0 * fi * n20 * mu(i_ - 1, j_)
        + 4.0 * fj * n11 * mu(i_, j_ - 1);
    let vz = -a_ * wy + b_ * wx + (order + 2.0) * c_ * mu(i_, j_);
    let wz = fi * mu(i_ - 1, j_ + 1) - fj * mu(i_ + 1, j_ - 1);
    RowVector6::new(vx, vy, vz, wx, wy, wz)
}

/// The interaction matrix of (x<sub>n</sub>, y<sub>n</sub>, a<sub>n</sub>, α), rows in that order, columns
/// (v<sub>x</sub>, v<sub>y</sub>, v<sub>z</sub>, ω<sub>x</sub>, ω<sub>y</sub>, ω<sub>z</sub>) of the camera velocity in the camera frame
/// (ViSP's order), for the object plane `plane` (see the [module
/// docs](super)).
pub fn interaction(m: &ImageMoments, norm: &Normalisation, plane: &Plane) -> Matrix4x6<f64> {
    let f = MomentFeatures::of(m, norm);
    let a = m.area;
    let (xg, yg) = (m.xg, m.yg);
    let (n20, n11, n02) = (m.mu(2, 0) / a, m.mu(1, 1) / a, m.mu(0, 2) / a);
    let (pa, pb, pc) = (plane.a, plane.b, plane.c);
    let inv_zg = pa * xg + pb * yg + pc;
    let l_a = RowVector6::new(
        -a * pa,
        -a * pb,
        a * (3.0 * inv_zg - pc),
        3.0 * a * yg,
        -3.0 * a * xg,
        0.0,
    );
    let l_an = l_a * (-f.an / (2.0 * a));
    let l_xg = RowVector6::new(
        -inv_zg,
        0.0,
        xg * inv_zg + 4.0 * (pa * n20 + pb * n11),
        xg * yg + 4.0 * n11,
        -(1.0 + xg * xg + 4.0 * n20),
        yg,
    );
    let l_yg = RowVector6::new(
        0.0,
        -inv_zg,
        yg * inv_zg + 4.0 * (pa * n11 + pb * n02),
        1.0 + yg * yg + 4.0 * n02,
        -xg * yg - 4.0 * n11,
        -xg,
    );
    let l_xn = l_an * xg + l_xg * f.an;
    let l_yn = l_an * yg + l_yg * f.an;
    let (mu20, mu11, mu02) = (m.mu(2, 0), m.mu(1, 1), m.mu(0, 2));
    let u = mu20 - mu02;
    let d = u * u + 4.0 * mu11 * mu11;
    let l20 = central_row(m, 2, 0, plane);
    let l11 = central_row(m, 1, 1, plane);
    let l02 = central_row(m, 0, 2, plane);
    let l_alpha = (l11 * u - (l20 - l02) * mu11) / d;
    Matrix4x6::from_rows(&[l_xn, l_yn, l_an, l_alpha])
}

/// The camera twist (v, ω) in the camera frame of the tool twist
/// `tool` = (v, ω) in the tool frame, for a camera at pose `hand_eye` in
/// the tool frame: ω<sub>c</sub> = Rᵀω, v<sub>c</sub> = Rᵀ(v + ω × t).
pub fn camera_twist(
    hand_eye: &Isometry3<f64>,
    tool: &nalgebra::Vector6<f64>,
) -> nalgebra::Vector6<f64> {
    let r_inv = hand_eye.rotation.inverse();
    let v = tool.fixed_rows::<3>(0).into_owned();
    let w = tool.fixed_rows::<3>(3).into_owned();
    let vc = r_inv * (v + w.cross(&hand_eye.translation.vector));
    let wc = r_inv * w;
    nalgebra::Vector6::new(vc.x, vc.y, vc.z, wc.x, wc.y, wc.z)
}

/// Which interaction matrix the control law inverts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InteractionModel {
    /// The current image's, with the plane's distance estimated from the
    /// area (d = d\*·a<sub>n</sub>/Z\*). The default.
    #[default]
    Current,
    /// The goal view's, L(s\*), computed once.
    Desired,
    /// The mean ½(L(s) + L(s\*)).
    Mean,
}

//! The eigenspace: PCA of k training images by the snapshot method
//! (paper §5.1–5.2).
//!
//! The paper's covariance matrix `Q = 1/k Σ (xⁱ−μ)(xⁱ−μ)ᵀ` is m×m — for a
//! 128×128 crop that is 16 384² entries — and, as §5.2 says, "completely
//! intractable". Its non-zero eigenvalues are those of the k×k Gram matrix
//! `G = X Xᵀ` (rows of `X` are the centred samples) divided by k, and if
//! `G vᵢ = γᵢ vᵢ` then `aᵢ = Xᵀvᵢ / ‖Xᵀvᵢ‖` satisfies `λᵢ aᵢ = Q aᵢ` with
//! `λᵢ = γᵢ / k`. So this module forms `G` in f64 (exactly by popcounts for
//! masks, by a vectorised upper-triangle kernel for grey samples), finds its
//! l largest eigenpairs through its tridiagonal form (bisection and inverse
//! iteration) where that pays (k ≥ 4(2l+8)), and otherwise, or where a
//! residual is not at rounding level, by nalgebra's full
//! `try_symmetric_eigen` under an iteration budget (plain `symmetric_eigen`
//! may never return on some inputs). The projection is the paper's
//! `p = A(x − μ)`, with `A = (a₁ … a_l)ᵀ`; §5.2 writes `A·x`, which differs
//! only by the constant `A μ`, and centring keeps the manifold of Fig. 5
//! around the origin, which §5.3's atan2 relies on.
//!
//! Choices where the paper is silent:
//! - eigenvalues are those of `Q` with the paper's `1/k` (scikit-learn's
//!   `explained_variance_` uses `1/(k−1)`);
//! - each component's sign is fixed so that its entry of largest magnitude
//!   is positive, which makes training independent of solver details;
//! - identical training samples are an error unless
//!   [`EigenspaceConfig::allow_duplicates`] is set: they add nothing but a
//!   zero eigenvalue, and a rotation sequence that contains them is of a
//!   symmetric part, which the caller should know.
//!
//! # Limits
//!
//! Training and loading check counts before they allocate: at most
//! [`MAX_COMPONENTS`] components and [`MAX_TRAINING_SAMPLES`] samples (the
//! Gram matrix is k×k), and sample values (and a saved mean) of magnitude
//! at most [`MAX_SAMPLE_MAGNITUDE`], so that projections stay finite. A
//! trained eigenspace passes the same consistency checks as a loaded one,
//! so it always loads back; samples whose variance is too small for f64 to
//! resolve (values around 10⁻¹⁶⁰) are [`EigenError::Unresolvable`].
//!
//! # Example
//!
//! Train on a rotation sequence of a bar, project a view (Fig. 5):
//!
//! ```
//! use eyeinhand::eigen::{Eigenspace, EigenspaceConfig};
//! use eyeinhand::vision::Mask;
//!
//! // 36 views of an off-centre bar, every 10°.
//! let views: Vec<Mask> = (0..36)
//!     .map(|v| {
//!         let a = v as f64 * 10f64.to_radians();
//!         Mask::from_fn(32, 32, |x, y| {
//!             let (dx, dy) = (x as f64 - 15.5, y as f64 - 15.5);
//!             let u = a.cos() * dx + a.sin() * dy;
//!             let w = -a.sin() * dx + a.cos() * dy;
//!             (-4.0..12.0).contains(&u) && w.abs() < 3.0
//!         })
//!         .unwrap()
//!     })
//!     .collect();
//! let config = EigenspaceConfig { components: 4, ..Default::default() };
//! let space = Eigenspace::train(&views, &config)?;
//! assert_eq!(space.components(), 4);
//! // Components come by decreasing variance, and explain part of the total.
//! let ratio = space.explained_variance_ratio();
//! assert!(ratio.windows(2).all(|w| w[0] >= w[1]));
//! assert!(ratio.iter().sum::<f64>() < 1.0);
//! let p = space.project(&views[3])?;
//! assert_eq!(p.len(), 4);
//! // A model saves and loads losslessly.
//! let back = Eigenspace::from_json(&space.to_json()?)?;
//! assert_eq!(back.project(&views[3])?, p);
//! # Ok::<(), eyeinhand::eigen::EigenError>(())
//! ```

use super::EigenError;
use super::dense::{Centred, centred_gram, project};
use super::gram::{PackedMasks, double_centre};
use super::leading::leading_eigenpairs;
use super::sample::Sample;
use crate::persist::{self, Persist, PersistError};
use nalgebra::{DMatrix, DMatrixView};
use serde::{Deserialize, Serialize};

/// The most principal components an eigenspace (or an orientation coding)
/// may keep: 2¹⁰. The paper keeps about 10; the limit bounds the l×l
/// orthonormality check of a loaded basis and the l(l − 1)/2 pairs that
/// [`OrientationCoding::search`](super::OrientationCoding::search) tries.
pub const MAX_COMPONENTS: usize = 1 << 10;

/// The most training samples: 2¹², which bounds the k×k Gram matrix and its
/// eigen-decomposition (128 MiB). A rotation sequence has one view a degree
/// or a few, 360 at most in the paper.
pub const MAX_TRAINING_SAMPLES: usize = 1 << 12;

/// The largest magnitude of a sample value and of a saved mean: 10¹⁰⁰.
/// Pixel values are grey levels or 0/1; with values this bounded, every
/// projection stays below [`MAX_PROJECTION_MAGNITUDE`] and every variance
/// finite.
pub const MAX_SAMPLE_MAGNITUDE: f64 = 1e100;

/// The largest magnitude of a projection (or of a value in a saved
/// decoding table): 10¹⁵⁰. A projection of a sample within
/// [`MAX_SAMPLE_MAGNITUDE`] onto unit components stays below it for any
/// pixel count, and squared distances between such values stay finite.
pub const MAX_PROJECTION_MAGNITUDE: f64 = 1e150;

/// How an [`Eigenspace`] is trained.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenspaceConfig {
    /// Number l of principal components kept. Default 8.
    pub components: usize,
    /// Whether identical training samples are accepted (as from a
    /// symmetric part's rotation sequence). Default `false`: they are a
    /// [`EigenError::DuplicateSamples`].
    pub allow_duplicates: bool,
    /// An eigenvalue of at most this fraction of the largest counts as
    /// zero; asking for more components than remain is
    /// [`EigenError::RankDeficient`]. Default `1e-10`, well above the
    /// `k·ε` noise floor of the Gram route.
    pub rank_tolerance: f64,
    /// Budget of QR iterations of the eigen-solver, per order of the Gram
    /// matrix. Default 30 (LAPACK's budget).
    pub iterations_per_order: usize,
}

impl Default for EigenspaceConfig {
    fn default() -> Self {
        Self {
            components: 8,
            allow_duplicates: false,
            rank_tolerance: 1e-10,
            iterations_per_order: 30,
        }
    }
}

/// The eigenspace of the first l principal components of a training set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "EigenspaceData")]
pub struct Eigenspace {
    dim: usize,
    samples: usize,
    mean: Vec<f64>,
    /// Pixel-major m×l: the l component values of pixel p are contiguous,
    /// so that one pass over a sample projects it onto all components.
    basis: Vec<f64>,
    eigenvalues: Vec<f64>,
    total_variance: f64,
}

/// The serialised form, validated into an [`Eigenspace`] on load.
#[derive(Deserialize)]
struct EigenspaceData {
    dim: usize,
    samples: usize,
    mean: Vec<f64>,
    basis: Vec<f64>,
    eigenvalues: Vec<f64>,
    total_variance: f64,
}

impl TryFrom<EigenspaceData> for Eigenspace {
    type Error = EigenError;

    fn try_from(d: EigenspaceData) -> Result<Self, EigenError> {
        let space = Self {
            dim: d.dim,
            samples: d.samples,
            mean: d.mean,
            basis: d.basis,
            eigenvalues: d.eigenvalues,
            total_variance: d.total_variance,
        };
        space
            .consistency()
            .map_err(|why| EigenError::Corrupt(why.to_owned()))?;
        Ok(space)
    }
}

impl Eigenspace {
    /// Why this eigenspace breaks its invariants, if it does: the checks of
    /// a load, which training repeats on its result. Counts are checked
    /// before the l×l product of the orthonormality test is formed.
    fn consistency(&self) -> Result<(), &'static str> {
        let l = self.eigenvalues.len();
        if self.dim == 0 || l == 0 {
            return Err("no pixels or no components");
        }
        if l > MAX_COMPONENTS {
            return Err("more components than MAX_COMPONENTS");
        }
        if self.samples > MAX_TRAINING_SAMPLES {
            return Err("more training samples than MAX_TRAINING_SAMPLES");
        }
        if self.mean.len() != self.dim || Some(self.basis.len()) != self.dim.checked_mul(l) {
            return Err("mean or basis size does not match dim and components");
        }
        if self.samples <= l {
            return Err("fewer samples than components + 1");
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.mean) || !finite(&self.basis) || !finite(&self.eigenvalues) {
            return Err("non-finite value");
        }
        if self.mean.iter().any(|m| m.abs() > MAX_SAMPLE_MAGNITUDE) {
            return Err("mean beyond MAX_SAMPLE_MAGNITUDE");
        }
        if self.eigenvalues.windows(2).any(|w| w[0] < w[1]) || self.eigenvalues[l - 1] <= 0.0 {
            return Err("eigenvalues not positive and descending");
        }
        let sum: f64 = self.eigenvalues.iter().sum();
        if !(sum.is_finite()
            && self.total_variance.is_finite()
            && self.total_variance >= sum * (1.0 - 1e-9))
        {
            return Err("total variance below the kept eigenvalues");
        }
        let basis = DMatrixView::from_slice(&self.basis, l, self.dim);
        let gram = basis * basis.transpose();
        let tol = 1e-8;
        for i in 0..l {
            for j in 0..l {
                let want = if i == j { 1.0 } else { 0.0 };
                if (gram[(i, j)] - want).abs() > tol {
                    return Err("basis is not orthonormal");
                }
            }
        }
        Ok(())
    }

    /// Trains the eigenspace of `samples` (all of the same pixel count).
    ///
    /// Needs at least `components + 1` samples: k centred samples span at
    /// most k − 1 directions. When every sample is binary (masks) the Gram
    /// matrix is formed by the exact bit-packed route.
    ///
    /// # Errors
    /// Besides the size and rank errors, [`EigenError::TooMany`] past
    /// [`MAX_COMPONENTS`] or [`MAX_TRAINING_SAMPLES`],
    /// [`EigenError::OutOfRange`] for a sample value beyond
    /// [`MAX_SAMPLE_MAGNITUDE`], and [`EigenError::Unresolvable`] where the
    /// result would fail its own load checks (variance too small for f64).
    pub fn train<S: Sample>(samples: &[S], config: &EigenspaceConfig) -> Result<Self, EigenError> {
        let l = config.components;
        let k = samples.len();
        if l == 0 {
            return Err(EigenError::Empty { what: "components" });
        }
        if l > MAX_COMPONENTS {
            return Err(EigenError::TooMany {
                what: "components",
                given: l,
                max: MAX_COMPONENTS,
            });
        }
        if k > MAX_TRAINING_SAMPLES {
            return Err(EigenError::TooMany {
                what: "training samples",
                given: k,
                max: MAX_TRAINING_SAMPLES,
            });
        }
        if !(config.rank_tolerance.is_finite() && (0.0..1.0).contains(&config.rank_tolerance)) {
            return Err(EigenError::InvalidParameter {
                name: "rank_tolerance",
                reason: format!("{} is not in [0, 1)", config.rank_tolerance),
            });
        }
        if config.iterations_per_order == 0 {
            return Err(EigenError::InvalidParameter {
                name: "iterations_per_order",
                reason: "must be at least 1".into(),
            });
        }
        if k < l + 1 {
            return Err(EigenError::TooFewSamples {
                given: k,
                needed: l + 1,
            });
        }
        let m = samples[0].pixel_count();
        if m == 0 {
            return Err(EigenError::Empty { what: "sample" });
        }
        let binary: Option<Vec<&[u8]>> = samples.iter().map(|s| s.binary()).collect();
        // Grey samples that do not hold f64 values are copied here once.
        let mut copy = Vec::new();
        let (route, gram, mean) = match binary {
            Some(bytes) => {
                for (index, s) in samples.iter().enumerate() {
                    check_size(s, index, m)?;
                }
                let p = PackedMasks::pack(bytes.into_iter(), m);
                let mean = p
                    .pixel_counts()
                    .iter()
                    .map(|&c| f64::from(c) / k as f64)
                    .collect();
                let gram = double_centre(&p.raw_gram(), k);
                (Route::Packed(p), gram, mean)
            }
            None => {
                let cols = dense_columns(samples, m, &mut copy)?;
                let Some((gram, mean)) = centred_gram(&cols, MAX_SAMPLE_MAGNITUDE) else {
                    return Err(first_fault(&cols).unwrap_or(EigenError::Unresolvable {
                        reason: "a value the Gram matrix refused passed every check",
                    }));
                };
                (Route::Dense(cols), gram, mean)
            }
        };

        let trace: f64 = gram.diagonal().iter().sum();
        // Centring dense values leaves each off by up to about k·ε of its
        // size: a variance below that noise is none (the packed route's
        // is exact).
        let noise = match &route {
            Route::Dense(cols) => {
                let energy: f64 = cols.iter().flat_map(|c| c.iter()).map(|v| v * v).sum();
                (k as f64 * f64::EPSILON).powi(2) * energy
            }
            Route::Packed(_) => 0.0,
        };
        if trace <= noise {
            return Err(EigenError::ZeroVariance);
        }
        if !config.allow_duplicates
            && let Some((first, second)) = find_duplicate(samples, &gram)
        {
            return Err(EigenError::DuplicateSamples { first, second });
        }

        let (values, v) = match leading_eigenpairs(&gram, l) {
            Some(pairs) => pairs,
            None => {
                let budget = config.iterations_per_order.saturating_mul(k);
                let eig = gram
                    .clone()
                    .try_symmetric_eigen(f64::EPSILON, budget)
                    .ok_or(EigenError::NoConvergence { size: k })?;
                let mut order: Vec<usize> = (0..k).collect();
                order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
                let kept = &order[..l];
                (
                    kept.iter().map(|&i| eig.eigenvalues[i]).collect(),
                    DMatrix::from_fn(k, l, |j, c| eig.eigenvectors[(j, kept[c])]),
                )
            }
        };
        // The values are in decreasing order, so the rank (eigenvalues
        // above the tolerance) is below l exactly when this count is.
        let rank = values
            .iter()
            .take_while(|&&value| value > config.rank_tolerance * values[0])
            .count();
        if rank < l {
            return Err(EigenError::RankDeficient { requested: l, rank });
        }

        let mut basis = match &route {
            Route::Dense(cols) => project(&Centred { cols, mean: &mean }, &v),
            Route::Packed(p) => mask_components(p, &v, &mean),
        };
        normalise_columns(&mut basis, l)?;

        let space = Self {
            dim: m,
            samples: k,
            mean,
            basis,
            eigenvalues: values.iter().map(|value| value / k as f64).collect(),
            total_variance: trace / k as f64,
        };
        // What a load would refuse must not come out of training: with a
        // variance near f64's underflow the basis loses its orthonormality
        // to rounding.
        space
            .consistency()
            .map_err(|reason| EigenError::Unresolvable { reason })?;
        Ok(space)
    }

    /// Number l of components kept.
    pub fn components(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Pixel count m of a sample.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number k of training samples.
    pub fn training_samples(&self) -> usize {
        self.samples
    }

    /// The mean sample μ.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Principal component `aᵢ` (unit length, m values); `None` past l.
    pub fn component(&self, i: usize) -> Option<Vec<f64>> {
        let l = self.components();
        (i < l).then(|| self.basis.iter().skip(i).step_by(l).copied().collect())
    }

    /// Eigenvalues `λ₁ ≥ … ≥ λ_l > 0` of the covariance `Q` (with `1/k`).
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// Total variance `trace Q`, the sum of all k eigenvalues.
    pub fn total_variance(&self) -> f64 {
        self.total_variance
    }

    /// Fraction of the total variance that each kept component explains.
    pub fn explained_variance_ratio(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|e| e / self.total_variance)
            .collect()
    }

    /// The projection `p = A(x − μ)` of a sample, l values.
    pub fn project<S: Sample + ?Sized>(&self, sample: &S) -> Result<Vec<f64>, EigenError> {
        let mut p = vec![0.0; self.components()];
        self.project_into(sample, &mut p)?;
        Ok(p)
    }

    /// [`project`](Self::project) into a caller's buffer of length l.
    pub fn project_into<S: Sample + ?Sized>(
        &self,
        sample: &S,
        out: &mut [f64],
    ) -> Result<(), EigenError> {
        let l = self.components();
        self.check(sample)?;
        if out.len() != l {
            return Err(EigenError::SizeMismatch {
                index: 0,
                expected: l,
                actual: out.len(),
            });
        }
        out.fill(0.0);
        let rows = self.basis.chunks_exact(l);
        match sample.binary() {
            // A mask's x − μ is 1 − μ on the foreground and −μ elsewhere.
            Some(bytes) => {
                for ((row, &mu), &b) in rows.zip(&self.mean).zip(bytes) {
                    let d = f64::from(b) - mu;
                    for (o, a) in out.iter_mut().zip(row) {
                        *o += a * d;
                    }
                }
            }
            None => {
                let mut x = vec![0.0; self.dim];
                sample.write_f64(&mut x);
                check_magnitude(&x, 0)?;
                for ((row, &mu), &v) in rows.zip(&self.mean).zip(&x) {
                    let d = v - mu;
                    for (o, a) in out.iter_mut().zip(row) {
                        *o += a * d;
                    }
                }
            }
        }
        Ok(())
    }

    /// The sample `μ + Aᵀp` that a projection stands for.
    pub fn reconstruct(&self, projection: &[f64]) -> Result<Vec<f64>, EigenError> {
        let l = self.components();
        if projection.len() != l {
            return Err(EigenError::SizeMismatch {
                index: 0,
                expected: l,
                actual: projection.len(),
            });
        }
        if let Some(position) = projection.iter().position(|v| !v.is_finite()) {
            return Err(EigenError::NonFinite { index: 0, position });
        }
        if let Some(position) = projection
            .iter()
            .position(|v| v.abs() > MAX_PROJECTION_MAGNITUDE)
        {
            return Err(EigenError::OutOfRange { index: 0, position });
        }
        Ok(self
            .basis
            .chunks_exact(l)
            .zip(&self.mean)
            .map(|(row, mu)| mu + row.iter().zip(projection).map(|(a, p)| a * p).sum::<f64>())
            .collect())
    }

    /// Squared distance between a sample and its reconstruction from l
    /// components.
    pub fn reconstruction_error<S: Sample + ?Sized>(&self, sample: &S) -> Result<f64, EigenError> {
        let p = self.project(sample)?;
        let r = self.reconstruct(&p)?;
        let mut x = vec![0.0; self.dim];
        sample.write_f64(&mut x);
        Ok(x.iter().zip(&r).map(|(a, b)| (a - b) * (a - b)).sum())
    }

    /// The eigenspace as bare JSON, without kind or version (a file is
    /// [`Persist::save`]'s, in the envelope).
    pub fn to_json(&self) -> Result<String, EigenError> {
        serde_json::to_string(self).map_err(|e| EigenError::Corrupt(e.to_string()))
    }

    /// An eigenspace from [`to_json`](Self::to_json) output; anything
    /// malformed or inconsistent is [`EigenError::Corrupt`].
    pub fn from_json(json: &str) -> Result<Self, EigenError> {
        serde_json::from_str(json).map_err(|e| EigenError::Corrupt(e.to_string()))
    }

    fn check<S: Sample + ?Sized>(&self, sample: &S) -> Result<(), EigenError> {
        if sample.pixel_count() != self.dim {
            return Err(EigenError::SizeMismatch {
                index: 0,
                expected: self.dim,
                actual: sample.pixel_count(),
            });
        }
        if let Some(position) = sample.first_non_finite() {
            return Err(EigenError::NonFinite { index: 0, position });
        }
        Ok(())
    }
}

/// Saved as its serde form; an inconsistent one is
/// [`PersistError::Invalid`]. Version 0 is the bare JSON of
/// [`Eigenspace::to_json`].
impl Persist for Eigenspace {
    const KIND: &'static str = "eigenspace";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

/// Refuses sample values beyond [`MAX_SAMPLE_MAGNITUDE`] (binary samples
/// never are); `index` names the sample in the error.
fn check_magnitude(values: &[f64], index: usize) -> Result<(), EigenError> {
    match values.iter().position(|v| v.abs() > MAX_SAMPLE_MAGNITUDE) {
        Some(position) => Err(EigenError::OutOfRange { index, position }),
        None => Ok(()),
    }
}

enum Route<'a> {
    Packed(PackedMasks),
    /// The samples' values, one slice per sample (not centred).
    Dense(Vec<&'a [f64]>),
}

fn check_size<S: Sample>(s: &S, index: usize, m: usize) -> Result<(), EigenError> {
    if s.pixel_count() == m {
        Ok(())
    } else {
        Err(EigenError::SizeMismatch {
            index,
            expected: m,
            actual: s.pixel_count(),
        })
    }
}

/// The samples' values as one slice each, where they lie or copied once
/// into `copy` (samples that do not hold f64 values), each checked for
/// its size. Faults are reported in sample order, as one scan per sample
/// would find them: a size mismatch only where no earlier sample holds a
/// faulty value.
fn dense_columns<'a, S: Sample>(
    samples: &'a [S],
    m: usize,
    copy: &'a mut Vec<f64>,
) -> Result<Vec<&'a [f64]>, EigenError> {
    let misfit = samples.iter().position(|s| s.pixel_count() != m);
    let held: Option<Vec<&[f64]>> = samples.iter().map(|s| s.as_f64()).collect();
    let cols = match held {
        Some(cols) => cols,
        None => {
            copy.resize(m * samples.len(), 0.0);
            let sized = misfit.unwrap_or(samples.len());
            for (col, s) in copy.chunks_exact_mut(m).zip(&samples[..sized]) {
                s.write_f64(col);
            }
            copy.chunks_exact(m).collect()
        }
    };
    if let Some(index) = misfit {
        if let Some(fault) = first_fault(&cols[..index]) {
            return Err(fault);
        }
        check_size(&samples[index], index, m)?;
    }
    Ok(cols)
}

/// The first non-finite value, or else the first out of range, of the
/// first faulty sample.
fn first_fault(cols: &[&[f64]]) -> Option<EigenError> {
    cols.iter().enumerate().find_map(
        |(index, col)| match col.iter().position(|v| !v.is_finite()) {
            Some(position) => Some(EigenError::NonFinite { index, position }),
            None => check_magnitude(col, index).err(),
        },
    )
}

/// `A = Σⱼ (xʲ − μ) vⱼᵀ` for binary samples, pixel-major: the raw
/// `Σⱼ xʲ vⱼᵀ` by the projection kernel, which reads each mask's bits as
/// 0 and 1 whatever their pattern (adding a weight times 1 or 0 gives the
/// same sums as adding the weights of the foreground samples alone), then
/// less `μ (Σⱼ vⱼ)ᵀ`.
fn mask_components(p: &PackedMasks, v: &DMatrix<f64>, mean: &[f64]) -> Vec<f64> {
    let l = v.ncols();
    let mut a = project(p, v);
    let col_sums: Vec<f64> = (0..l).map(|c| v.column(c).sum()).collect();
    for (row, mu) in a.chunks_exact_mut(l).zip(mean) {
        for (t, s) in row.iter_mut().zip(&col_sums) {
            *t -= mu * s;
        }
    }
    a
}

/// Scales each component to unit length and fixes its sign (largest entry
/// positive).
fn normalise_columns(basis: &mut [f64], l: usize) -> Result<(), EigenError> {
    // One pass over the pixel-major rows for all components, each summed
    // in pixel order as a pass per component would.
    let mut norm2 = vec![0.0; l];
    let mut peak = vec![0.0f64; l];
    for row in basis.chunks_exact(l) {
        for ((n, p), &v) in norm2.iter_mut().zip(&mut peak).zip(row) {
            *n += v * v;
            if v.abs() > p.abs() {
                *p = v;
            }
        }
    }
    let mut scale = Vec::with_capacity(l);
    for (c, (n, p)) in norm2.iter().zip(&peak).enumerate() {
        let norm = n.sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(EigenError::RankDeficient {
                requested: l,
                rank: c,
            });
        }
        scale.push(p.signum() / norm);
    }
    for row in basis.chunks_exact_mut(l) {
        for (v, s) in row.iter_mut().zip(&scale) {
            *v *= s;
        }
    }
    Ok(())
}

/// The first pair of identical samples. The centred Gram matrix gives
/// `‖xⁱ − xʲ‖² = Gᵢᵢ + Gⱼⱼ − 2Gᵢⱼ`, which screens all pairs cheaply; a pair
/// that passes is then compared exactly.
fn find_duplicate<S: Sample>(samples: &[S], gram: &DMatrix<f64>) -> Option<(usize, usize)> {
    let k = samples.len();
    let m = samples[0].pixel_count();
    let mut a = vec![0.0; m];
    let mut b = vec![0.0; m];
    for i in 0..k {
        for j in (i + 1)..k {
            let scale = gram[(i, i)] + gram[(j, j)];
            let dist = scale - 2.0 * gram[(i, j)];
            if dist <= 1e-9 * scale + f64::MIN_POSITIVE {
                samples[i].write_f64(&mut a);
                samples[j].write_f64(&mut b);
                if a == b {
                    return Some((i, j));
                }
            }
        }
    }
    None
}

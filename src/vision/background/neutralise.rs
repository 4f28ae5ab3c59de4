//! The learned table's per-pixel transform ([`TableColours::neutral`]) on
//! whole vectors of pixels: 16 a step with AVX-512 (F, BW, VBMI), 8 with
//! AVX2, and the portable blocks of [`neutralise_blocks`] elsewhere, each
//! bit for bit the per-pixel reference.
//!
//! The kernel is [`score`]'s arithmetic in the same order on lanes: every
//! `if x < y { x } else { y }` of the reference is `MINPS` (which returns
//! its second operand unless the first is smaller), every `x > y` select
//! `MAXPS`, and no product is contracted into a fused multiply-add. The
//! reference's `round` (half away from zero), which x86 has no rounding
//! mode for, is taken on the value clamped to [0, 255] as truncation plus
//! one where the (exact) fraction is at least one half: rounding is
//! monotone and 0 and 255 are integers, so clamping first changes
//! nothing, and a NaN, which cannot arise, would give 0 on both.
//!
//! The image is read from its own buffer and written to another (a
//! thread's spare, see [`with_neutral`]), so the front end's pass reads
//! the moved pixels without an image allocated and faulted in each frame.

use super::{Background, Hoisted, TableColours, neutralise_blocks};
use crate::vision::planar::Route;
use image::RgbImage;
use std::cell::RefCell;

/// The most bytes a thread keeps for the moved image between frames
/// (a 1280 × 1024 frame); a larger image gets a buffer of its own.
const MAX_SPARE: usize = 3 * 1280 * 1024;

thread_local! {
    /// The last moved image's buffer, for the next frame.
    static SPARE: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on the interleaved bytes of `image` as the front end's pass
/// sees them on `background`: the image's own on the grey table (and
/// before learning), else the pixels moved onto the grey axis
/// ([`Background::neutralise`], bit for bit) in a buffer the thread keeps.
pub(crate) fn with_neutral<R>(
    background: &Background,
    image: &RgbImage,
    f: impl FnOnce(&RgbImage) -> R,
) -> R {
    let Background::Table(table) = background else {
        return f(image);
    };
    let mut buffer = SPARE.with(|s| s.take());
    // Every byte is written below: only a new length needs filling.
    buffer.resize(image.as_raw().len(), 0);
    table.neutralise_into(image.as_raw(), &mut buffer);
    let moved = RgbImage::from_raw(image.width(), image.height(), buffer)
        .expect("the buffer has the image's length");
    let out = f(&moved);
    let buffer = moved.into_raw();
    if buffer.capacity() <= MAX_SPARE {
        SPARE.with(|s| *s.borrow_mut() = buffer);
    }
    out
}

impl TableColours {
    /// Every whole pixel of `src` (interleaved RGB) moved as
    /// [`neutral`](Self::neutral) moves it into `dst` (of `src`'s length;
    /// a trailing partial pixel is copied as it is), on the fastest route
    /// this CPU runs.
    pub(super) fn neutralise_into(&self, src: &[u8], dst: &mut [u8]) {
        self.neutralise_on(Route::detect(), src, dst);
    }

    /// [`neutralise_into`](Self::neutralise_into) on `route` (the portable
    /// one where this CPU lacks it).
    pub(super) fn neutralise_on(&self, route: Route, src: &[u8], dst: &mut [u8]) {
        assert_eq!(src.len(), dst.len(), "source and destination lengths");
        let hoisted = self.hoisted();
        let route = match route {
            // The kernel's VRANGEPS is AVX-512DQ, beyond the route's own
            // F, BW and VBMI.
            #[cfg(target_arch = "x86_64")]
            Route::Avx512
                if route.runs_here() && !std::arch::is_x86_feature_detected!("avx512dq") =>
            {
                Route::Avx2
            }
            _ if route.runs_here() => route,
            _ => Route::Portable,
        };
        let done = match route {
            Route::Portable => {
                dst.copy_from_slice(src);
                neutralise_blocks(&hoisted, dst);
                dst.len() / (3 * super::BLOCK) * (3 * super::BLOCK)
            }
            // SAFETY: `runs_here` found AVX2 on this CPU.
            #[cfg(target_arch = "x86_64")]
            Route::Avx2 => unsafe { x86::run_avx2(&hoisted, src, dst) },
            // SAFETY: `runs_here` found AVX-512F, BW and VBMI on this CPU,
            // and DQ was checked above.
            #[cfg(target_arch = "x86_64")]
            Route::Avx512 => unsafe { x86::run_avx512(&hoisted, src, dst) },
        };
        let whole = src.len() / 3 * 3;
        for (p, q) in src[done..whole]
            .chunks_exact(3)
            .zip(dst[done..whole].chunks_exact_mut(3))
        {
            q.copy_from_slice(&self.neutral(&hoisted, [p[0], p[1], p[2]]));
        }
        dst[whole..].copy_from_slice(&src[whole..]);
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Hoisted;
    use crate::vision::background::MAX_TABLE_COLOURS;
    use std::arch::x86_64::*;

    /// `[e(0), e(1), e(2)]` written out: a closure in the kernel would be
    /// compiled apart from it, without its instruction set.
    macro_rules! each3 {
        ($k:ident => $e:expr) => {
            [
                {
                    let $k = 0;
                    $e
                },
                {
                    let $k = 1;
                    $e
                },
                {
                    let $k = 2;
                    $e
                },
            ]
        };
    }

    /// The lane operations the kernel needs, each the reference's scalar
    /// operation on every lane.
    trait Lanes: Copy {
        /// Pixels a vector holds.
        const PIXELS: usize;
        unsafe fn splat(v: f32) -> Self;
        unsafe fn add(a: Self, b: Self) -> Self;
        unsafe fn sub(a: Self, b: Self) -> Self;
        unsafe fn mul(a: Self, b: Self) -> Self;
        /// `if a < b { a } else { b }`.
        unsafe fn min(a: Self, b: Self) -> Self;
        /// `if a > b { a } else { b }`.
        unsafe fn max(a: Self, b: Self) -> Self;
        /// `if a.abs() > b.abs() { a.abs() } else { b.abs() }`.
        unsafe fn max_abs(a: Self, b: Self) -> Self;
        /// `if a < b { x } else { y }`.
        unsafe fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self;
        /// The channels of [`PIXELS`](Self::PIXELS) interleaved pixels.
        unsafe fn load(p: *const u8) -> [Self; 3];
        /// The channels' `x.round().clamp(0.0, 255.0) as u8`, interleaved.
        unsafe fn round_store(p: *mut u8, x: [Self; 3]);
    }

    /// One chromaticity's constants in lanes.
    #[derive(Clone, Copy)]
    struct Splat<V> {
        /// Whether every channel of β is positive: no channel is
        /// `unbounded`, which the kernel then leaves out.
        bounded: bool,
        beta: [V; 3],
        inv: [V; 3],
        unbounded: [V; 3],
        slope: [V; 3],
        inv_slope: [V; 3],
    }

    #[inline(always)]
    unsafe fn splat<V: Lanes>(h: &Hoisted<f32>) -> Splat<V> {
        // SAFETY (for every block below): the caller's route has the
        // instructions `V` uses.
        unsafe {
            Splat {
                bounded: h.unbounded == [0.0; 3],
                beta: each3!(k => V::splat(h.beta[k])),
                inv: each3!(k => V::splat(h.inv[k])),
                unbounded: each3!(k => V::splat(h.unbounded[k])),
                slope: each3!(k => V::splat(h.slope[k])),
                inv_slope: each3!(k => V::splat(h.inv_slope[k])),
            }
        }
    }

    /// The reference's running maximum of |u_i − a·s_i| from 0: the
    /// greatest of the three (all ≥ +0, none NaN), in any order.
    #[inline(always)]
    unsafe fn range<V: Lanes>(u: &[V; 3], slope: &[V; 3], a: V) -> V {
        unsafe {
            let e = each3!(i => V::sub(u[i], V::mul(a, slope[i])));
            V::max_abs(V::max_abs(e[0], e[1]), e[2])
        }
    }

    /// [`super::super::score`] on lanes, operation for operation.
    #[inline(always)]
    unsafe fn score<V: Lanes>(c: &[V; 3], h: &Splat<V>) -> (V, V) {
        unsafe {
            let u = [V::sub(c[0], c[1]), V::sub(c[0], c[2]), V::sub(c[1], c[2])];
            let inf = V::splat(f32::INFINITY);
            let zero = V::splat(0.0);
            // c·(1/β) ≥ 0 is finite (β ≥ MIN_CHANNEL), so adding a 0 of
            // `unbounded` keeps it, and with one channel bounded `top` is
            // finite and the select keeps it: where every channel is
            // bounded, the two are left out.
            let top = if h.bounded {
                let b = each3!(k => V::mul(c[k], h.inv[k]));
                V::min(b[2], V::min(b[1], b[0]))
            } else {
                let mut top = inf;
                for ((&c, &inv), &unbounded) in c.iter().zip(&h.inv).zip(&h.unbounded) {
                    let bound = V::add(V::mul(c, inv), unbounded);
                    top = V::min(bound, top);
                }
                V::select_lt(top, inf, top, zero)
            };
            let mut best = (range(&u, &h.slope, top), top);
            for (&u_i, &inv_slope) in u.iter().zip(&h.inv_slope) {
                let a = V::mul(u_i, inv_slope);
                let a = V::max(a, zero);
                let a = V::min(a, top);
                let v = range(&u, &h.slope, a);
                best = (
                    V::select_lt(v, best.0, v, best.0),
                    V::select_lt(v, best.0, a, best.1),
                );
            }
            best
        }
    }

    /// The whole vectors of pixels of `src` moved into `dst`; returns the
    /// bytes done (the rest goes pixel by pixel).
    #[inline(always)]
    unsafe fn run<V: Lanes>(hoisted: &[Hoisted<f32>], src: &[u8], dst: &mut [u8]) -> usize {
        let count = hoisted.len().min(MAX_TABLE_COLOURS);
        let Some(first) = hoisted.first() else {
            return 0;
        };
        let mut splats = [unsafe { splat::<V>(first) }; MAX_TABLE_COLOURS];
        for (s, h) in splats.iter_mut().zip(hoisted).skip(1) {
            *s = unsafe { splat::<V>(h) };
        }
        let step = 3 * V::PIXELS;
        let whole = src.len().min(dst.len()) / step * step;
        for at in (0..whole).step_by(step) {
            // SAFETY: `at + step <= whole` bytes lie in both slices.
            unsafe {
                let c = V::load(src.as_ptr().add(at));
                // The first chromaticity's finite score is always below
                // the reference's initial infinity: it starts the search.
                let (mut bs, mut ba) = score(&c, &splats[0]);
                let mut bb = splats[0].beta;
                for h in &splats[1..count] {
                    let (s, a) = score(&c, h);
                    ba = V::select_lt(s, bs, a, ba);
                    bb = each3!(k => V::select_lt(s, bs, h.beta[k], bb[k]));
                    bs = V::select_lt(s, bs, s, bs);
                }
                let out = each3!(k => V::sub(c[k], V::mul(ba, bb[k])));
                V::round_store(dst.as_mut_ptr().add(at), out);
            }
        }
        whole
    }

    impl Lanes for __m256 {
        const PIXELS: usize = 8;
        #[inline(always)]
        unsafe fn splat(v: f32) -> Self {
            unsafe { _mm256_set1_ps(v) }
        }
        #[inline(always)]
        unsafe fn add(a: Self, b: Self) -> Self {
            unsafe { _mm256_add_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn sub(a: Self, b: Self) -> Self {
            unsafe { _mm256_sub_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn mul(a: Self, b: Self) -> Self {
            unsafe { _mm256_mul_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn min(a: Self, b: Self) -> Self {
            unsafe { _mm256_min_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn max(a: Self, b: Self) -> Self {
            unsafe { _mm256_max_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn max_abs(a: Self, b: Self) -> Self {
            unsafe {
                let sign = _mm256_set1_ps(-0.0);
                _mm256_max_ps(_mm256_andnot_ps(sign, a), _mm256_andnot_ps(sign, b))
            }
        }
        #[inline(always)]
        unsafe fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
            unsafe { _mm256_blendv_ps(y, x, _mm256_cmp_ps::<_CMP_LT_OQ>(a, b)) }
        }
        #[inline(always)]
        unsafe fn load(p: *const u8) -> [Self; 3] {
            unsafe {
                // Bytes 0–15 and 16–23: channel k of pixel i is byte 3i + k.
                let lo = _mm_loadu_si128(p.cast());
                let hi = _mm_loadl_epi64(p.add(16).cast());
                each3!(k => {
                    let bytes = _mm_or_si128(
                        _mm_shuffle_epi8(lo, _mm_loadu_si128(FROM_LO[k].as_ptr().cast())),
                        _mm_shuffle_epi8(hi, _mm_loadu_si128(FROM_HI[k].as_ptr().cast())),
                    );
                    _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes))
                })
            }
        }
        #[inline(always)]
        unsafe fn round_store(p: *mut u8, x: [Self; 3]) {
            unsafe {
                // Clamped first (rounding is monotone, the bounds
                // integers), then truncated, plus one where the exact
                // fraction is at least a half.
                let (zero, half, one, top) = (
                    _mm256_setzero_ps(),
                    _mm256_set1_ps(0.5),
                    _mm256_set1_ps(1.0),
                    _mm256_set1_ps(255.0),
                );
                let [r, g, b] = each3!(k => {
                    let x = _mm256_min_ps(_mm256_max_ps(x[k], zero), top);
                    let t = _mm256_round_ps::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(x);
                    let up = _mm256_cmp_ps::<_CMP_GE_OQ>(_mm256_sub_ps(x, t), half);
                    _mm256_cvttps_epi32(_mm256_add_ps(t, _mm256_and_ps(up, one)))
                });
                // Per 128-bit half (pixels 0–3, 4–7): r r r r g g g g b b b b b b b b.
                let bytes =
                    _mm256_packus_epi16(_mm256_packus_epi32(r, g), _mm256_packus_epi32(b, b));
                let order: [i8; 16] = [0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11, -1, -1, -1, -1];
                let order = _mm_loadu_si128(order.as_ptr().cast());
                let bytes = _mm256_shuffle_epi8(bytes, _mm256_set_m128i(order, order));
                let (lo, hi) = (
                    _mm256_castsi256_si128(bytes),
                    _mm256_extracti128_si256::<1>(bytes),
                );
                // Pixels 0–3 in bytes 0–11 (the 4 more, 12–15, are
                // overwritten next), pixels 4–7 in 12–23.
                _mm_storeu_si128(p.cast(), lo);
                _mm_storel_epi64(p.add(12).cast(), hi);
                std::ptr::write_unaligned(p.add(20).cast::<i32>(), _mm_extract_epi32::<2>(hi));
            }
        }
    }

    impl Lanes for __m512 {
        const PIXELS: usize = 16;
        #[inline(always)]
        unsafe fn splat(v: f32) -> Self {
            unsafe { _mm512_set1_ps(v) }
        }
        #[inline(always)]
        unsafe fn add(a: Self, b: Self) -> Self {
            unsafe { _mm512_add_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn sub(a: Self, b: Self) -> Self {
            unsafe { _mm512_sub_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn mul(a: Self, b: Self) -> Self {
            unsafe { _mm512_mul_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn min(a: Self, b: Self) -> Self {
            unsafe { _mm512_min_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn max(a: Self, b: Self) -> Self {
            unsafe { _mm512_max_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn max_abs(a: Self, b: Self) -> Self {
            // VRANGEPS: the operand of the greater magnitude (imm8 bits
            // 1:0 = 11), its sign cleared (bits 3:2 = 10).
            unsafe { _mm512_range_ps::<0b1011>(a, b) }
        }
        #[inline(always)]
        unsafe fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
            unsafe { _mm512_mask_blend_ps(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, b), y, x) }
        }
        #[inline(always)]
        unsafe fn load(p: *const u8) -> [Self; 3] {
            unsafe {
                // 48 bytes, the rest of the vector masked off (no access).
                let v = _mm512_maskz_loadu_epi8(PIXEL_BYTES, p.cast());
                let planes = _mm512_permutexvar_epi8(_mm512_loadu_si512(PLANES.as_ptr().cast()), v);
                let lanes = [
                    _mm512_castsi512_si128(planes),
                    _mm512_extracti32x4_epi32::<1>(planes),
                    _mm512_extracti32x4_epi32::<2>(planes),
                ];
                each3!(k => _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(lanes[k])))
            }
        }
        #[inline(always)]
        unsafe fn round_store(p: *mut u8, x: [Self; 3]) {
            unsafe {
                // x + ½ rounded towards zero, then down to an integer, is
                // ⌊x + ½⌋ exactly: x rounded half away from zero for every
                // x ≥ 0, and ≤ 0 for every x < 0 (which the clamp makes 0).
                let half = _mm512_set1_ps(0.5);
                let [r, g, b] = each3!(k => {
                    let y = _mm512_add_round_ps::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(
                        x[k], half,
                    );
                    _mm512_cvt_roundps_epi32::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(y)
                });
                // The clamp to [0, 255]: the packs' signed-to-unsigned
                // saturation. Per 128-bit lane j: r, g, b, b of pixels
                // 4j to 4j + 3, four bytes each.
                let bytes =
                    _mm512_packus_epi16(_mm512_packus_epi32(r, g), _mm512_packus_epi32(b, b));
                let bytes =
                    _mm512_permutexvar_epi8(_mm512_loadu_si512(INTERLEAVE.as_ptr().cast()), bytes);
                _mm512_mask_storeu_epi8(p.cast(), PIXEL_BYTES, bytes);
            }
        }
    }

    /// For channel k, where each of 8 pixels' bytes (3i + k) lies in the
    /// first 16 bytes (`FROM_LO`) or the next 8 (`FROM_HI`); −1 elsewhere.
    const FROM_LO: [[i8; 16]; 3] = shuffle(0);
    const FROM_HI: [[i8; 16]; 3] = shuffle(16);

    const fn shuffle(base: usize) -> [[i8; 16]; 3] {
        let mut out = [[-1i8; 16]; 3];
        let mut k = 0;
        while k < 3 {
            let mut i = 0;
            while i < 8 {
                let at = 3 * i + k;
                if at >= base && at < base + 16 {
                    out[k][i] = (at - base) as i8;
                }
                i += 1;
            }
            k += 1;
        }
        out
    }

    /// Channel k of pixel i (byte 3i + k) to byte 16k + i; the last 16
    /// bytes are not read.
    const PLANES: [u8; 64] = {
        let mut out = [0u8; 64];
        let mut at = 0;
        while at < 48 {
            out[at] = (3 * (at % 16) + at / 16) as u8;
            at += 1;
        }
        out
    };

    /// Output byte 3i + k (channel k of pixel i = 4j + m) from byte
    /// 16j + 4k + m of the packed lanes; the last 16 are not stored.
    const INTERLEAVE: [u8; 64] = {
        let mut out = [0u8; 64];
        let mut at = 0;
        while at < 48 {
            let (i, k) = (at / 3, at % 3);
            out[at] = (16 * (i / 4) + 4 * k + i % 4) as u8;
            at += 1;
        }
        out
    };

    /// The 48 bytes of 16 pixels.
    const PIXEL_BYTES: __mmask64 = (1 << 48) - 1;

    /// [`run`] on AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) fn run_avx2(hoisted: &[Hoisted<f32>], src: &[u8], dst: &mut [u8]) -> usize {
        // SAFETY: this function has AVX2.
        unsafe { run::<__m256>(hoisted, src, dst) }
    }

    /// [`run`] on AVX-512.
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vbmi")]
    pub(super) fn run_avx512(hoisted: &[Hoisted<f32>], src: &[u8], dst: &mut [u8]) -> usize {
        // SAFETY: this function has AVX-512F, BW, DQ and VBMI.
        unsafe { run::<__m512>(hoisted, src, dst) }
    }
}

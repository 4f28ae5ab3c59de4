//! The fused pass on planar rows, the fast path of
//! [`Preprocessor::silhouette`](super::Preprocessor::silhouette) for every
//! window whose sums and division fit 16-bit lanes (radius ≤ 5).
//!
//! Each source row is split into its R, G and B planes once, as it enters
//! the window; from then on every step (vertical and horizontal window
//! sums, max and min of the channel sums, the rounding divisions, the
//! threshold and the erosion) is the same operation on consecutive lanes,
//! which the compiler vectorises with no shuffles. The interleaved layout
//! of [`super::fused`] needs every third value of a row, which costs more
//! than the arithmetic.
//!
//! The code is written once and compiled three times: for AVX-512, for
//! AVX2 and for the baseline target ([`Route`]), the widest one this CPU
//! runs chosen at run time. Three steps have hand-written x86 kernels
//! ([`Kernels`]), each tested against its portable loop: the plane split
//! (the compiler does not turn a stride-3 byte loop into shuffles), the
//! 3×3 MaxDiff (it widens the 16-bit high-half multiply to 32-bit lanes)
//! and the Otsu histogram of a grey background.
//!
//! With Otsu's threshold the MaxDiff rows go to the output buffer with
//! their histogram, and the second pass thresholds and erodes them in
//! place: a ring of three binary rows holds what the erosion still needs,
//! so no second image is allocated.

use super::VisionError;
use super::filter::NarrowDivider;
use super::fused::Cut;
use super::mask::erode_row;

/// The instruction set the planar pass is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Route {
    /// The baseline target, no run-time features.
    Portable,
    /// x86-64 AVX2: 16 lanes of u16.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// x86-64 AVX-512 (F, BW and VBMI for the byte permutes): 32 lanes of
    /// u16.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Route {
    /// Every route this CPU runs, from the narrowest to the widest: what
    /// the tests of each fast path compare with their naive references.
    #[cfg(test)]
    pub(super) fn runnable() -> Vec<Route> {
        let all = [
            Route::Portable,
            #[cfg(target_arch = "x86_64")]
            Route::Avx2,
            #[cfg(target_arch = "x86_64")]
            Route::Avx512,
        ];
        all.into_iter().filter(|r| r.runs_here()).collect()
    }

    /// The fastest route this CPU runs.
    pub(super) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if Self::Avx512.runs_here() {
                return Self::Avx512;
            }
            if Self::Avx2.runs_here() {
                return Self::Avx2;
            }
        }
        Self::Portable
    }

    /// Whether this CPU has the route's instructions.
    pub(super) fn runs_here(self) -> bool {
        match self {
            Self::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512vbmi")
            }
        }
    }
}

/// The silhouette bytes and threshold of `src` (3·width·height bytes,
/// checked by the caller) on `route`, or `None` where the window is too
/// large for 16-bit lanes (the caller then takes the interleaved pass). A
/// route this CPU does not run falls back to the portable one.
pub(super) fn silhouette_bytes_on(
    route: Route,
    src: &[u8],
    width: u32,
    height: u32,
    radius: u32,
    cut: Cut,
) -> Result<Option<(Vec<u8>, u8)>, VisionError> {
    super::filter::check_radius(radius)?;
    let Some(divider) = narrow_divider(radius) else {
        return Ok(None);
    };
    let mut rows = PlanarRows::new(
        src,
        width as usize,
        height as usize,
        radius as usize,
        divider,
    );
    let route = if route.runs_here() {
        route
    } else {
        Route::Portable
    };
    let out = match route {
        Route::Portable => run_portable(&mut rows, cut),
        // SAFETY: `runs_here` found AVX2 on this CPU.
        #[cfg(target_arch = "x86_64")]
        Route::Avx2 => unsafe { x86::run_avx2(&mut rows, cut) },
        // SAFETY: `runs_here` found AVX-512F, BW and VBMI on this CPU.
        #[cfg(target_arch = "x86_64")]
        Route::Avx512 => unsafe { x86::run_avx512(&mut rows, cut) },
    };
    Ok(Some(out))
}

/// The 16-bit divider of a (2r+1)² window whose sums fit 16 bits, if any.
fn narrow_divider(radius: u32) -> Option<NarrowDivider> {
    let side = 2 * radius + 1;
    let n = side * side;
    if 255 * n >= 1 << 16 {
        return None;
    }
    super::filter::RoundingDivider::new(n).narrow()
}

/// How a route splits one interleaved RGB row into planes: unsafe, since
/// a route's split needs that route's instructions.
type Split = unsafe fn(&[u8], &mut [u8], &mut [u8], &mut [u8]);

/// How a route makes a MaxDiff row of a 3×3 window from the three padded
/// planes of vertical sums (`out.len() + 2` each); unsafe as [`Split`].
type MaxDiff3x3 = unsafe fn(NarrowDivider, [&[u16]; 3], &mut [u8]);

/// How a route adds values to a histogram; unsafe as [`Split`].
type Histogram = unsafe fn(&[u8], &mut Counts);

/// A route's hand-written kernels.
#[derive(Clone, Copy)]
struct Kernels {
    split: Split,
    max_diff_3x3: MaxDiff3x3,
    histogram: Histogram,
}

const PORTABLE: Kernels = Kernels {
    split: split_portable,
    max_diff_3x3: max_diff_3x3_portable,
    histogram: add_portable,
};

fn add_portable(values: &[u8], counts: &mut Counts) {
    counts.add(values);
}

/// Streams the MaxDiff rows of the mean-filtered image from planar rows.
struct PlanarRows<'a> {
    src: &'a [u8],
    width: usize,
    height: usize,
    radius: usize,
    divider: NarrowDivider,
    /// The 2r+1 rows of the window, each three planes of `width` bytes;
    /// the row y + r of the window around row y sits in slot (y + r) mod
    /// (2r+1), where the row leaving the window was.
    ring: Vec<Vec<u8>>,
    /// The entering row, split before the leaving one is subtracted.
    fresh: Vec<u8>,
    /// Vertical sums: three planes of `width + 2r`, each with r replicated
    /// values on either side, so the horizontal sums read no border case.
    column: Vec<u16>,
    /// Window sums of the current row, three planes of `width`.
    sums: Vec<u16>,
    next: usize,
}

impl<'a> PlanarRows<'a> {
    fn new(
        src: &'a [u8],
        width: usize,
        height: usize,
        radius: usize,
        divider: NarrowDivider,
    ) -> Self {
        Self {
            src,
            width,
            height,
            radius,
            divider,
            ring: vec![vec![0; 3 * width]; 2 * radius + 1],
            fresh: vec![0; 3 * width],
            column: vec![0; 3 * (width + 2 * radius)],
            sums: vec![0; 3 * width],
            next: 0,
        }
    }

    #[inline(always)]
    fn src_row(&self, y: isize) -> &'a [u8] {
        let len = 3 * self.width;
        let y = y.clamp(0, self.height as isize - 1) as usize;
        &self.src[y * len..(y + 1) * len]
    }

    /// Writes the next row's MaxDiff values into `out` (`width` bytes).
    #[inline(always)]
    fn next_row(&mut self, kernels: Kernels, out: &mut [u8]) {
        let split = kernels.split;
        let (w, r) = (self.width, self.radius);
        let padded = w + 2 * r;
        let y = self.next as isize;
        if self.next == 0 {
            self.column.fill(0);
            for (k, dy) in (-(r as isize)..=r as isize).enumerate() {
                let row = self.src_row(dy);
                let slot = &mut self.ring[(k + r + 1) % (2 * r + 1)];
                split_planes(split, row, slot, w);
                for (c, plane) in slot.chunks_exact(w).enumerate() {
                    let col = &mut self.column[c * padded + r..c * padded + r + w];
                    for (s, &v) in col.iter_mut().zip(plane) {
                        *s += u16::from(v);
                    }
                }
            }
        } else {
            let slot = (self.next + r) % (2 * r + 1);
            let entering = self.src_row(y + r as isize);
            split_planes(split, entering, &mut self.fresh, w);
            let old = &self.ring[slot];
            for c in 0..3 {
                let col = &mut self.column[c * padded + r..c * padded + r + w];
                let (a, s) = (&self.fresh[c * w..(c + 1) * w], &old[c * w..(c + 1) * w]);
                for ((v, &a), &s) in col.iter_mut().zip(a).zip(s) {
                    // The leaving value is part of the sum: no wrap.
                    *v = *v + u16::from(a) - u16::from(s);
                }
            }
            std::mem::swap(&mut self.ring[slot], &mut self.fresh);
        }
        self.next += 1;
        for plane in self.column.chunks_exact_mut(padded) {
            let (first, last) = (plane[r], plane[r + w - 1]);
            plane[..r].fill(first);
            plane[r + w..].fill(last);
        }
        if r == 1 {
            let (cr, rest) = self.column.split_at(w + 2);
            let (cg, cb) = rest.split_at(w + 2);
            // SAFETY: `run` is only handed the kernels of a route whose
            // instructions its caller found on this CPU.
            unsafe { (kernels.max_diff_3x3)(self.divider, [cr, cg, cb], out) };
            return;
        }
        for (s, col) in self
            .sums
            .chunks_exact_mut(w)
            .zip(self.column.chunks_exact(padded))
        {
            s.copy_from_slice(&col[..w]);
            for k in 1..=2 * r {
                for (o, &v) in s.iter_mut().zip(&col[k..k + w]) {
                    *o += v;
                }
            }
        }
        let d = self.divider;
        let (sr, rest) = self.sums.split_at(w);
        let (sg, sb) = rest.split_at(w);
        for (((o, &a), &b), &c) in out.iter_mut().zip(sr).zip(sg).zip(sb) {
            *o = max_diff_of_sums(d, a, b, c);
        }
    }
}

/// The MaxDiff row of a 3×3 window (the default) straight from the padded
/// vertical sums: the horizontal sums stay in registers instead of going
/// through `sums`.
#[inline(always)]
fn max_diff_3x3_portable(d: NarrowDivider, [cr, cg, cb]: [&[u16]; 3], out: &mut [u8]) {
    let w = out.len();
    let ([r0, r1, r2], [g0, g1, g2], [b0, b1, b2]) =
        (shifted(cr, w), shifted(cg, w), shifted(cb, w));
    let red = r0.iter().zip(r1).zip(r2).map(|((&a, &b), &c)| a + b + c);
    let green = g0.iter().zip(g1).zip(g2).map(|((&a, &b), &c)| a + b + c);
    let blue = b0.iter().zip(b1).zip(b2).map(|((&a, &b), &c)| a + b + c);
    for (((o, a), b), c) in out.iter_mut().zip(red).zip(green).zip(blue) {
        *o = max_diff_of_sums(d, a, b, c);
    }
}

/// A padded plane of vertical sums at horizontal offsets −1, 0 and +1.
#[inline(always)]
fn shifted(c: &[u16], w: usize) -> [&[u16]; 3] {
    [&c[..w], &c[1..w + 1], &c[2..w + 2]]
}

/// MaxDiff of the rounded means of three channel sums. Rounding a sum to
/// its mean is monotone, so this is the MaxDiff of the three means (see
/// `super::fused`).
#[inline(always)]
fn max_diff_of_sums(d: NarrowDivider, a: u16, b: u16, c: u16) -> u8 {
    let (hi, lo) = (a.max(b).max(c), a.min(b).min(c));
    (d.divide(hi) - d.divide(lo)) as u8
}

#[inline(always)]
fn split_planes(split: Split, row: &[u8], planes: &mut [u8], w: usize) {
    let (r, gb) = planes.split_at_mut(w);
    let (g, b) = gb.split_at_mut(w);
    // SAFETY: `run` is only handed the split of a route whose instructions
    // its caller found on this CPU.
    unsafe { split(row, r, g, b) };
}

/// Splits interleaved RGB bytes into three planes, pixel by pixel.
#[inline(always)]
fn split_portable(row: &[u8], r: &mut [u8], g: &mut [u8], b: &mut [u8]) {
    for (((p, r), g), b) in row.chunks_exact(3).zip(r).zip(g).zip(b) {
        *r = p[0];
        *g = p[1];
        *b = p[2];
    }
}

/// The whole pass, inlined into each route's entry point so that it is
/// compiled with that route's features.
#[inline(always)]
fn run(rows: &mut PlanarRows, kernels: Kernels, cut: Cut) -> (Vec<u8>, u8) {
    let Cut {
        threshold, cleanup, ..
    } = cut;
    let (w, h) = (rows.width, rows.height);
    let mut out = Vec::with_capacity(w * h);
    if threshold.needs_histogram() {
        let mut row = vec![0u8; w];
        for _ in 0..h {
            rows.next_row(kernels, &mut row);
            out.extend_from_slice(&row);
        }
        let mut counts = Counts::default();
        // SAFETY: `run` is only handed the kernels of a route whose
        // instructions its caller found on this CPU.
        unsafe { (kernels.histogram)(&out, &mut counts) };
        let histogram = counts.histogram();
        let t = threshold.resolve(&histogram);
        let low = cut.low(&histogram, t);
        threshold_in_place(&mut out, w, t, low, cleanup);
        if low.is_some() {
            super::hysteresis::keep_connected(&mut out, w);
        }
        return (out, t);
    }
    let t = threshold.resolve(&[0; 256]);
    let mut max_diff = vec![0u8; w];
    if !cleanup {
        for _ in 0..h {
            rows.next_row(kernels, &mut max_diff);
            out.extend(max_diff.iter().map(|&v| u8::from(v > t)));
        }
        return (out, t);
    }
    let mut ring = [vec![0u8; w], vec![0u8; w], vec![0u8; w]];
    let mut vertical = vec![0u8; w];
    let mut eroded = vec![0u8; w];
    // Pixels outside the image are background: the first and last rows
    // never survive the erosion.
    out.resize(w, 0);
    for y in 0..h {
        rows.next_row(kernels, &mut max_diff);
        binarize_row(&max_diff, t, &mut ring[y % 3]);
        if y >= 2 {
            let [a, b, c] = [(y - 2) % 3, (y - 1) % 3, y % 3];
            erode_row(&ring[a], &ring[b], &ring[c], &mut vertical, &mut eroded);
            out.extend_from_slice(&eroded);
        }
    }
    if h > 1 {
        out.resize(w * h, 0);
    }
    (out, t)
}

/// Thresholds the MaxDiff image in `image` at `t` (and at `low`, see
/// [`binarize_pair_row`](super::hysteresis::binarize_pair_row)) and, with
/// `cleanup`, erodes it, in place.
#[inline(always)]
fn threshold_in_place(image: &mut [u8], w: usize, t: u8, low: Option<u8>, cleanup: bool) {
    if !cleanup {
        for v in image.iter_mut() {
            *v = match low {
                Some(low) => u8::from(*v > t) | (u8::from(*v > low) << 1),
                None => u8::from(*v > t),
            };
        }
        return;
    }
    let h = image.len() / w;
    let mut ring = [vec![0u8; w], vec![0u8; w], vec![0u8; w]];
    let mut vertical = vec![0u8; w];
    for y in 0..h {
        cut_row(&image[y * w..(y + 1) * w], t, low, &mut ring[y % 3]);
        // Row y − 1's MaxDiff is in the ring now, so it may be
        // overwritten with its eroded value.
        if y >= 2 {
            let [a, b, c] = [(y - 2) % 3, (y - 1) % 3, y % 3];
            let out = &mut image[(y - 1) * w..y * w];
            erode_row(&ring[a], &ring[b], &ring[c], &mut vertical, out);
        }
    }
    image[..w].fill(0);
    image[(h - 1) * w..].fill(0);
}

/// [`binarize_row`], or the pair cut where there is a lower threshold.
#[inline(always)]
fn cut_row(max_diff: &[u8], t: u8, low: Option<u8>, out: &mut [u8]) {
    match low {
        Some(low) => super::hysteresis::binarize_pair_row(max_diff, t, low, out),
        None => binarize_row(max_diff, t, out),
    }
}

#[inline(always)]
fn binarize_row(max_diff: &[u8], t: u8, out: &mut [u8]) {
    for (o, &v) in out.iter_mut().zip(max_diff) {
        *o = u8::from(v > t);
    }
}

/// A histogram in `TABLES` partial tables. Neighbouring MaxDiff values
/// are often equal (a smooth grey background), and increments of one
/// counter wait on each other's stores; with the values of each eight-byte
/// word spread over as many tables, an equal neighbour lands in another
/// table. u32 counts suffice: a mask has at most 2²⁶ pixels.
struct Counts([[u32; 256]; TABLES]);

const TABLES: usize = 8;

impl Default for Counts {
    fn default() -> Self {
        Self([[0; 256]; TABLES])
    }
}

impl Counts {
    #[inline(always)]
    fn add(&mut self, values: &[u8]) {
        let mut words = values.chunks_exact(8);
        for word in &mut words {
            // One load per eight values, not one per value: the loads
            // compete with the increments' own loads.
            let mut v = u64::from_le_bytes(word.try_into().expect("eight bytes"));
            for table in &mut self.0 {
                table[(v & 0xff) as usize] += 1;
                v >>= 8;
            }
        }
        for &v in words.remainder() {
            self.0[0][v as usize] += 1;
        }
    }

    fn histogram(&self) -> [u64; 256] {
        let mut out = [0u64; 256];
        for p in &self.0 {
            for (o, &c) in out.iter_mut().zip(p) {
                *o += u64::from(c);
            }
        }
        out
    }
}

fn run_portable(rows: &mut PlanarRows, cut: Cut) -> (Vec<u8>, u8) {
    run(rows, PORTABLE, cut)
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{
        Counts, Cut, Kernels, NarrowDivider, PlanarRows, max_diff_of_sums, run, split_portable,
    };
    use std::arch::x86_64::*;

    /// The 3×3 MaxDiff kernel in `L` lanes of u16: per plane two adds for
    /// the horizontal sum, then max, min, and the rounding division as a
    /// high-half multiply and a shift. Written out because the compiler,
    /// from the portable loop, widens that multiply to 32-bit lanes and
    /// narrows it again; [`mulhi_avx2`] keeps it from doing so here too.
    macro_rules! max_diff_kernel {
        (
            $name:ident, $features:literal, lanes: $l:literal, $vec:ty,
            $set1:ident, $load:ident, $add:ident, $max:ident, $min:ident,
            $mulhi:ident, $srl:ident, $sub:ident, $store_bytes:expr
        ) => {
            #[target_feature(enable = $features)]
            pub(super) fn $name(d: NarrowDivider, planes: [&[u16]; 3], out: &mut [u8]) {
                const L: usize = $l;
                let w = out.len();
                assert!(planes.iter().all(|p| p.len() >= w + 2), "padded planes");
                let (half, multiplier, shift) = d.parts();
                let half = $set1(half as i16);
                let multiplier = $set1(multiplier as i16);
                let shift = _mm_cvtsi32_si128(shift as i32);
                let sum = |p: &[u16], x: usize| -> $vec {
                    // SAFETY: x + L + 2 ≤ w + 2 ≤ p.len(), so the three
                    // loads of L lanes from x, x + 1 and x + 2 are in bounds.
                    unsafe {
                        let q = p.as_ptr().add(x);
                        $add(
                            $add($load(q.cast()), $load(q.add(1).cast())),
                            $load(q.add(2).cast()),
                        )
                    }
                };
                let mut x = 0;
                while x + L <= w {
                    let (r, g, b) = (sum(planes[0], x), sum(planes[1], x), sum(planes[2], x));
                    let hi = $max($max(r, g), b);
                    let lo = $min($min(r, g), b);
                    let hi = $srl($mulhi($add(hi, half), multiplier), shift);
                    let lo = $srl($mulhi($add(lo, half), multiplier), shift);
                    let q = $sub(hi, lo);
                    // SAFETY: x + L ≤ w = out.len(): L bytes are writable.
                    unsafe { $store_bytes(out.as_mut_ptr().add(x), q) };
                    x += L;
                }
                for x in x..w {
                    let s = |p: &[u16]| p[x] + p[x + 1] + p[x + 2];
                    out[x] = max_diff_of_sums(d, s(planes[0]), s(planes[1]), s(planes[2]));
                }
            }
        };
    }

    /// Values below this are counted in vector registers.
    const LOW: usize = 16;

    /// Adds `values` to `counts`, 64 at a time: a block whose values are
    /// all below [`LOW`] (most of a grey background) is counted with one
    /// compare and one masked add per value, into byte counters in
    /// registers; any other block takes the scalar tables. The byte
    /// counters are flushed before they could wrap.
    #[target_feature(enable = "avx512f,avx512bw")]
    pub(super) fn histogram_avx512(values: &[u8], counts: &mut Counts) {
        let mut acc = [_mm512_setzero_si512(); LOW];
        let ones = _mm512_set1_epi8(1);
        let limit = _mm512_set1_epi8(LOW as i8);
        let mut pending = 0u32;
        let mut blocks = values.chunks_exact(64);
        for block in &mut blocks {
            // SAFETY: `block` is 64 readable bytes.
            let v = unsafe { _mm512_loadu_si512(block.as_ptr().cast()) };
            if _mm512_cmpge_epu8_mask(v, limit) != 0 {
                counts.add(block);
                continue;
            }
            for (b, a) in acc.iter_mut().enumerate() {
                let hit = _mm512_cmpeq_epi8_mask(v, _mm512_set1_epi8(b as i8));
                *a = _mm512_mask_add_epi8(*a, hit, *a, ones);
            }
            pending += 1;
            if pending == u32::from(u8::MAX) {
                flush(&mut acc, counts);
                pending = 0;
            }
        }
        flush(&mut acc, counts);
        counts.add(blocks.remainder());
    }

    /// Values below this are counted in registers by the AVX2 histogram:
    /// fewer than [`LOW`], as AVX2 has half as many vector registers and no
    /// mask registers.
    const LOW_AVX2: usize = 12;

    /// [`histogram_avx512`] in 32-byte blocks: a block whose values are
    /// all below [`LOW_AVX2`] is counted with one compare and one subtract
    /// per value (a match is −1), into byte counters in registers.
    #[target_feature(enable = "avx2")]
    pub(super) fn histogram_avx2(values: &[u8], counts: &mut Counts) {
        let mut acc = [_mm256_setzero_si256(); LOW_AVX2];
        // v < LOW_AVX2 exactly where max(v, LOW_AVX2 − 1) is LOW_AVX2 − 1.
        let top = _mm256_set1_epi8((LOW_AVX2 - 1) as i8);
        let mut pending = 0u32;
        let mut blocks = values.chunks_exact(32);
        for block in &mut blocks {
            // SAFETY: `block` is 32 readable bytes.
            let v = unsafe { _mm256_loadu_si256(block.as_ptr().cast()) };
            let low = _mm256_cmpeq_epi8(_mm256_max_epu8(v, top), top);
            if _mm256_movemask_epi8(low) != -1 {
                counts.add(block);
                continue;
            }
            for (b, a) in acc.iter_mut().enumerate() {
                let hit = _mm256_cmpeq_epi8(v, _mm256_set1_epi8(b as i8));
                *a = _mm256_sub_epi8(*a, hit);
            }
            pending += 1;
            if pending == u32::from(u8::MAX) {
                flush_avx2(&mut acc, counts);
                pending = 0;
            }
        }
        flush_avx2(&mut acc, counts);
        counts.add(blocks.remainder());
    }

    /// Moves the AVX2 byte counters into `counts` and clears them.
    #[target_feature(enable = "avx2")]
    fn flush_avx2(acc: &mut [__m256i; LOW_AVX2], counts: &mut Counts) {
        for (b, a) in acc.iter_mut().enumerate() {
            // Sums of eight bytes each, then of the four sums.
            let s = _mm256_sad_epu8(*a, _mm256_setzero_si256());
            let total = _mm256_extract_epi64::<0>(s)
                + _mm256_extract_epi64::<1>(s)
                + _mm256_extract_epi64::<2>(s)
                + _mm256_extract_epi64::<3>(s);
            counts.0[0][b] += total as u32;
            *a = _mm256_setzero_si256();
        }
    }

    /// Moves the byte counters into `counts` and clears them.
    #[target_feature(enable = "avx512f,avx512bw")]
    fn flush(acc: &mut [__m512i; LOW], counts: &mut Counts) {
        for (b, a) in acc.iter_mut().enumerate() {
            // Sums of eight bytes each, then of the eight sums.
            let total = _mm512_reduce_add_epi64(_mm512_sad_epu8(*a, _mm512_setzero_si512()));
            counts.0[0][b] += total as u32;
            *a = _mm512_setzero_si512();
        }
    }

    /// The high halves of the u16 products of `a` and `b` in one
    /// `vpmulhuw`. `_mm256_mulhi_epu16` is not that: LLVM rewrites it as a
    /// widening multiply, and inside the kernel's loop, with the multiplier
    /// widened once before it, it then multiplies 32-bit lanes: two
    /// multiplies, two widenings and a pack and permute per division
    /// (seen with `perf annotate` on `max_diff_avx2`).
    #[target_feature(enable = "avx2")]
    #[inline]
    fn mulhi_avx2(a: __m256i, b: __m256i) -> __m256i {
        let high: __m256i;
        // SAFETY: the instruction reads and writes these registers only,
        // and this function's AVX2 feature provides it.
        unsafe {
            std::arch::asm!(
                "vpmulhuw {high}, {a}, {b}",
                high = lateout(ymm_reg) high,
                a = in(ymm_reg) a,
                b = in(ymm_reg) b,
                options(pure, nomem, nostack, preserves_flags),
            );
        }
        high
    }

    /// [`mulhi_avx2`] in 32 lanes.
    #[target_feature(enable = "avx512f,avx512bw")]
    #[inline]
    fn mulhi_avx512(a: __m512i, b: __m512i) -> __m512i {
        let high: __m512i;
        // SAFETY: as in `mulhi_avx2`, with AVX-512BW's instruction.
        unsafe {
            std::arch::asm!(
                "vpmulhuw {high}, {a}, {b}",
                high = lateout(zmm_reg) high,
                a = in(zmm_reg) a,
                b = in(zmm_reg) b,
                options(pure, nomem, nostack, preserves_flags),
            );
        }
        high
    }

    /// Stores the 16 u16 lanes of `q` (each below 256) as 16 bytes.
    /// Safety: `out` must have 16 writable bytes.
    #[target_feature(enable = "avx2")]
    unsafe fn store_bytes_avx2(out: *mut u8, q: __m256i) {
        let packed = _mm_packus_epi16(_mm256_castsi256_si128(q), _mm256_extracti128_si256::<1>(q));
        // SAFETY: the caller passes 16 writable bytes.
        unsafe { _mm_storeu_si128(out.cast(), packed) };
    }

    /// Stores the 32 u16 lanes of `q` (each below 256) as 32 bytes.
    /// Safety: `out` must have 32 writable bytes.
    #[target_feature(enable = "avx512f,avx512bw")]
    unsafe fn store_bytes_avx512(out: *mut u8, q: __m512i) {
        // SAFETY: the caller passes 32 writable bytes.
        unsafe { _mm256_storeu_si256(out.cast(), _mm512_cvtepi16_epi8(q)) };
    }

    max_diff_kernel!(
        max_diff_avx2, "avx2", lanes: 16, __m256i,
        _mm256_set1_epi16, _mm256_loadu_si256, _mm256_add_epi16, _mm256_max_epu16,
        _mm256_min_epu16, mulhi_avx2, _mm256_srl_epi16, _mm256_sub_epi16,
        store_bytes_avx2
    );
    max_diff_kernel!(
        max_diff_avx512, "avx512f,avx512bw", lanes: 32, __m512i,
        _mm512_set1_epi16, _mm512_loadu_si512, _mm512_add_epi16, _mm512_max_epu16,
        _mm512_min_epu16, mulhi_avx512, _mm512_srl_epi16, _mm512_sub_epi16,
        store_bytes_avx512
    );

    #[target_feature(enable = "avx2")]
    pub(super) fn run_avx2(rows: &mut PlanarRows, cut: Cut) -> (Vec<u8>, u8) {
        run(
            rows,
            Kernels {
                split: split_avx2,
                max_diff_3x3: max_diff_avx2,
                histogram: histogram_avx2,
            },
            cut,
        )
    }

    #[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
    pub(super) fn run_avx512(rows: &mut PlanarRows, cut: Cut) -> (Vec<u8>, u8) {
        run(
            rows,
            Kernels {
                split: split_avx512,
                max_diff_3x3: max_diff_avx512,
                histogram: histogram_avx512,
            },
            cut,
        )
    }

    /// Sixteen pixels at a time: one byte shuffle per 16-byte lane gathers
    /// each channel of five or six pixels, and ORs of three shuffles make
    /// each plane.
    #[target_feature(enable = "avx2")]
    pub(super) fn split_avx2(row: &[u8], r: &mut [u8], g: &mut [u8], b: &mut [u8]) {
        const N: usize = 16;
        let n = r.len().min(g.len()).min(b.len()).min(row.len() / 3);
        let blocks = n / N;
        // For source block k (bytes 16k..16k+16 of 48) and plane c, the
        // index of each output byte's source in that block, or 0x80 (zero)
        // where the byte comes from another block.
        let table = |c: usize, k: usize| {
            let mut t = [0x80u8; 16];
            for (i, v) in t.iter_mut().enumerate() {
                let s = 3 * i + c;
                if s / 16 == k {
                    *v = (s % 16) as u8;
                }
            }
            t
        };
        let mut masks = [[_mm_setzero_si128(); 3]; 3];
        for (c, m) in masks.iter_mut().enumerate() {
            for (k, v) in m.iter_mut().enumerate() {
                let t = table(c, k);
                // SAFETY: `t` is 16 readable bytes.
                *v = unsafe { _mm_loadu_si128(t.as_ptr().cast()) };
            }
        }
        for i in 0..blocks {
            let s = &row[3 * N * i..3 * N * (i + 1)];
            // SAFETY: `s` is 48 readable bytes.
            let v = unsafe {
                [
                    _mm_loadu_si128(s.as_ptr().cast()),
                    _mm_loadu_si128(s.as_ptr().add(16).cast()),
                    _mm_loadu_si128(s.as_ptr().add(32).cast()),
                ]
            };
            for (c, plane) in [&mut *r, &mut *g, &mut *b].into_iter().enumerate() {
                let m = &masks[c];
                let x = _mm_or_si128(
                    _mm_or_si128(_mm_shuffle_epi8(v[0], m[0]), _mm_shuffle_epi8(v[1], m[1])),
                    _mm_shuffle_epi8(v[2], m[2]),
                );
                let out = &mut plane[N * i..N * (i + 1)];
                // SAFETY: `out` is 16 writable bytes.
                unsafe { _mm_storeu_si128(out.as_mut_ptr().cast(), x) };
            }
        }
        let done = N * blocks;
        split_portable(
            &row[3 * done..],
            &mut r[done..],
            &mut g[done..],
            &mut b[done..],
        );
    }

    /// Sixty-four pixels at a time: two two-table byte permutes per plane.
    #[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
    pub(super) fn split_avx512(row: &[u8], r: &mut [u8], g: &mut [u8], b: &mut [u8]) {
        const N: usize = 64;
        let n = r.len().min(g.len()).min(b.len()).min(row.len() / 3);
        let blocks = n / N;
        // Plane c's byte i is source byte 3i + c of 192: the first permute
        // takes it from source registers 0 and 1 (bytes 0..128) where it
        // lies there, the second from register 2 (bytes 128..192) into
        // the rest, keeping the first's result (index bit 6 picks it).
        let mut first = [[0u8; 64]; 3];
        let mut second = [[0u8; 64]; 3];
        for c in 0..3 {
            for i in 0..64 {
                let s = 3 * i + c;
                if s < 128 {
                    first[c][i] = s as u8;
                    second[c][i] = i as u8;
                } else {
                    second[c][i] = 64 + (s - 128) as u8;
                }
            }
        }
        // SAFETY: each table is 64 readable bytes.
        let (f, sc) = unsafe {
            (
                first.map(|t| _mm512_loadu_si512(t.as_ptr().cast())),
                second.map(|t| _mm512_loadu_si512(t.as_ptr().cast())),
            )
        };
        for i in 0..blocks {
            let s = &row[3 * N * i..3 * N * (i + 1)];
            // SAFETY: `s` is 192 readable bytes.
            let v = unsafe {
                [
                    _mm512_loadu_si512(s.as_ptr().cast()),
                    _mm512_loadu_si512(s.as_ptr().add(64).cast()),
                    _mm512_loadu_si512(s.as_ptr().add(128).cast()),
                ]
            };
            for (c, plane) in [&mut *r, &mut *g, &mut *b].into_iter().enumerate() {
                let low = _mm512_permutex2var_epi8(v[0], f[c], v[1]);
                let x = _mm512_permutex2var_epi8(low, sc[c], v[2]);
                let out = &mut plane[N * i..N * (i + 1)];
                // SAFETY: `out` is 64 writable bytes.
                unsafe { _mm512_storeu_si512(out.as_mut_ptr().cast(), x) };
            }
        }
        let done = N * blocks;
        split_portable(
            &row[3 * done..],
            &mut r[done..],
            &mut g[done..],
            &mut b[done..],
        );
    }
}

#[cfg(test)]
mod tests {
    use super::super::Threshold;
    use super::*;
    use proptest::prelude::*;

    fn routes() -> Vec<Route> {
        Route::runnable()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn every_split_equals_the_pixel_loop(bytes in proptest::collection::vec(any::<u8>(), 0..700)) {
            let n = bytes.len() / 3;
            let mut expected = vec![0u8; 3 * n];
            split_planes(split_portable, &bytes[..3 * n], &mut expected, n);
            #[cfg(target_arch = "x86_64")]
            for (route, split) in [(Route::Avx2, x86::split_avx2 as Split), (Route::Avx512, x86::split_avx512)] {
                if route.runs_here() {
                    let mut got = vec![0u8; 3 * n];
                    // `split_planes` calls it: `runs_here` found the
                    // route's instructions.
                    split_planes(split, &bytes[..3 * n], &mut got, n);
                    prop_assert_eq!(&got, &expected, "{:?}", route);
                }
            }
            for i in 0..n {
                prop_assert_eq!([expected[i], expected[n + i], expected[2 * n + i]], [bytes[3 * i], bytes[3 * i + 1], bytes[3 * i + 2]]);
            }
        }
    }

    /// A random image with structure: blobs of one colour on a noisy grey
    /// ground, or plain noise, so that thresholds and erosion have edges to
    /// work on.
    fn image(w: u32, h: u32, seed: u64) -> image::RgbImage {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let noise_only = rng.random_bool(0.2);
        let (cx, cy) = (rng.random_range(0..w), rng.random_range(0..h));
        let radius = rng.random_range(1..w.max(h).max(2));
        let colour: [u8; 3] = rng.random();
        let noise = rng.random_range(1..60u8);
        image::RgbImage::from_fn(w, h, |x, y| {
            if noise_only {
                return image::Rgb(rng.random());
            }
            let inside = x.abs_diff(cx).pow(2) + y.abs_diff(cy).pow(2) <= radius * radius;
            let base = if inside { colour } else { [120; 3] };
            image::Rgb(base.map(|c| c.saturating_add(rng.random_range(0..noise))))
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

        /// Every route of the planar pass against the step-by-step chain
        /// (mean filter, MaxDiff, histogram, threshold, erosion), for
        /// widths around the kernels' block sizes.
        #[test]
        fn every_route_equals_the_step_by_step_chain(
            w in 1u32..150,
            h in 1u32..12,
            seed in any::<u64>(),
            radius in 1u32..6,
            threshold in prop_oneof![any::<u8>().prop_map(Threshold::Fixed), (0u8..60).prop_map(|min| Threshold::Otsu { min })],
            cleanup in any::<bool>(),
            hysteresis in any::<bool>(),
        ) {
            let img = image(w, h, seed);
            let pre = crate::vision::Preprocessor::builder()
                .radius(radius)
                .threshold(threshold)
                .cleanup(cleanup)
                .hysteresis(hysteresis)
                .largest_component(false)
                .build()
                .unwrap();
            let stages = pre.stages(&img).unwrap();
            let cut = Cut { threshold, cleanup, hysteresis };
            for route in routes() {
                let (bytes, t) = silhouette_bytes_on(route, img.as_raw(), w, h, radius, cut)
                    .unwrap()
                    .expect("radius 1..=5 takes the planar pass");
                prop_assert_eq!(t, stages.threshold, "{:?}", route);
                prop_assert_eq!(&bytes[..], stages.grown.as_slice(), "{:?}", route);
            }
            let (bytes, t) = super::super::fused::interleaved_silhouette_bytes(img.as_raw(), w, h, radius, cut).unwrap();
            prop_assert_eq!(t, stages.threshold);
            prop_assert_eq!(&bytes[..], stages.grown.as_slice(), "interleaved");
        }

        /// The hand-written 3×3 MaxDiff kernels against the portable loop,
        /// on any sums a 3×3 window can have.
        #[test]
        fn every_max_diff_kernel_equals_the_portable_loop(
            sums in proptest::collection::vec([0u16..=765, 0u16..=765, 0u16..=765], 3..200),
        ) {
            let w = sums.len() - 2;
            let planes: Vec<Vec<u16>> = (0..3).map(|c| sums.iter().map(|s| s[c]).collect()).collect();
            let planes = [&planes[0][..], &planes[1][..], &planes[2][..]];
            let d = narrow_divider(1).unwrap();
            let mut expected = vec![0u8; w];
            max_diff_3x3_portable(d, planes, &mut expected);
            for (i, &e) in expected.iter().enumerate() {
                let s = |c: usize| u32::from(planes[c][i]) + u32::from(planes[c][i + 1]) + u32::from(planes[c][i + 2]);
                let mean = |c: usize| ((s(c) + 4) / 9) as i32;
                let naive = [mean(0), mean(1), mean(2)];
                prop_assert_eq!(i32::from(e), naive.iter().max().unwrap() - naive.iter().min().unwrap());
            }
            #[cfg(target_arch = "x86_64")]
            for (route, kernel) in [(Route::Avx2, x86::max_diff_avx2 as MaxDiff3x3), (Route::Avx512, x86::max_diff_avx512)] {
                if route.runs_here() {
                    let mut got = vec![0u8; w];
                    // SAFETY: `runs_here` found the route's instructions.
                    unsafe { kernel(d, planes, &mut got) };
                    prop_assert_eq!(&got, &expected, "{:?}", route);
                }
            }
        }
    }

    /// The histogram of `values` by every vector kernel this CPU runs.
    fn vector_histograms(values: &[u8]) -> Vec<(Route, [u64; 256])> {
        #[cfg(target_arch = "x86_64")]
        {
            let kernels: [(Route, Histogram); 2] = [
                (Route::Avx2, x86::histogram_avx2),
                (Route::Avx512, x86::histogram_avx512),
            ];
            kernels
                .into_iter()
                .filter(|(route, _)| route.runs_here())
                .map(|(route, kernel)| {
                    let mut got = Counts::default();
                    // SAFETY: `runs_here` found the kernel's instructions.
                    unsafe { kernel(values, &mut got) };
                    (route, got.histogram())
                })
                .collect()
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = values;
            Vec::new()
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

        /// The vector histograms against the scalar tables, on values mostly
        /// below its register range with a few above, at any length, and on
        /// long inputs whose byte counters must be flushed.
        #[test]
        fn every_histogram_equals_the_scalar_one(
            runs in proptest::collection::vec((0u8..16, 1usize..2000), 0..30),
            spikes in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6),
            repeat in 1usize..20,
        ) {
            // Runs of one value, as a flat background gives: a lane can
            // count the same value in more blocks than a byte holds.
            let low: Vec<u8> = runs.iter().flat_map(|&(v, n)| std::iter::repeat_n(v, n)).collect();
            let mut values: Vec<u8> = low.iter().copied().cycle().take(low.len() * repeat).collect();
            for &(at, v) in &spikes {
                if !values.is_empty() {
                    let n = values.len();
                    values[at % n] = v;
                }
            }
            let mut expected = Counts::default();
            expected.add(&values);
            let mut naive = [0u64; 256];
            for &v in &values {
                naive[v as usize] += 1;
            }
            prop_assert_eq!(expected.histogram(), naive);
            for (route, got) in vector_histograms(&values) {
                prop_assert_eq!(got, naive, "{:?}", route);
            }
        }
    }

    /// A flat background: every lane counts the same value in more blocks
    /// than a byte counter holds, so the flush must come in time.
    #[test]
    fn a_flat_background_is_counted_exactly() {
        for len in [64 * 255, 64 * 256 + 7, 64 * 1000 + 63] {
            let mut values = vec![5u8; len];
            values[len / 2] = 200;
            let mut naive = [0u64; 256];
            naive[5] = len as u64 - 1;
            naive[200] = 1;
            let mut counts = Counts::default();
            counts.add(&values);
            assert_eq!(counts.histogram(), naive);
            for (route, got) in vector_histograms(&values) {
                assert_eq!(got, naive, "{route:?}, {len}");
            }
        }
    }

    #[test]
    fn too_wide_a_window_declines() {
        let img = image(5, 5, 1);
        for radius in [0, 6] {
            let out = silhouette_bytes_on(
                Route::Portable,
                img.as_raw(),
                5,
                5,
                radius,
                Cut {
                    threshold: Threshold::Fixed(10),
                    cleanup: true,
                    hysteresis: true,
                },
            );
            assert!(out.unwrap().is_none(), "radius {radius}");
        }
    }

    #[test]
    fn the_widest_route_that_runs_here_is_detected() {
        // `routes` lists them from narrowest to widest.
        assert_eq!(Some(&Route::detect()), routes().last());
    }
}

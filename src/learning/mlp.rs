//! The energy network's lean inference path: weights in contiguous row-major buffers, matrix
//! products by `matrixmultiply`'s sgemm, bias and SELU fused in one pass, no autograd.
//!
//! Layers: `Dense` (y = W x + b) with SELU between them and none after the last, which outputs
//! one energy per row. [`Tail`] runs everything after the first layer's product on a block of
//! rows, with its own kernel; the scorer (`predict`) builds that first product from cached
//! per-grasp parts and spreads the blocks over the thread pool.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SELU's scale lambda (Klambauer et al. 2017).
pub const SELU_LAMBDA: f32 = 1.050_700_9;
/// SELU's negative saturation alpha.
pub const SELU_ALPHA: f32 = 1.673_263_2;

/// SELU, branch-free so that a loop over a buffer vectorises (the exponential was most of the
/// inference time through libm's scalar `expf`).
#[inline]
pub fn selu(x: f32) -> f32 {
    let neg = SELU_LAMBDA * SELU_ALPHA * (exp(x.min(0.0)) - 1.0);
    if x > 0.0 { SELU_LAMBDA * x } else { neg }
}

/// Adds `bias` to every row of `v` (rows of `bias.len()` values; an empty bias adds nothing)
/// and, when `activate`, applies SELU: one pass over the buffer. On x86-64 CPUs with AVX-512 or
/// AVX2 (detected at run time) it runs a copy of the same code compiled for them: the same
/// operations in the same order, so the same bits, with 16 or 8 lanes.
pub fn bias_selu_in_place(v: &mut [f32], bias: &[f32], activate: bool) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, the one feature `bias_selu_avx512` is compiled for.
            unsafe { bias_selu_avx512(v, bias, activate) };
            return;
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the one feature `bias_selu_avx2` is compiled for.
            unsafe { bias_selu_avx2(v, bias, activate) };
            return;
        }
    }
    bias_selu(v, bias, activate);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn bias_selu_avx512(v: &mut [f32], bias: &[f32], activate: bool) {
    bias_selu(v, bias, activate);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn bias_selu_avx2(v: &mut [f32], bias: &[f32], activate: bool) {
    bias_selu(v, bias, activate);
}

#[inline(always)]
fn bias_selu(v: &mut [f32], bias: &[f32], activate: bool) {
    match (bias.is_empty(), activate) {
        (true, true) => v.iter_mut().for_each(|x| *x = selu(*x)),
        (true, false) => {}
        (false, true) => v
            .chunks_exact_mut(bias.len())
            .for_each(|r| r.iter_mut().zip(bias).for_each(|(x, b)| *x = selu(*x + b))),
        (false, false) => v
            .chunks_exact_mut(bias.len())
            .for_each(|r| r.iter_mut().zip(bias).for_each(|(x, b)| *x += b)),
    }
}

/// e^x for x in [-87, 88] (clamped outside), within 2 ulp: x = k ln 2 + r with |r| <= ln 2 / 2,
/// e^r by Cephes' `expf` polynomial, 2^k put straight into the exponent bits. Plain arithmetic
/// only, so it vectorises.
#[inline]
pub fn exp(x: f32) -> f32 {
    const LOG2_E: f32 = std::f32::consts::LOG2_E;
    // ln 2 split so that k * LN2_HI is exact
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // adding and subtracting 1.5 * 2^23 rounds to the nearest integer
    const ROUND: f32 = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let t = x * LOG2_E + ROUND;
    let k = t - ROUND;
    // t's low mantissa bits hold k: integer arithmetic on the bits, which vectorises
    let ki = t.to_bits().wrapping_sub(ROUND.to_bits()) as i32;
    let r = x - k * LN2_HI - k * LN2_LO;
    let z = r * r;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 0.5;
    let y = p * z + r + 1.0;
    y * f32::from_bits(((ki + 127) << 23) as u32)
}

/// One fully connected layer: `outputs x inputs` weights (row-major) and `outputs` biases.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Weights, `outputs x inputs`, row-major.
    pub weight: Vec<f32>,
    /// Biases, one per output.
    pub bias: Vec<f32>,
}

/// A multilayer perceptron with SELU between layers.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    /// The layers, input side first; SELU follows every layer but the last.
    pub layers: Vec<Dense>,
}

/// `out (rows x n) = x (rows x k) * W^T` for W of shape n x k, row-major throughout.
pub(crate) fn matmul_t(x: &[f32], rows: usize, k: usize, w: &[f32], n: usize, out: &mut [f32]) {
    debug_assert!(x.len() >= rows * k && w.len() >= n * k && out.len() >= rows * n);
    // SAFETY: the slices hold rows*k, n*k and rows*n elements (checked above in debug builds,
    // guaranteed by every caller), and the strides describe exactly those row-major layouts.
    unsafe {
        matrixmultiply::sgemm(
            rows,
            k,
            n,
            1.0,
            x.as_ptr(),
            k as isize,
            1,
            w.as_ptr(),
            1,
            k as isize,
            0.0,
            out.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

impl Mlp {
    /// Layers of the given widths (`sizes[0]` inputs ... `sizes[last]` outputs), weights drawn
    /// LeCun-normal (the initialisation SELU networks want), biases zero.
    pub fn random(sizes: &[usize], seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let layers = sizes
            .windows(2)
            .map(|w| {
                let std = (1.0 / w[0] as f64).sqrt();
                let normal = rand_distr_normal(std);
                Dense {
                    inputs: w[0],
                    outputs: w[1],
                    weight: (0..w[0] * w[1]).map(|_| normal(&mut rng) as f32).collect(),
                    bias: vec![0.0; w[1]],
                }
            })
            .collect();
        Self { layers }
    }

    /// The network's input width: the first layer's, 0 without layers.
    pub fn inputs(&self) -> usize {
        self.layers.first().map_or(0, |l| l.inputs)
    }

    /// One output per row of `x` (`rows x inputs`, row-major).
    pub fn forward(&self, x: &[f32], rows: usize) -> Vec<f32> {
        assert_eq!(
            x.len(),
            rows * self.inputs(),
            "input is rows x {}",
            self.inputs()
        );
        let mut cur = x.to_vec();
        for i in 0..self.layers.len() {
            cur = self.layer(i, &cur, rows, i + 1 < self.layers.len());
        }
        cur
    }

    /// Layer `i` on `rows` rows, with bias and (when `activate`) SELU fused after the product.
    /// A one-output layer (the energy) is a dot product per row: a matrix product's packing
    /// would cost more than its arithmetic.
    fn layer(&self, i: usize, x: &[f32], rows: usize, activate: bool) -> Vec<f32> {
        let l = &self.layers[i];
        let mut out = vec![0.0; rows * l.outputs];
        if l.outputs == 1 {
            for (o, r) in out.iter_mut().zip(x.chunks_exact(l.inputs)) {
                *o = dot(r, &l.weight);
            }
        } else {
            matmul_t(x, rows, l.inputs, &l.weight, l.outputs, &mut out);
        }
        bias_selu_in_place(&mut out, &l.bias, activate);
        out
    }
}

/// The network after its first layer, laid out for inference on small blocks of rows: each
/// hidden layer's weights input-major (`inputs x outputs`), so that a row's outputs gather one
/// broadcast input at a time into registers, with no packing per call (a general matrix product
/// packs both operands on every call, which at J's 128-row blocks cost as much as its
/// arithmetic).
///
/// Each output is its bias plus the products in input order, by fused multiply-adds, and SELU
/// is the scalar [`selu`]: every row's result is the same bits whatever block it is in, and on
/// every instruction set (AVX-512, AVX2 or none, detected at run time). Layers wider than
/// [`WIDE`] go through `matrixmultiply` (also independent of the block).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tail {
    /// The first layer's width.
    first_outputs: usize,
    layers: Vec<TailLayer>,
}

#[derive(Debug, Clone, PartialEq)]
struct TailLayer {
    inputs: usize,
    outputs: usize,
    /// `inputs x outputs`, row-major (W transposed); for a one-output layer or a wide one
    /// (see [`WIDE`]), W itself.
    wt: Vec<f32>,
    bias: Vec<f32>,
}

/// Layers with more weights than this go through `matrixmultiply`'s blocked product instead of
/// the register kernel: past it W^T no longer stays in cache between rows (at 256 x 256 the two
/// break even, at 512 x 512 the blocked product is 1.2x faster).
const WIDE: usize = 256 * 256;

impl TailLayer {
    fn wide(&self) -> bool {
        self.inputs * self.outputs >= WIDE
    }
}

/// What writes a block's first-layer pre-activations for [`Tail::run`]. Implementations mark
/// `fill` `#[inline(always)]`: it then runs with the instruction set the pass picked, so that
/// its loops vectorise as the pass's do.
pub(crate) trait Fill {
    /// Writes `rows x h` values into `first`.
    fn fill(&self, first: &mut [f32]);
}

/// The buffers [`Tail::run`] works in, kept between blocks.
#[derive(Debug, Default)]
pub(crate) struct TailScratch {
    a: Vec<f32>,
    b: Vec<f32>,
}

impl Tail {
    /// The layers of `mlp` after the first.
    pub(crate) fn new(mlp: &Mlp) -> Self {
        let layers = (mlp.layers.iter().skip(1))
            .map(|l| {
                let mut t = TailLayer {
                    inputs: l.inputs,
                    outputs: l.outputs,
                    wt: l.weight.clone(),
                    bias: l.bias.clone(),
                };
                if l.outputs > 1 && !t.wide() {
                    for o in 0..l.outputs {
                        for i in 0..l.inputs {
                            t.wt[i * l.outputs + o] = l.weight[o * l.inputs + i];
                        }
                    }
                }
                t
            })
            .collect();
        Self {
            first_outputs: mlp.layers.first().map_or(0, |l| l.outputs),
            layers,
        }
    }

    /// The energies of `out.len()` rows (into `out`): `fill` writes the first layer's
    /// pre-activations (`rows x h`, bias included), then SELU and the later layers follow. For a
    /// network of one layer, the first layer is the energy.
    pub(crate) fn run(&self, fill: &impl Fill, s: &mut TailScratch, out: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        {
            let fma = std::is_x86_feature_detected!("fma");
            if fma && std::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F and FMA, the features `run_avx512` is compiled for.
                unsafe { self.run_avx512(fill, s, out) };
                return;
            }
            if fma && std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 and FMA, the features `run_avx2` is compiled for.
                unsafe { self.run_avx2(fill, s, out) };
                return;
            }
        }
        self.run_with(fill, s, out, dense);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,fma")]
    fn run_avx512(&self, fill: &impl Fill, s: &mut TailScratch, out: &mut [f32]) {
        // SAFETY (of the kernel): AVX-512F implies AVX2, and the caller checked FMA
        self.run_with(fill, s, out, |x, r, l, o| unsafe { dense_fma(x, r, l, o) });
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn run_avx2(&self, fill: &impl Fill, s: &mut TailScratch, out: &mut [f32]) {
        // SAFETY (of the kernel): the caller checked AVX2 and FMA
        self.run_with(fill, s, out, |x, r, l, o| unsafe { dense_fma(x, r, l, o) });
    }

    /// The pass with `dense` for the hidden layers' products; the SELU loops take the caller's
    /// instruction set.
    #[inline(always)]
    fn run_with(
        &self,
        fill: &impl Fill,
        s: &mut TailScratch,
        out: &mut [f32],
        dense: impl Fn(&[f32], usize, &TailLayer, &mut [f32]),
    ) {
        let rows = out.len();
        let (mut a, mut b) = (std::mem::take(&mut s.a), std::mem::take(&mut s.b));
        b.resize(rows * self.first_outputs, 0.0);
        fill.fill(&mut b);
        let Some((last, hidden)) = self.layers.split_last() else {
            out.copy_from_slice(&b);
            (s.a, s.b) = (a, b);
            return;
        };
        b.iter_mut().for_each(|x| *x = selu(*x));
        let mut cur: &[f32] = &b;
        for l in hidden {
            a.resize(rows * l.outputs, 0.0);
            if l.wide() {
                matmul_t(cur, rows, l.inputs, &l.wt, l.outputs, &mut a);
                let biased = a.chunks_exact_mut(l.outputs);
                biased.for_each(|r| r.iter_mut().zip(&l.bias).for_each(|(v, b)| *v += b));
            } else {
                dense(cur, rows, l, &mut a);
            }
            a.iter_mut().for_each(|x| *x = selu(*x));
            std::mem::swap(&mut a, &mut b);
            cur = &b;
        }
        // the energy: one output, a dot product per row
        for (o, x) in out.iter_mut().zip(cur.chunks_exact(last.inputs)) {
            *o = dot(x, &last.wt) + last.bias[0];
        }
        (s.a, s.b) = (a, b);
    }
}

/// `out = x W + b` for `rows` rows of one hidden layer: each output its bias plus the products
/// in input order, by fused multiply-adds (the reference for [`dense_fma`], which gives the
/// same bits).
fn dense(x: &[f32], rows: usize, l: &TailLayer, out: &mut [f32]) {
    dense_columns(x, rows, l, out, 0..l.outputs);
}

/// [`dense`] for the outputs `cols` only.
#[inline]
fn dense_columns(
    x: &[f32],
    rows: usize,
    l: &TailLayer,
    out: &mut [f32],
    cols: std::ops::Range<usize>,
) {
    let (k, n) = (l.inputs, l.outputs);
    for (xr, or) in x.chunks_exact(k).zip(out.chunks_exact_mut(n)).take(rows) {
        let or = &mut or[cols.clone()];
        or.copy_from_slice(&l.bias[cols.clone()]);
        for (v, wrow) in xr.iter().zip(l.wt.chunks_exact(n)) {
            or.iter_mut()
                .zip(&wrow[cols.clone()])
                .for_each(|(o, w)| *o = v.mul_add(*w, *o));
        }
    }
}

/// [`dense`] in AVX2 registers: six rows and sixteen outputs at a time (twelve accumulators,
/// enough to cover the multiply-adds' latency), each input broadcast against a row of W^T; the
/// same operations per output in the same order, so the same bits. Output groups go outermost,
/// so that a group's columns of W^T (`inputs x 16`) stay in cache while every row passes.
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn dense_fma(x: &[f32], rows: usize, l: &TailLayer, out: &mut [f32]) {
    let (k, n) = (l.inputs, l.outputs);
    assert!(x.len() >= rows * k && out.len() >= rows * n);
    let full = n / 16 * 16;
    for o0 in (0..full).step_by(16) {
        let mut r = 0;
        while r + 6 <= rows {
            // SAFETY: rows r..r+6 lie inside x and out (asserted above), o0 + 16 <= n
            unsafe { tile_fma::<6>(x, r, o0, l, out) };
            r += 6;
        }
        while r < rows {
            // SAFETY: as above, one row
            unsafe { tile_fma::<1>(x, r, o0, l, out) };
            r += 1;
        }
    }
    // outputs past the last whole group of 16: the reference's order
    dense_columns(x, rows, l, out, full..n);
}

/// Rows `r..r + R`, outputs `o0..o0 + 16` of [`dense_fma`].
///
/// # Safety
/// As [`dense_fma`], with rows `r..r + R` inside `x` and `out`, and `o0 + 16 <= outputs`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tile_fma<const R: usize>(x: &[f32], r: usize, o0: usize, l: &TailLayer, out: &mut [f32]) {
    use std::arch::x86_64::{_mm256_fmadd_ps, _mm256_loadu_ps, _mm256_set1_ps, _mm256_storeu_ps};
    let (k, n) = (l.inputs, l.outputs);
    let xp = x.as_ptr();
    // SAFETY: o0 + 16 <= n, so every load and store below stays in its row of W^T, of the bias
    // and of out; rows r..r+R lie inside x and out (the caller's contract)
    unsafe {
        let bias = l.bias.as_ptr().add(o0);
        let (b0, b1) = (_mm256_loadu_ps(bias), _mm256_loadu_ps(bias.add(8)));
        let mut acc = [[b0, b1]; R];
        let mut w = l.wt.as_ptr().add(o0);
        for kk in 0..k {
            let (w0, w1) = (_mm256_loadu_ps(w), _mm256_loadu_ps(w.add(8)));
            for (i, a) in acc.iter_mut().enumerate() {
                let v = _mm256_set1_ps(*xp.add((r + i) * k + kk));
                a[0] = _mm256_fmadd_ps(v, w0, a[0]);
                a[1] = _mm256_fmadd_ps(v, w1, a[1]);
            }
            w = w.add(n);
        }
        for (i, a) in acc.iter().enumerate() {
            let o = out.as_mut_ptr().add((r + i) * n + o0);
            _mm256_storeu_ps(o, a[0]);
            _mm256_storeu_ps(o.add(8), a[1]);
        }
    }
}

/// Sum of the products of `a` and `b`, in eight running sums (so that it vectorises; the order
/// is fixed, so is the result).
#[inline]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// A normal sampler by Box-Muller (keeps the dependency list short and the stream stable).
fn rand_distr_normal(std: f64) -> impl Fn(&mut ChaCha8Rng) -> f64 {
    use rand::Rng;
    move |rng: &mut ChaCha8Rng| {
        let u: f64 = rng.random_range(f64::EPSILON..1.0);
        let v: f64 = rng.random();
        std * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: &Mlp, x: &[f32]) -> f32 {
        let mut cur = x.to_vec();
        for (i, l) in m.layers.iter().enumerate() {
            let mut next = vec![0.0f32; l.outputs];
            for (o, n) in next.iter_mut().enumerate() {
                let s: f32 = (0..l.inputs)
                    .map(|k| l.weight[o * l.inputs + k] * cur[k])
                    .sum();
                *n = s + l.bias[o];
                if i + 1 < m.layers.len() {
                    *n = selu(*n);
                }
            }
            cur = next;
        }
        cur[0]
    }

    #[test]
    fn batched_forward_equals_row_by_row() {
        let mut m = Mlp::random(&[13, 32, 32, 1], 3);
        m.layers[0]
            .bias
            .iter_mut()
            .enumerate()
            .for_each(|(i, b)| *b = i as f32 * 0.01);
        let rows = 17;
        let x: Vec<f32> = (0..rows * 13)
            .map(|i| ((i * 7919) % 97) as f32 / 97.0 - 0.5)
            .collect();
        let y = m.forward(&x, rows);
        for r in 0..rows {
            assert!((y[r] - naive(&m, &x[r * 13..(r + 1) * 13])).abs() < 1e-4);
        }
    }

    /// First-layer rows given whole.
    struct Rows<'a>(&'a [f32]);

    impl Fill for Rows<'_> {
        fn fill(&self, first: &mut [f32]) {
            first.copy_from_slice(self.0);
        }
    }

    #[test]
    fn the_tail_from_the_first_layer_equals_the_forward_pass() {
        // widths that leave outputs past the groups of 16, rows past the groups of 6, and a wide
        // layer
        for sizes in [
            &[7, 24, 16, 1][..],
            &[7, 40, 33, 19, 1],
            &[7, 1],
            &[7, 300, 260, 1],
        ] {
            let mut m = Mlp::random(sizes, 4);
            m.layers
                .iter_mut()
                .for_each(|l| l.bias.iter_mut().for_each(|b| *b = 0.1));
            let tail = Tail::new(&m);
            for rows in [1, 3, 4, 130] {
                let x: Vec<f32> = (0..rows * 7).map(|i| (i as f32 * 0.37).sin()).collect();
                let l = &m.layers[0];
                let mut first = vec![0.0; rows * l.outputs];
                matmul_t(&x, rows, 7, &l.weight, l.outputs, &mut first);
                for r in first.chunks_exact_mut(l.outputs) {
                    r.iter_mut().zip(&l.bias).for_each(|(v, b)| *v += b);
                }
                let mut e = vec![0.0; rows];
                tail.run(&Rows(&first), &mut TailScratch::default(), &mut e);
                for (r, v) in e.iter().enumerate() {
                    let want = naive(&m, &x[r * 7..(r + 1) * 7]);
                    assert!((v - want).abs() < 1e-4, "{sizes:?}, row {r}: {v} vs {want}");
                }
                // a row's bits do not depend on the rows beside it, nor on the instruction set
                let mut one = vec![0.0];
                let last = rows - 1;
                let row = Rows(&first[last * l.outputs..]);
                tail.run_with(&row, &mut TailScratch::default(), &mut one, dense);
                assert_eq!(
                    one[0].to_bits(),
                    e[last].to_bits(),
                    "{sizes:?}, {rows} rows"
                );
            }
        }
    }

    #[test]
    fn the_fast_exponential_agrees_with_libm() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -87.0 + 175.0 * i as f32 / 200_000.0;
            let (a, b) = (exp(x) as f64, (x as f64).exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 5e-7, "relative error {worst}");
        assert_eq!(exp(-1000.0), exp(-87.0));
        assert!(exp(0.0) == 1.0);
    }

    #[test]
    fn selu_over_a_buffer_gives_the_scalar_bits() {
        let x: Vec<f32> = (0..1003).map(|i| (i as f32 - 500.0) * 0.037).collect();
        let mut y = x.clone();
        bias_selu_in_place(&mut y, &[], true);
        for (a, b) in x.iter().zip(&y) {
            assert_eq!(selu(*a).to_bits(), b.to_bits(), "at {a}");
        }
        // with a bias per column, fused: rows of 17, and without the activation
        let bias: Vec<f32> = (0..17).map(|i| i as f32 * 0.11 - 0.8).collect();
        let x = &x[..17 * 59];
        for activate in [true, false] {
            let mut y = x.to_vec();
            bias_selu_in_place(&mut y, &bias, activate);
            for (i, (a, b)) in x.iter().zip(&y).enumerate() {
                let z = a + bias[i % 17];
                let want = if activate { selu(z) } else { z };
                assert_eq!(want.to_bits(), b.to_bits(), "at {i}");
            }
        }
    }

    #[test]
    fn selu_is_continuous_at_zero_and_scaled() {
        assert!(selu(1e-7).abs() < 1e-6 && selu(-1e-7).abs() < 1e-6);
        assert!((selu(1.0) - SELU_LAMBDA).abs() < 1e-6);
        assert!((selu(-50.0) + SELU_LAMBDA * SELU_ALPHA).abs() < 1e-4);
    }
}

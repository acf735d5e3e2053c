//! The energy network's lean inference path: weights in contiguous row-major buffers, matrix
//! products by `matrixmultiply`'s sgemm, bias and SELU fused in one pass, no autograd.
//!
//! Layers: `Dense` (y = W x + b) with SELU between them and none after the last, which outputs
//! one energy per row. For a fixed grasp set, the grasp part of the first layer does not change
//! between queries: [`GraspCache`] holds W_g g_j + b for every candidate, so a query pays only
//! for the pose part (one small product per pose) and the later layers.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SELU's scale and negative saturation (Klambauer et al. 2017).
pub const SELU_LAMBDA: f32 = 1.050_700_9;
pub const SELU_ALPHA: f32 = 1.673_263_2;

#[inline]
pub fn selu(x: f32) -> f32 {
    if x > 0.0 {
        SELU_LAMBDA * x
    } else {
        SELU_LAMBDA * SELU_ALPHA * (x.exp() - 1.0)
    }
}

/// One fully connected layer: `outputs x inputs` weights (row-major) and `outputs` biases.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

/// A multilayer perceptron with SELU between layers.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    pub layers: Vec<Dense>,
}

/// `out (rows x n) = x (rows x k) * W^T` for W of shape n x k, row-major throughout.
fn matmul_t(x: &[f32], rows: usize, k: usize, w: &[f32], n: usize, out: &mut [f32]) {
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
    fn layer(&self, i: usize, x: &[f32], rows: usize, activate: bool) -> Vec<f32> {
        let l = &self.layers[i];
        let mut out = vec![0.0; rows * l.outputs];
        matmul_t(x, rows, l.inputs, &l.weight, l.outputs, &mut out);
        for r in out.chunks_exact_mut(l.outputs) {
            for (v, b) in r.iter_mut().zip(&l.bias) {
                let y = *v + b;
                *v = if activate { selu(y) } else { y };
            }
        }
        out
    }

    /// The grasp half of the first layer for every candidate: `grasps` holds `n` rows of the
    /// grasp-and-width encoding, which sits at columns `split..` of the input.
    pub fn precompute_grasps(&self, split: usize, grasps: &[f32], n: usize) -> GraspCache {
        let l = &self.layers[0];
        let gk = l.inputs - split;
        assert_eq!(grasps.len(), n * gk, "grasp rows are {gk} wide");
        // the grasp columns of W, as their own row-major block
        let wg: Vec<f32> = (0..l.outputs)
            .flat_map(|o| {
                l.weight[o * l.inputs + split..(o + 1) * l.inputs]
                    .iter()
                    .copied()
            })
            .collect();
        let mut partial = vec![0.0; n * l.outputs];
        matmul_t(grasps, n, gk, &wg, l.outputs, &mut partial);
        for r in partial.chunks_exact_mut(l.outputs) {
            for (v, b) in r.iter_mut().zip(&l.bias) {
                *v += b;
            }
        }
        let wp: Vec<f32> = (0..l.outputs)
            .flat_map(|o| l.weight[o * l.inputs..o * l.inputs + split].iter().copied())
            .collect();
        GraspCache {
            split,
            n,
            partial,
            pose_weight: wp,
        }
    }

    /// Energies of every cached grasp at each pose (`poses` holds `m` rows of the pose encoding):
    /// `m x n` values, pose by pose, from one pass of `m n` rows through the later layers.
    pub fn energies(&self, cache: &GraspCache, poses: &[f32], m: usize) -> Vec<f32> {
        let l = &self.layers[0];
        let h = l.outputs;
        assert_eq!(poses.len(), m * cache.split);
        let mut pose_part = vec![0.0; m * h];
        matmul_t(poses, m, cache.split, &cache.pose_weight, h, &mut pose_part);
        let rows = m * cache.n;
        let mut hidden = vec![0.0; rows * h];
        for (p, block) in pose_part
            .chunks_exact(h)
            .zip(hidden.chunks_exact_mut(cache.n * h))
        {
            for (row, g) in block.chunks_exact_mut(h).zip(cache.partial.chunks_exact(h)) {
                for ((v, a), b) in row.iter_mut().zip(p).zip(g) {
                    *v = a + b;
                }
            }
        }
        let last = self.layers.len() == 1;
        if !last {
            hidden.iter_mut().for_each(|v| *v = selu(*v));
        }
        let mut cur = hidden;
        for i in 1..self.layers.len() {
            cur = self.layer(i, &cur, rows, i + 1 < self.layers.len());
        }
        cur
    }
}

/// The first layer's grasp half for a fixed candidate set, and its pose half's weights.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspCache {
    split: usize,
    n: usize,
    /// n x h: W_g g_j + b.
    partial: Vec<f32>,
    /// h x split: the pose columns of W.
    pose_weight: Vec<f32>,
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

    #[test]
    fn cached_grasps_give_the_plain_forward() {
        let (pose_len, grasp_len) = (12, 10);
        let mut m = Mlp::random(&[pose_len + grasp_len, 24, 16, 1], 4);
        m.layers[0].bias.iter_mut().for_each(|b| *b = 0.1);
        let (np, ng) = (3, 5);
        let poses: Vec<f32> = (0..np * pose_len)
            .map(|i| (i as f32 * 0.37).sin())
            .collect();
        let grasps: Vec<f32> = (0..ng * grasp_len)
            .map(|i| (i as f32 * 0.91).cos())
            .collect();
        let cache = m.precompute_grasps(pose_len, &grasps, ng);
        let e = m.energies(&cache, &poses, np);
        for p in 0..np {
            for g in 0..ng {
                let mut row = poses[p * pose_len..(p + 1) * pose_len].to_vec();
                row.extend_from_slice(&grasps[g * grasp_len..(g + 1) * grasp_len]);
                assert!((e[p * ng + g] - naive(&m, &row)).abs() < 1e-4);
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

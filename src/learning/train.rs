//! Training the energy network with dfdx: dfdx records the forward pass on its tape and
//! differentiates the paper's loss; the layer widths are runtime values (from the scenario), so
//! parameters are plain runtime-shaped tensors and AdamW is applied to them here.

use dfdx::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::mlp::{Dense, Mlp, SELU_ALPHA, SELU_LAMBDA};

/// Training settings (the authors': AdamW 1e-3, weight decay 1e-4, batches of 1024, dropout 0.1,
/// t = 0.5, alpha = 0.2, up to 100 epochs, the learning rate halved on a plateau, early stopping).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainOptions {
    /// Hidden layer widths. The default, 128, 64, 64, is the smallest network we found that
    /// meets Table II's F1 targets at the paper's size (F >= 98, J >= 96; 64 x 3 misses both), at
    /// two fifths of 128 x 3's arithmetic, which J's speed target against method A needs (see
    /// EXPERIMENTS.md and BENCHMARKS.md).
    pub hidden: Vec<usize>,
    /// AdamW's initial learning rate.
    pub learning_rate: f64,
    /// AdamW's decoupled weight decay.
    pub weight_decay: f64,
    /// Rows per batch.
    pub batch: usize,
    /// The most epochs; training stops earlier when the score stalls for `patience` epochs.
    pub epochs: usize,
    /// The loss temperature t (see `loss`).
    pub temperature: f64,
    /// Weight of L_reg in the loss.
    pub alpha: f64,
    /// Dropout after each hidden layer while training (none at inference).
    pub dropout: f64,
    /// The fewest batches an epoch trains: a training set smaller than this many batches is
    /// passed over again (reshuffled) within the epoch. Plateau and patience count epochs, so
    /// without it a small set (Table II's 5 %: 10 batches) stops after a few hundred steps,
    /// its learning rate halved on the noise of its first scores. 1 (the default): every pass
    /// is an epoch, as in the authors' code.
    pub min_batches: usize,
    /// Epochs without a better score before the learning rate is halved.
    pub plateau: usize,
    /// Epochs without a better score before training stops.
    pub patience: usize,
    /// Encode the grasp's TCP pose in the world too (see `encoding`); off gives the paper's
    /// encoding.
    pub world_grasp: bool,
    /// Encode the placement index as a one-hot (the paper's encoding). Off for models that span
    /// objects: one object's placement k means nothing for another, and T's rotation already
    /// says which face is down.
    pub placement_onehot: bool,
    /// Encode the grasp in the object frame (the paper's encoding). With `world_grasp` it is
    /// redundant: T and T·g give g. Off, the model sees a grasp only through where it puts the
    /// gripper in the world, which is what IK and collision depend on; that carries over to
    /// grasps it was not trained on (Table III).
    pub object_grasp: bool,
    /// With `world_grasp`, encode the TCP's approach axis in the world as well (see
    /// `encoding`).
    pub world_approach: bool,
    /// Encode the object's pose and placement (the paper's encoding). Off (with `world_grasp`),
    /// a row says nothing about which face of which object is down: the grasp is seen through
    /// where it puts the gripper and, with `geometry`, through the object's shape around it.
    pub object_pose: bool,
    /// Encode the object's shape around each grasp as a depth image in the TCP frame (see
    /// `geometry`); `None` (the default): no shape inputs.
    pub geometry: Option<super::geometry::GeometryPatch>,
    /// Train on this many grasps per training pose (per pair for D), drawn afresh at each
    /// from the dataset's candidates, which then stand for a pool: a few grasps at many poses,
    /// each pose its own, instead of the same candidate set at every pose. The test and
    /// validation splits keep every candidate. `None` (the default): every candidate at every
    /// training pose, the paper's data.
    pub grasps_per_pose: Option<usize>,
    /// Seeds the weights, the shuffles, dropout and the fresh grasps.
    pub seed: u64,
}

impl Default for TrainOptions {
    fn default() -> Self {
        Self {
            hidden: vec![128, 64, 64],
            learning_rate: 1e-3,
            weight_decay: 1e-4,
            batch: 1024,
            epochs: 100,
            temperature: 0.5,
            alpha: 0.2,
            dropout: 0.1,
            min_batches: 1,
            plateau: 3,
            patience: 8,
            world_grasp: true,
            placement_onehot: true,
            object_grasp: true,
            world_approach: true,
            object_pose: true,
            geometry: None,
            grasps_per_pose: None,
            seed: 0,
        }
    }
}

type Param2 = Tensor<(usize, usize), f32, Cpu>;
type Param1 = Tensor<(usize,), f32, Cpu>;

struct Adam {
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
    step: i32,
}

/// The network as dfdx tensors.
struct Net {
    w: Vec<Param2>,
    b: Vec<Param1>,
}

impl Net {
    fn from_mlp(dev: &Cpu, mlp: &Mlp) -> Self {
        Self {
            w: mlp
                .layers
                .iter()
                .map(|l| dev.tensor_from_vec(l.weight.clone(), (l.outputs, l.inputs)))
                .collect(),
            b: mlp
                .layers
                .iter()
                .map(|l| dev.tensor_from_vec(l.bias.clone(), (l.outputs,)))
                .collect(),
        }
    }

    fn to_mlp(&self) -> Mlp {
        Mlp {
            layers: self
                .w
                .iter()
                .zip(&self.b)
                .map(|(w, b)| {
                    let (o, i) = *w.shape();
                    Dense {
                        inputs: i,
                        outputs: o,
                        weight: w.as_vec(),
                        bias: b.as_vec(),
                    }
                })
                .collect(),
        }
    }
}

fn selu_t<T: Tape<f32, Cpu> + Merge<NoneTape>>(
    x: Tensor<(usize, usize), f32, Cpu, T>,
) -> Tensor<(usize, usize), f32, Cpu, T> {
    // SELU = lambda relu(x) + lambda alpha (exp(-relu(-x)) - 1)
    let neg = x.with_empty_tape().negate().relu().negate().exp() - 1.0;
    x.relu() * SELU_LAMBDA + neg * (SELU_LAMBDA * SELU_ALPHA)
}

/// One loss evaluation with gradients: returns (loss, gradient of every weight, of every bias).
fn step_grads(
    net: &Net,
    x: &[f32],
    rows: usize,
    labels: &[bool],
    o: &TrainOptions,
    dev: &Cpu,
) -> (f32, Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let d = net.w[0].shape().1;
    let input: Tensor<(usize, usize), f32, Cpu> = dev.tensor_from_vec(x.to_vec(), (rows, d));
    let mut h = input.leaky_trace();
    let last = net.w.len() - 1;
    for (k, (w, b)) in net.w.iter().zip(&net.b).enumerate() {
        let out = w.shape().0;
        let y = h.matmul(w.clone().permute::<(usize, usize), Axes2<1, 0>>())
            + b.clone().broadcast_like::<_, Axis<0>>(&(rows, out));
        h = if k == last {
            y
        } else if o.dropout > 0.0 {
            selu_t(y).dropout(o.dropout)
        } else {
            selu_t(y)
        };
    }
    let e = h.reshape_like(&(rows,)) / o.temperature as f32;
    let pos: Vec<f32> = labels.iter().map(|&l| l as u8 as f32).collect();
    let np = pos.iter().sum::<f32>().max(1.0);
    let nn = (rows as f32 - np).max(1.0);
    let mp: Tensor<(usize,), f32, Cpu> =
        dev.tensor_from_vec(pos.iter().map(|p| p / np).collect(), (rows,));
    let mn: Tensor<(usize,), f32, Cpu> =
        dev.tensor_from_vec(pos.iter().map(|p| (1.0 - p) / nn).collect(), (rows,));
    let sq = e.with_empty_tape().square();
    let mean_pos = (e.with_empty_tape() * mp.clone()).sum::<(), _>();
    let mean_neg = (e.with_empty_tape() * mn.clone()).sum::<(), _>();
    let log_z = e.negate().logsumexp::<(), _>();
    let reg = (sq.with_empty_tape() * mp).sum::<(), _>() + (sq * mn).sum::<(), _>();
    let loss = mean_pos.with_empty_tape() + log_z + (mean_pos - mean_neg) + reg * o.alpha as f32;
    let value = loss.array();
    let grads = loss.backward();
    (
        value,
        net.w.iter().map(|w| grads.get(w).as_vec()).collect(),
        net.b.iter().map(|b| grads.get(b).as_vec()).collect(),
    )
}

/// One epoch's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Epoch {
    /// Mean training loss over the epoch's batches.
    pub loss: f32,
    /// The score the caller gave the network after the epoch.
    pub score: f64,
    /// The learning rate the epoch ran at.
    pub learning_rate: f64,
    /// Batches trained (a pass over the set, or more to reach `min_batches`).
    pub batches: usize,
    /// Rows in those batches.
    pub rows: usize,
}

/// Trains a network on `rows` input rows of width `d` with feasibility `labels`: the mean loss of
/// each epoch. Deterministic for `opts.seed` on one thread.
pub fn train(x: &[f32], d: usize, labels: &[bool], opts: &TrainOptions) -> (Mlp, Vec<f32>) {
    let (m, h) = train_with(x, d, labels, opts, |_| 0.0);
    (m, h.into_iter().map(|e| e.loss).collect())
}

/// As [`train`], scoring the network after every epoch with `score` (higher is better, e.g. F1
/// on a test split): returns the best-scoring network (the last one on ties) with each epoch's
/// figures. The learning rate is halved after `opts.plateau` epochs without a better score, and
/// training stops after `opts.patience`.
pub fn train_with(
    x: &[f32],
    d: usize,
    labels: &[bool],
    opts: &TrainOptions,
    mut score: impl FnMut(&Mlp) -> f64,
) -> (Mlp, Vec<Epoch>) {
    let rows = labels.len();
    assert_eq!(x.len(), rows * d);
    let dev = Cpu::seed_from_u64(opts.seed);
    let mut sizes = vec![d];
    sizes.extend(&opts.hidden);
    sizes.push(1);
    let mut mlp = Mlp::random(&sizes, opts.seed);
    let mut net = Net::from_mlp(&dev, &mlp);
    mlp = net.to_mlp();
    let n_params: Vec<usize> = net
        .w
        .iter()
        .map(|w| w.shape().0 * w.shape().1)
        .chain(net.b.iter().map(|b| b.shape().0))
        .collect();
    let mut adam = Adam {
        m: n_params.iter().map(|&n| vec![0.0; n]).collect(),
        v: n_params.iter().map(|&n| vec![0.0; n]).collect(),
        step: 0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed ^ 0x5eed);
    let mut order: Vec<usize> = (0..rows).collect();
    let mut history: Vec<Epoch> = Vec::new();
    let mut lr = opts.learning_rate;
    let (mut best, mut since_best, mut since_cut) = (f64::NEG_INFINITY, 0, 0);
    for _ in 0..opts.epochs {
        let (mut total, mut batches, mut trained) = (0.0, 0, 0);
        loop {
            order.shuffle(&mut rng);
            let before = batches;
            for chunk in order.chunks(opts.batch.max(2)) {
                let has = |v: bool| chunk.iter().any(|&i| labels[i] == v);
                if !(has(true) && has(false)) {
                    continue;
                }
                let bx: Vec<f32> = chunk
                    .iter()
                    .flat_map(|&i| x[i * d..(i + 1) * d].iter().copied())
                    .collect();
                let bl: Vec<bool> = chunk.iter().map(|&i| labels[i]).collect();
                let (loss, gw, gb) = step_grads(&net, &bx, chunk.len(), &bl, opts, &dev);
                total += loss;
                batches += 1;
                trained += chunk.len();
                adam.update(
                    &mut net,
                    gw.into_iter().chain(gb),
                    lr as f32,
                    opts.weight_decay as f32,
                );
            }
            // a pass with no batch holding both classes would never reach the minimum
            if batches >= opts.min_batches || batches == before {
                break;
            }
        }
        let snapshot = net.to_mlp();
        let sc = score(&snapshot);
        history.push(Epoch {
            loss: if batches > 0 {
                total / batches as f32
            } else {
                f32::NAN
            },
            score: sc,
            learning_rate: lr,
            batches,
            rows: trained,
        });
        if sc >= best {
            if sc > best {
                since_best = 0;
                since_cut = 0;
            }
            best = sc;
            mlp = snapshot;
        } else {
            since_best += 1;
            since_cut += 1;
        }
        if since_best >= opts.patience.max(1) {
            break;
        }
        if since_cut >= opts.plateau.max(1) {
            lr *= 0.5;
            since_cut = 0;
        }
    }
    (mlp, history)
}

impl Adam {
    /// One AdamW step on every parameter (weights first, then biases, as `grads` come).
    fn update(
        &mut self,
        net: &mut Net,
        grads: impl Iterator<Item = Vec<f32>>,
        lr: f32,
        weight_decay: f32,
    ) {
        self.step += 1;
        let (b1, b2, eps) = (0.9f32, 0.999f32, 1e-8f32);
        let (c1, c2) = (1.0 - b1.powi(self.step), 1.0 - b2.powi(self.step));
        let nw = net.w.len();
        for (k, g) in grads.enumerate() {
            let mut p = if k < nw {
                net.w[k].as_vec()
            } else {
                net.b[k - nw].as_vec()
            };
            for i in 0..p.len() {
                let (m, v) = (&mut self.m[k][i], &mut self.v[k][i]);
                *m = b1 * *m + (1.0 - b1) * g[i];
                *v = b2 * *v + (1.0 - b2) * g[i] * g[i];
                // decoupled weight decay (AdamW)
                p[i] -= lr * ((*m / c1) / ((*v / c2).sqrt() + eps) + weight_decay * p[i]);
            }
            if k < nw {
                net.w[k].copy_from(&p);
            } else {
                net.b[k - nw].copy_from(&p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::thresholds::best_f1;

    #[test]
    fn dfdx_loss_equals_the_reference_and_its_gradient_the_finite_difference() {
        let dev = Cpu::seed_from_u64(0);
        let mut mlp = Mlp::random(&[3, 5, 1], 2);
        mlp.layers[0].bias = vec![0.1, -0.2, 0.05, 0.0, 0.3];
        let x: Vec<f32> = (0..24)
            .map(|i| ((i * 37 % 11) as f32 - 5.0) / 5.0)
            .collect();
        let labels = [true, false, true, true, false, false, true, false];
        let o = TrainOptions {
            dropout: 0.0,
            ..Default::default()
        };
        let net = Net::from_mlp(&dev, &mlp);
        let (value, gw, _) = step_grads(&net, &x, 8, &labels, &o, &dev);
        let e: Vec<f64> = mlp.forward(&x, 8).iter().map(|&v| v as f64).collect();
        let reference =
            crate::learning::loss::ebm_loss(&e, &labels, o.temperature, o.alpha).unwrap();
        assert!(
            (value as f64 - reference.total).abs() < 1e-4,
            "{value} vs {}",
            reference.total
        );
        // d loss / d w[0][(1, 2)] by central differences on the f64 reference
        let h = 1e-3f32;
        let at = |delta: f32| {
            let mut m = mlp.clone();
            m.layers[0].weight[3 + 2] += delta;
            let e: Vec<f64> = m.forward(&x, 8).iter().map(|&v| v as f64).collect();
            crate::learning::loss::ebm_loss(&e, &labels, o.temperature, o.alpha)
                .unwrap()
                .total
        };
        let fd = (at(h) - at(-h)) / (2.0 * h as f64);
        assert!(
            (gw[0][5] as f64 - fd).abs() < 1e-2 * fd.abs().max(1.0),
            "{} vs {fd}",
            gw[0][5]
        );
    }

    #[test]
    fn learns_a_separable_rule_far_better_than_chance() {
        // feasible when the point lies inside a disc: not linearly separable
        let n = 3000;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        use rand::Rng;
        let x: Vec<f32> = (0..2 * n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        let labels: Vec<bool> = (0..n)
            .map(|i| x[2 * i].powi(2) + x[2 * i + 1].powi(2) < 0.4)
            .collect();
        let opts = TrainOptions {
            hidden: vec![32, 32],
            batch: 256,
            epochs: 30,
            learning_rate: 3e-3,
            ..Default::default()
        };
        let (mlp, hist) = train(&x, 2, &labels, &opts);
        assert!(
            hist.last().unwrap() < hist.first().unwrap(),
            "the loss falls: {hist:?}"
        );
        let e = mlp.forward(&x, n);
        let (_, s) = best_f1(&e, &labels);
        // chance (predicting all positive) gives F1 = 2p/(1+p) with p ~ 0.31: about 0.48
        assert!(s.f1 > 0.9, "F1 {}", s.f1);
    }

    #[test]
    fn a_small_set_is_passed_over_again_to_reach_the_fewest_batches() {
        let n = 600;
        let x: Vec<f32> = (0..n).map(|i| (i as f32 / n as f32) * 2.0 - 1.0).collect();
        let labels: Vec<bool> = x.iter().map(|&v| v > 0.2).collect();
        let opts = TrainOptions {
            hidden: vec![8],
            batch: 100,
            epochs: 2,
            ..Default::default()
        };
        let (_, once) = train_with(&x, 1, &labels, &opts, |_| 0.0);
        assert!(once.iter().all(|e| e.batches == 6), "{once:?}");
        let more = TrainOptions {
            min_batches: 15,
            ..opts
        };
        let (_, thrice) = train_with(&x, 1, &labels, &more, |_| 0.0);
        // whole passes: three of six batches reach fifteen
        assert!(thrice.iter().all(|e| e.batches == 18), "{thrice:?}");
    }
}

//! Fitting the energy models on a dataset: the best epoch by test F1 kept, thresholds picked by
//! best F1 on the validation split.
//!
//! - The feasibility model (F, L and J use it) trains on `train` (first `fraction` of the poses),
//!   scores epochs on `test`, and picks h_f on the `validation` poses and h_s on the joint
//!   energies of pairs of them (the paper's synthesised shared-grasp validation set, with every
//!   pair of poses rather than consecutive ones: see [`super::pairs`]).
//! - The pair model (D) trains on the shared labels of `d_train`'s pairs, scores epochs on
//!   `d_test`, and picks h_s' on `d_validation`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::encoding::{Candidates, Encoding, RowGrasps, encode_pairs, encode_set};
use super::model::{EnergyModel, EpochFigures, MODEL_FORMAT, ModelMeta, Thresholds};
use super::pairs::{THRESHOLD_ROWS, joint_of_pairs};
use super::thresholds::best_f1;
use super::train::{TrainOptions, train_with};
use crate::dataset::{Dataset, DatasetError, PoseSet};
use crate::grasps::GraspSet;
use crate::math::iso_from_array;

/// Why a model could not be fitted.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The dataset could not be read, or labels another grasp set.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A split the model needs has no poses.
    #[error("{}: the {split} split is empty: give it a size in the scenario's `dataset`", dir.display())]
    EmptySplit {
        /// The dataset folder.
        dir: PathBuf,
        /// The split's name.
        split: String,
    },
    /// The share of the training split to train on is outside (0, 1].
    #[error("the training fraction must be in (0, 1], got {0}")]
    Fraction(f64),
    /// The encoding reads the object's shape, and the dataset was loaded without it.
    #[error("{}: the encoding reads the object's shape around each grasp, and none was given", .0.display())]
    NoObject(PathBuf),
    /// Fresh grasps per pose asked for beyond the dataset's candidates.
    #[error(
        "{}: learning.grasps_per_pose is {per_pose}, but the dataset labels only {grasps} \
         candidates",
        dir.display()
    )]
    GraspsPerPose {
        /// The dataset.
        dir: PathBuf,
        /// The scenario's `grasps_per_pose`.
        per_pose: usize,
        /// The dataset's candidates.
        grasps: usize,
    },
    /// Datasets fitted together that a model cannot read alike.
    #[error(
        "{}: this dataset's encoding ({found:?}) differs from {}'s ({expected:?}): use the same \
         gripper, and placement_onehot: false across objects",
        dir.display(),
        first.display()
    )]
    Encoding {
        /// The dataset that differs.
        dir: PathBuf,
        /// Its encoding.
        found: Box<Encoding>,
        /// The first dataset.
        first: PathBuf,
        /// The first dataset's encoding.
        expected: Box<Encoding>,
    },
}

/// Which model to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// E(T, g, w) on per-pose feasibility: F, L and J.
    Feasibility,
    /// E(T_init, T_goal, g, w) on shared labels: D.
    Pair,
}

impl std::str::FromStr for ModelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "feasibility" | "f" | "j" => Ok(Self::Feasibility),
            "pair" | "d" => Ok(Self::Pair),
            _ => Err(format!("expected feasibility or pair, got '{s}'")),
        }
    }
}

/// A loaded dataset with the grasp set it labels.
pub struct Planned {
    /// The grasp candidates the masks' columns stand for.
    pub grasps: GraspSet,
    /// The labelled pose sets.
    pub data: Dataset,
    /// The gripper's widest opening (the encoding's width scale).
    pub jaw_max: f64,
    /// The folder it was read from, for messages.
    pub dir: PathBuf,
    /// The object in its own frame, as it collides: what geometry patches are read from.
    pub object: Option<crate::collision::shapes::PlacedShape>,
}

impl Planned {
    /// Loads the dataset in `dir`, refusing one labelled over another grasp set than `grasps`.
    pub fn load(dir: &Path, grasps: GraspSet, jaw_max: f64) -> Result<Self, FitError> {
        let data = Dataset::load(dir, Some(&grasps.hash_hex()))?;
        Ok(Self {
            grasps,
            data,
            jaw_max,
            dir: dir.to_path_buf(),
            object: None,
        })
    }

    /// The same dataset with the object's shape (its own frame), for encodings that read it.
    pub fn with_object(self, object: crate::collision::shapes::PlacedShape) -> Self {
        Self {
            object: Some(object),
            ..self
        }
    }

    /// Every candidate's geometry patch under `enc` (nothing when it has none).
    pub fn geometry(&self, enc: &Encoding) -> Result<Vec<f32>, FitError> {
        enc.patches(self.object.as_ref(), &self.grasps)
            .ok_or_else(|| FitError::NoObject(self.dir.clone()))
    }

    /// A split, refused when empty.
    pub fn set(&self, name: &str) -> Result<&PoseSet, FitError> {
        self.data
            .sets
            .get(name)
            .filter(|s| !s.is_empty())
            .ok_or_else(|| FitError::EmptySplit {
                dir: self.dir.clone(),
                split: name.into(),
            })
    }

    /// The encoding of a model of `kind` on this dataset.
    pub fn encoding(&self, kind: ModelKind, opts: &TrainOptions) -> Encoding {
        let placements = if opts.placement_onehot {
            self.data.header.placements
        } else {
            0
        };
        Encoding {
            pair: kind == ModelKind::Pair,
            world_grasp: opts.world_grasp,
            object_grasp: opts.object_grasp,
            world_approach: opts.world_grasp && opts.world_approach,
            object_pose: opts.object_pose,
            geometry: opts.geometry,
            ..Encoding::pose(placements, self.jaw_max)
        }
    }
}

/// Pose `i` of a set with its placement.
pub fn pose_of(set: &PoseSet, i: usize) -> (crate::math::Iso, usize) {
    (
        iso_from_array(&set.poses[7 * i..7 * i + 7]).expect("dataset poses are checked on reading"),
        set.placement[i] as usize,
    )
}

/// Shared labels of a paired set's pair `k`, grasp by grasp.
pub fn shared_labels(set: &PoseSet, k: usize, n: usize) -> impl Iterator<Item = bool> + '_ {
    let (a, b) = (set.mask(2 * k, n), set.mask(2 * k + 1, n));
    a.iter().zip(b).map(|(x, y)| *x == 1 && *y == 1)
}

/// Fits the model of `kind` on `planned`, training on the first `fraction` of the training
/// split; `progress` draws a bar on a terminal.
pub fn fit(
    planned: &Planned,
    kind: ModelKind,
    fraction: f64,
    opts: &TrainOptions,
    progress: bool,
) -> Result<EnergyModel, FitError> {
    fit_sources(&[planned], kind, fraction, opts, progress)
}

/// The train, test and validation splits a model of `kind` uses.
fn splits(planned: &Planned, kind: ModelKind) -> Result<[&PoseSet; 3], FitError> {
    let names = match kind {
        ModelKind::Feasibility => ["train", "test", "validation"],
        ModelKind::Pair => ["d_train", "d_test", "d_validation"],
    };
    Ok([
        planned.set(names[0])?,
        planned.set(names[1])?,
        planned.set(names[2])?,
    ])
}

/// Fits one model on the union of several datasets (the paper's Table IV trains on
/// combinations of objects): the first `fraction` of each training split, epochs scored on the
/// union of the test splits, thresholds picked on the union of the validation splits. The
/// datasets must agree on the encoding: the same gripper, and with the placement one-hot the
/// same placement count. Panics when `sources` is empty.
pub fn fit_sources(
    sources: &[&Planned],
    kind: ModelKind,
    fraction: f64,
    opts: &TrainOptions,
    progress: bool,
) -> Result<EnergyModel, FitError> {
    let first = sources
        .first()
        .expect("fit_sources needs at least one dataset");
    if !(fraction > 0.0 && fraction <= 1.0) {
        return Err(FitError::Fraction(fraction));
    }
    let enc = first.encoding(kind, opts);
    for s in &sources[1..] {
        if s.encoding(kind, opts) != enc {
            return Err(FitError::Encoding {
                dir: s.dir.clone(),
                found: Box::new(s.encoding(kind, opts)),
                first: first.dir.clone(),
                expected: Box::new(enc),
            });
        }
    }
    let units = |set: &PoseSet| match kind {
        ModelKind::Feasibility => set.len(),
        ModelKind::Pair => set.len() / 2,
    };
    let encode = |set: &PoseSet, c: Candidates, units: usize, pick: RowGrasps| match kind {
        ModelKind::Feasibility => encode_set(set, &enc, c.grasps, c.geometry, 0..units, pick),
        ModelKind::Pair => encode_pairs(set, &enc, c.grasps, c.geometry, 0..units, pick),
    };
    // train, test and validation rows and labels
    let (mut xt, mut xs, mut xv) = (Vec::<f32>::new(), Vec::new(), Vec::new());
    let (mut yt, mut ys, mut yv) = (Vec::<bool>::new(), Vec::new(), Vec::new());
    // each source's validation rows: (first row, poses, grasps), for the pairs that pick h_s
    let mut val_blocks = Vec::new();
    for (k, s) in sources.iter().enumerate() {
        let [train, test, val] = splits(s, kind)?;
        let grasps = &s.grasps;
        let geometry = s.geometry(&enc)?;
        let cands = Candidates {
            grasps,
            geometry: &geometry,
        };
        if let Some(per_pose) = opts.grasps_per_pose.filter(|&p| p > grasps.len()) {
            return Err(FitError::GraspsPerPose {
                dir: s.dir.clone(),
                per_pose,
                grasps: grasps.len(),
            });
        }
        let fresh = opts
            .grasps_per_pose
            .map_or(RowGrasps::All, |per_pose| RowGrasps::Fresh {
                per_pose,
                seed: crate::hash::stage_seed(opts.seed, &format!("fresh grasps/{k}")),
            });
        val_blocks.push((yv.len(), units(val), grasps.len()));
        let m = ((units(train) as f64 * fraction).ceil() as usize).clamp(1, units(train));
        for ((x, y), (set, n, pick)) in [(&mut xt, &mut yt), (&mut xs, &mut ys), (&mut xv, &mut yv)]
            .into_iter()
            .zip([
                (train, m, fresh),
                (test, units(test), RowGrasps::All),
                (val, units(val), RowGrasps::All),
            ])
        {
            let (a, b) = encode(set, cands, n, pick);
            x.extend(a);
            y.extend(b);
        }
    }
    let bar = crate::progress::bar(
        opts.epochs as u64,
        &format!("training {kind:?} {{bar:30}} epoch {{pos}}/{{len}}, {{msg}}"),
        progress,
    );
    let t0 = Instant::now();
    let (mlp, history) = train_with(&xt, enc.row_len(), &yt, opts, |net| {
        let f1 = best_f1(&net.forward(&xs, ys.len()), &ys).1.f1;
        bar.inc(1);
        bar.set_message(format!("test F1 {f1:.3}"));
        f1
    });
    bar.finish_and_clear();
    let seconds = t0.elapsed().as_secs_f64();

    let ev = mlp.forward(&xv, yv.len());
    let (h_v, _) = best_f1(&ev, &yv);
    let thresholds = match kind {
        ModelKind::Pair => Thresholds {
            h_f: h_v as f64,
            h_s: h_v as f64,
        },
        ModelKind::Feasibility => {
            let (joint, shared) = joint_of_pairs(&ev, &yv, &val_blocks, THRESHOLD_ROWS);
            Thresholds {
                h_f: h_v as f64,
                h_s: best_f1(&joint, &shared).0 as f64,
            }
        }
    };
    let mut sizes = vec![enc.row_len()];
    sizes.extend(&opts.hidden);
    sizes.push(1);
    let samples_seen: usize = history.iter().map(|e| e.rows).sum();
    // a model over several grasp sets binds to none of them: its hash names them all, so
    // loading it against any one set is refused
    let hashes: Vec<String> = sources.iter().map(|s| s.grasps.hash_hex()).collect();
    Ok(EnergyModel {
        meta: ModelMeta {
            format: MODEL_FORMAT.into(),
            encoding: enc,
            sizes,
            grasp_hash: hashes.join("+"),
            grasps: sources.iter().map(|s| s.grasps.len()).sum(),
            thresholds,
            epochs: history
                .iter()
                .map(|e| EpochFigures {
                    loss: e.loss as f64,
                    test_f1: e.score,
                    learning_rate: e.learning_rate,
                    batches: e.batches,
                })
                .collect(),
            samples: yt.len(),
            samples_per_second: samples_seen as f64 / seconds.max(1e-9),
        },
        mlp,
    })
}

//! `sharedgrasp train`: the feasibility model (F, L and J use it) fitted on a dataset, the best
//! epoch by test F1 kept, thresholds h_f and h_s picked by best F1 on the validation split.

use std::path::Path;
use std::time::Instant;

use super::encoding::{Encoding, encode_set};
use super::model::{EnergyModel, EpochFigures, MODEL_FORMAT, ModelMeta, Thresholds};
use super::predict::EnergyScorer;
use super::thresholds::best_f1;
use super::train::train_with;
use crate::dataset::Dataset;
use crate::math::iso_from_array;
use crate::scenario::{LoadedScenario, ScenarioError};

/// Fits the feasibility model of `loaded`'s grasp set on the dataset in `data`, training on the
/// first `fraction` of the training poses.
pub fn fit_feasibility(
    loaded: &LoadedScenario,
    data: &Path,
    fraction: f64,
) -> Result<EnergyModel, ScenarioError> {
    if !(fraction > 0.0 && fraction <= 1.0) {
        return Err(
            loaded.invalid_field("--fraction", format!("must be in (0, 1], got {fraction}"))
        );
    }
    let gripper = loaded.gripper()?;
    let object = loaded.object_model()?;
    let (grasps, _) = loaded.grasp_set(object.as_ref(), &gripper)?;
    let ds = Dataset::load(data, Some(&grasps.hash_hex()))
        .map_err(|e| loaded.invalid_field("dataset", e.to_string()))?;
    let enc = Encoding {
        placements: ds.header.placements,
        jaw_max: gripper.params.jaw_max,
    };
    let set = |name: &str| {
        ds.sets
            .get(name)
            .filter(|s| !s.is_empty())
            .ok_or_else(|| loaded.invalid_field("dataset", format!("the {name} split is empty")))
    };
    let (train, test, val) = (set("train")?, set("test")?, set("validation")?);
    let m = ((train.len() as f64 * fraction).ceil() as usize).clamp(1, train.len());
    let (xt, yt) = encode_set(train, &enc, &grasps, 0..m);
    let (xs, ys) = encode_set(test, &enc, &grasps, 0..test.len());
    let opts = loaded.scenario.learning.clone();
    let t0 = Instant::now();
    let (mlp, history) = train_with(&xt, enc.row_len(), &yt, &opts, |net| {
        best_f1(&net.forward(&xs, ys.len()), &ys).1.f1
    });
    let seconds = t0.elapsed().as_secs_f64();

    // h_f on the validation poses; h_s on their consecutive pairs' joint energies
    let (xv, yv) = encode_set(val, &enc, &grasps, 0..val.len());
    let (h_f, _) = best_f1(&mlp.forward(&xv, yv.len()), &yv);
    let scorer = EnergyScorer::new(mlp.clone(), enc.clone(), &grasps)
        .map_err(|e| loaded.invalid_field("learning", e.to_string()))?;
    let n = grasps.len();
    let (mut joint, mut shared) = (Vec::new(), Vec::new());
    for k in 0..val.len() / 2 {
        let pose = |i: usize| {
            (
                iso_from_array(&val.poses[7 * i..7 * i + 7]).expect("checked poses"),
                val.placement[i] as usize,
            )
        };
        joint.extend(scorer.joint(pose(2 * k), pose(2 * k + 1)));
        let (a, b) = (val.mask(2 * k, n), val.mask(2 * k + 1, n));
        shared.extend(a.iter().zip(b).map(|(x, y)| *x == 1 && *y == 1));
    }
    let (h_s, _) = best_f1(&joint, &shared);
    let mut sizes = vec![enc.row_len()];
    sizes.extend(&opts.hidden);
    sizes.push(1);
    Ok(EnergyModel {
        meta: ModelMeta {
            format: MODEL_FORMAT.into(),
            encoding: enc,
            sizes,
            grasp_hash: grasps.hash_hex(),
            grasps: n,
            thresholds: Thresholds {
                h_f: h_f as f64,
                h_s: h_s as f64,
            },
            epochs: history
                .iter()
                .map(|&(loss, test_f1)| EpochFigures {
                    loss: loss as f64,
                    test_f1,
                })
                .collect(),
            samples: yt.len(),
            samples_per_second: yt.len() as f64 * opts.epochs as f64 / seconds.max(1e-9),
        },
        mlp,
    })
}

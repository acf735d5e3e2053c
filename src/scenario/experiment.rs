//! The `experiment` section: what the paper's experiments run over a scenario.

use std::path::PathBuf;

use super::ObjectSpec;

/// What the experiments of a scenario run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentOptions {
    /// Table II: shares of the training split each model is trained on.
    pub fractions: Vec<f64>,
    /// The width trade-off: hidden-layer widths tried (three layers each).
    pub widths: Vec<usize>,
    /// Table I: the candidate-set sizes (the scenario's grasp sampler with each count).
    pub candidate_sets: Vec<usize>,
    /// Table I: pose pairs per set.
    pub trials: usize,
    /// Table III: the candidate-set sizes models are trained on.
    pub train_sets: Vec<usize>,
    /// Table III: the size of the unseen set they are scored on (drawn with the grasp
    /// sampler's seed + 1).
    pub eval_set: usize,
    /// Table III: (pose, grasp) samples of the unseen set's `test` and (pair, grasp) samples of
    /// its `d_test` split. The paper used 5k.
    pub eval_samples: usize,
    /// Tables III and IV: train on fresh grasps. Each object's training data then labels a pool
    /// of this many candidates (the scenario's sampler with this count), and each model trains
    /// on as many grasps per pose, drawn afresh at each pose from the pool, as its candidate set
    /// has (Table III: each training size; Table IV: the scenario's `count`), at the same poses
    /// and samples as the fixed set. `None` (the default): the paper's fixed candidate sets.
    pub grasp_pool: Option<usize>,
    /// Table IV: the objects, each named by a short key (the paper's Bt, Bn, Mg, Pd).
    pub objects: Vec<NamedObject>,
    /// Table IV: the object combinations models are trained on.
    pub train_combos: Vec<Vec<String>>,
    /// Table IV: the objects every model is scored on.
    pub test_objects: Vec<String>,
    /// Where results go, relative to the scenario (default `results/<scenario name>` under the
    /// working directory).
    pub out: Option<PathBuf>,
}

impl Default for ExperimentOptions {
    fn default() -> Self {
        Self {
            fractions: vec![1.0, 0.5, 0.15, 0.05],
            widths: vec![64, 128, 256, 512],
            candidate_sets: vec![57, 109, 352],
            trials: 1000,
            train_sets: vec![57, 83, 109, 352],
            eval_set: 922,
            eval_samples: 5000,
            grasp_pool: None,
            objects: Vec::new(),
            train_combos: Vec::new(),
            test_objects: Vec::new(),
            out: None,
        }
    }
}

/// An object of Table IV: its key and its `object` section.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedObject {
    /// The object's short key in Table IV, such as `Bn`, as `train_combos` name it.
    pub name: String,
    /// Its `object` section: mesh, scale, density, placements.
    pub object: ObjectSpec,
}

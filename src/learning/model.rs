//! Energy model files: the weights as safetensors (`layers.K.weight`, `layers.K.bias`, f32,
//! row-major `outputs x inputs`), and everything needed to use them in the safetensors metadata
//! under the key `sharedgrasp`, as JSON ([`ModelMeta`]): the encoding, the layer sizes, the grasp
//! set's hash, the thresholds and the training figures.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use super::encoding::Encoding;
use super::mlp::{Dense, Mlp};
use crate::dataset::MAX_PLACEMENTS;

/// Format tag of the metadata.
pub const MODEL_FORMAT: &str = "sharedgrasp-energy-1";

/// Thresholds picked by best F1 on the validation split. (Stored as f64: an f32 written as its
/// shortest decimal and read back through f64 can round twice and come back one ulp off.)
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Thresholds {
    /// Per-pose feasibility (F and L): feasible when E < h_f.
    pub h_f: f64,
    /// Joint energy of a pose pair (J): shared when E_init + E_goal < h_s. A pair model's (D's)
    /// h_s' sits here, and in `h_f` too: it has one threshold.
    pub h_s: f64,
}

/// One training epoch's figures.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpochFigures {
    /// Mean training loss over the epoch's batches.
    pub loss: f64,
    /// F1 on the test split at its own best threshold (the model kept is the best of these).
    pub test_f1: f64,
    /// The learning rate the epoch ran at.
    pub learning_rate: f64,
    /// Batches the epoch trained (absent in models written before it was recorded).
    #[serde(default)]
    pub batches: usize,
}

/// What a model file says about itself.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelMeta {
    /// [`MODEL_FORMAT`], checked on reading.
    pub format: String,
    /// How a (pose, grasp) row is encoded for the network.
    pub encoding: Encoding,
    /// Layer widths, inputs first.
    pub sizes: Vec<usize>,
    /// Hash of the grasp set the model was trained on (16 hex digits, see `GraspSet::hash_hex`).
    pub grasp_hash: String,
    /// Size of that grasp set.
    pub grasps: usize,
    /// The thresholds picked on the validation split.
    pub thresholds: Thresholds,
    /// The training figures, one per epoch run.
    pub epochs: Vec<EpochFigures>,
    /// Training samples ((pose, grasp) rows) and throughput.
    pub samples: usize,
    /// Training throughput, samples per second of training.
    pub samples_per_second: f64,
}

/// The largest magnitude an input number is assumed to reach when bounding a network's output:
/// positions are in metres (a robot's workspace is a few), rotation entries, one-hots and
/// widths over the jaw's maximum are within 1 or 2.
pub const INPUT_BOUND: f64 = 100.0;

/// The largest output bound (and hidden-layer bound) a model may have over inputs within
/// [`INPUT_BOUND`]: far below `f32::MAX`, so that no energy can overflow to infinity.
pub const MAX_ACTIVATION: f64 = 1e30;

impl ModelMeta {
    /// Checks the fields the weights do not: at least one layer, no layer of width 0, one
    /// output, at most [`MAX_PLACEMENTS`] placements, a positive finite `jaw_max`, finite
    /// thresholds and a non-empty grasp set.
    pub fn validate(&self) -> Result<(), String> {
        if self.sizes.len() < 2 {
            return Err(format!(
                "sizes {:?}: a network needs an input and an output width",
                self.sizes
            ));
        }
        if let Some(k) = self.sizes.iter().position(|&w| w == 0) {
            return Err(format!("sizes {:?}: layer {k} has width 0", self.sizes));
        }
        if self.sizes.last() != Some(&1) {
            return Err(format!(
                "sizes {:?}: an energy model has 1 output",
                self.sizes
            ));
        }
        let placements = self.encoding.placements;
        if placements > MAX_PLACEMENTS {
            return Err(format!(
                "encoding.placements is {placements}, must be at most {MAX_PLACEMENTS}"
            ));
        }
        let jaw = self.encoding.jaw_max;
        if !(jaw.is_finite() && jaw > 0.0) {
            return Err(format!(
                "encoding.jaw_max is {jaw}, must be finite and > 0 (metres)"
            ));
        }
        if let Some(g) = &self.encoding.geometry {
            g.validate()
                .map_err(|m| format!("encoding.geometry: {m}"))?;
        }
        for (name, h) in [("h_f", self.thresholds.h_f), ("h_s", self.thresholds.h_s)] {
            if !h.is_finite() {
                return Err(format!("thresholds.{name} is {h}, must be finite"));
            }
        }
        if self.grasps == 0 {
            return Err("grasps is 0; a model scores a non-empty grasp set".into());
        }
        Ok(())
    }
}

/// Refuses a network whose activations could leave [`MAX_ACTIVATION`] for inputs within
/// [`INPUT_BOUND`] (interval bounds, layer by layer, in f64), naming the layer's weight tensor:
/// finite but huge weights would otherwise give infinite energies that compare as never shared.
fn check_output_bound(mlp: &Mlp) -> Result<(), String> {
    use super::mlp::{SELU_ALPHA, SELU_LAMBDA};
    let mut bound = vec![INPUT_BOUND; mlp.inputs()];
    for (k, l) in mlp.layers.iter().enumerate() {
        let last = k + 1 == mlp.layers.len();
        let out: Vec<f64> = l
            .weight
            .chunks_exact(l.inputs)
            .zip(&l.bias)
            .map(|(row, b)| {
                let pre = row
                    .iter()
                    .zip(&bound)
                    .map(|(w, x)| (*w as f64).abs() * x)
                    .sum::<f64>()
                    + (*b as f64).abs();
                // SELU is at most lambda x above zero and saturates at -lambda alpha below
                if last {
                    pre
                } else {
                    (SELU_LAMBDA as f64 * pre).max((SELU_LAMBDA * SELU_ALPHA) as f64)
                }
            })
            .collect();
        let worst = out.iter().copied().fold(0.0, f64::max);
        if !worst.is_finite() || worst > MAX_ACTIVATION {
            return Err(format!(
                "layers.{k}.weight: with inputs within +-{INPUT_BOUND} its outputs could reach \
                 {worst:.3e}, beyond the {MAX_ACTIVATION:e} an f32 energy model may reach"
            ));
        }
        bound = out;
    }
    Ok(())
}

/// Why a model file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The model file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The model file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is not a model of this format: bad safetensors, metadata or tensor shapes.
    #[error("{path}: {message}")]
    Bad {
        /// The model file.
        path: PathBuf,
        /// What is wrong, naming the tensor or metadata field.
        message: String,
    },
}

/// A trained model.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyModel {
    /// What the file says about the model.
    pub meta: ModelMeta,
    /// The network's weights.
    pub mlp: Mlp,
}

impl EnergyModel {
    /// Writes the model atomically.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let bad = |message: String| ModelError::Bad {
            path: path.to_path_buf(),
            message,
        };
        let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = self
            .mlp
            .layers
            .iter()
            .enumerate()
            .flat_map(|(k, l)| {
                let le = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
                [
                    (
                        format!("layers.{k}.weight"),
                        vec![l.outputs, l.inputs],
                        le(&l.weight),
                    ),
                    (format!("layers.{k}.bias"), vec![l.outputs], le(&l.bias)),
                ]
            })
            .collect();
        let views = bytes
            .iter()
            .map(|(n, s, b)| TensorView::new(Dtype::F32, s.clone(), b).map(|v| (n.clone(), v)))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| bad(e.to_string()))?;
        let meta = HashMap::from([(
            "sharedgrasp".to_string(),
            serde_json::to_string(&self.meta).expect("metadata serialises"),
        )]);
        let out = safetensors::serialize(views, Some(meta)).map_err(|e| bad(e.to_string()))?;
        crate::output::write_atomic(path, &out).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a model; with `grasp_hash`, refuses one trained on another grasp set, unless its
    /// encoding has no pose block: such a model sees a grasp only through where it puts the
    /// gripper (and the object's shape around it), is trained to carry across grasps and
    /// objects, and scores any candidate set.
    pub fn load(path: &Path, grasp_hash: Option<&str>) -> Result<Self, ModelError> {
        let bad = |message: String| ModelError::Bad {
            path: path.to_path_buf(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let st = SafeTensors::deserialize(&bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let (_, md) = SafeTensors::read_metadata(&bytes).map_err(|e| bad(e.to_string()))?;
        let text = md
            .metadata()
            .as_ref()
            .and_then(|m| m.get("sharedgrasp"))
            .ok_or_else(|| bad("no sharedgrasp metadata: not one of our energy models".into()))?;
        let meta: ModelMeta =
            serde_json::from_str(text).map_err(|e| bad(format!("metadata: {e}")))?;
        if meta.format != MODEL_FORMAT {
            return Err(bad(format!(
                "format '{}', expected '{MODEL_FORMAT}'",
                meta.format
            )));
        }
        if let Some(h) = grasp_hash
            && meta.encoding.object_pose
            && h != meta.grasp_hash
        {
            return Err(bad(format!(
                "trained on grasp set {} ({} grasps), not {h}: train it for this grasp set",
                meta.grasp_hash, meta.grasps
            )));
        }
        meta.validate().map_err(bad)?;
        let mut layers = Vec::new();
        for (k, w) in meta.sizes.windows(2).enumerate() {
            let read = |name: String, shape: Vec<usize>| -> Result<Vec<f32>, ModelError> {
                let t = st.tensor(&name).map_err(|e| bad(format!("{name}: {e}")))?;
                if t.dtype() != Dtype::F32 || t.shape() != shape.as_slice() {
                    return Err(bad(format!(
                        "{name}: {:?} {:?}, expected F32 {shape:?}",
                        t.dtype(),
                        t.shape()
                    )));
                }
                let v: Vec<f32> = t
                    .data()
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect();
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(bad(format!("{name}: holds non-finite weights")));
                }
                Ok(v)
            };
            layers.push(Dense {
                inputs: w[0],
                outputs: w[1],
                weight: read(format!("layers.{k}.weight"), vec![w[1], w[0]])?,
                bias: read(format!("layers.{k}.bias"), vec![w[1]])?,
            });
        }
        let mlp = Mlp { layers };
        if mlp.inputs() != meta.encoding.row_len() {
            return Err(bad(format!(
                "input width {} does not match the encoding's {}",
                mlp.inputs(),
                meta.encoding.row_len()
            )));
        }
        check_output_bound(&mlp).map_err(bad)?;
        Ok(Self { meta, mlp })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> EnergyModel {
        let encoding = Encoding::pose(3, 0.104);
        let mlp = Mlp::random(&[encoding.row_len(), 16, 8, 1], 5);
        EnergyModel {
            meta: ModelMeta {
                format: MODEL_FORMAT.into(),
                sizes: vec![encoding.row_len(), 16, 8, 1],
                encoding,
                grasp_hash: "0123456789abcdef".into(),
                grasps: 57,
                thresholds: Thresholds {
                    h_f: -0.2,
                    h_s: -0.5,
                },
                epochs: vec![EpochFigures {
                    loss: 1.0,
                    test_f1: 0.5,
                    learning_rate: 1e-3,
                    batches: 3,
                }],
                samples: 100,
                // a value whose shortest decimal needs exact parsing to come back bit for bit
                samples_per_second: 79_039.123_456_789,
            },
            mlp,
        }
    }

    #[test]
    fn a_saved_model_reloads_to_identical_energies() {
        let dir = std::env::temp_dir().join(format!("sg-model-{}", std::process::id()));
        let p = dir.join("m.safetensors");
        let m = model();
        m.save(&p).unwrap();
        let back = EnergyModel::load(&p, Some("0123456789abcdef")).unwrap();
        assert_eq!(back, m);
        let x: Vec<f32> = (0..5 * m.meta.encoding.row_len())
            .map(|i| (i as f32 * 0.3).sin())
            .collect();
        assert_eq!(back.mlp.forward(&x, 5), m.mlp.forward(&x, 5));
        let e = EnergyModel::load(&p, Some("fedcba9876543210"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.safetensors") && e.contains("grasp set"),
            "{e}"
        );
        // without the pose block, a model scores any grasp set
        let mut general = model();
        general.meta.encoding.object_pose = false;
        general.meta.encoding.world_grasp = true;
        general.meta.sizes[0] = general.meta.encoding.row_len();
        general.mlp = Mlp::random(&general.meta.sizes, 5);
        general.save(&p).unwrap();
        assert_eq!(
            EnergyModel::load(&p, Some("fedcba9876543210")).unwrap(),
            general
        );
        std::fs::write(&p, b"garbage").unwrap();
        assert!(EnergyModel::load(&p, None).is_err());
    }

    /// Saves `m` and returns the load error.
    fn refused(m: &EnergyModel, name: &str) -> String {
        let dir = std::env::temp_dir().join(format!("sg-model-bad-{}", std::process::id()));
        let p = dir.join(name);
        m.save(&p).unwrap();
        let e = EnergyModel::load(&p, None).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
        e
    }

    #[test]
    fn absurd_metadata_is_refused() {
        let mut m = model();
        m.meta.encoding.jaw_max = 0.0;
        assert!(refused(&m, "jaw0.safetensors").contains("jaw_max"));
        m.meta.encoding.jaw_max = -0.1;
        assert!(refused(&m, "jawneg.safetensors").contains("jaw_max"));
        let mut m = model();
        m.meta.thresholds.h_s = 1e308 * 10.0;
        // JSON has no infinity: it is written as null and refused as metadata
        assert!(refused(&m, "hs.safetensors").contains("metadata"));
        let mut m = model();
        m.meta.encoding.placements = usize::MAX;
        assert!(refused(&m, "p.safetensors").contains("placements"));
        let mut m = model();
        m.meta.encoding.geometry = Some(crate::learning::geometry::GeometryPatch {
            grid: 0,
            ..Default::default()
        });
        assert!(refused(&m, "geo.safetensors").contains("encoding.geometry"));
        let mut m = model();
        m.meta.grasps = 0;
        assert!(refused(&m, "g0.safetensors").contains("grasps"));
        let mut m = model();
        m.meta.sizes[2] = 9;
        assert!(refused(&m, "sizes.safetensors").contains("layers.1.weight"));
    }

    #[test]
    fn a_hidden_layer_of_width_zero_is_refused() {
        let encoding = Encoding::pose(3, 0.104);
        let mut m = model();
        m.mlp = Mlp::random(&[encoding.row_len(), 0, 8, 1], 5);
        m.meta.sizes = vec![encoding.row_len(), 0, 8, 1];
        assert!(refused(&m, "w0.safetensors").contains("layer 1 has width 0"));
    }

    #[test]
    fn weights_that_could_overflow_the_energy_are_refused() {
        let mut m = model();
        m.mlp.layers[1].weight[3] = 1e30;
        let e = refused(&m, "huge.safetensors");
        assert!(
            e.contains("layers.1.weight") && e.contains("could reach"),
            "{e}"
        );
        // large but harmless weights load
        let mut m = model();
        m.mlp.layers[1].weight[3] = 1e3;
        let dir = std::env::temp_dir().join(format!("sg-model-ok-{}", std::process::id()));
        m.save(&dir.join("ok.safetensors")).unwrap();
        assert!(EnergyModel::load(&dir.join("ok.safetensors"), None).is_ok());
    }
}

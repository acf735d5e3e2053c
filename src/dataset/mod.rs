//! Planned data: object poses labelled with the feasible mask over G0, written as NumPy arrays
//! with a JSON header, readable outside Rust.
//!
//! A dataset is a folder of *pose sets*: `train`, `test` and `validation` for the feasibility
//! models (J, L, F), and `d_train`, `d_test`, `d_validation` for D, whose rows pair up (rows 2k and
//! 2k+1 are one (initial, goal) pair; its shared mask is the AND of the two rows). Any two rows of
//! the validation set likewise give a ground-truth shared set; h_s is picked on all such pairs.
//! For each set `S` the folder holds
//!
//! | file | dtype, shape | content |
//! | --- | --- | --- |
//! | `S_poses.npy` | f64, M x 7 | object pose in the world, `[x, y, z, qx, qy, qz, qw]` |
//! | `S_table.npy` | f64, M x 3 | the same pose as (x, y, yaw) on the table |
//! | `S_placement.npy` | u32, M | stable placement index |
//! | `S_feasible.npy` | u8, M x N | 1 where grasp j is feasible at pose i |
//!
//! and `header.json` ([`Header`]): the grasp set's hash and size, the robot, the scenario, the
//! seeds and every array's shape. Readers refuse a folder whose arrays disagree with the header, or
//! whose grasp hash is not the one they expect.

pub mod generate;

pub use generate::{
    GRASPS_FILE, GenerateError, GenerateOptions, GenerateReport, Labelling, PoseSource, Shard,
    draw, generate,
};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use npyz::WriterBuilder;

use crate::geometry::poses::MAX_POSES;
use crate::validate::{FieldError, count};

/// The sizes of a dataset, as a scenario asks for them.
///
/// Limits: each split at most [`MAX_SAMPLES`] samples and (checked once the grasp set is known,
/// [`DatasetSpec::check_sizes`]) at most [`MAX_POSES`] poses.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DatasetSpec {
    /// Feasibility samples, (pose, grasp) pairs, per split, 0 to [`MAX_SAMPLES`]; each split
    /// holds ceil(samples / grasps) poses. The paper: 50k / 15k / 10k (or 200k / 50k / 30k).
    pub train: usize,
    /// Feasibility samples of the test split, 0 to [`MAX_SAMPLES`].
    pub test: usize,
    /// Feasibility samples of the validation split, 0 to [`MAX_SAMPLES`].
    pub validation: usize,
    /// Shared-grasp samples, (pair, grasp), per split for D, 0 to [`MAX_SAMPLES`].
    pub d_train: usize,
    /// Shared-grasp samples of D's test split, 0 to [`MAX_SAMPLES`].
    pub d_test: usize,
    /// Shared-grasp samples of D's validation split, 0 to [`MAX_SAMPLES`].
    pub d_validation: usize,
    /// Poses labelled per chunk file, 1 to [`MAX_POSES`]: the unit of resuming and sharding.
    pub chunk: usize,
    /// Output folder, relative to the scenario (`--out` overrides).
    pub out: Option<PathBuf>,
}

impl Default for DatasetSpec {
    fn default() -> Self {
        Self {
            train: 50_000,
            test: 15_000,
            validation: 10_000,
            d_train: 0,
            d_test: 0,
            d_validation: 0,
            chunk: 64,
            out: None,
        }
    }
}

/// The pose sets, in file order.
pub const SETS: [&str; 6] = [
    "train",
    "test",
    "validation",
    "d_train",
    "d_test",
    "d_validation",
];

/// The most samples one split may ask for: its feasible mask takes about a byte a sample (two
/// for a D split), so this keeps a split's mask under 200 MB.
pub const MAX_SAMPLES: usize = 100_000_000;

impl DatasetSpec {
    fn splits(&self) -> [(&'static str, usize); 6] {
        [
            ("train", self.train),
            ("test", self.test),
            ("validation", self.validation),
            ("d_train", self.d_train),
            ("d_test", self.d_test),
            ("d_validation", self.d_validation),
        ]
    }

    /// The ranges that do not depend on the grasp set: each split 0 to [`MAX_SAMPLES`] samples,
    /// `chunk` 1 to [`MAX_POSES`].
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, samples) in self.splits() {
            count(name, samples, 0, MAX_SAMPLES)?;
        }
        count("chunk", self.chunk, 1, MAX_POSES)
    }

    /// What the splits need for a grasp set of `n` candidates, refused before anything is drawn
    /// or allocated: each split at most [`MAX_POSES`] poses. (The feasible mask, poses x grasps
    /// bytes, is about the split's samples, twice that for a D split: [`MAX_SAMPLES`] bounds it.)
    pub fn check_sizes(&self, n: usize) -> Result<(), FieldError> {
        self.validate()?;
        let poses = self.poses(n);
        for (name, samples) in self.splits() {
            let m = poses[name];
            if m > MAX_POSES {
                return Err(FieldError::new(
                    name,
                    format!(
                        "{samples} samples over {n} grasps need {m} poses, more than the limit of \
                         {MAX_POSES}"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Poses in each set for a grasp set of `n` candidates: a set of (pose, grasp) samples needs
    /// samples / n poses; a D set of (pair, grasp) samples twice as many (validation is rounded up
    /// to an even count, as it was when h_s was picked on its consecutive pairs, so that
    /// datasets keep their sizes).
    pub fn poses(&self, n: usize) -> BTreeMap<String, usize> {
        let per = |samples: usize| samples.div_ceil(n.max(1));
        let mut m = BTreeMap::new();
        for (name, samples) in SETS.iter().zip([
            self.train,
            self.test,
            self.validation,
            self.d_train,
            self.d_test,
            self.d_validation,
        ]) {
            // a D sample is a (pair, grasp): two poses per candidate set's worth of samples
            let mut poses = per(samples);
            if name.starts_with("d_") {
                poses *= 2;
            } else if *name == "validation" {
                poses += poses % 2;
            }
            m.insert(name.to_string(), poses);
        }
        m
    }
}

/// `header.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// [`FORMAT`], checked on reading.
    pub format: String,
    /// Hash of the grasp set the masks' columns are (16 hex digits, see `GraspSet::hash_hex`).
    pub grasp_hash: String,
    /// Size of that grasp set: the masks' column count.
    pub grasps: usize,
    /// The robot's name, from its URDF.
    pub robot: String,
    /// The chain's joint names, base to tip.
    pub joints: Vec<String>,
    /// The scenario's file name.
    pub scenario: String,
    /// The scenario's seed the poses were drawn from.
    pub seed: u64,
    /// How many stable placements the object has; the range of the `placement` arrays.
    pub placements: usize,
    /// Poses per set.
    pub sets: BTreeMap<String, usize>,
    /// Every array file with its shape.
    pub arrays: BTreeMap<String, Vec<u64>>,
    /// Feasible share per set, for a first look.
    pub feasible_fraction: BTreeMap<String, f64>,
}

/// Format tag of the header.
pub const FORMAT: &str = "sharedgrasp-dataset-1";

/// Why a dataset could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A dataset file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A dataset file is malformed or does not fit the header: a bad `.npy`, shape or value.
    #[error("{path}: {message}")]
    Bad {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> DatasetError + '_ {
    move |source| DatasetError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One labelled pose set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseSet {
    /// M x 7, row-major: each object pose in the world frame as `[x, y, z, qx, qy, qz, qw]`.
    pub poses: Vec<f64>,
    /// M x 3: each pose as its table pose `[x, y, yaw]` (metres, radians).
    pub table: Vec<f64>,
    /// Each pose's stable placement index.
    pub placement: Vec<u32>,
    /// M x N, row-major, 0 or 1: whether grasp j is feasible at pose i.
    pub feasible: Vec<u8>,
}

impl PoseSet {
    /// How many poses the set holds (M).
    pub fn len(&self) -> usize {
        self.placement.len()
    }

    /// Whether the set holds no pose.
    pub fn is_empty(&self) -> bool {
        self.placement.is_empty()
    }

    /// Row `i` of the feasible mask.
    pub fn mask(&self, i: usize, n: usize) -> &[u8] {
        &self.feasible[i * n..(i + 1) * n]
    }
}

/// Writes a NumPy array atomically.
pub fn write_npy<T: npyz::AutoSerialize + Copy>(
    path: &Path,
    shape: &[u64],
    data: &[T],
) -> Result<(), DatasetError> {
    let mut buf = Vec::new();
    {
        let mut w = npyz::WriteOptions::new()
            .default_dtype()
            .shape(shape)
            .writer(&mut buf)
            .begin_nd()
            .map_err(io(path))?;
        w.extend(data.iter().copied()).map_err(io(path))?;
        w.finish().map_err(io(path))?;
    }
    crate::output::write_atomic(path, &buf).map_err(io(path))
}

/// The most stable placements a dataset header may claim: each is a column of every input row,
/// so an absurd count would exhaust memory in training rather than fail here.
pub const MAX_PLACEMENTS: usize = 10_000;

/// The shape an `.npy` header claims, read from its text without building it: a shape whose
/// element count overflows `u64` is refused before the reader multiplies it out. `None` when the
/// header is not one this can read; the reader then reports it.
fn claimed_shape(bytes: &[u8]) -> Option<Vec<u64>> {
    // the header dict follows a 10- or 12-byte preamble; numpy keeps it short
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let after = &text[text.find("'shape'")? + 7..];
    let tuple = &after[after.find('(')? + 1..];
    let tuple = &tuple[..tuple.find(')')?];
    tuple
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().ok())
        .collect()
}

/// Reads a NumPy array, checking its shape and that the file holds exactly the data it claims
/// before decoding any. A Fortran-order (column-major) 2-D array is transposed to our row-major.
pub fn read_npy<T: npyz::Deserialize>(path: &Path, shape: &[u64]) -> Result<Vec<T>, DatasetError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let bad = |message: String| DatasetError::Bad {
        path: path.to_path_buf(),
        message,
    };
    if let Some(claimed) = claimed_shape(&bytes)
        && claimed
            .iter()
            .try_fold(1u64, |a, &d| a.checked_mul(d))
            .is_none()
    {
        return Err(bad(format!(
            "shape {claimed:?} has more elements than fit in 64 bits"
        )));
    }
    let npy = npyz::NpyFile::new(&bytes[..]).map_err(io(path))?;
    if npy.shape() != shape {
        return Err(bad(format!(
            "shape {:?}, the header says {shape:?}",
            npy.shape()
        )));
    }
    let header = npy.header().clone();
    let data = npy.into_inner();
    let want = header
        .dtype()
        .num_bytes()
        .and_then(|b| (b as u64).checked_mul(header.len()));
    if want != Some(data.len() as u64) {
        return Err(bad(format!(
            "holds {} data bytes; shape {shape:?} of {} needs {}",
            data.len(),
            header.dtype().descr(),
            want.map_or("more than 2^64".into(), |w| w.to_string())
        )));
    }
    let order = header.order();
    let v = npyz::NpyFile::with_header(header, data)
        .into_vec::<T>()
        .map_err(io(path))?;
    Ok(match (order, shape) {
        (npyz::Order::Fortran, &[rows, cols]) => transpose(v, rows as usize, cols as usize),
        _ => v,
    })
}

/// A column-major `rows x cols` matrix as row-major.
fn transpose<T>(v: Vec<T>, rows: usize, cols: usize) -> Vec<T> {
    let mut cells: Vec<Option<T>> = v.into_iter().map(Some).collect();
    let mut out = Vec::with_capacity(cells.len());
    for i in 0..rows {
        for j in 0..cols {
            out.extend(cells[j * rows + i].take());
        }
    }
    out
}

/// Refuses a pose that is not finite or whose quaternion is not a unit one (within 1e-3), and a
/// table pose that is not finite, naming the file and the row.
fn check_poses(set: &PoseSet, poses: &Path, table: &Path) -> Result<(), DatasetError> {
    for (i, row) in set.poses.chunks_exact(7).enumerate() {
        crate::math::iso_from_array(row).map_err(|e| DatasetError::Bad {
            path: poses.to_path_buf(),
            message: format!("row {i}: {e}"),
        })?;
    }
    if let Some(i) = set.table.iter().position(|v| !v.is_finite()) {
        return Err(DatasetError::Bad {
            path: table.to_path_buf(),
            message: format!("row {}: not a finite number", i / 3),
        });
    }
    Ok(())
}

/// A dataset read back, checked against its header.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The dataset's `header.json`.
    pub header: Header,
    /// The pose sets by split name (`train`, `test`, `validation`, `d_train`, ...).
    pub sets: BTreeMap<String, PoseSet>,
}

impl Dataset {
    /// Reads `dir`; with `grasp_hash`, refuses a dataset made for another grasp set.
    pub fn load(dir: &Path, grasp_hash: Option<&str>) -> Result<Self, DatasetError> {
        let hp = dir.join("header.json");
        let text = std::fs::read_to_string(&hp).map_err(io(&hp))?;
        let header: Header = serde_json::from_str(&text).map_err(|e| DatasetError::Bad {
            path: hp.clone(),
            message: e.to_string(),
        })?;
        let bad = |message: String| DatasetError::Bad {
            path: hp.clone(),
            message,
        };
        if header.format != FORMAT {
            return Err(bad(format!(
                "format '{}', expected '{FORMAT}'",
                header.format
            )));
        }
        if let Some(h) = grasp_hash
            && h != header.grasp_hash
        {
            return Err(bad(format!(
                "made for grasp set {}, not {h}: label it again for this grasp set",
                header.grasp_hash
            )));
        }
        if header.placements == 0 || header.placements > MAX_PLACEMENTS {
            return Err(bad(format!(
                "placements: {}, must be 1..={MAX_PLACEMENTS}",
                header.placements
            )));
        }
        if header.grasps == 0 {
            return Err(bad("grasps: 0, a dataset needs at least one".into()));
        }
        let n = header.grasps as u64;
        let mut sets = BTreeMap::new();
        for (name, &m) in &header.sets {
            let m = m as u64;
            let shape = |suffix: &str| -> Result<Vec<u64>, DatasetError> {
                let key = format!("{name}_{suffix}.npy");
                let s = header
                    .arrays
                    .get(&key)
                    .ok_or_else(|| bad(format!("no array {key}")))?;
                Ok(s.clone())
            };
            let expect = [
                ("poses", vec![m, 7]),
                ("table", vec![m, 3]),
                ("placement", vec![m]),
                ("feasible", vec![m, n]),
            ];
            for (suffix, want) in &expect {
                if &shape(suffix)? != want {
                    return Err(bad(format!(
                        "{name}_{suffix}.npy is listed as {:?}, expected {want:?}",
                        shape(suffix)?
                    )));
                }
            }
            let f = |s: &str| dir.join(format!("{name}_{s}.npy"));
            let set = PoseSet {
                poses: read_npy(&f("poses"), &[m, 7])?,
                table: read_npy(&f("table"), &[m, 3])?,
                placement: read_npy(&f("placement"), &[m])?,
                feasible: read_npy(&f("feasible"), &[m, n])?,
            };
            check_poses(&set, &f("poses"), &f("table"))?;
            if let Some(p) = set
                .placement
                .iter()
                .find(|&&p| p as usize >= header.placements)
            {
                return Err(bad(format!("{name}: placement {p} out of range")));
            }
            if set.feasible.iter().any(|&v| v > 1) {
                return Err(bad(format!(
                    "{name}: feasible mask holds values other than 0 and 1"
                )));
            }
            sets.insert(name.clone(), set);
        }
        Ok(Self { header, sets })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An `.npy` file with a hand-written header dict and `data`.
    fn npy(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut h = dict.to_string();
        while !(10 + h.len() + 1).is_multiple_of(16) {
            h.push(' ');
        }
        h.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(h.len() as u16).to_le_bytes());
        b.extend_from_slice(h.as_bytes());
        b.extend_from_slice(data);
        b
    }

    #[test]
    fn claimed_sizes_are_checked_before_reading() {
        let dir = std::env::temp_dir().join(format!("sg-npy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("big.npy");
        let huge = u64::MAX;
        let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({huge}, 7), }}");
        std::fs::write(&p, npy(&dict, &[0; 16])).unwrap();
        let e = read_npy::<f64>(&p, &[huge, 7]).unwrap_err().to_string();
        assert!(e.contains("big.npy") && e.contains("64 bits"), "{e}");
        // a shape that fits, but more data than the file holds
        let dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (10000000, 7), }";
        std::fs::write(&p, npy(dict, &[0; 16])).unwrap();
        let e = read_npy::<f64>(&p, &[10_000_000, 7])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("big.npy") && e.contains("holds 16 data bytes"),
            "{e}"
        );
        // column-major data comes back row-major
        let dict = "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }";
        let data: Vec<u8> = [1.0f64, 4.0, 2.0, 5.0, 3.0, 6.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        std::fs::write(&p, npy(dict, &data)).unwrap();
        assert_eq!(
            read_npy::<f64>(&p, &[2, 3]).unwrap(),
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        );
    }
}

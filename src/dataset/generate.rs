//! Generating a dataset: poses drawn per set, labelled chunk by chunk (resumable, shardable), then
//! assembled into the final arrays.

use std::collections::BTreeMap;
use std::path::Path;

use super::{DatasetError, DatasetSpec, FORMAT, Header, SETS, read_npy, write_npy};
use crate::collision::CollisionWorld;
use crate::geometry::placement::Placement;
use crate::geometry::poses::{MAX_POSES, SampleMethod, TablePose, Workspace, sample_poses};
use crate::grasps::GraspSet;
use crate::hash::stage_seed;
use crate::math::{Iso, iso_to_array};
use crate::robot::Chain;
use crate::validate::FieldError;

/// Why a dataset could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// A file of the dataset could not be read or written.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A size of the dataset settings is out of range.
    #[error("dataset.{}: {}", .0.field, .0.message)]
    Size(FieldError),
    /// The poses asked for cannot be drawn.
    #[error("sampling: {0}")]
    Sampling(String),
    /// The object has no placement to draw poses from.
    #[error("object: no placement passed the drop test")]
    NoPlacement,
    /// The output folder holds the chunks of another dataset.
    #[error(
        "dataset: {} holds chunks of another dataset; remove it or write this one elsewhere",
        .0.display()
    )]
    OtherDataset(std::path::PathBuf),
}

/// The grasp set's file in a dataset folder: column j of every `*_feasible.npy` is its grasp j.
pub const GRASPS_FILE: &str = "grasps.ron";

/// Where poses are drawn: the object's placements moved in SE(2) over the workspace, kept where
/// they stand on the table clear of obstacles.
#[derive(Clone, Copy)]
pub struct PoseSource<'a> {
    /// The scene the poses must be clear in.
    pub world: &'a CollisionWorld,
    /// The placements that passed their drop test, in order.
    pub placements: &'a [Placement],
    /// The SE(2) ranges poses are drawn over.
    pub workspace: &'a Workspace,
    /// How they are drawn.
    pub method: SampleMethod,
    /// The master seed; each stream draws with its own seed derived from it.
    pub seed: u64,
}

/// What a dataset labels, besides its poses.
pub struct Labelling<'a> {
    /// Labels poses: for each, whether each grasp candidate is feasible there (the shared-grasp
    /// search's labelling, say).
    pub label: &'a mut dyn FnMut(&[Iso]) -> Vec<Vec<bool>>,
    /// The grasp candidates, the masks' columns.
    pub grasps: &'a GraspSet,
    /// The robot's chain, named in the header.
    pub chain: &'a Chain,
    /// The scenario's file name, for the header.
    pub scenario: String,
}

/// One of N shards of a generation job: it labels the chunks whose global index is `index`
/// modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard's number K, 0-based, below `count`.
    pub index: usize,
    /// The number of shards N, at least 1.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("expected K/N, got '{s}'"))?;
        let (index, count): (usize, usize) = (
            k.parse().map_err(|_| format!("bad shard index '{k}'"))?,
            n.parse().map_err(|_| format!("bad shard count '{n}'"))?,
        );
        if count == 0 || index >= count {
            return Err(format!("shard {index}/{count}: need 0 <= K < N"));
        }
        Ok(Self { index, count })
    }
}

/// How to run a generation.
#[derive(Debug, Clone, Default)]
pub struct GenerateOptions {
    /// Label only this shard's chunks; `None`: all of them.
    pub shard: Option<Shard>,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Stop after labelling this many chunks (for tests of resuming: an interrupted run).
    pub max_chunks: Option<usize>,
}

/// What a generation did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GenerateReport {
    /// Chunks in the whole dataset, over every split and shard.
    pub chunks: usize,
    /// This shard's chunks labelled by this run.
    pub labelled_now: usize,
    /// This shard's chunks found already labelled (by an earlier, interrupted run).
    pub already_done: usize,
    /// Chunks that belong to other shards.
    pub left_to_other_shards: usize,
    /// The header, when every chunk was present and the dataset was assembled.
    pub header: Option<Header>,
}

/// The manifest that ties a chunk folder to one dataset.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Manifest {
    format: String,
    grasp_hash: String,
    grasps: usize,
    seed: u64,
    chunk: usize,
    sets: BTreeMap<String, usize>,
    /// FNV hash of every drawn pose, so a changed scene or workspace cannot mix with old chunks.
    poses_hash: String,
}

/// Draws `m` poses (at most [`MAX_POSES`]) for stream `set` that stand on the table clear of
/// obstacles: deterministic for the seed and the stream's name (a larger draw is made, from the
/// same seed, until enough are kept).
pub fn draw(
    from: &PoseSource,
    set: &str,
    m: usize,
) -> Result<Vec<(TablePose, Iso)>, GenerateError> {
    let (world, placements) = (from.world, from.placements);
    if m > MAX_POSES {
        return Err(GenerateError::Sampling(format!(
            "{set} asks for {m} poses, more than the limit of {MAX_POSES}"
        )));
    }
    if placements.is_empty() {
        return Err(GenerateError::NoPlacement);
    }
    let seed = stage_seed(from.seed, &format!("dataset/{set}"));
    let mut factor = 1;
    loop {
        let drawn = sample_poses(
            placements.len(),
            from.workspace,
            m * factor + 16,
            from.method,
            seed,
        );
        let kept: Vec<_> = drawn
            .into_iter()
            .filter_map(|tp| {
                let pose = tp.iso(&placements[tp.placement].pose);
                (world.on_table(tp.x, tp.y) && world.object_blocked(&pose).is_none())
                    .then_some((tp, pose))
            })
            .take(m)
            .collect();
        if kept.len() == m {
            return Ok(kept);
        }
        factor *= 2;
        if factor > 64 {
            return Err(GenerateError::Sampling(format!(
                "cannot place {m} poses clear of the obstacles"
            )));
        }
    }
}

fn chunk_path(out: &Path, set: &str, k: usize) -> std::path::PathBuf {
    out.join("chunks").join(format!("{set}-{k:05}.npy"))
}

/// Generates (or resumes, or shards) a dataset into `out`: `spec`'s pose sets drawn from
/// `from`, each pose labelled by `with`.
pub fn generate(
    from: &PoseSource,
    with: Labelling,
    spec: &DatasetSpec,
    out: &Path,
    opts: &GenerateOptions,
) -> Result<GenerateReport, GenerateError> {
    spec.validate().map_err(GenerateError::Size)?;
    if from.placements.is_empty() {
        return Err(GenerateError::NoPlacement);
    }
    let grasps = with.grasps;
    let n = grasps.len();
    spec.check_sizes(n).map_err(GenerateError::Size)?;
    let sizes = spec.poses(n);

    // every set's poses, drawn up front (cheap), and the manifest that pins them
    let mut drawn: BTreeMap<String, Vec<(TablePose, Iso)>> = BTreeMap::new();
    for set in SETS {
        drawn.insert(set.to_string(), draw(from, set, sizes[set])?);
    }
    let poses_hash = crate::hash::fnv1a(
        drawn
            .values()
            .flatten()
            .flat_map(|(_, p)| iso_to_array(p))
            .flat_map(|v| v.to_le_bytes()),
    );
    let manifest = Manifest {
        format: FORMAT.into(),
        grasp_hash: grasps.hash_hex(),
        grasps: n,
        seed: from.seed,
        chunk: spec.chunk,
        sets: sizes.clone(),
        poses_hash: format!("{poses_hash:016x}"),
    };
    let mpath = out.join("chunks/manifest.json");
    match std::fs::read_to_string(&mpath) {
        Ok(text) => {
            let old: Option<Manifest> = serde_json::from_str(&text).ok();
            if old.as_ref() != Some(&manifest) {
                return Err(GenerateError::OtherDataset(out.to_path_buf()));
            }
        }
        Err(_) => {
            crate::output::write_atomic(
                &mpath,
                serde_json::to_string_pretty(&manifest)
                    .expect("serialises")
                    .as_bytes(),
            )
            .map_err(|source| DatasetError::Io {
                path: mpath.clone(),
                source,
            })?;
        }
    }

    // the chunks, in a global order shared by all shards
    let mut chunks = Vec::new();
    for set in SETS {
        let m = sizes[set];
        for k in 0..m.div_ceil(spec.chunk) {
            chunks.push((set, k, k * spec.chunk, ((k + 1) * spec.chunk).min(m)));
        }
    }
    let mut report = GenerateReport {
        chunks: chunks.len(),
        labelled_now: 0,
        already_done: 0,
        left_to_other_shards: 0,
        header: None,
    };
    let done = |set: &str, k: usize, rows: usize| {
        read_npy::<u8>(&chunk_path(out, set, k), &[rows as u64, n as u64]).is_ok()
    };
    let mine: Vec<_> = chunks
        .iter()
        .enumerate()
        .filter(|(g, _)| opts.shard.is_none_or(|sh| g % sh.count == sh.index))
        .map(|(_, c)| *c)
        .collect();
    report.left_to_other_shards = chunks.len() - mine.len();
    let todo: Vec<_> = mine
        .iter()
        .filter(|(set, k, a, b)| !done(set, *k, b - a))
        .copied()
        .collect();
    report.already_done = mine.len() - todo.len();

    let bar = crate::progress::bar(
        todo.len() as u64,
        "labelling {bar:40} {pos}/{len} chunks, {per_sec}, eta {eta}",
        opts.progress,
    );
    for (set, k, a, b) in todo.into_iter().take(opts.max_chunks.unwrap_or(usize::MAX)) {
        let poses: Vec<Iso> = drawn[set][a..b].iter().map(|(_, p)| *p).collect();
        let labels = (with.label)(&poses);
        let mut mask = Vec::with_capacity((b - a) * n);
        for l in &labels {
            mask.extend((0..n).map(|j| l.get(j).copied().unwrap_or(false) as u8));
        }
        write_npy(&chunk_path(out, set, k), &[(b - a) as u64, n as u64], &mask)?;
        report.labelled_now += 1;
        bar.inc(1);
    }
    bar.finish_and_clear();

    // assemble once every chunk is there
    if !chunks.iter().all(|(set, k, a, b)| done(set, *k, b - a)) {
        return Ok(report);
    }
    let mut arrays = BTreeMap::new();
    let mut fraction = BTreeMap::new();
    for set in SETS {
        let rows = &drawn[set];
        let m = rows.len() as u64;
        let poses: Vec<f64> = rows.iter().flat_map(|(_, p)| iso_to_array(p)).collect();
        let table: Vec<f64> = rows.iter().flat_map(|(t, _)| [t.x, t.y, t.yaw]).collect();
        let placement: Vec<u32> = rows.iter().map(|(t, _)| t.placement as u32).collect();
        let mut feasible = Vec::with_capacity(rows.len() * n);
        for (cs, k, a, b) in chunks.iter().filter(|c| c.0 == set) {
            feasible.extend(read_npy::<u8>(
                &chunk_path(out, cs, *k),
                &[(b - a) as u64, n as u64],
            )?);
        }
        let f = |s: &str| out.join(format!("{set}_{s}.npy"));
        write_npy(&f("poses"), &[m, 7], &poses)?;
        write_npy(&f("table"), &[m, 3], &table)?;
        write_npy(&f("placement"), &[m], &placement)?;
        write_npy(&f("feasible"), &[m, n as u64], &feasible)?;
        arrays.insert(format!("{set}_poses.npy"), vec![m, 7]);
        arrays.insert(format!("{set}_table.npy"), vec![m, 3]);
        arrays.insert(format!("{set}_placement.npy"), vec![m]);
        arrays.insert(format!("{set}_feasible.npy"), vec![m, n as u64]);
        let ones = feasible.iter().filter(|&&v| v == 1).count();
        fraction.insert(
            set.to_string(),
            if feasible.is_empty() {
                0.0
            } else {
                ones as f64 / feasible.len() as f64
            },
        );
    }
    let header = Header {
        format: FORMAT.into(),
        grasp_hash: grasps.hash_hex(),
        grasps: n,
        robot: with.chain.name.clone(),
        joints: with.chain.joint_names(),
        scenario: with.scenario,
        seed: from.seed,
        placements: from.placements.len(),
        sets: sizes,
        arrays,
        feasible_fraction: fraction,
    };
    // the grasp set beside the masks, so their columns map to grasp poses (its hash is the
    // header's grasp_hash: the file round-trips it bit for bit)
    let gp = out.join(GRASPS_FILE);
    crate::output::write_atomic(&gp, grasps.to_ron().as_bytes())
        .map_err(|source| DatasetError::Io { path: gp, source })?;
    let hp = out.join("header.json");
    crate::output::write_atomic(
        &hp,
        serde_json::to_string_pretty(&header)
            .expect("serialises")
            .as_bytes(),
    )
    .map_err(|source| DatasetError::Io { path: hp, source })?;
    report.header = Some(header);
    Ok(report)
}

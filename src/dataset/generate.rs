//! Generating a dataset: poses drawn per set, labelled chunk by chunk (resumable, shardable), then
//! assembled into the final arrays.

use std::collections::BTreeMap;
use std::path::Path;

use super::{DatasetError, DatasetSpec, FORMAT, Header, SETS, read_npy, write_npy};
use crate::geometry::poses::{MAX_POSES, TablePose, sample_poses};
use crate::math::{Iso, iso_to_array};
use crate::objects::{kept_placements, placements};
use crate::robot::PackageMap;
use crate::scenario::{LoadedScenario, ScenarioError, stage_seed};
use crate::validate::FieldError;

/// One of N shards of a generation job: it labels the chunks whose global index is `index`
/// modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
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
    pub shard: Option<Shard>,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Stop after labelling this many chunks (for tests of resuming: an interrupted run).
    pub max_chunks: Option<usize>,
}

/// What a generation did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GenerateReport {
    pub chunks: usize,
    pub labelled_now: usize,
    pub already_done: usize,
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

fn fnv(bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes.into_iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// Draws `m` poses (at most [`MAX_POSES`]) for stream `set` that stand on the table clear of
/// obstacles: deterministic for the scenario seed and the stream's name (a larger draw is made,
/// from the same seed, until enough are kept).
pub fn draw(
    loaded: &LoadedScenario,
    world: &crate::collision::CollisionWorld,
    placements: &[crate::geometry::placement::Placement],
    set: &str,
    m: usize,
) -> Result<Vec<(TablePose, Iso)>, ScenarioError> {
    let s = &loaded.scenario;
    if m > MAX_POSES {
        return Err(loaded.invalid_field(
            "sampling",
            format!("{set} asks for {m} poses, more than the limit of {MAX_POSES}"),
        ));
    }
    if placements.is_empty() {
        return Err(loaded.invalid_field("object", "no placement passed the drop test"));
    }
    let seed = stage_seed(s.seed, &format!("dataset/{set}"));
    let mut factor = 1;
    loop {
        let drawn = sample_poses(
            placements.len(),
            &s.sampling.workspace,
            m * factor + 16,
            s.sampling.method,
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
            return Err(loaded.invalid_field(
                "sampling",
                format!("cannot place {m} poses clear of the obstacles"),
            ));
        }
    }
}

fn chunk_path(out: &Path, set: &str, k: usize) -> std::path::PathBuf {
    out.join("chunks").join(format!("{set}-{k:05}.npy"))
}

/// Generates (or resumes, or shards) the dataset of a scenario into `out`.
pub fn generate(
    loaded: &LoadedScenario,
    packages: &PackageMap,
    spec: &DatasetSpec,
    out: &Path,
    opts: &GenerateOptions,
) -> Result<GenerateReport, ScenarioError> {
    let s = &loaded.scenario;
    let ds_err = |e: DatasetError| loaded.invalid_field("dataset", e.to_string());
    let size_err = |e: FieldError| loaded.invalid_field(&format!("dataset.{}", e.field), e.message);
    spec.validate().map_err(size_err)?;
    let object = loaded
        .object_model()?
        .ok_or_else(|| loaded.invalid_field("object", "a dataset needs an object"))?;
    let o = s
        .object
        .as_ref()
        .expect("an object model implies an object spec");
    let (list, rep) = placements(&object, &o.placements, &o.physics);
    let kept = kept_placements(list, &rep);
    if kept.is_empty() {
        return Err(loaded.invalid_field("object", "no placement passed the drop test"));
    }
    let gripper = loaded.gripper()?;
    let (grasps, _) = loaded.grasp_set(Some(&object), &gripper)?;
    let n = grasps.len();
    spec.check_sizes(n).map_err(size_err)?;
    let robot = loaded.robot(packages)?;
    let world = loaded.collision_world(&robot, Some(gripper))?;
    let sizes = spec.poses(n);

    // every set's poses, drawn up front (cheap), and the manifest that pins them
    let mut drawn: BTreeMap<String, Vec<(TablePose, Iso)>> = BTreeMap::new();
    for set in SETS {
        drawn.insert(
            set.to_string(),
            draw(loaded, &world, &kept, set, sizes[set])?,
        );
    }
    let poses_hash = fnv(drawn
        .values()
        .flatten()
        .flat_map(|(_, p)| iso_to_array(p))
        .flat_map(|v| v.to_le_bytes()));
    let manifest = Manifest {
        format: FORMAT.into(),
        grasp_hash: grasps.hash_hex(),
        grasps: n,
        seed: s.seed,
        chunk: spec.chunk,
        sets: sizes.clone(),
        poses_hash: format!("{poses_hash:016x}"),
    };
    let mpath = out.join("chunks/manifest.json");
    match std::fs::read_to_string(&mpath) {
        Ok(text) => {
            let old: Option<Manifest> = serde_json::from_str(&text).ok();
            if old.as_ref() != Some(&manifest) {
                return Err(loaded.invalid_field(
                    "dataset",
                    format!(
                        "{} holds chunks of another dataset; remove it or choose another --out",
                        out.display()
                    ),
                ));
            }
        }
        Err(_) => {
            crate::output::write_atomic(
                &mpath,
                serde_json::to_string_pretty(&manifest)
                    .expect("serialises")
                    .as_bytes(),
            )
            .map_err(|source| ScenarioError::Io {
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
    let mut search = loaded.shared_search_with(packages, &grasps)?;
    for (set, k, a, b) in todo.into_iter().take(opts.max_chunks.unwrap_or(usize::MAX)) {
        let poses: Vec<Iso> = drawn[set][a..b].iter().map(|(_, p)| *p).collect();
        let labels = search.label(&poses);
        let mut mask = Vec::with_capacity((b - a) * n);
        for l in &labels {
            mask.extend((0..n).map(|j| l.feasible.get(j).copied().unwrap_or(false) as u8));
        }
        write_npy(&chunk_path(out, set, k), &[(b - a) as u64, n as u64], &mask).map_err(ds_err)?;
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
            feasible.extend(
                read_npy::<u8>(&chunk_path(out, cs, *k), &[(b - a) as u64, n as u64])
                    .map_err(ds_err)?,
            );
        }
        let f = |s: &str| out.join(format!("{set}_{s}.npy"));
        write_npy(&f("poses"), &[m, 7], &poses).map_err(ds_err)?;
        write_npy(&f("table"), &[m, 3], &table).map_err(ds_err)?;
        write_npy(&f("placement"), &[m], &placement).map_err(ds_err)?;
        write_npy(&f("feasible"), &[m, n as u64], &feasible).map_err(ds_err)?;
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
        robot: robot.chain.name.clone(),
        joints: robot.chain.joint_names(),
        // the file name only: shards run from other folders or machines must write the same header
        scenario: loaded
            .path
            .file_name()
            .map(|f| f.to_string_lossy().to_string())
            .unwrap_or_default(),
        seed: s.seed,
        placements: kept.len(),
        sets: sizes,
        arrays,
        feasible_fraction: fraction,
    };
    let hp = out.join("header.json");
    crate::output::write_atomic(
        &hp,
        serde_json::to_string_pretty(&header)
            .expect("serialises")
            .as_bytes(),
    )
    .map_err(|source| ScenarioError::Io { path: hp, source })?;
    report.header = Some(header);
    Ok(report)
}

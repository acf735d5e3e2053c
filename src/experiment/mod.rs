//! The paper's experiments as commands over scenario files: each writes JSON and a Markdown table
//! into its output folder.

pub mod figures;
pub mod regrasp;
pub mod table1;
pub mod table2;
pub mod table3;
pub mod table4;
pub mod widths;

use std::path::{Path, PathBuf};

use crate::scenario::{GraspSource, LoadedScenario, ScenarioError};
use crate::setup::{Setup, SetupError};

/// The scenario with `n` sampled candidates instead of its own count.
fn with_candidates(loaded: &LoadedScenario, n: usize) -> Result<LoadedScenario, ScenarioError> {
    let mut l = loaded.clone();
    match &mut l.scenario.grasps {
        Some(GraspSource::Sample(o)) => o.count = Some(n),
        _ => {
            return Err(loaded.invalid_field(
                "grasps",
                "this experiment samples its candidate sets: give grasps: Sample((..))",
            ));
        }
    }
    Ok(l)
}

/// The scenario whose planned data trains a model of `n` candidates, and the name of its
/// dataset folder. Without `experiment.grasp_pool`: the scenario's sampler with `n` candidates
/// (`data-<tag>`). With a pool of P: the sampler with P candidates, labelled at as many poses
/// as `n` candidates would be (each split's samples scaled by P / n), and `learning.
/// grasps_per_pose` = n, so the model trains on the same samples at the same poses, its grasps
/// drawn afresh at each pose (`pool<P>-<tag>`).
fn training_scenario(
    loaded: &LoadedScenario,
    n: usize,
    tag: &str,
) -> Result<(LoadedScenario, String), ScenarioError> {
    let Some(pool) = loaded.scenario.experiment.grasp_pool else {
        return Ok((with_candidates(loaded, n)?, format!("data-{tag}")));
    };
    let mut l = with_candidates(loaded, pool)?;
    let d = &mut l.scenario.dataset;
    for s in [
        &mut d.train,
        &mut d.test,
        &mut d.validation,
        &mut d.d_train,
        &mut d.d_test,
        &mut d.d_validation,
    ] {
        *s = s.div_ceil(n) * pool;
    }
    l.scenario.learning.grasps_per_pose = Some(n);
    Ok((l, format!("pool{pool}-{tag}")))
}

/// The folder an experiment of `loaded` writes to: `--out`, else `experiment.out`, else
/// `results/<scenario file stem>`.
pub fn out_dir(loaded: &LoadedScenario, cli: Option<&Path>) -> PathBuf {
    match (cli, &loaded.scenario.experiment.out) {
        (Some(d), _) => d.to_path_buf(),
        (None, Some(d)) => loaded.resolve(d),
        (None, None) => {
            let stem = loaded
                .path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "experiment".into());
            PathBuf::from("results").join(stem)
        }
    }
}

/// Generates (or resumes, or reuses) the scenario's dataset in `dir`.
pub fn ensure_dataset(setup: &Setup, dir: &Path, progress: bool) -> Result<(), SetupError> {
    let opts = crate::dataset::GenerateOptions {
        shard: None,
        progress,
        max_chunks: None,
    };
    setup.generate_dataset(&setup.loaded.scenario.dataset, dir, &opts)?;
    Ok(())
}

/// Writes `text` atomically to `dir/name`, naming the file on failure.
pub fn write(dir: &Path, name: &str, text: &str) -> Result<(), SetupError> {
    let p = dir.join(name);
    crate::output::write_atomic(&p, text.as_bytes()).map_err(|e| {
        ScenarioError::Io {
            path: p.clone(),
            source: e,
        }
        .into()
    })
}

/// The values in first-seen order, each once: a table's column groups.
fn distinct<T: PartialEq>(values: impl Iterator<Item = T>) -> Vec<T> {
    let mut out = Vec::new();
    for v in values {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// The experiments `sharedgrasp experiment` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// Table I: S_G, T, S_M and N of R, A, J^R and J^O per candidate set.
    Table1,
    /// Table II: data efficiency of J, D, L and F.
    Table2,
    /// Table III: J, D, L and F on unseen grasps.
    Table3,
    /// Table IV: J, D, L and F on unseen objects.
    Table4,
    /// Hidden width against F1 and inference time.
    Widths,
    /// Regrasping through intermediate placements, energy-guided against analytic-only.
    Regrasp,
}

/// An experiment's results: JSON and Markdown, both also written to the output folder.
pub struct Outcome {
    /// The results as JSON (the table's serde form).
    pub json: serde_json::Value,
    /// The results as a Markdown table.
    pub markdown: String,
    /// The output folder they were written to.
    pub out: PathBuf,
}

/// Runs experiment `which` of `loaded`: generates (or reuses) its dataset in `data` (default
/// `<out>/data`; Table I makes one per candidate set in `out`), then writes `<name>.json` and
/// `<name>.md` to `out`.
pub fn run(
    which: Which,
    loaded: &LoadedScenario,
    packages: &crate::robot::PackageMap,
    out: &Path,
    data: Option<&Path>,
    progress: bool,
) -> Result<Outcome, SetupError> {
    let (name, json, markdown) = match which {
        Which::Table1 => {
            let t = table1::run(loaded, packages, out, progress)?;
            ("table1", serde_json::to_value(&t), t.markdown())
        }
        Which::Table3 => {
            let t = table3::run(loaded, packages, out, progress)?;
            ("table3", serde_json::to_value(&t), t.markdown())
        }
        Which::Table4 => {
            let t = table4::run(loaded, packages, out, progress)?;
            ("table4", serde_json::to_value(&t), t.markdown())
        }
        Which::Regrasp => {
            let t = regrasp::run(loaded, packages, out, data, progress)?;
            ("regrasp", serde_json::to_value(&t), t.markdown())
        }
        Which::Table2 | Which::Widths => {
            let data = data.map_or_else(|| out.join("data"), Path::to_path_buf);
            let setup = Setup::build(loaded, packages)?;
            ensure_dataset(&setup, &data, progress)?;
            let planned = setup.planned(&data)?;
            if which == Which::Table2 {
                let t = table2::run(loaded, &planned, progress)?;
                ("table2", serde_json::to_value(&t), t.markdown())
            } else {
                let rows = widths::run(loaded, &planned, progress)?;
                (
                    "widths",
                    serde_json::to_value(serde_json::json!({ "rows": rows })),
                    widths::markdown(&rows),
                )
            }
        }
    };
    let mut json = json.expect("results serialise");
    // the scenario file, as given, so that `report` can say how to rerun the table
    if let Some(o) = json.as_object_mut() {
        o.insert("scenario".into(), loaded.path.display().to_string().into());
    }
    write(out, &format!("{name}.json"), &format!("{json:#}\n"))?;
    write(out, &format!("{name}.md"), &markdown)?;
    Ok(Outcome {
        json,
        markdown,
        out: out.to_path_buf(),
    })
}

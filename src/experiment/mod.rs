//! The paper's experiments as commands over scenario files: each writes JSON and a Markdown table
//! into its output folder.

pub mod table1;
pub mod table2;
pub mod widths;

use std::path::{Path, PathBuf};

use crate::scenario::{LoadedScenario, ScenarioError};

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
            out: None,
        }
    }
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
pub fn ensure_dataset(
    loaded: &LoadedScenario,
    packages: &crate::robot::PackageMap,
    dir: &Path,
    progress: bool,
) -> Result<(), ScenarioError> {
    let opts = crate::dataset::GenerateOptions {
        shard: None,
        progress,
        max_chunks: None,
    };
    crate::dataset::generate(loaded, packages, &loaded.scenario.dataset, dir, &opts)?;
    Ok(())
}

/// Writes `text` atomically to `dir/name`, naming the file on failure.
pub fn write(dir: &Path, name: &str, text: &str) -> Result<(), ScenarioError> {
    let p = dir.join(name);
    crate::output::write_atomic(&p, text.as_bytes()).map_err(|e| ScenarioError::Io {
        path: p.clone(),
        source: e,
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Table I: S_G, T, S_M and N of R, A, J^R and J^O per candidate set.
    Table1,
    /// Table II: data efficiency of J, D, L and F.
    Table2,
    /// Hidden width against F1 and inference time.
    Widths,
}

/// An experiment's results: JSON and Markdown, both also written to the output folder.
pub struct Outcome {
    pub json: serde_json::Value,
    pub markdown: String,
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
) -> Result<Outcome, ScenarioError> {
    let (name, json, markdown) = match which {
        Which::Table1 => {
            let t = table1::run(loaded, packages, out, progress)?;
            ("table1", serde_json::to_value(&t), t.markdown())
        }
        Which::Table2 | Which::Widths => {
            let data = data.map_or_else(|| out.join("data"), Path::to_path_buf);
            ensure_dataset(loaded, packages, &data, progress)?;
            let planned = crate::learning::fit::Planned::load(loaded, &data)?;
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
    let json = json.expect("results serialise");
    write(out, &format!("{name}.json"), &format!("{json:#}\n"))?;
    write(out, &format!("{name}.md"), &markdown)?;
    Ok(Outcome {
        json,
        markdown,
        out: out.to_path_buf(),
    })
}

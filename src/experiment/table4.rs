//! Table IV: generalisation to unseen objects. Each object of `experiment.objects` gets its own
//! planned dataset (its own placements and candidates); feasibility (J, L, F) and pair (D)
//! models are trained on each combination in `experiment.train_combos` and scored on every
//! object in `experiment.test_objects`, seen in training or not.
//!
//! The models here drop the placement one-hot: placement k of one object is not placement k of
//! another, and T's rotation already says which face is down.

use std::path::Path;
use std::time::Instant;

use super::figures::Prf;
use crate::learning::encoding::Candidates;
use crate::learning::evaluate::{self, Predictor};
use crate::learning::fit::{ModelKind, fit_sources};
use crate::scenario::{LoadedScenario, ScenarioError};
use crate::setup::{Setup, SetupError};

/// One predictor of one trained model on one object.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// The predictor.
    pub method: Predictor,
    /// The training objects, joined by `+` (the paper's "Bt+Bn").
    pub train: String,
    /// The object scored on, by its name in `experiment.objects`.
    pub object: String,
    /// The object was among the training objects (the paper's grey cells).
    pub seen: bool,
    /// The scores on that object.
    #[serde(flatten)]
    pub figures: Prf,
}

/// One object's data.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObjectData {
    /// The object's name in `experiment.objects`, such as `Bn`.
    pub name: String,
    /// Its mesh file, as the scenario gives it.
    pub mesh: String,
    /// How many stable placements it has.
    pub placements: usize,
    /// Size of its grasp-candidate set.
    pub candidates: usize,
    /// Share of (pair, grasp) samples of its `d_test` split that are shared, percent.
    pub shared_rate: f64,
}

/// The table and how it was made.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table4 {
    /// One row per predictor per training combination per object.
    pub rows: Vec<Row>,
    /// The objects' data, in `experiment.objects` order.
    pub objects: Vec<ObjectData>,
    /// With fresh grasps (`experiment.grasp_pool`): the pool each object's training poses draw
    /// their grasps from, as many per pose as its candidate set has; `None`: the fixed sets.
    #[serde(default)]
    pub grasp_pool: Option<usize>,
    /// The models' hidden layer widths.
    pub hidden: Vec<usize>,
    /// Wall time of the whole experiment, seconds.
    pub seconds: f64,
}

/// The scenario with `experiment.objects[i]` as its object.
fn object_scenario(loaded: &LoadedScenario, i: usize) -> LoadedScenario {
    let mut l = loaded.clone();
    l.scenario.object = Some(loaded.scenario.experiment.objects[i].object.clone());
    l
}

/// Checks that every name the table refers to is one of its objects.
fn check_names(loaded: &LoadedScenario) -> Result<(), ScenarioError> {
    let e = &loaded.scenario.experiment;
    if e.objects.is_empty() || e.train_combos.is_empty() || e.test_objects.is_empty() {
        return Err(loaded.invalid_field(
            "experiment",
            "table4 needs objects, train_combos and test_objects",
        ));
    }
    let known = |n: &String| e.objects.iter().any(|o| &o.name == n);
    let unknown = e
        .train_combos
        .iter()
        .flatten()
        .chain(&e.test_objects)
        .find(|n| !known(n));
    if let Some(n) = unknown {
        return Err(loaded.invalid_field(
            "experiment",
            format!("'{n}' is not the name of one of experiment.objects"),
        ));
    }
    if let Some(c) = e.train_combos.iter().find(|c| c.is_empty()) {
        return Err(loaded.invalid_field("experiment.train_combos", format!("empty combo {c:?}")));
    }
    Ok(())
}

/// Runs the table: datasets under `out/data-<name>`, then every combination's models.
pub fn run(
    loaded: &LoadedScenario,
    packages: &crate::robot::PackageMap,
    out: &Path,
    progress: bool,
) -> Result<Table4, SetupError> {
    check_names(loaded)?;
    let t0 = Instant::now();
    let e = &loaded.scenario.experiment;
    let mut scenarios = Vec::new();
    let mut planned = Vec::new();
    let mut objects = Vec::new();
    let mut pools = Vec::new();
    for (i, o) in e.objects.iter().enumerate() {
        let l = object_scenario(loaded, i);
        let data = out.join(format!("data-{}", o.name));
        let setup = Setup::build(&l, packages)?;
        super::ensure_dataset(&setup, &data, progress)?;
        let p = setup.planned(&data)?;
        let d_test = p.set("d_test")?;
        let n = p.grasps.len();
        let shared: usize = (0..d_test.len() / 2)
            .map(|k| {
                crate::learning::fit::shared_labels(d_test, k, n)
                    .filter(|s| *s)
                    .count()
            })
            .sum();
        objects.push(ObjectData {
            name: o.name.clone(),
            mesh: o.object.mesh.display().to_string(),
            placements: p.data.header.placements,
            candidates: n,
            shared_rate: 100.0 * shared as f64 / (d_test.len() / 2 * n).max(1) as f64,
        });
        // with fresh grasps, the models train on a pool dataset at the same poses instead
        let pool = match e.grasp_pool {
            Some(_) => {
                let (tl, folder) = super::training_scenario(&l, n, &o.name)?;
                let setup = Setup::build(&tl, packages)?;
                let dir = out.join(folder);
                super::ensure_dataset(&setup, &dir, progress)?;
                Some(setup.planned(&dir)?)
            }
            None => None,
        };
        scenarios.push(l);
        planned.push(p);
        pools.push(pool);
    }
    let index = |name: &str| {
        e.objects
            .iter()
            .position(|o| o.name == name)
            .expect("checked")
    };
    let mut opts = loaded.scenario.learning.clone();
    opts.placement_onehot = false;
    if e.grasp_pool.is_some() {
        // as many fresh grasps a pose as the smallest fixed set has (one count for all: the
        // objects share the sampler's settings)
        opts.grasps_per_pose = objects.iter().map(|o| o.candidates).min();
    }
    let mut rows = Vec::new();
    for combo in &e.train_combos {
        let sources: Vec<_> = combo
            .iter()
            .map(|n| pools[index(n)].as_ref().unwrap_or(&planned[index(n)]))
            .collect();
        let f = fit_sources(&sources, ModelKind::Feasibility, 1.0, &opts, progress)?;
        let d = fit_sources(&sources, ModelKind::Pair, 1.0, &opts, progress)?;
        let train = combo.join("+");
        for name in &e.test_objects {
            let (l, p) = (&scenarios[index(name)], &planned[index(name)]);
            let bad = |e: evaluate::EvaluateError| l.invalid_field("learning", e.to_string());
            let (test, d_test) = (p.set("test")?, p.set("d_test")?);
            let geometry = p.geometry(&f.meta.encoding)?;
            let cands = Candidates {
                grasps: &p.grasps,
                geometry: &geometry,
            };
            for (method, s) in evaluate::all(&f, &d, cands, test, d_test).map_err(bad)? {
                rows.push(Row {
                    method,
                    train: train.clone(),
                    object: name.clone(),
                    seen: combo.contains(name),
                    figures: s.into(),
                });
            }
        }
    }
    Ok(Table4 {
        rows,
        objects,
        grasp_pool: e.grasp_pool,
        hidden: opts.hidden.clone(),
        seconds: t0.elapsed().as_secs_f64(),
    })
}

impl Table4 {
    /// The table as Markdown, laid out like the paper's: one row per method and training
    /// combination, one column group per scored object; seen objects in italics (the paper's
    /// grey).
    pub fn markdown(&self) -> String {
        let objects = super::distinct(self.rows.iter().map(|r| r.object.clone()));
        let combos = super::distinct(self.rows.iter().map(|r| r.train.clone()));
        let mut s = String::from("| | Dataset |");
        for o in &objects {
            s += &format!(" {o}: P | R | F1 |");
        }
        s += "\n|---|---|";
        s += &"---|---|---|".repeat(objects.len());
        s += "\n";
        for p in [Predictor::J, Predictor::D, Predictor::L, Predictor::F] {
            for c in &combos {
                s += &format!("| {p:?} | {c} |");
                for o in &objects {
                    match self
                        .rows
                        .iter()
                        .find(|r| r.method == p && &r.train == c && &r.object == o)
                    {
                        Some(r) if r.seen => {
                            let f = &r.figures;
                            s += &format!(
                                " _{:.1}_ | _{:.1}_ | _{:.1}_ |",
                                f.precision, f.recall, f.f1
                            )
                        }
                        Some(r) => s += &r.figures.cells(),
                        None => s += " | | |",
                    }
                }
                s += "\n";
            }
        }
        s += "\nItalics: the object was in the training set. Objects:";
        for o in &self.objects {
            s += &format!(
                " {} ({}, {} placements, {} candidates, {:.1} % of pair samples shared);",
                o.name, o.mesh, o.placements, o.candidates, o.shared_rate
            );
        }
        s.pop();
        s += ".";
        if let Some(p) = self.grasp_pool {
            s += &format!(
                " Fresh grasps: each object's models trained on as many grasps per pose as its \
                 candidate set has, drawn afresh at each pose from a pool of {p} (the same poses \
                 and samples), and scored on its candidate set."
            );
        }
        s + "\n"
    }
}

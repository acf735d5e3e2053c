//! Each figure from its inputs, as the `plot` command asks for it: load what it needs, compute
//! its data, draw it into the output folder, and report the files and key numbers.

use std::path::{Path, PathBuf};

use super::PlotError;
use super::canvas::render;
use super::data::grid::{GridSpec, energy_grid};
use super::data::predictors;
use super::data::timing::timing_series;
use super::pr::PrFigure;
use super::thresholds::ThresholdsFigure;
use super::timing::TimingFigure;
use crate::learning::evaluate::Predictor;
use crate::learning::fit::Planned;
use crate::learning::model::EnergyModel;
use crate::setup::Setup;

/// The figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum What {
    /// F1, precision and recall against h_f and h_s (validation split).
    Thresholds,
    /// Precision-recall curves of J, D, L and F (test splits).
    Pr,
    /// One grasp's energy over the table beside its true feasibility.
    Energy,
    /// Time against candidate count for A and J (from table1.json or `bench shared` JSON).
    Timing,
}

impl What {
    /// The file stem the figure is written under.
    pub fn stem(self) -> &'static str {
        match self {
            What::Thresholds => "thresholds",
            What::Pr => "pr",
            What::Energy => "energy",
            What::Timing => "timing",
        }
    }
}

/// Everything a figure may need; each takes what it uses and refuses to start without it.
pub struct Inputs<'a> {
    /// The scenario's set-up.
    pub setup: Option<&'a Setup>,
    /// The feasibility model (F, J, L; h_f and h_s).
    pub model: Option<&'a Path>,
    /// The pair model (D).
    pub pair_model: Option<&'a Path>,
    /// The dataset folder.
    pub data: Option<&'a Path>,
    /// Table I or `bench shared` JSON files.
    pub table1: &'a [PathBuf],
    /// The energy map's slice: grasp, placement, yaw and cell count.
    pub grid: GridSpec,
}

/// What was drawn: the files, and the figure's key numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Report {
    /// Which figure was drawn.
    pub plot: What,
    /// The files written, in the output folder.
    pub files: Vec<PathBuf>,
    /// The figure's key numbers as JSON, flattened into the report.
    #[serde(flatten)]
    pub figures: serde_json::Value,
    /// The key numbers as one line of text.
    #[serde(skip)]
    pub summary: String,
}

fn need<'a, T: ?Sized>(v: Option<&'a T>, what: What, flag: &str) -> Result<&'a T, PlotError> {
    v.ok_or_else(|| PlotError::Argument(format!("plot {} needs {flag}", what.stem())))
}

/// Names the model file in a model's mismatch error.
fn at(path: &Path) -> impl Fn(PlotError) -> PlotError + '_ {
    move |e| match e {
        PlotError::Model(message) => PlotError::Input {
            path: path.to_path_buf(),
            message,
        },
        e => e,
    }
}

/// Makes figure `what` from `inputs` in the folder `out`.
pub fn make(what: What, inputs: &Inputs, out: &Path) -> Result<Report, PlotError> {
    let (files, figures, summary) = match what {
        What::Thresholds => thresholds(inputs, out)?,
        What::Pr => pr(inputs, out)?,
        What::Energy => energy(inputs, out)?,
        What::Timing => timing(inputs, out)?,
    };
    Ok(Report {
        plot: what,
        files: files.to_vec(),
        figures,
        summary,
    })
}

/// The files written and the figure's key numbers, as JSON and as text.
type Made = ([PathBuf; 2], serde_json::Value, String);

/// The scenario, the feasibility model (checked against the dataset's grasp set) and the
/// dataset that thresholds and pr need.
fn model_and_data<'a>(
    inputs: &Inputs<'a>,
    what: What,
) -> Result<(&'a Path, EnergyModel, Planned), PlotError> {
    let setup = need(inputs.setup, what, "--scenario FILE")?;
    let model_path = need(inputs.model, what, "--model F_MODEL (from `train`)")?;
    let data = need(inputs.data, what, "--data DIR (the model's dataset)")?;
    let planned = setup.planned(data)?;
    let model = EnergyModel::load(model_path, Some(&planned.grasps.hash_hex()))?;
    Ok((model_path, model, planned))
}

fn thresholds(inputs: &Inputs, out: &Path) -> Result<Made, PlotError> {
    let (model_path, model, planned) = model_and_data(inputs, What::Thresholds)?;
    let t = model.meta.thresholds;
    let val = planned.set("validation")?;
    let per = predictors::per_pose(&model, &planned, val).map_err(at(model_path))?;
    let joint = crate::learning::evaluate::synthesised_joint(&per, planned.grasps.len());
    let fig = ThresholdsFigure {
        curves: vec![
            predictors::threshold_curve(
                "h_f",
                "h_f: per-pose feasibility, validation poses",
                &per,
                t.h_f,
            ),
            predictors::threshold_curve(
                "h_s",
                "h_s: E_init + E_goal, pairs of validation poses",
                &joint,
                t.h_s,
            ),
        ],
    };
    let files = render(&fig, out, What::Thresholds.stem())?;
    let text = fig
        .curves
        .iter()
        .map(|c| format!("{} = {:.3}: F1 {:.3}", c.symbol, c.chosen, c.at_chosen.f1))
        .collect::<Vec<_>>()
        .join("; ");
    Ok((files, serde_json::json!({ "curves": fig.curves }), text))
}

fn pr(inputs: &Inputs, out: &Path) -> Result<Made, PlotError> {
    let (model_path, model, planned) = model_and_data(inputs, What::Pr)?;
    let t = model.meta.thresholds;
    let grasps = &planned.grasps;
    let test = planned.set("test")?;
    let d_test = planned.set("d_test")?;
    let per = predictors::per_pose(&model, &planned, test).map_err(at(model_path))?;
    let (joint, max) =
        predictors::joint_and_conjunction(&model, &planned, d_test).map_err(at(model_path))?;
    let mut curves = vec![predictors::pr_curve(Predictor::J, &joint, t.h_s)];
    if let Some(p) = inputs.pair_model {
        let d = EnergyModel::load(p, Some(&grasps.hash_hex()))?;
        let scored = predictors::direct(&d, &planned, d_test).map_err(at(p))?;
        curves.push(predictors::pr_curve(
            Predictor::D,
            &scored,
            d.meta.thresholds.h_s,
        ));
    }
    curves.push(predictors::pr_curve(Predictor::L, &max, t.h_f));
    curves.push(predictors::pr_curve(Predictor::F, &per, t.h_f));
    let fig = PrFigure { curves };
    let files = render(&fig, out, What::Pr.stem())?;
    let text = fig
        .curves
        .iter()
        .map(|c| {
            format!(
                "{:?}: AUC {:.3}, P {:.3} R {:.3} F1 {:.3} at h = {:.3}",
                c.predictor,
                c.auc,
                c.operating.precision,
                c.operating.recall,
                c.operating.f1,
                c.threshold
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    Ok((files, serde_json::json!({ "curves": fig.curves }), text))
}

fn energy(inputs: &Inputs, out: &Path) -> Result<Made, PlotError> {
    let setup = need(inputs.setup, What::Energy, "--scenario FILE")?;
    let model_path = need(inputs.model, What::Energy, "--model F_MODEL (from `train`)")?;
    let model = EnergyModel::load(model_path, None)?;
    let grid = energy_grid(setup, &model, &inputs.grid).map_err(at(model_path))?;
    let files = render(&grid, out, What::Energy.stem())?;
    let (lo, hi) = grid.range();
    let feasible = grid.feasible.iter().filter(|&&f| f).count();
    let predicted = (0..grid.energy.len())
        .filter(|&i| grid.predicted(i))
        .count();
    let json = serde_json::json!({
        "grasp": grid.grasp,
        "placement": grid.placement,
        "yaw_deg": grid.yaw.to_degrees(),
        "cells": [grid.xs.len(), grid.ys.len()],
        "cell_m": grid.cell,
        "h_f": grid.h_f,
        "energy_range": [lo, hi],
        "feasible_cells": feasible,
        "predicted_cells": predicted,
        "agreement": grid.agreement(),
        "workspace_agreement": grid.workspace_agreement(),
    });
    let text = format!(
        "grasp {}: {feasible} of {} cells feasible, {predicted} predicted (E < h_f = {:.3}), {:.1} % agree ({:.1} % in the workspace)",
        grid.grasp,
        grid.energy.len(),
        grid.h_f,
        100.0 * grid.agreement(),
        100.0 * grid.workspace_agreement()
    );
    Ok((files, json, text))
}

fn timing(inputs: &Inputs, out: &Path) -> Result<Made, PlotError> {
    if inputs.table1.is_empty() {
        return Err(PlotError::Argument(
            "plot timing needs --table1 FILE (table1.json or `bench shared --json` output), one or more"
                .into(),
        ));
    }
    let fig = TimingFigure {
        series: timing_series(inputs.table1)?,
    };
    let files = render(&fig, out, What::Timing.stem())?;
    let text = fig
        .series
        .iter()
        .map(|s| {
            let pts: Vec<String> = s
                .points
                .iter()
                .map(|(n, t)| format!("{n}: {t:.2} ms"))
                .collect();
            format!("{} {}", s.method, pts.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ");
    Ok((files, serde_json::json!({ "series": fig.series }), text))
}

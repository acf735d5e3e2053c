//! The energy map: one grasp's energy over a grid of object positions on the table, at a fixed
//! placement and yaw, beside its analytic feasibility (IK and collision,
//! [`crate::feasibility::Checker::reach`]) at the same poses, computed in parallel.

use rayon::prelude::*;

use crate::collision::Scratch;
use crate::geometry::poses::TablePose;
use crate::grasps::GraspSet;
use crate::learning::encoding::{Candidates, Encoding};
use crate::learning::model::EnergyModel;
use crate::learning::predict::EnergyScorer;
use crate::plots::PlotError;
use crate::plots::energy::EnergyGrid;
use crate::setup::Setup;

/// Which slice of the pose space to map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// Grasp id (its index in the scenario's grasp set); `None`: the grasp of lowest mean
    /// energy over the workspace, the one the model thinks most often feasible.
    pub grasp: Option<usize>,
    /// Stable placement index (the model's placement order, most probable first).
    pub placement: usize,
    /// Yaw about the vertical, radians.
    pub yaw: f64,
    /// Cells along the longer side of the mapped region.
    pub cells: usize,
}

/// Maps `model`'s energy of `spec.grasp` and its true feasibility over the scenario's workspace
/// and table (the bounding box of both, metres, world frame).
pub fn energy_grid(
    setup: &Setup,
    model: &EnergyModel,
    spec: &GridSpec,
) -> Result<EnergyGrid, PlotError> {
    let grasps = setup.grasps()?;
    if model.meta.grasp_hash != grasps.hash_hex() {
        return Err(PlotError::Model(format!(
            "trained on grasp set {}, the scenario's is {}",
            model.meta.grasp_hash,
            grasps.hash_hex()
        )));
    }
    if grasps.is_empty() {
        return Err(PlotError::Argument(
            "the scenario has no grasp candidates to map".into(),
        ));
    }
    let enc = &model.meta.encoding;
    if enc.pair {
        return Err(PlotError::Model(
            "a pair (D) model: the energy map needs the feasibility model".into(),
        ));
    }
    let placements = setup.placements()?;
    // a model without the placement one-hot (one trained across objects) has no count
    if enc.object_pose && enc.placements != 0 && enc.placements != placements.len() {
        return Err(PlotError::Model(format!(
            "trained on {} placements, the scenario's object has {}",
            enc.placements,
            placements.len()
        )));
    }
    let placement = placements.get(spec.placement).ok_or_else(|| {
        PlotError::Argument(format!(
            "--placement {}: the object has {} placements",
            spec.placement,
            placements.len()
        ))
    })?;
    if !spec.yaw.is_finite() {
        return Err(PlotError::Argument("--yaw is not finite".into()));
    }
    if spec.cells < 2 {
        return Err(PlotError::Argument("--cells must be at least 2".into()));
    }

    let ws = &setup.loaded.scenario.sampling.workspace;
    let workspace = [ws.x[0], ws.x[1], ws.y[0], ws.y[1]];
    let table = setup.loaded.scenario.scene.table.as_ref().map(|t| {
        let (hx, hy) = (t.size[0] / 2.0, t.size[1] / 2.0);
        [
            t.center[0] - hx,
            t.center[0] + hx,
            t.center[1] - hy,
            t.center[1] + hy,
        ]
    });
    let region = table.map_or(workspace, |t| {
        [
            t[0].min(workspace[0]),
            t[1].max(workspace[1]),
            t[2].min(workspace[2]),
            t[3].max(workspace[3]),
        ]
    });
    // a margin, so that the outlines stand clear of the map's edge
    let m = 0.04 * (region[1] - region[0]).max(region[3] - region[2]);
    let region = [region[0] - m, region[1] + m, region[2] - m, region[3] + m];
    let longer = (region[1] - region[0]).max(region[3] - region[2]);
    let cell = longer / spec.cells as f64;
    if cell.is_nan() || cell <= 0.0 {
        return Err(PlotError::Argument(
            "the workspace and table are empty: nothing to map".into(),
        ));
    }
    let nx = ((region[1] - region[0]) / cell).round().max(1.0) as usize;
    let ny = ((region[3] - region[2]) / cell).round().max(1.0) as usize;
    let centre = |lo: f64, i: usize| lo + (i as f64 + 0.5) * cell;
    let xs: Vec<f64> = (0..nx).map(|i| centre(region[0], i)).collect();
    let ys: Vec<f64> = (0..ny).map(|i| centre(region[2], i)).collect();
    let poses: Vec<(crate::math::Iso, usize)> = ys
        .iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .map(|(x, y)| {
            let tp = TablePose {
                placement: spec.placement,
                x,
                y,
                yaw: spec.yaw,
            };
            (tp.iso(&placement.pose), spec.placement)
        })
        .collect();

    let id = match spec.grasp {
        Some(g) if g >= grasps.len() => {
            return Err(PlotError::Argument(format!(
                "--grasp {g}: the scenario has {} grasps",
                grasps.len()
            )));
        }
        Some(g) => g,
        None => favourite(setup, model, grasps, &poses, &xs, &ys, &workspace)?,
    };
    let grasp = grasps.grasps[id].clone();
    let one = GraspSet {
        grasps: vec![grasp.clone()],
    };
    let geometry = patches(setup, enc, &one)?;
    let cands = Candidates {
        grasps: &one,
        geometry: &geometry,
    };
    let scorer = EnergyScorer::new(model.mlp.clone(), enc.clone(), cands)
        .map_err(|e| PlotError::Model(e.to_string()))?;
    let energy = scorer.energies(&poses);

    let (kin, scene) = setup.ecs_resources();
    let clear = !scene.world.gripper_touches_object(&grasp.pose, grasp.width);
    let checker = scene.checker(&kin);
    let feasible: Vec<bool> = poses
        .par_iter()
        .map_init(Scratch::default, |scratch, (object, _)| {
            checker
                .reach(object, &grasp.pose, grasp.width, clear, scratch)
                .is_some()
        })
        .collect();
    Ok(EnergyGrid {
        grasp: id,
        placement: spec.placement,
        yaw: spec.yaw,
        xs,
        ys,
        cell,
        energy,
        feasible,
        h_f: model.meta.thresholds.h_f,
        workspace,
        table,
    })
}

/// The candidates' geometry patches, when the model reads them.
fn patches(setup: &Setup, enc: &Encoding, grasps: &GraspSet) -> Result<Vec<f32>, PlotError> {
    setup.geometry(enc, grasps).ok_or_else(|| {
        PlotError::Model("the model reads the object's shape: the scenario has no object".into())
    })
}

/// Poses the default grasp is chosen on, at most.
const CHOICE_POSES: usize = 200;

/// The grasp of lowest mean energy over the grid cells inside the workspace (up to
/// [`CHOICE_POSES`] of them, evenly spread), lowest id on ties.
fn favourite(
    setup: &Setup,
    model: &EnergyModel,
    grasps: &GraspSet,
    poses: &[(crate::math::Iso, usize)],
    xs: &[f64],
    ys: &[f64],
    ws: &[f64; 4],
) -> Result<usize, PlotError> {
    let inside: Vec<(crate::math::Iso, usize)> = poses
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            let (x, y) = (xs[i % xs.len()], ys[i / xs.len()]);
            x >= ws[0] && x <= ws[1] && y >= ws[2] && y <= ws[3]
        })
        .map(|(_, p)| *p)
        .collect();
    let pool = if inside.is_empty() { poses } else { &inside };
    let step = pool.len().div_ceil(CHOICE_POSES).max(1);
    let chosen: Vec<_> = pool.iter().step_by(step).copied().collect();
    let geometry = patches(setup, &model.meta.encoding, grasps)?;
    let cands = Candidates {
        grasps,
        geometry: &geometry,
    };
    let scorer = EnergyScorer::new(model.mlp.clone(), model.meta.encoding.clone(), cands)
        .map_err(|e| PlotError::Model(e.to_string()))?;
    let e = scorer.energies(&chosen);
    let n = grasps.len();
    // the same poses for every grasp: the total orders as the mean
    let total = |g: usize| (0..chosen.len()).map(|i| e[i * n + g] as f64).sum::<f64>();
    Ok((0..n)
        .min_by(|&a, &b| total(a).total_cmp(&total(b)).then(a.cmp(&b)))
        .unwrap_or(0))
}

//! Checks of a parsed scenario that need no file beyond it: ranges, finiteness, and the fields
//! that depend on each other. What needs the robot or the mesh (a seed's length against the
//! chain, say) is checked when the [`crate::setup::Setup`] is built.

use super::{ConfigSpec, GraspSource, LoadedScenario, ScenarioError, check_jaw};
use crate::validate::FieldError;

impl LoadedScenario {
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        let s = &self.scenario;
        if !s.gripper.mount.finite() {
            return Err(self.invalid("gripper.mount", "not finite"));
        }
        if s.gripper.preset.is_none() && s.gripper.params.is_none() {
            return Err(self.invalid("gripper", "give a preset (wrs, robotiq2f85) or params"));
        }
        let m = s.collision.margin;
        if !(m.is_finite() && m >= 0.0) {
            return Err(self.invalid("collision.margin", format!("must be >= 0, got {m}")));
        }
        if let Some(t) = &s.scene.table
            && !(t.size.iter().all(|v| v.is_finite() && *v > 0.0)
                && t.center.iter().all(|v| v.is_finite()))
        {
            return Err(self.invalid("scene.table", "sizes must be positive and finite"));
        }
        for (i, o) in s.scene.obstacles.iter().enumerate() {
            if !o.pose.finite() {
                return Err(self.invalid(&format!("scene.obstacles[{i}].pose"), "not finite"));
            }
        }
        let gripper = self.gripper_params()?;
        for (i, t) in s.targets.iter().enumerate() {
            if !t.pose.finite() {
                return Err(self.invalid(&format!("targets[{i}].pose"), "not finite"));
            }
            if let Some(w) = t.jaw {
                check_jaw(&gripper, w)
                    .map_err(|m| self.invalid(&format!("targets[{i}].jaw"), m))?;
            }
        }
        if let Some(o) = &s.object {
            if !(o.scale.is_finite() && o.scale > 0.0) {
                return Err(
                    self.invalid("object.scale", format!("must be positive, got {}", o.scale))
                );
            }
            if o.pose.is_some_and(|p| !p.finite()) || o.transform.is_some_and(|p| !p.finite()) {
                return Err(self.invalid("object.pose", "not finite"));
            }
            if !(o.density.is_finite() && o.density > 0.0) {
                return Err(self.invalid(
                    "object.density",
                    format!("must be positive, got {}", o.density),
                ));
            }
            self.options("object.placements", o.placements.validate())?;
            self.options("object.physics", o.physics.validate())?;
        }
        self.validate_robot()?;
        if let Some(GraspSource::Sample(o)) = &s.grasps {
            self.options(
                "grasps",
                o.validate()
                    .map_err(|e| FieldError::new(e.field, e.message)),
            )?;
        }
        self.options("collision.acm", s.collision.acm.validate())?;
        self.options("sampling", s.sampling.validate())?;
        self.options("dataset", s.dataset.validate())?;
        self.options("regrasp", s.regrasp.validate())?;
        self.validate_learning()
    }

    /// An options struct's [`FieldError`], placed at `prefix` in this file.
    fn options(&self, prefix: &str, r: Result<(), FieldError>) -> Result<(), ScenarioError> {
        r.map_err(|e| self.invalid(&format!("{prefix}.{}", e.field), e.message))
    }

    /// What can be checked of the robot without loading it (its length is checked against the
    /// chain in [`LoadedScenario::robot`]).
    fn validate_robot(&self) -> Result<(), ScenarioError> {
        let r = &self.scenario.robot;
        match &r.seed_config {
            Some(ConfigSpec::Values(q)) if q.iter().any(|v| !v.is_finite()) => {
                return Err(self.invalid("robot.seed_config", "not finite"));
            }
            Some(ConfigSpec::Named(name)) if r.srdf.is_none() => {
                return Err(self.invalid(
                    "robot.seed_config",
                    format!("'{name}' names a group state, but the scenario has no robot.srdf"),
                ));
            }
            _ => {}
        }
        if r.group.is_some() && r.srdf.is_none() {
            return Err(self.invalid("robot.group", "needs robot.srdf"));
        }
        if let Some((p, o)) = r.analytic_tolerance
            && !(p.is_finite() && p >= 0.0 && o.is_finite() && o >= 0.0)
        {
            return Err(self.invalid(
                "robot.analytic_tolerance",
                format!("(metres, radians) must both be >= 0 and finite, got ({p}, {o})"),
            ));
        }
        self.options("robot.numeric", r.numeric.validate())
    }

    fn validate_learning(&self) -> Result<(), ScenarioError> {
        let l = &self.scenario.learning;
        if l.hidden.is_empty() || l.hidden.contains(&0) {
            return Err(self.invalid("learning.hidden", "give one or more positive widths"));
        }
        if !(l.object_grasp || l.world_grasp) {
            return Err(self.invalid(
                "learning.object_grasp",
                "with world_grasp off too, rows would not say which grasp they score",
            ));
        }
        for (name, v) in [
            ("learning.learning_rate", l.learning_rate),
            ("learning.temperature", l.temperature),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(self.invalid(name, format!("must be positive, got {v}")));
            }
        }
        for (name, v) in [
            ("learning.weight_decay", l.weight_decay),
            ("learning.alpha", l.alpha),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(self.invalid(name, format!("must be >= 0, got {v}")));
            }
        }
        if !(0.0..1.0).contains(&l.dropout) {
            return Err(self.invalid(
                "learning.dropout",
                format!("must be in [0, 1), got {}", l.dropout),
            ));
        }
        if l.batch < 2 {
            return Err(self.invalid("learning.batch", "must be at least 2"));
        }
        if !(l.object_pose || l.world_grasp) {
            return Err(self.invalid(
                "learning.object_pose",
                "with world_grasp off too, rows would not say where the grasp is",
            ));
        }
        if let Some(g) = &l.geometry {
            g.validate()
                .map_err(|m| self.invalid("learning.geometry", m))?;
        }
        if l.grasps_per_pose == Some(0) {
            return Err(self.invalid("learning.grasps_per_pose", "must be at least 1"));
        }
        let e = &self.scenario.experiment;
        if let Some(f) = e.fractions.iter().find(|f| !(**f > 0.0 && **f <= 1.0)) {
            return Err(self.invalid(
                "experiment.fractions",
                format!("each must be in (0, 1], got {f}"),
            ));
        }
        if e.widths.contains(&0) {
            return Err(self.invalid("experiment.widths", "widths must be positive"));
        }
        if e.candidate_sets.contains(&0) {
            return Err(self.invalid("experiment.candidate_sets", "sizes must be positive"));
        }
        if e.grasp_pool == Some(0) {
            return Err(self.invalid("experiment.grasp_pool", "must be at least 1"));
        }
        if e.trials == 0 {
            return Err(self.invalid("experiment.trials", "must be at least 1"));
        }
        self.options("execution", self.scenario.execution.validate())?;
        self.scenario
            .planning
            .validate()
            .map_err(|e| self.invalid(&format!("planning.{}", e.field), e.message))
    }
}

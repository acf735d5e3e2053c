//! Each joint's velocity and acceleration limits and the scaling factors a plan keeps, resolved
//! from the planner's overrides, MoveIt's `joint_limits.yaml`, the URDF and stated defaults (see
//! [`resolve`]).

use super::{OptionsError, PlanningOptions};
use crate::robot::{Chain, MoveitLimits};

/// The velocity limit of a joint that no source limits (rad/s; m/s for a prismatic joint): pi,
/// this planner's limit for every joint before limits were read from the robot. MoveIt's TOTG
/// (time_optimal_trajectory_generation.cpp) used 1 rad/s and 1 rad/s^2 with a warning until
/// MoveIt 2 (#1794, December 2022), which refuses to time a trajectory for such a joint.
pub const DEFAULT_VELOCITY: f64 = std::f64::consts::PI;

/// The acceleration limit of a joint that no source limits (rad/s^2; m/s^2 for a prismatic
/// joint): 6, this planner's limit before limits were read from the robot (a URDF has none).
pub const DEFAULT_ACCELERATION: f64 = 6.0;

/// Where a joint's limit came from, highest precedence first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitSource {
    /// The scenario's `planning.velocity` / `planning.acceleration`.
    Scenario,
    /// The `joint_limits.yaml`, where `has_*_limits: true` and the maximum is > 0.
    Yaml,
    /// The URDF's `<limit velocity>`, where > 0 (velocity only: a URDF has no acceleration).
    Urdf,
    /// [`DEFAULT_VELOCITY`] or [`DEFAULT_ACCELERATION`], with a warning.
    Default,
}

/// Where a scaling factor came from, highest precedence first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ScalingSource {
    /// The request's `velocity_scaling` / `acceleration_scaling`.
    Request,
    /// The `joint_limits.yaml`'s `default_*_scaling_factor`.
    Yaml,
    /// 1: the limits as they are.
    Default,
}

/// One kind of limit (velocity or acceleration) for every joint of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The unscaled limit of each joint, chain order, > 0 and finite.
    pub limits: Vec<f64>,
    /// Where each came from.
    pub sources: Vec<LimitSource>,
    /// The factor the limits are scaled by, in (0, 1].
    pub scaling: f64,
    /// Where the scaling factor came from.
    pub scaling_source: ScalingSource,
}

impl Resolved {
    /// Each joint's limit times the scaling factor: what the trajectory must respect.
    pub fn scaled(&self) -> Vec<f64> {
        self.limits.iter().map(|v| v * self.scaling).collect()
    }
}

/// Every joint's velocity and acceleration limits, where they came from, and what the
/// resolution warns about.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedLimits {
    /// Chain order.
    pub joints: Vec<String>,
    /// rad/s (m/s for a prismatic joint).
    pub velocity: Resolved,
    /// rad/s^2 (m/s^2).
    pub acceleration: Resolved,
    /// One line each: defaults used, and what the yaml gives that is ignored.
    pub warnings: Vec<String>,
}

impl ResolvedLimits {
    /// The scaled (velocity, acceleration) limits, chain order: what the time parameterisation
    /// must respect.
    pub fn scaled(&self) -> (Vec<f64>, Vec<f64>) {
        (self.velocity.scaled(), self.acceleration.scaled())
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Velocity,
    Acceleration,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Self::Velocity => "velocity",
            Self::Acceleration => "acceleration",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Self::Velocity => "rad/s",
            Self::Acceleration => "rad/s^2",
        }
    }

    fn default(self) -> f64 {
        match self {
            Self::Velocity => DEFAULT_VELOCITY,
            Self::Acceleration => DEFAULT_ACCELERATION,
        }
    }

    /// Where a limit of this kind could have come from but did not, for the default's warning.
    fn sources_tried(self) -> &'static str {
        match self {
            Self::Velocity => "no override, joint_limits.yaml or URDF velocity > 0",
            Self::Acceleration => "no override or joint_limits.yaml gives one; a URDF has none",
        }
    }
}

/// Resolves every joint's velocity and acceleration limits and the scaling factors; pure.
///
/// Per joint, highest precedence first:
/// 1. `opts.velocity` / `opts.acceleration` (one value for all joints or one per joint);
/// 2. the yaml's entry for the joint, where `has_*_limits: true` and `max_*` > 0;
/// 3. the URDF's `<limit velocity>`, where > 0 (velocity only);
/// 4. [`DEFAULT_VELOCITY`] (pi rad/s) or [`DEFAULT_ACCELERATION`] (6 rad/s^2), with a warning
///    naming the joint and the value (one line for all joints when all use it).
///
/// The scaling factors, each in (0, 1]: `opts.velocity_scaling` / `opts.acceleration_scaling`
/// (per request, like MoveIt's `max_velocity_scaling_factor`); else the yaml's
/// `default_*_scaling_factor`; else 1.
///
/// Yaml entries of joints the chain lacks (a gripper's) are ignored, and so are their warnings.
/// Fails when `opts` does not validate or an override has a length other than the chain's.
pub fn resolve(
    chain: &Chain,
    yaml: Option<&MoveitLimits>,
    opts: &PlanningOptions,
) -> Result<ResolvedLimits, OptionsError> {
    opts.validate()?;
    let mut warnings: Vec<String> = yaml.map(|y| y.warnings.clone()).unwrap_or_default();
    for j in &chain.joints {
        if let Some(entry) = yaml.and_then(|y| y.joint(&j.name)) {
            warnings.extend(entry.warnings.iter().cloned());
        }
    }
    let velocity = resolve_kind(chain, yaml, opts, Kind::Velocity, &mut warnings)?;
    let acceleration = resolve_kind(chain, yaml, opts, Kind::Acceleration, &mut warnings)?;
    Ok(ResolvedLimits {
        joints: chain.joint_names(),
        velocity,
        acceleration,
        warnings,
    })
}

fn resolve_kind(
    chain: &Chain,
    yaml: Option<&MoveitLimits>,
    opts: &PlanningOptions,
    kind: Kind,
    warnings: &mut Vec<String>,
) -> Result<Resolved, OptionsError> {
    let (over, request, file_factor) = match kind {
        Kind::Velocity => (
            &opts.velocity,
            opts.velocity_scaling,
            yaml.and_then(|y| y.default_velocity_scaling_factor),
        ),
        Kind::Acceleration => (
            &opts.acceleration,
            opts.acceleration_scaling,
            yaml.and_then(|y| y.default_acceleration_scaling_factor),
        ),
    };
    let over = over
        .as_ref()
        .map(|l| l.per_joint(chain.dof(), kind.name()))
        .transpose()?;
    let (limits, sources): (Vec<f64>, Vec<LimitSource>) = chain
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let entry = yaml.and_then(|y| y.joint(&j.name));
            let from_yaml = entry.and_then(|e| match kind {
                Kind::Velocity => e.velocity(),
                Kind::Acceleration => e.acceleration(),
            });
            let from_urdf = match kind {
                Kind::Velocity => Some(j.velocity).filter(|v| *v > 0.0),
                Kind::Acceleration => None,
            };
            if let Some(v) = over.as_ref().map(|o| o[i]) {
                (v, LimitSource::Scenario)
            } else if let Some(v) = from_yaml {
                (v, LimitSource::Yaml)
            } else if let Some(v) = from_urdf {
                (v, LimitSource::Urdf)
            } else {
                (kind.default(), LimitSource::Default)
            }
        })
        .unzip();
    warn_defaults(chain, &sources, kind, warnings);
    let (scaling, scaling_source) = match (request, file_factor) {
        (Some(f), _) => (f, ScalingSource::Request),
        (None, Some(f)) => (f, ScalingSource::Yaml),
        (None, None) => (1.0, ScalingSource::Default),
    };
    Ok(Resolved {
        limits,
        sources,
        scaling,
        scaling_source,
    })
}

/// One warning for the joints on the default: one line when all are, else one per joint.
fn warn_defaults(chain: &Chain, sources: &[LimitSource], kind: Kind, warnings: &mut Vec<String>) {
    let on_default: Vec<&str> = chain
        .joints
        .iter()
        .zip(sources)
        .filter(|(_, s)| **s == LimitSource::Default)
        .map(|(j, _)| j.name.as_str())
        .collect();
    let tail = format!(
        "no {} limit ({}): using the default {:.4} {}",
        kind.name(),
        kind.sources_tried(),
        kind.default(),
        kind.unit()
    );
    if on_default.len() == chain.dof() && chain.dof() > 1 {
        warnings.push(format!("every joint ({}): {tail}", on_default.join(", ")));
    } else {
        warnings.extend(on_default.iter().map(|n| format!("joint '{n}': {tail}")));
    }
}

//! Scenario files (RON): what a run loads and does. Paths inside resolve relative to the file.
//!
//! Every struct refuses unknown fields, so a typo is an error that names the field, the file, the
//! line and the column, rather than a setting silently ignored.

use std::path::{Path, PathBuf};

use crate::collision::{
    AcmOptions, CollisionError, CollisionWorld, MeshMode, Obstacle, ObstacleShape, Table,
};
use crate::geometry::poses::MAX_POSES;
use crate::geometry::{Gripper, GripperParams, GripperPreset};
use crate::math::{Iso, iso_from_xyz_rpy};
use crate::robot::{
    ChainSpec, IkKind, IkSolver, MoveitLimits, NumericOptions, PackageMap, ResolvedLimits,
    RobotError, Srdf, UrdfRobot, joint_limits,
};
use crate::validate::{self, FieldError};

/// A whole run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub robot: RobotSpec,
    #[serde(default)]
    pub gripper: GripperSpec,
    #[serde(default)]
    pub scene: SceneSpec,
    #[serde(default)]
    pub collision: CollisionSpec,
    /// The object to grasp, when the scenario has one.
    #[serde(default)]
    pub object: Option<ObjectSpec>,
    /// The grasp candidates G0.
    #[serde(default)]
    pub grasps: Option<GraspSource>,
    /// How object poses are drawn on the table.
    #[serde(default)]
    pub sampling: PoseSampling,
    /// Planned data for the learning stages: sizes, chunking, output.
    #[serde(default)]
    pub dataset: crate::dataset::DatasetSpec,
    /// How the energy model is trained.
    #[serde(default)]
    pub learning: crate::learning::train::TrainOptions,
    /// What the `experiment` commands run.
    #[serde(default)]
    pub experiment: crate::experiment::ExperimentOptions,
    /// The motion planner's settings (RRT-Connect, Cartesian segments, timing, attempts).
    #[serde(default)]
    pub planning: crate::planning::PlanningOptions,
    /// What `run` does, in order (default: `[targets]`).
    #[serde(default = "default_stages")]
    pub stages: Vec<StageName>,
    /// TCP poses to reach (world frame), for runs that solve IK at given targets.
    #[serde(default)]
    pub targets: Vec<TargetSpec>,
    /// Master seed; each random stage derives its own from it.
    #[serde(default)]
    pub seed: u64,
}

/// The arm.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// URDF file, relative to the scenario.
    pub urdf: PathBuf,
    /// ROS packages for `package://` mesh names, folders relative to the scenario.
    #[serde(default)]
    pub packages: PackageMap,
    #[serde(default)]
    pub base: Option<String>,
    #[serde(default)]
    pub tip: Option<String>,
    /// MoveIt SRDF file, relative to the scenario: its planning group's chain gives `base` and
    /// `tip` when they are not given (and must agree with them when they are), its group states
    /// are start configurations by name, and its `disable_collisions` pairs are exempt from
    /// self-collision checks on top of the sampled matrix (see `collision::acm`).
    #[serde(default)]
    pub srdf: Option<PathBuf>,
    /// The SRDF's planning group (default: its only group with a chain).
    #[serde(default)]
    pub group: Option<String>,
    #[serde(default)]
    pub ik: IkKind,
    #[serde(default)]
    pub numeric: NumericOptions,
    /// Accuracy of closed-form solutions, (metres, radians), each >= 0: unpolished solutions are
    /// returned when the URDF's rounding error is within it (default: polish to 1e-10).
    #[serde(default)]
    pub analytic_tolerance: Option<(f64, f64)>,
    /// The configuration IK solutions are sorted against (and numeric IK starts from): joint
    /// values, or the name of a group state in `srdf`.
    #[serde(default)]
    pub seed_config: Option<ConfigSpec>,
    /// MoveIt's `joint_limits.yaml` for the robot, relative to the scenario: velocity and
    /// acceleration limits and default scaling factors, below `planning.velocity` and
    /// `planning.acceleration` and above the URDF (see [`crate::robot::joint_limits::resolve`]).
    #[serde(default)]
    pub joint_limits: Option<PathBuf>,
    /// How URDF collision meshes become shapes (`primitives`: boxes and cylinders fitted to hold
    /// every triangle of each link's mesh).
    #[serde(default)]
    pub mesh_mode: MeshMode,
    /// A URDF of primitives for the same links (say, ours for an official mesh description),
    /// relative to the scenario: checks run on its primitives, measured at load against the
    /// main URDF's collision meshes.
    #[serde(default)]
    pub collision_urdf: Option<PathBuf>,
    /// Grow `collision_urdf`'s primitives until they hold every triangle of the meshes (default);
    /// `false` keeps them as given, and only reports how far the meshes stick out.
    #[serde(default = "yes")]
    pub grow_primitives: bool,
}

fn yes() -> bool {
    true
}

/// A configuration as a scenario or the command line gives it: joint values (radians or metres),
/// or the name of a group state of the robot's SRDF (`robot.srdf`, its planning group).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum ConfigSpec {
    Values(Vec<f64>),
    Named(String),
}

impl<'de> serde::Deserialize<'de> for ConfigSpec {
    // by hand rather than untagged: serde's untagged error does not say what was expected
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = ConfigSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of joint values or the name of a group state of robot.srdf")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ConfigSpec, E> {
                Ok(ConfigSpec::Named(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<ConfigSpec, A::Error> {
                let mut q = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    q.push(v);
                }
                Ok(ConfigSpec::Values(q))
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl std::str::FromStr for ConfigSpec {
    type Err = String;

    /// Comma-separated joint values, or a state's name (anything that does not start like a
    /// number).
    fn from_str(s: &str) -> Result<Self, String> {
        let t = s.trim();
        let numeric = t.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c));
        if !numeric {
            return if t.is_empty() || t.contains(',') {
                Err(format!(
                    "expected comma-separated joint values or a group state's name, got '{s}'"
                ))
            } else {
                Ok(Self::Named(t.to_string()))
            };
        }
        t.split(',')
            .map(|v| match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(format!("'{v}' is not a finite number")),
            })
            .collect::<Result<_, _>>()
            .map(Self::Values)
    }
}

/// The gripper: a preset, or explicit parameters, and its mount on the flange.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperSpec {
    #[serde(default)]
    pub preset: Option<GripperPreset>,
    /// Overrides the preset when given.
    #[serde(default)]
    pub params: Option<GripperParams>,
    /// Overrides the preset's (or params') `grasp_clearance` (metres).
    #[serde(default)]
    pub grasp_clearance: Option<f64>,
    /// Gripper frame in the flange frame.
    #[serde(default)]
    pub mount: PoseSpec,
}

impl Default for GripperSpec {
    fn default() -> Self {
        Self {
            preset: Some(GripperPreset::Wrs),
            params: None,
            grasp_clearance: None,
            mount: PoseSpec::default(),
        }
    }
}

/// A pose as URDF writes one: translation (metres) and fixed-axis roll, pitch, yaw (radians).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    #[serde(default)]
    pub xyz: [f64; 3],
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl PoseSpec {
    pub fn iso(&self) -> Iso {
        iso_from_xyz_rpy(self.xyz, self.rpy)
    }

    fn finite(&self) -> bool {
        self.xyz.iter().chain(&self.rpy).all(|v| v.is_finite())
    }
}

/// Table and obstacles.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    #[serde(default = "default_table")]
    pub table: Option<Table>,
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
}

fn default_table() -> Option<Table> {
    Some(Table::default())
}

impl Default for SceneSpec {
    fn default() -> Self {
        Self {
            table: default_table(),
            obstacles: Vec::new(),
        }
    }
}

/// One fixed obstacle.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    pub name: String,
    pub shape: ObstacleShape,
    #[serde(default)]
    pub pose: PoseSpec,
}

/// The object: a mesh file in its own frame, and where it stands for runs that place it once.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// STL or OBJ file, relative to the scenario.
    pub mesh: PathBuf,
    /// Factor from file units to metres.
    #[serde(default = "one")]
    pub scale: f64,
    /// Collision shape: the convex hull by default.
    #[serde(default)]
    pub mesh_mode: MeshMode,
    /// Moves the scaled mesh into the object frame.
    #[serde(default)]
    pub transform: Option<PoseSpec>,
    /// Uniform density, kg/m^3 (mass properties; the centre of mass decides the placements).
    #[serde(default = "water")]
    pub density: f64,
    /// Object pose in the world (for `check-collision` and `run` targets).
    #[serde(default)]
    pub pose: Option<PoseSpec>,
    /// How stable placements are found and filtered.
    #[serde(default)]
    pub placements: crate::geometry::placement::PlacementOptions,
    /// The drop test each placement must pass (friction, tolerance, collider).
    #[serde(default)]
    pub physics: crate::physics::DropOptions,
}

fn one() -> f64 {
    1.0
}

fn water() -> f64 {
    1000.0
}

/// Object poses: a stable placement moved in SE(2) over the workspace.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseSampling {
    pub workspace: crate::geometry::poses::Workspace,
    pub method: crate::geometry::poses::SampleMethod,
    /// Poses the `poses` stage draws (before those that overlap an obstacle are dropped), 0 to
    /// [`MAX_POSES`].
    pub count: usize,
    /// (initial, goal) pairs the `shared` stage answers, taken in order from the kept poses, 0 to
    /// [`MAX_POSES`] / 2.
    pub pairs: usize,
}

impl PoseSampling {
    /// The workspace's ranges and the counts' limits.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.workspace
            .validate()
            .map_err(|e| e.within("workspace"))?;
        validate::count("count", self.count, 0, MAX_POSES)?;
        validate::count("pairs", self.pairs, 0, MAX_POSES / 2)
    }
}

/// The stages a run can do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageName {
    /// Stable placements of the object, each dropped in rapier (`placements.json`).
    Placements,
    /// The grasp candidate set (`grasps.ron` and `grasps.csv`).
    Grasps,
    /// Object poses on the table (`poses.json`).
    Poses,
    /// The feasible mask of every grasp at every kept pose (`labels.npy`, poses x grasps, u8);
    /// needs the poses stage.
    Label,
    /// Shared grasps (method A) of pose pairs (`shared.json`); needs the poses stage.
    Shared,
    /// A pick-and-place motion for each of those pairs with method A, from the robot's seed
    /// configuration (`plans.json`: the trajectories); needs the poses stage.
    Plan,
    /// Planned data (see `dataset`), into `--out DIR/dataset` or `dataset.out`.
    Dataset,
    /// IK and collision at the scenario's TCP targets.
    Targets,
}

fn default_stages() -> Vec<StageName> {
    vec![StageName::Targets]
}

/// A seed for one random stage, derived from the scenario's master seed and the stage's name, so
/// that stages draw independent streams and a new stage never shifts another's.
pub fn stage_seed(master: u64, stage: &str) -> u64 {
    stage.bytes().fold(
        0xcbf2_9ce4_8422_2325u64 ^ master.wrapping_mul(0x9e37_79b9_7f4a_7c15),
        |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3),
    )
}

/// Where the grasp candidates come from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum GraspSource {
    /// Antipodal sampling on the object's mesh.
    Sample(crate::grasps::AntipodalOptions),
    /// A grasp file (`.ron` or the paper's `.csv`), relative to the scenario.
    File(PathBuf),
}

/// Collision settings.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionSpec {
    /// Safety margin, metres: closer than this counts as a collision.
    #[serde(default)]
    pub margin: f64,
    #[serde(default)]
    pub acm: AcmOptions,
}

/// A TCP target (world frame) and the jaw opening to check it with.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    #[serde(default)]
    pub name: Option<String>,
    pub pose: PoseSpec,
    /// Jaw opening, metres, within the gripper's `[jaw_min, jaw_max]`; default: fully open.
    #[serde(default)]
    pub jaw: Option<f64>,
}

/// Refuses a jaw opening outside the gripper's range `[jaw_min, jaw_max]` (or NaN).
pub fn check_jaw(params: &GripperParams, w: f64) -> Result<(), String> {
    if (params.jaw_min..=params.jaw_max).contains(&w) {
        Ok(())
    } else {
        Err(format!(
            "jaw {w} m is outside the gripper's range [{}, {}]",
            params.jaw_min, params.jaw_max
        ))
    }
}

/// Why a scenario could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}:{col}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        col: usize,
        message: String,
    },
    #[error("{path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Model(#[from] crate::learning::model::ModelError),
    #[error("{path}: {source}")]
    Collision {
        path: PathBuf,
        source: CollisionError,
    },
}

/// A scenario and the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedScenario {
    pub scenario: Scenario,
    pub path: PathBuf,
}

impl LoadedScenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses scenario text; `path` names it in errors and anchors relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        // implicit Some: optional fields are written as plain values
        let scenario: Scenario = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| ScenarioError::Syntax {
                path: path.to_path_buf(),
                line: e.span.start.line,
                col: e.span.start.col,
                message: e.code.to_string(),
            })?;
        let loaded = Self {
            scenario,
            path: path.to_path_buf(),
        };
        loaded.validate()?;
        Ok(loaded)
    }

    /// An error about one field of this scenario.
    pub fn invalid_field(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        self.invalid(field, message)
    }

    fn invalid(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.clone(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    fn validate(&self) -> Result<(), ScenarioError> {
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
        let gripper = self.gripper()?;
        for (i, t) in s.targets.iter().enumerate() {
            if !t.pose.finite() {
                return Err(self.invalid(&format!("targets[{i}].pose"), "not finite"));
            }
            if let Some(w) = t.jaw {
                check_jaw(&gripper.params, w)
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
        if e.trials == 0 {
            return Err(self.invalid("experiment.trials", "must be at least 1"));
        }
        self.scenario
            .planning
            .validate()
            .map_err(|e| self.invalid(&format!("planning.{}", e.field), e.message))
    }

    /// The folder relative paths are taken from.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }

    /// Resolves a path written in the scenario.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir().join(p)
        }
    }

    /// Reads the object meshes (the `object`'s and Table IV's `experiment.objects`) given by a
    /// relative path from `dir` instead of the scenario's folder: for scenarios over meshes that
    /// are not ours to ship, whose folder is given on the command line.
    pub fn with_mesh_dir(mut self, dir: &Path) -> Self {
        let rebase = |o: &mut ObjectSpec| {
            if o.mesh.is_relative() {
                o.mesh =
                    std::path::absolute(dir.join(&o.mesh)).unwrap_or_else(|_| dir.join(&o.mesh));
            }
        };
        if let Some(o) = &mut self.scenario.object {
            rebase(o);
        }
        self.scenario
            .experiment
            .objects
            .iter_mut()
            .for_each(|n| rebase(&mut n.object));
        self
    }

    /// Loads the robot, with extra packages (from the command line) overriding the scenario's.
    pub fn robot(&self, extra: &PackageMap) -> Result<UrdfRobot, ScenarioError> {
        let r = &self.scenario.robot;
        let mut packages = PackageMap::default();
        for (k, v) in r.packages.iter() {
            packages.insert(k.clone(), self.resolve(v));
        }
        for (k, v) in extra.iter() {
            packages.insert(k.clone(), v.clone());
        }
        let spec = self.chain_spec()?;
        let mut robot = UrdfRobot::from_file(&self.resolve(&r.urdf), &packages, &spec)?;
        // every command that uses the robot loads it here: the seed's length, the
        // joint_limits.yaml and the limit overrides' lengths are checked once
        self.seed_config(&robot)?;
        self.resolve_joint_limits(&robot.chain)?;
        if let Some(file) = &r.collision_urdf {
            let given = UrdfRobot::from_file(&self.resolve(file), &packages, &spec)?;
            let report =
                crate::collision::enclose::substitute(&mut robot, &given, r.grow_primitives)
                    .map_err(|source| ScenarioError::Collision {
                        path: self.path.clone(),
                        source,
                    })?;
            for l in report.iter().filter(|l| l.excursion_m > 0.0) {
                eprintln!(
                    "warning: {}: robot.collision_urdf: link '{}' has mesh vertices up to \
                     {:.2} mm outside its primitives; {}",
                    self.path.display(),
                    l.link,
                    l.excursion_m * 1e3,
                    if l.grown {
                        "grown to cover them (robot.grow_primitives: false keeps them as given)"
                    } else {
                        "kept as given (robot.grow_primitives: false): checks may miss contacts"
                    }
                );
            }
        }
        Ok(robot)
    }

    /// The robot's joint velocity and acceleration limits and scaling factors, from
    /// `planning.velocity` / `planning.acceleration`, `robot.joint_limits`, the URDF and the
    /// stated defaults, in that order (see [`joint_limits::resolve`]); each warning (a default
    /// used, a key ignored) goes to stderr as one line naming this scenario.
    pub fn joint_limits(
        &self,
        chain: &crate::robot::Chain,
    ) -> Result<ResolvedLimits, ScenarioError> {
        let limits = self.resolve_joint_limits(chain)?;
        for w in &limits.warnings {
            eprintln!("warning: {}: joint limits: {w}", self.path.display());
        }
        Ok(limits)
    }

    /// The planner's settings for `chain`: `planning` with the robot's resolved limits in
    /// `velocity` and `acceleration`, already scaled (see [`LoadedScenario::joint_limits`]).
    pub fn planning_options(
        &self,
        chain: &crate::robot::Chain,
    ) -> Result<crate::planning::PlanningOptions, ScenarioError> {
        let (velocity, acceleration) = self.joint_limits(chain)?.scaled();
        Ok(crate::planning::PlanningOptions {
            velocity: Some(crate::planning::JointLimit::Each(velocity)),
            acceleration: Some(crate::planning::JointLimit::Each(acceleration)),
            velocity_scaling: None,
            acceleration_scaling: None,
            ..self.scenario.planning.clone()
        })
    }

    fn resolve_joint_limits(
        &self,
        chain: &crate::robot::Chain,
    ) -> Result<ResolvedLimits, ScenarioError> {
        let yaml = match &self.scenario.robot.joint_limits {
            Some(p) => Some(MoveitLimits::from_file(&self.resolve(p))?),
            None => None,
        };
        joint_limits::resolve(chain, yaml.as_ref(), &self.scenario.planning)
            .map_err(|e| self.invalid(&format!("planning.{}", e.field), e.message))
    }

    /// The mounted gripper.
    pub fn gripper(&self) -> Result<Gripper, ScenarioError> {
        let g = &self.scenario.gripper;
        let mut params = match (&g.params, g.preset) {
            (Some(p), _) => p.clone(),
            (None, Some(p)) => p.params(),
            (None, None) => return Err(self.invalid("gripper", "give a preset or params")),
        };
        if let Some(c) = g.grasp_clearance {
            params.grasp_clearance = c;
        }
        Gripper::new(params, g.mount.iso()).map_err(|e| self.invalid("gripper", e.to_string()))
    }

    /// The IK solver for the robot's chain.
    pub fn ik_solver(&self, robot: &UrdfRobot) -> Result<IkSolver, ScenarioError> {
        let r = &self.scenario.robot;
        let mut numeric = r.numeric.clone();
        numeric.seed ^= self.scenario.seed;
        let mut solver = IkSolver::new(&robot.chain, r.ik, numeric)
            .map_err(|e| self.invalid("robot.ik", e.to_string()))?;
        if let (IkSolver::Analytic(g), Some((p, o))) = (&mut solver, r.analytic_tolerance) {
            g.set_tolerance(p, o);
        }
        Ok(solver)
    }

    /// The SRDF `robot.srdf` names, read.
    pub fn srdf(&self) -> Result<Option<Srdf>, ScenarioError> {
        match &self.scenario.robot.srdf {
            Some(f) => Ok(Some(Srdf::from_file(&self.resolve(f))?)),
            None => Ok(None),
        }
    }

    /// Which chain to take from the URDF: `robot.base` and `robot.tip`, with the SRDF planning
    /// group's chain filling in the ones not given. A given one that differs from the chain's is
    /// an error naming both.
    fn chain_spec(&self) -> Result<ChainSpec, ScenarioError> {
        let r = &self.scenario.robot;
        let mut spec = ChainSpec {
            base: r.base.clone(),
            tip: r.tip.clone(),
        };
        let Some(srdf) = self.srdf()? else {
            return Ok(spec);
        };
        let group = srdf.planning_group(r.group.as_deref())?;
        let Some((group, chain)) = group.and_then(|g| g.chain().map(|c| (&g.name, c))) else {
            return Ok(spec);
        };
        for (field, given, from_srdf) in [
            ("robot.base", &mut spec.base, &chain.base_link),
            ("robot.tip", &mut spec.tip, &chain.tip_link),
        ] {
            match given {
                Some(g) if g != from_srdf => {
                    return Err(self.invalid(
                        field,
                        format!(
                            "'{g}' differs from '{from_srdf}', which the chain of group \
                             '{group}' in {} gives",
                            srdf.path.display()
                        ),
                    ));
                }
                Some(_) => {}
                None => *given = Some(from_srdf.clone()),
            }
        }
        Ok(spec)
    }

    /// The seed configuration, checked against the chain.
    pub fn seed_config(&self, robot: &UrdfRobot) -> Result<Vec<f64>, ScenarioError> {
        match &self.scenario.robot.seed_config {
            Some(c) => self.config(robot, c, "robot.seed_config"),
            None => Ok(robot
                .chain
                .joints
                .iter()
                .map(|j| 0.0f64.clamp(j.lower, j.upper))
                .collect()),
        }
    }

    /// A configuration given as joint values, or as the name of a state of the SRDF's planning
    /// group, with as many values as the chain has joints; `field` says where it was given
    /// (`robot.seed_config`, `--start`).
    pub fn config(
        &self,
        robot: &UrdfRobot,
        spec: &ConfigSpec,
        field: &str,
    ) -> Result<Vec<f64>, ScenarioError> {
        let dof = robot.chain.dof();
        let q = match spec {
            ConfigSpec::Values(q) => q.clone(),
            ConfigSpec::Named(name) => self.named_config(robot, name, field)?,
        };
        if q.len() != dof {
            return Err(self.invalid(
                field,
                format!("has {} values, the chain has {dof} joints", q.len()),
            ));
        }
        Ok(q)
    }

    /// The state `name` of the SRDF's planning group, for the chain's joints.
    fn named_config(
        &self,
        robot: &UrdfRobot,
        name: &str,
        field: &str,
    ) -> Result<Vec<f64>, ScenarioError> {
        let Some(srdf) = self.srdf()? else {
            return Err(self.invalid(
                field,
                format!("'{name}' names a group state, but the scenario has no robot.srdf"),
            ));
        };
        let group = srdf
            .planning_group(self.scenario.robot.group.as_deref())?
            .ok_or_else(|| {
                self.invalid(
                    field,
                    format!(
                        "'{name}': {} has no group with a chain; choose one with robot.group",
                        srdf.path.display()
                    ),
                )
            })?;
        let joints: Vec<&str> = robot.chain.joints.iter().map(|j| j.name.as_str()).collect();
        Ok(srdf.state_config(&group.name, name, &joints)?)
    }

    /// The object's collision shape in its own frame, if the scenario has an object.
    pub fn object_shape(&self) -> Result<Option<crate::collision::PlacedShape>, ScenarioError> {
        let (Some(o), Some(model)) = (&self.scenario.object, self.object_model()?) else {
            return Ok(None);
        };
        crate::collision::shapes::mesh_to_shape(&model.mesh, &model.path, o.mesh_mode)
            .map(Some)
            .map_err(|source| ScenarioError::Collision {
                path: self.path.clone(),
                source,
            })
    }

    /// The object model (mesh in its frame, mass properties), if the scenario has an object.
    pub fn object_model(&self) -> Result<Option<crate::objects::ObjectModel>, ScenarioError> {
        let Some(o) = &self.scenario.object else {
            return Ok(None);
        };
        let t = o.transform.map(|p| p.iso());
        crate::objects::ObjectModel::load(&self.resolve(&o.mesh), o.scale, t.as_ref(), o.density)
            .map(Some)
            .map_err(|e| self.invalid("object", e.to_string()))
    }

    /// The grasp candidates: loaded from the scenario's file, or sampled on the object with the
    /// stage seed derived from the master seed (and the sampler's own `seed`).
    pub fn grasp_set(
        &self,
        object: Option<&crate::objects::ObjectModel>,
        gripper: &Gripper,
    ) -> Result<
        (
            crate::grasps::GraspSet,
            Option<crate::grasps::antipodal::AntipodalStats>,
        ),
        ScenarioError,
    > {
        match &self.scenario.grasps {
            Some(GraspSource::File(f)) => crate::grasps::GraspSet::load(&self.resolve(f))
                .map(|s| (s, None))
                .map_err(|e| self.invalid("grasps", e.to_string())),
            Some(GraspSource::Sample(opts)) => {
                let obj = object
                    .ok_or_else(|| self.invalid("object", "sampling grasps needs an object"))?;
                let mut o = opts.clone();
                o.seed ^= stage_seed(self.scenario.seed, "grasps");
                crate::grasps::antipodal::sample(&obj.mesh, gripper, &o)
                    .map(|(s, st)| (s, Some(st)))
                    .map_err(|e| self.invalid("grasps", e.to_string()))
            }
            None => Err(self.invalid("grasps", "the scenario names no grasp source")),
        }
    }

    /// A shared-grasp search session for this scenario's robot, scene, object and grasps.
    pub fn shared_search(
        &self,
        packages: &PackageMap,
    ) -> Result<crate::shared::SharedSearch, ScenarioError> {
        let gripper = self.gripper()?;
        let object = self.object_model()?;
        let (grasps, _) = self.grasp_set(object.as_ref(), &gripper)?;
        self.shared_search_with(packages, &grasps)
    }

    /// As [`LoadedScenario::shared_search`], with a grasp set already in hand.
    pub fn shared_search_with(
        &self,
        packages: &PackageMap,
        grasps: &crate::grasps::GraspSet,
    ) -> Result<crate::shared::SharedSearch, ScenarioError> {
        let (kin, scene) = self.ecs_resources(packages)?;
        let planning = self.planning_options(&scene.world.chain)?;
        Ok(crate::shared::SharedSearch::new(kin, scene, grasps).with_planning(planning))
    }

    /// The object's stable placements that pass their drop test, most probable first (the order
    /// of the energy model's placement one-hot).
    pub fn table_placements(
        &self,
    ) -> Result<Vec<crate::geometry::placement::Placement>, ScenarioError> {
        let object = self
            .object_model()?
            .ok_or_else(|| self.invalid("object", "the scenario has no object"))?;
        let o = self
            .scenario
            .object
            .as_ref()
            .expect("an object model implies a spec");
        let (list, report) = crate::objects::placements(&object, &o.placements, &o.physics);
        Ok(crate::objects::kept_placements(list, &report))
    }

    /// A search session that also answers J^R and J^O with the feasibility model in
    /// `model_path` (refused when trained on another grasp set or other placements).
    pub fn shared_search_with_model(
        &self,
        packages: &PackageMap,
        model_path: &Path,
    ) -> Result<crate::shared::SharedSearch, ScenarioError> {
        let gripper = self.gripper()?;
        let object = self.object_model()?;
        let (grasps, _) = self.grasp_set(object.as_ref(), &gripper)?;
        let model =
            crate::learning::model::EnergyModel::load(model_path, Some(&grasps.hash_hex()))?;
        let placements = self.table_placements()?;
        let enc = &model.meta.encoding;
        let bad = |message: String| ScenarioError::Invalid {
            path: model_path.to_path_buf(),
            field: "encoding".into(),
            message,
        };
        if enc.pair {
            return Err(bad(
                "a pair (D) model: J^R and J^O need the feasibility model".into(),
            ));
        }
        if enc.placements != placements.len() {
            return Err(bad(format!(
                "trained on {} placements, the scenario's object has {}",
                enc.placements,
                placements.len()
            )));
        }
        let scorer = crate::learning::predict::EnergyScorer::new(model.mlp, enc.clone(), &grasps)
            .map_err(|e| bad(e.to_string()))?;
        let resource = crate::resources::EnergyModelResource {
            scorer,
            thresholds: model.meta.thresholds,
        };
        Ok(self
            .shared_search_with(packages, &grasps)?
            .with_model(resource, placements.into_iter().map(|p| p.pose).collect()))
    }

    /// The resources our systems need (the robot's kinematics, the collision scene with the
    /// object's shape), for a host that installs them in its own world.
    pub fn ecs_resources(
        &self,
        packages: &PackageMap,
    ) -> Result<
        (
            crate::resources::Kinematics,
            crate::resources::CollisionScene,
        ),
        ScenarioError,
    > {
        let robot = self.robot(packages)?;
        let gripper = self.gripper()?;
        let kin = crate::resources::Kinematics {
            solver: self.ik_solver(&robot)?,
            seed_config: self.seed_config(&robot)?,
        };
        let world = self.collision_world(&robot, Some(gripper))?;
        let scene = crate::resources::CollisionScene {
            world,
            margin: self.scenario.collision.margin,
        };
        Ok((kin, scene))
    }

    /// The object's pose in the world, when the scenario fixes one.
    pub fn object_pose(&self) -> Option<Iso> {
        self.scenario
            .object
            .as_ref()
            .and_then(|o| o.pose)
            .map(|p| p.iso())
    }

    /// The collision world: robot, gripper, table, obstacles and the object's shape.
    pub fn collision_world(
        &self,
        robot: &UrdfRobot,
        gripper: Option<Gripper>,
    ) -> Result<CollisionWorld, ScenarioError> {
        let s = &self.scenario;
        let wrap = |source| ScenarioError::Collision {
            path: self.path.clone(),
            source,
        };
        let mut obstacles = Vec::new();
        for o in &s.scene.obstacles {
            obstacles.push(Obstacle {
                name: o.name.clone(),
                pose: o.pose.iso(),
                shape: o.shape.build(self.dir()).map_err(wrap)?,
            });
        }
        let mut world = CollisionWorld::new(
            robot,
            s.robot.mesh_mode,
            gripper,
            s.scene.table.as_ref(),
            obstacles,
            self.object_shape()?,
            &s.collision.acm,
        )
        .map_err(wrap)?;
        if let Some(srdf) = self.srdf()? {
            let mut acm = world.acm().clone();
            for w in acm.apply_srdf(&world, &srdf) {
                eprintln!("warning: {w}");
            }
            world.set_acm(acm);
        }
        Ok(world)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"(robot: (urdf: "arm.urdf"))"#;

    #[test]
    fn minimal_scenario_takes_defaults() {
        let s = LoadedScenario::parse(MINIMAL, Path::new("/x/s.ron")).unwrap();
        assert_eq!(
            s.resolve(&s.scenario.robot.urdf),
            PathBuf::from("/x/arm.urdf")
        );
        assert!(s.scenario.scene.table.is_some());
        assert_eq!(s.scenario.gripper.preset, Some(GripperPreset::Wrs));
    }

    #[test]
    fn unknown_field_names_line_and_field() {
        let text = "(\n  robot: (urdf: \"a.urdf\", colour: 3),\n)";
        let e = LoadedScenario::parse(text, Path::new("s.ron"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.ron:2:"), "{e}");
        assert!(e.contains("colour"), "{e}");
    }

    #[test]
    fn bad_enum_lists_allowed_values() {
        let text = r#"(robot: (urdf: "a.urdf", ik: Magic))"#;
        let e = LoadedScenario::parse(text, Path::new("s.ron"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("analytic") && e.contains("numeric"), "{e}");
    }

    /// Each out-of-range value is refused at load, naming the file and the field's full path.
    #[test]
    fn every_option_is_checked_at_load_naming_its_field() {
        let robot = |extra: &str| format!(r#"(robot: (urdf: "a.urdf", {extra}))"#);
        let top = |extra: &str| format!(r#"(robot: (urdf: "a.urdf"), {extra})"#);
        let object = |extra: &str| top(&format!(r#"object: (mesh: "b.obj", {extra})"#));
        let cases = [
            (
                top("sampling: (workspace: (x: (0.5, -0.5)))"),
                "sampling.workspace.x",
            ),
            (
                top("sampling: (workspace: (y: (NaN, 1.0)))"),
                "sampling.workspace.y",
            ),
            (
                top("sampling: (workspace: (yaw: (0.0, inf)))"),
                "sampling.workspace.yaw",
            ),
            (
                top("sampling: (workspace: (position_resolution: -1.0))"),
                "sampling.workspace.position_resolution",
            ),
            (
                top("sampling: (workspace: (yaw_resolution: NaN))"),
                "sampling.workspace.yaw_resolution",
            ),
            (top("sampling: (count: 1000000000000)"), "sampling.count"),
            (
                top("sampling: (pairs: 18446744073709551615)"),
                "sampling.pairs",
            ),
            (
                top("dataset: (train: 1000000000000000000)"),
                "dataset.train",
            ),
            (
                top("dataset: (d_validation: 100000001)"),
                "dataset.d_validation",
            ),
            (top("dataset: (chunk: 0)"), "dataset.chunk"),
            (
                robot("numeric: (max_iterations: 1000000000000)"),
                "robot.numeric.max_iterations",
            ),
            (
                robot("numeric: (restarts: 1000000000000)"),
                "robot.numeric.restarts",
            ),
            (
                robot("numeric: (max_solutions: 0)"),
                "robot.numeric.max_solutions",
            ),
            (
                robot("numeric: (position_tolerance: 0.0)"),
                "robot.numeric.position_tolerance",
            ),
            (
                robot("numeric: (orientation_tolerance: NaN)"),
                "robot.numeric.orientation_tolerance",
            ),
            (
                robot("analytic_tolerance: (-1.0, 0.0)"),
                "robot.analytic_tolerance",
            ),
            (
                robot("analytic_tolerance: (0.0, NaN)"),
                "robot.analytic_tolerance",
            ),
            (robot("seed_config: [0.0, inf]"), "robot.seed_config"),
            (
                top("collision: (acm: (samples: 100000000000))"),
                "collision.acm.samples",
            ),
            (
                top("collision: (acm: (clearance: -0.01))"),
                "collision.acm.clearance",
            ),
            (
                top("collision: (acm: (clearance: NaN))"),
                "collision.acm.clearance",
            ),
            (
                object("placements: (min_margin: -1.0)"),
                "object.placements.min_margin",
            ),
            (
                object("placements: (min_probability: NaN)"),
                "object.placements.min_probability",
            ),
            (
                object("placements: (merge_angle: 4.0)"),
                "object.placements.merge_angle",
            ),
            (
                object("physics: (friction: NaN)"),
                "object.physics.friction",
            ),
            (
                object("physics: (friction: -0.5)"),
                "object.physics.friction",
            ),
            (
                object("physics: (drop_height: -1.0)"),
                "object.physics.drop_height",
            ),
            (
                object("physics: (tolerance_deg: NaN)"),
                "object.physics.tolerance_deg",
            ),
            (
                object("physics: (max_time: 1e12)"),
                "object.physics.max_time",
            ),
            (
                object("physics: (max_time: 0.0)"),
                "object.physics.max_time",
            ),
            (
                top("targets: [(pose: ()), (pose: (), jaw: -1.0)]"),
                "targets[1].jaw",
            ),
            (top("targets: [(pose: (), jaw: 5.0)]"), "targets[0].jaw"),
            (top("targets: [(pose: (), jaw: NaN)]"), "targets[0].jaw"),
            (
                top("targets: [(pose: (xyz: (NaN, 0.0, 0.0)))]"),
                "targets[0].pose",
            ),
        ];
        for (text, field) in cases {
            let e = LoadedScenario::parse(&text, Path::new("/x/s.ron"))
                .map(|_| ())
                .expect_err(&text)
                .to_string();
            assert!(
                e.starts_with(&format!("/x/s.ron: {field}: ")),
                "{text}: {e}"
            );
        }
    }

    /// The limits themselves are accepted, and so are the jaw range's ends.
    #[test]
    fn values_at_the_limits_load() {
        let text = r#"(
            robot: (urdf: "a.urdf", numeric: (max_iterations: 1000, restarts: 1000,
                position_tolerance: 1.0), analytic_tolerance: (0.0, 0.0)),
            collision: (acm: (samples: 1000000, clearance: 0.0)),
            sampling: (count: 1000000, pairs: 500000, workspace: (x: (0.2, 0.2))),
            dataset: (train: 100000000, chunk: 1000000),
            targets: [(pose: (), jaw: 0.0), (pose: (), jaw: 0.104)],
        )"#;
        LoadedScenario::parse(text, Path::new("s.ron")).unwrap();
    }

    /// A dataset's pose count depends on the grasp set: checked once it is known.
    #[test]
    fn dataset_sizes_are_checked_against_the_grasp_count() {
        let spec = crate::dataset::DatasetSpec {
            train: crate::dataset::MAX_SAMPLES,
            ..Default::default()
        };
        let e = spec.check_sizes(10).unwrap_err();
        assert_eq!(e.field, "train");
        assert!(
            e.message.contains("10000000 poses") && e.message.contains("1000000"),
            "{e}"
        );
        spec.check_sizes(100).unwrap();
    }

    #[test]
    fn every_bundled_scenario_loads() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut n = 0;
        for dir in [root.clone(), root.join("paper")] {
            for e in std::fs::read_dir(&dir).unwrap() {
                let p = e.unwrap().path();
                if p.extension().is_some_and(|x| x == "ron") {
                    LoadedScenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
                    n += 1;
                }
            }
        }
        assert!(n >= 10, "{n} scenarios");
    }

    #[test]
    fn negative_margin_is_refused() {
        let text = r#"(robot: (urdf: "a.urdf"), collision: (margin: -1.0))"#;
        let e = LoadedScenario::parse(text, Path::new("s.ron"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("collision.margin"), "{e}");
    }
}

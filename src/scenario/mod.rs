//! Scenario files (RON): what a run loads and does, as a serde schema with its validation. Paths
//! inside resolve relative to the file. This module builds nothing: [`crate::setup::Setup`] turns
//! a loaded scenario into the robot, the gripper, the object and the collision world.
//!
//! Every struct refuses unknown fields, so a typo is an error that names the field, the file, the
//! line and the column, rather than a setting silently ignored.

mod checks;
mod experiment;

pub use experiment::{ExperimentOptions, NamedObject};

use std::path::{Path, PathBuf};

use crate::collision::{AcmOptions, MeshMode, ObstacleShape, Table};
use crate::geometry::poses::MAX_POSES;
use crate::geometry::{GripperParams, GripperPreset};
use crate::math::{Iso, iso_from_xyz_rpy};
use crate::robot::{IkKind, NumericOptions, PackageMap};
use crate::validate::{self, FieldError};

/// A whole run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The arm: its URDF, chain, IK and limits.
    pub robot: RobotSpec,
    /// The gripper and its mount (default: the WRS preset).
    #[serde(default)]
    pub gripper: GripperSpec,
    /// The table and the obstacles.
    #[serde(default)]
    pub scene: SceneSpec,
    /// The collision margin and the allowed-collision sampling.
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
    pub experiment: ExperimentOptions,
    /// The motion planner's settings (RRT-Connect, Cartesian segments, timing, attempts).
    #[serde(default)]
    pub planning: crate::planning::PlanningOptions,
    /// How plans are executed in physics: grip force, friction, density, tolerance.
    #[serde(default)]
    pub execution: crate::execution::ExecutionOptions,
    /// How tasks with no shared grasp are planned through intermediate placements.
    #[serde(default)]
    pub regrasp: crate::regrasp::RegraspOptions,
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
    /// The chain's base link (default: the SRDF group's, else the URDF tree's root).
    #[serde(default)]
    pub base: Option<String>,
    /// The chain's tip link, the flange (default: the SRDF group's, else the last link of the
    /// longest chain from the base).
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
    /// Which IK solver (default: `auto`, closed form where the chain allows it).
    #[serde(default)]
    pub ik: IkKind,
    /// The numeric solver's settings.
    #[serde(default)]
    pub numeric: NumericOptions,
    /// Accuracy of closed-form solutions, (metres, radians), each >= 0: unpolished solutions are
    /// returned when the chain's departure from the closed form's shape (axes 2-4 not quite
    /// parallel, say) is within it (default: polish to 1e-10). Rounded right angles need no
    /// polish: the closed form takes them as they are.
    #[serde(default)]
    pub analytic_tolerance: Option<(f64, f64)>,
    /// The configuration IK solutions are sorted against (and numeric IK starts from): joint
    /// values, or the name of a group state in `srdf`.
    #[serde(default)]
    pub seed_config: Option<ConfigSpec>,
    /// MoveIt's `joint_limits.yaml` for the robot, relative to the scenario: velocity and
    /// acceleration limits and default scaling factors, below `planning.velocity` and
    /// `planning.acceleration` and above the URDF (see [`crate::planning::limits::resolve`]).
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
    /// One value per joint, chain order.
    Values(Vec<f64>),
    /// The name of a group state of the SRDF.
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
    /// A named gripper model (default: `wrs`).
    #[serde(default)]
    pub preset: Option<GripperPreset>,
    /// Overrides the preset when given.
    #[serde(default)]
    pub params: Option<GripperParams>,
    /// Overrides the preset's (or params') `grasp_clearance` (metres).
    #[serde(default)]
    pub grasp_clearance: Option<f64>,
    /// Overrides the preset's (or params') finger `padding` (metres): 0 checks the bare finger
    /// boxes, as the authors' code checks its hand against the table.
    #[serde(default)]
    pub padding: Option<f64>,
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
            padding: None,
            mount: PoseSpec::default(),
        }
    }
}

/// A pose as URDF writes one: translation (metres) and fixed-axis roll, pitch, yaw (radians).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation, metres (default: zero).
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch and yaw about the fixed x, y and z axes, radians (default: zero).
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl PoseSpec {
    /// The pose as an isometry.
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
    /// The table the object stands on (default: the default table; `None`: no table).
    #[serde(default = "default_table")]
    pub table: Option<Table>,
    /// The fixed obstacles.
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
    /// The obstacle's body name in the collision world, as collision reports name it.
    pub name: String,
    /// Its shape, in its own frame.
    pub shape: ObstacleShape,
    /// Its pose in the world frame (default: the world origin).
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
    /// The ranges of x, y (metres, world frame) and yaw (radians) poses are drawn from.
    pub workspace: crate::geometry::poses::Workspace,
    /// How poses are spread over the workspace.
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
    /// How the allowed-collision matrix of the robot's bodies is sampled.
    #[serde(default)]
    pub acm: AcmOptions,
}

/// A TCP target (world frame) and the jaw opening to check it with.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// The target's label in reports (default: `target<index>`).
    #[serde(default)]
    pub name: Option<String>,
    /// The TCP pose, world frame.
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
    /// The scenario file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The scenario file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is not valid RON for the schema: a syntax error, an unknown or missing field,
    /// a value of the wrong type.
    #[error("{path}:{line}:{col}: {message}")]
    Syntax {
        /// The scenario file.
        path: PathBuf,
        /// The 1-based line of the error.
        line: usize,
        /// The 1-based column of the error.
        col: usize,
        /// The RON parser's message.
        message: String,
    },
    /// A field's value is out of range or does not fit the rest of the scenario.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The scenario file.
        path: PathBuf,
        /// The field's dotted path in the scenario, such as `sampling.count`.
        field: String,
        /// What is wrong with its value.
        message: String,
    },
}

/// A scenario and the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedScenario {
    /// The parsed, validated scenario.
    pub scenario: Scenario,
    /// The file it was read from; relative paths inside resolve against its folder.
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

    /// The gripper's dimensions: `gripper.params`, else its preset's, with `grasp_clearance` and
    /// `padding` overridden when given; checked (see [`GripperParams::validate`]).
    pub fn gripper_params(&self) -> Result<GripperParams, ScenarioError> {
        let g = &self.scenario.gripper;
        let mut params = match (&g.params, g.preset) {
            (Some(p), _) => p.clone(),
            (None, Some(p)) => p.params(),
            (None, None) => return Err(self.invalid("gripper", "give a preset or params")),
        };
        if let Some(c) = g.grasp_clearance {
            params.grasp_clearance = c;
        }
        if let Some(p) = g.padding {
            params.padding = p;
        }
        params
            .validate()
            .map_err(|e| self.invalid("gripper", e.to_string()))?;
        Ok(params)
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

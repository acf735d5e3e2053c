//! Which grasps of an object work at both its start and its goal pose, and the pick-and-place
//! motion that uses one.
//!
//! A grasp candidate (a gripper pose in the object frame with a jaw width) is *feasible* at an
//! object pose when the arm reaches it (IK) without collision, and *shared* when it is feasible
//! at both the initial and the goal pose. [`SharedSearch`] answers that analytically (method A)
//! or with a learnt energy model (methods J^R and J^O), and plans the pick and place.
//!
//! # Entry points
//!
//! Every public item is re-exported here at the root; the modules themselves are private.
//!
//! - **Scenario and set-up.** [`LoadedScenario`] reads a scenario file (RON) and checks it;
//!   a host may also write a [`Scenario`] in code. [`Setup::build`] turns it, once, into the
//!   robot, the gripper, the object with its placements and grasp set, and the collision world.
//!   [`run_scenario`] runs the scenario's stages and [`run_experiment`] the paper's experiment
//!   its `experiment` section describes, as the `run` and `experiment` commands do.
//! - **The search.** [`SharedSearch`] (from [`Setup::shared_search`]) answers shared-grasp
//!   queries ([`SharedAnswer`]) and plans pick-and-place tasks ([`TaskSpec`], [`TaskAnswer`]),
//!   one at a time or in batches, by a [`Method`].
//! - **Regrasping.** [`Regrasper`] plans a task whose poses share no grasp through
//!   intermediate placements ([`RegraspPlan`]), guided by the energies or analytically
//!   ([`Guide`]); [`SharedSearch::regrasp`] runs it over a search session's grasps.
//! - **The ECS.** [`SharedGraspPlugin`] installs the same systems, ordered by
//!   [`SharedGraspSystems`], into a host program's own bevy_ecs `World` and `Schedule`;
//!   [`spawn_grasps`] adds the grasp candidates. The components (the query entities'
//!   [`WorldGrasp`], [`Feasibility`], the tasks' [`PickPlaceTask`], [`SelectedGrasp`],
//!   [`MotionPlan`], ...) and resources ([`Kinematics`], [`CollisionScene`], ...) are all here.
//! - **The building blocks**, each usable alone: the robot ([`UrdfRobot`], [`Chain`],
//!   [`IkSolver`], [`Srdf`], [`MoveitLimits`]); geometry ([`TriMesh`], [`Gripper`],
//!   [`stable_placements`], [`ObjectModel`]); collision ([`CollisionWorld`], [`CollisionQuery`],
//!   [`AllowedCollisions`]); physics ([`drop_test`]); grasps ([`GraspSet`],
//!   [`sample_antipodal`]); planning ([`Planner`], [`PickPlaceRequest`], [`Trajectory`]);
//!   learning ([`EnergyModel`], [`fit`], [`train`], [`best_f1`], [`evaluate_feasibility`]);
//!   datasets ([`Dataset`],
//!   [`GenerateOptions`]); and pose helpers ([`Iso`], [`iso_from_xyz_rpy`]).
//! - **The command line.** [`run_command_line`] is the `sharedgrasp` binary.
//!
//! ```
//! use sharedgrasp::{LoadedScenario, Method, Setup};
//!
//! let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/quickstart.ron");
//! let setup = Setup::build(&LoadedScenario::load(scenario.as_ref())?, &Default::default())?;
//! let mut search = setup.shared_search()?;
//! // two object poses on the table, drawn from the scenario's seed
//! let poses = setup.draw("doc", 2)?;
//! let answer = search.query(&poses[0].1, &poses[1].1, Method::A, 0)?;
//! for id in &answer.shared {
//!     let (at_start, at_goal) = &answer.configs[id];
//!     assert_eq!((at_start.len(), at_goal.len()), (6, 6));
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Layers
//!
//! Inside, each layer imports only the ones above it in this list:
//!
//! 1. Poses ([`Iso`] and its helpers), FNV-1a hashes and derived seeds.
//! 2. The robot (URDF, chains, IK, SRDF, joint limits), geometry (meshes, the gripper,
//!    placements, pose sampling), collision (parry3d scenes, the allowed-collision matrix,
//!    enclosing primitives), physics (rapier drops), grasps (antipodal sampling, grasp files)
//!    and objects (a mesh with its mass and placements).
//! 3. Planning (RRT-Connect, Cartesian segments, timing: [`Planner`]), feasibility (one grasp at
//!    one pose: [`Checker`]), the methods' selections ([`Selection`]), regrasping through
//!    intermediate placements ([`Regrasper`]), learning (the energy models) and datasets
//!    (planned data).
//! 4. The ECS: components, resources and systems ([`SharedGraspPlugin`]); [`SharedSearch`] and
//!    the task lines drive them.
//! 5. The scenario (the file's schema and its checks: [`Scenario`]) and what it builds
//!    ([`Setup`]).
//! 6. Applications over a set-up: a scenario's run ([`run_scenario`]) and the paper's
//!    experiments ([`run_experiment`]); and, for the command line alone, the experiments'
//!    report, renders and plots.
//! 7. The command line ([`run_command_line`]), one module per command.
#![warn(missing_docs)]

mod hash;
mod math;
mod output;
mod progress;
#[cfg(test)]
mod test_support;
mod validate;

mod collision;
mod geometry;
mod grasps;
mod objects;
mod physics;
mod robot;

mod dataset;
mod execution;
mod feasibility;
mod learning;
mod pick_planner;
mod planning;
mod regrasp;
mod selection;

mod components;
mod resources;
mod shared;
#[path = "../systems/mod.rs"]
mod systems;
mod tasks;

mod scenario;
mod setup;

mod cli;
mod experiment;
mod plots;
mod render;
mod report;
mod run;

// The libraries whose types the API carries: poses and vectors, collision shapes.
pub use nalgebra;
pub use parry3d;
pub use rapier3d;

// The command line: the whole `sharedgrasp` binary.
pub use cli::run_command_line;

// Scenario and set-up: the file's schema (what a host writes in code or RON), the loaded file,
// and what it builds once.
pub use scenario::{
    CollisionSpec, ConfigSpec, ExperimentOptions, GraspSource, GripperSpec, LoadedScenario,
    NamedObject, ObjectSpec, ObstacleSpec, PoseSampling, PoseSpec, RobotSpec, Scenario,
    ScenarioError, SceneSpec, StageName, TargetSpec,
};
pub use setup::{Setup, SetupError, cached_or_sampled as cached_or_sampled_acm};
pub use validate::FieldError;

// Running a scenario: its stages (what `sharedgrasp run` does) and the experiment of the paper
// its `experiment` section describes (what `sharedgrasp experiment` does), each with its report.
pub use experiment::{Outcome as ExperimentOutcome, Which as Experiment, run as run_experiment};
pub use run::{
    GraspSummary, LabelSummary, PairReport, PlanSummary, PoseEntry, PoseSummary, RunReport,
    TargetReport, run as run_scenario,
};

// The search: shared grasps of pose pairs and pick-and-place tasks, with their answers, the
// methods' picks, and the feasibility check of one grasp at one pose.
pub use feasibility::{Checker, RobotVerdict};
pub use selection::{Method, Pick, Selection};
pub use shared::{SearchError, SharedAnswer, SharedSearch, TaskAnswer, TaskSpec};

// Regrasping: tasks with no shared grasp planned through intermediate placements, guided by the
// energies or analytically, and the pieces of the search.
pub use regrasp::{
    Analytic as AnalyticRegraspSearch, Checks, GOAL as REGRASP_GOAL, Guide,
    Guided as GuidedRegraspSearch, INIT as REGRASP_INIT, MAX_CANDIDATES as MAX_REGRASP_CANDIDATES,
    MAX_STEPS as MAX_REGRASP_STEPS, Move as RegraspMove, RegraspOptions, RegraspOutcome,
    RegraspPlan, RegraspTask, Regrasper, Scorer as RegraspScorer, Search as RegraspSearch,
    Sequence as RegraspSequence, Stage as RegraspStage, Then as RegraspThen,
    Verifier as RegraspVerifier, fewest_regrasps, intermediate_poses,
    plan_sequence as plan_regrasp_sequence,
};

// The ECS: every component, the resources, the system sets and their installer.
pub use components::{
    ClearGrasp, Feasibility, GraspCandidate, GraspClearance, GraspOrder, IkSolutions, InFlight,
    Label, Labels, MotionPlan, ObjectAt, ObjectPose, OnTable, PickPlaceTask, PlanMotion,
    PoseEnergies, PoseRequest, QueryOf, RobotState, ScoreGrasps, ScoreOnly, SelectedGrasp,
    SharedGrasps, WorldGrasp,
};
pub use resources::{
    CollisionScene, EnergyModelResource, Kinematics, Planning, QueryPool, StageTimes,
    TablePlacements,
};
pub use systems::{SharedGraspPlugin, SharedGraspSystems, spawn_grasps};

// The robot: URDF loading with ROS packages, the kinematic chain, IK, SRDF and MoveIt joint
// limits.
pub use robot::ik::{IkError, UrGeometry, UrMismatch};
pub use robot::joint_limits::YamlJoint;
pub use robot::{
    Chain, ChainLink, ChainSpec, DisabledPair, GeometrySpec, GroupState, IkKind, IkSolver, Joint,
    JointKind, LinkCollision, MoveitLimits, NumericOptions, PackageMap, PackageSearch,
    ResolveError, RobotError, Solutions, Srdf, SrdfChain, SrdfGroup, UrdfRobot,
};

// Geometry: meshes, the gripper, stable placements, object poses on the table, and an object
// with its mass properties and drop-tested placements.
pub use geometry::mesh::{MAX_COORDINATE, MIN_EXTENT, MIN_THICKNESS};
pub use geometry::placement::{DEFAULT_MIN_MARGIN, Placement, PlacementOptions, stable_placements};
pub use geometry::poses::{MAX_POSES, SampleMethod, TablePose, Workspace, sample_poses};
pub use geometry::{
    Gripper, GripperError, GripperParams, GripperPart, GripperPreset, MassProperties, MeshError,
    MeshReport, TriMesh,
};
pub use objects::{
    ObjectError, ObjectModel, PlacementEntry, PlacementReport, kept_placements, placements,
};

// Physics: an object dropped on the table in rapier.
pub use physics::{ColliderKind, DropOptions, DropResult, check_placements, drop_test};
// Execution: a plan played in rapier, the arm kinematic, the pads force-limited, the object
// dynamic; and the verdict on where the object came to rest.
pub use execution::{
    ArmRig, Execution, ExecutionError, ExecutionFrame, ExecutionOptions, ExecutionScene, Executor,
    Failure, ObjectBody, Observed, PlacedObject, RigError, Tolerance, Touch, insert_fixed_scene,
    judge, physics_world,
};

// Collision: the world of robot, gripper, table, obstacles and object; queries; shapes; the
// allowed-collision matrix; primitives that enclose a link's meshes.
pub use collision::acm::{MAX_ACM_SAMPLES, Reason as AcmReason};
pub use collision::enclose::{
    LinkEnclosure, covers as primitives_cover, excursion as primitives_excursion,
    fitted as fitted_primitives, link_mesh, substitute as substitute_primitives,
};
pub use collision::shapes::{cuboid, cylinder_z, from_spec as shape_from_spec};
pub use collision::spheres::{
    BOX_EXCESS, BodySpheres, LANE_EPS, LANES, PREPASS_EXCESS, RobotSpheres, Sphere, SphereLanes,
    SphereScene, cover as sphere_cover,
};
pub use collision::{
    AcmOptions, AllowedCollisions, Body, BodyKind, CollisionError, CollisionQuery, CollisionWorld,
    EdgeRates, ElementReach, Hit, MeshMode, NamedMatrix, Obstacle, ObstacleShape, PlacedShape,
    Scratch, Table,
};

// Grasps: candidates and their files, antipodal sampling, and how well one set covers another.
pub use grasps::antipodal::{
    AntipodalStats, MAX_SURFACE_SAMPLES, SampleError, sample as sample_antipodal,
};
pub use grasps::{
    AntipodalOptions, AntipodalOptionsError, ConeSpec, Grasp, GraspFileError, GraspSet,
    coverage as grasp_coverage, grasp_angle,
};

// Planning: the pick-and-place planner and its request, plan and errors; the trajectory it
// returns; and the pieces it is built from (RRT-Connect, Cartesian lines, validity checks,
// blending and timing, joint limits).
pub use planning::limits::{
    DEFAULT_ACCELERATION, DEFAULT_VELOCITY, LimitSource, Resolved as ResolvedLimit, ScalingSource,
    resolve as resolve_limits,
};
pub use planning::{
    BlendedPath, Blocked, GripperAction, GripperEvent, JointLimit, JointLimits, JointPath, Load,
    OptionsError, PickPlacePlan, PickPlaceRequest, PlanError, Planner, PlanningOptions, Profile,
    ResolvedLimits, RosDuration, RrtStats, Segment, SegmentKind, Setting, Timing, TrajPoint,
    Trajectory, Validity, cartesian_line, distance_to_polyline, plan_pick_place, rrt_connect,
    segments, time_optimal, time_path,
};

// Learning: the energy model and its file, fitting one on a dataset, the encoding, the network,
// the scorer, training, thresholds by F1, and the predictors' figures on held-out data.
pub use learning::encoding::{Candidates, Encoding, RowGrasps, encode_set};
pub use learning::evaluate::{
    EvaluateError, Predictor, Scored, direct as evaluate_direct,
    feasibility as evaluate_feasibility, joint_and_conjunction as evaluate_joint_and_conjunction,
    per_pose_energies,
};
pub use learning::fit::{FitError, ModelKind, fit};
pub use learning::geometry::GeometryPatch;
pub use learning::mlp::{Dense as DenseLayer, Mlp};
pub use learning::model::{
    EnergyModel, EpochFigures, MODEL_FORMAT, ModelError, ModelMeta, Thresholds,
};
pub use learning::predict::{EnergyScorer, ScorerError};
pub use learning::thresholds::{Scores, best_f1};
pub use learning::train::{Epoch, TrainOptions, train};

// Datasets: planned data on disk, generating it (resumable, shardable), and reading it back
// with its grasp set.
pub use dataset::{
    Dataset, DatasetError, DatasetSpec, FORMAT as DATASET_FORMAT, GRASPS_FILE, GenerateError,
    GenerateOptions, GenerateReport, Header, MAX_PLACEMENTS, MAX_SAMPLES, PoseSet, PoseSource,
    Shard, write_npy,
};
pub use learning::fit::{Planned, pose_of as dataset_pose};

// Poses: the transform type and its conversions (arrays, URDF origins, parry3d) and distances.
pub use math::{
    Iso, PoseError, from_parry, iso_from_array, iso_from_xyz_rpy, iso_is_finite, iso_to_array,
    pose_error, rotation_from_rpy, to_parry,
};

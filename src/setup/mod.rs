//! A scenario turned into what the domain works on, built once: the robot, its limits and IK
//! solver, the gripper, the object with its placements and grasp set, and the collision world.
//!
//! [`Setup::build`] reads every file the scenario names and checks what needs them (a seed
//! configuration's length against the chain, say). The object's stable placements and the grasp
//! set cost a rapier drop per placement and an antipodal sampling: they are made on first use and
//! kept, so a command that needs neither never pays for them and one that needs both pays once.
//! Everything else (the CLI, the experiments, dataset generation, host programs) takes its parts
//! from here rather than from the scenario.

mod acm_cache;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::collision::{CollisionError, CollisionWorld, Obstacle, PlacedShape};
use crate::dataset::{
    DatasetSpec, GenerateError, GenerateOptions, GenerateReport, Labelling, PoseSource,
};
use crate::execution::{ExecutionScene, ObjectBody};
use crate::geometry::placement::Placement;
use crate::geometry::poses::TablePose;
use crate::geometry::{Gripper, MassProperties};
use crate::grasps::GraspSet;
use crate::grasps::antipodal::AntipodalStats;
use crate::hash::stage_seed;
use crate::learning::fit::{FitError, Planned};
use crate::learning::model::{EnergyModel, ModelError};
use crate::math::Iso;
use crate::objects::{ObjectModel, PlacementReport};
use crate::planning::{JointLimit, PlanningOptions, ResolvedLimits, limits};
use crate::resources::{CollisionScene, Kinematics};
use crate::robot::{ChainSpec, IkSolver, MoveitLimits, PackageMap, RobotError, Srdf, UrdfRobot};
use crate::scenario::{ConfigSpec, GraspSource, LoadedScenario, ScenarioError};
use crate::shared::SharedSearch;

pub use acm_cache::cached_or_sampled;

/// Why a scenario's set-up could not be built or used. Each names the file and, where it can,
/// the field.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The scenario file itself, or one of its fields.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The URDF, SRDF or joint limits it names.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// An energy model file.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A collision shape of the scenario.
    #[error("{path}: {source}")]
    Collision {
        /// The scenario file.
        path: PathBuf,
        /// What failed.
        source: CollisionError,
    },
    /// Generating the scenario's dataset.
    #[error("{path}: {source}")]
    Dataset {
        /// The scenario file.
        path: PathBuf,
        /// What failed.
        source: GenerateError,
    },
    /// Fitting a model on a dataset.
    #[error(transparent)]
    Fit(#[from] FitError),
}

/// The object of a scenario: its model, its collision shape, and (on first use) its placements.
struct ObjectParts {
    model: ObjectModel,
    shape: PlacedShape,
    placements: OnceLock<Placements>,
}

/// Every stable placement with its drop test, and those that passed it.
struct Placements {
    all: Vec<Placement>,
    report: PlacementReport,
    kept: Vec<Placement>,
}

/// Everything a scenario builds, built once (see the module's introduction).
pub struct Setup {
    /// The scenario it was built from.
    pub loaded: LoadedScenario,
    /// The robot, with `robot.collision_urdf`'s primitives substituted when given.
    pub robot: UrdfRobot,
    /// The robot's SRDF, when the scenario names one.
    pub srdf: Option<Srdf>,
    /// The mounted gripper.
    pub gripper: Gripper,
    /// The IK solver for the robot's chain.
    pub solver: IkSolver,
    /// The configuration IK solutions are sorted against.
    pub seed_config: Vec<f64>,
    /// Joint velocity and acceleration limits and scaling factors, resolved.
    pub limits: ResolvedLimits,
    /// Robot, gripper, table, obstacles and the object's shape.
    pub world: CollisionWorld,
    /// Set once the limits' warnings are written: when the limits are first used.
    limits_warned: std::sync::Once,
    object: Option<ObjectParts>,
    grasps: OnceLock<(GraspSet, Option<AntipodalStats>)>,
}

impl Setup {
    /// Builds the set-up of `loaded`, with `packages` (from the command line) overriding the
    /// scenario's own package folders. Warnings (primitives grown to cover their meshes, SRDF
    /// pairs that touch) go to stderr, one line each, naming the file.
    ///
    /// ```
    /// use sharedgrasp::{LoadedScenario, Setup};
    ///
    /// let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/quickstart.ron");
    /// let setup = Setup::build(&LoadedScenario::load(scenario.as_ref())?, &Default::default())?;
    /// assert_eq!(setup.robot.chain.dof(), 6);
    /// // made on first use, then kept
    /// assert_eq!(setup.grasps()?.len(), 109);
    /// assert!(!setup.placements()?.is_empty());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn build(loaded: &LoadedScenario, packages: &PackageMap) -> Result<Self, SetupError> {
        let srdf = match &loaded.scenario.robot.srdf {
            Some(f) => Some(Srdf::from_file(&loaded.resolve(f))?),
            None => None,
        };
        let robot = load_robot(loaded, packages, srdf.as_ref())?;
        let seed_config = match &loaded.scenario.robot.seed_config {
            Some(c) => config(loaded, srdf.as_ref(), &robot, c, "robot.seed_config")?,
            None => robot
                .chain
                .joints
                .iter()
                .map(|j| 0.0f64.clamp(j.lower, j.upper))
                .collect(),
        };
        let limits = resolve_limits(loaded, &robot)?;
        let params = loaded.gripper_params()?;
        let gripper = Gripper::new(params, loaded.scenario.gripper.mount.iso())
            .map_err(|e| loaded.invalid_field("gripper", e.to_string()))?;
        let solver = ik_solver(loaded, &robot)?;
        let object = object_parts(loaded)?;
        let world = collision_world(
            loaded,
            &robot,
            &gripper,
            object.as_ref().map(|o| o.shape.clone()),
            srdf.as_ref(),
        )?;
        Ok(Self {
            loaded: loaded.clone(),
            robot,
            srdf,
            gripper,
            solver,
            seed_config,
            limits,
            world,
            limits_warned: std::sync::Once::new(),
            object,
            grasps: OnceLock::new(),
        })
    }

    /// The scenario file, for messages.
    pub fn path(&self) -> &Path {
        &self.loaded.path
    }

    /// An error about one field of the scenario.
    pub fn invalid(&self, field: &str, message: impl Into<String>) -> SetupError {
        self.loaded.invalid_field(field, message).into()
    }

    /// The object model (mesh in its frame, mass properties), if the scenario has an object.
    pub fn object(&self) -> Option<&ObjectModel> {
        self.object.as_ref().map(|o| &o.model)
    }

    /// The object model, or an error naming `what` needs one.
    pub fn require_object(&self, what: &str) -> Result<&ObjectModel, SetupError> {
        self.object()
            .ok_or_else(|| self.invalid("object", format!("{what} needs an object")))
    }

    /// Every candidate's geometry patch under `enc` (see [`crate::GeometryPatch`]): empty
    /// when the encoding has none, `None` when it has one and the scenario has no object.
    pub fn geometry(
        &self,
        enc: &crate::learning::encoding::Encoding,
        grasps: &GraspSet,
    ) -> Option<Vec<f32>> {
        enc.patches(self.object_shape(), grasps)
    }

    /// The object's collision shape in its own frame, if the scenario has an object.
    pub fn object_shape(&self) -> Option<&PlacedShape> {
        self.object.as_ref().map(|o| &o.shape)
    }

    /// The object's pose in the world, when the scenario fixes one.
    pub fn object_pose(&self) -> Option<Iso> {
        (self.loaded.scenario.object.as_ref())
            .and_then(|o| o.pose)
            .map(|p| p.iso())
    }

    fn placement_parts(&self) -> Result<&Placements, SetupError> {
        let parts = (self.object.as_ref())
            .ok_or_else(|| self.invalid("object", "the scenario has no object"))?;
        let spec = (self.loaded.scenario.object.as_ref()).expect("object parts imply a spec");
        Ok(parts.placements.get_or_init(|| {
            let (all, report) =
                crate::objects::placements(&parts.model, &spec.placements, &spec.physics);
            let kept = crate::objects::kept_placements(all.clone(), &report);
            Placements { all, report, kept }
        }))
    }

    /// Every stable placement of the object with its drop test, most probable first (made on
    /// first use).
    pub fn placement_report(&self) -> Result<(&[Placement], &PlacementReport), SetupError> {
        let p = self.placement_parts()?;
        Ok((&p.all, &p.report))
    }

    /// The placements that pass their drop test, most probable first (the order of the energy
    /// model's placement one-hot).
    pub fn placements(&self) -> Result<&[Placement], SetupError> {
        Ok(&self.placement_parts()?.kept)
    }

    /// Where the scenario's object poses are drawn (its `sampling` over its kept placements).
    pub fn pose_source(&self) -> Result<PoseSource<'_>, SetupError> {
        let s = &self.loaded.scenario;
        Ok(PoseSource {
            world: &self.world,
            placements: self.placements()?,
            workspace: &s.sampling.workspace,
            method: s.sampling.method,
            seed: s.seed,
        })
    }

    /// `m` object poses of stream `set`, standing on the table clear of obstacles (see
    /// `dataset::draw`).
    pub fn draw(&self, set: &str, m: usize) -> Result<Vec<(TablePose, Iso)>, SetupError> {
        crate::dataset::draw(&self.pose_source()?, set, m).map_err(|e| self.dataset_error(e))
    }

    /// Generates (or resumes, or shards) the dataset `spec` describes into `out`.
    pub fn generate_dataset(
        &self,
        spec: &DatasetSpec,
        out: &Path,
        opts: &GenerateOptions,
    ) -> Result<GenerateReport, SetupError> {
        self.require_object("a dataset")?;
        let from = self.pose_source()?;
        let grasps = self.grasps()?;
        // built when the first chunk is labelled, after the settings are checked
        let mut search = None;
        let mut label = |poses: &[Iso]| {
            let search = search.get_or_insert_with(|| self.shared_search_with(grasps));
            let labels = search.label(poses);
            labels.into_iter().map(|l| l.feasible).collect()
        };
        let with = Labelling {
            label: &mut label,
            grasps,
            chain: &self.robot.chain,
            // the file name only: shards run from other folders or machines must write the same
            // header
            scenario: (self.loaded.path.file_name())
                .map(|f| f.to_string_lossy().to_string())
                .unwrap_or_default(),
        };
        crate::dataset::generate(&from, with, spec, out, opts).map_err(|e| self.dataset_error(e))
    }

    fn dataset_error(&self, source: GenerateError) -> SetupError {
        SetupError::Dataset {
            path: self.loaded.path.clone(),
            source,
        }
    }

    /// The dataset in `dir`, read with the scenario's grasp set (refused when it labels another)
    /// and the object's shape (for encodings that read it).
    pub fn planned(&self, dir: &Path) -> Result<Planned, SetupError> {
        let grasps = self.grasps()?.clone();
        let planned = Planned::load(dir, grasps, self.gripper.params.jaw_max)?;
        Ok(match self.object_shape() {
            Some(shape) => planned.with_object(shape.clone()),
            None => planned,
        })
    }

    /// The grasp candidates (made on first use): loaded from the scenario's file, or sampled on
    /// the object with the stage seed derived from the master seed (and the sampler's own
    /// `seed`).
    pub fn grasps(&self) -> Result<&GraspSet, SetupError> {
        Ok(&self.grasps_with_stats()?.0)
    }

    /// The grasp candidates with the sampler's statistics (`None` for a grasp file).
    pub fn grasps_with_stats(&self) -> Result<&(GraspSet, Option<AntipodalStats>), SetupError> {
        if let Some(g) = self.grasps.get() {
            return Ok(g);
        }
        let made = self.make_grasps()?;
        Ok(self.grasps.get_or_init(|| made))
    }

    fn make_grasps(&self) -> Result<(GraspSet, Option<AntipodalStats>), SetupError> {
        let s = &self.loaded.scenario;
        match &s.grasps {
            Some(GraspSource::File(f)) => GraspSet::load(&self.loaded.resolve(f))
                .map(|g| (g, None))
                .map_err(|e| self.invalid("grasps", e.to_string())),
            Some(GraspSource::Sample(opts)) => {
                let obj = self.require_object("sampling grasps")?;
                let mut o = opts.clone();
                o.seed ^= stage_seed(s.seed, "grasps");
                crate::grasps::antipodal::sample(&obj.mesh, &self.gripper, &o)
                    .map(|(g, st)| (g, Some(st)))
                    .map_err(|e| self.invalid("grasps", e.to_string()))
            }
            None => Err(self.invalid("grasps", "the scenario names no grasp source")),
        }
    }

    /// A configuration given as joint values, or as the name of a state of the SRDF's planning
    /// group, with as many values as the chain has joints; `field` says where it was given
    /// (`robot.seed_config`, `--start`).
    pub fn config(&self, spec: &ConfigSpec, field: &str) -> Result<Vec<f64>, SetupError> {
        config(&self.loaded, self.srdf.as_ref(), &self.robot, spec, field)
    }

    /// The planner's settings: `planning` with the robot's resolved limits in `velocity` and
    /// `acceleration`, already scaled. The first call writes the limits' warnings (a default used,
    /// a key ignored) to stderr, one line each naming the scenario.
    pub fn planning_options(&self) -> PlanningOptions {
        self.limits_warned.call_once(|| {
            for w in &self.limits.warnings {
                eprintln!("warning: {}: joint limits: {w}", self.path().display());
            }
        });
        let (velocity, acceleration) = self.limits.scaled();
        PlanningOptions {
            velocity: Some(JointLimit::Each(velocity)),
            acceleration: Some(JointLimit::Each(acceleration)),
            velocity_scaling: None,
            acceleration_scaling: None,
            ..self.loaded.scenario.planning.clone()
        }
    }

    /// The resources our systems need (the robot's kinematics, the collision scene with the
    /// object's shape), for a host that installs them in its own world.
    pub fn ecs_resources(&self) -> (Kinematics, CollisionScene) {
        (
            Kinematics {
                solver: self.solver.clone(),
                seed_config: self.seed_config.clone(),
            },
            CollisionScene {
                world: self.world.clone(),
                margin: self.loaded.scenario.collision.margin,
            },
        )
    }

    /// What executing the scenario's plans in physics needs: the collision world and the object
    /// as a rapier body, with the scenario's `execution` options (the object's density unless
    /// they give one). The object's convex decomposition is made here, once.
    pub fn execution_scene(&self) -> Result<ExecutionScene, SetupError> {
        let model = self.require_object("executing a plan")?;
        let opts = self.loaded.scenario.execution.clone();
        let bad = |e: String| self.invalid("object.mesh", format!("{}: {e}", model.path.display()));
        let mass = match opts.density {
            Some(d) => MassProperties::of(&model.mesh, d)
                .ok_or_else(|| bad("the mesh encloses no volume".into()))?,
            None => model.mass.clone(),
        };
        let support: Vec<_> = self.placements()?.iter().map(|p| p.normal).collect();
        let body =
            ObjectBody::new(&model.mesh, mass, &support, &opts).map_err(|e| bad(e.to_string()))?;
        Ok(ExecutionScene::new(self.world.clone(), body, opts))
    }

    /// A shared-grasp search session over the scenario's grasp set.
    pub fn shared_search(&self) -> Result<SharedSearch, SetupError> {
        Ok(self.shared_search_with(self.grasps()?))
    }

    /// A shared-grasp search session over `grasps`.
    pub fn shared_search_with(&self, grasps: &GraspSet) -> SharedSearch {
        let (kin, scene) = self.ecs_resources();
        SharedSearch::new(kin, scene, grasps).with_planning(self.planning_options())
    }

    /// A search session that also answers J^R and J^O with the feasibility model in
    /// `model_path` (refused when trained on another grasp set or other placements).
    pub fn shared_search_with_model(&self, model_path: &Path) -> Result<SharedSearch, SetupError> {
        let grasps = self.grasps()?;
        let model = EnergyModel::load(model_path, Some(&grasps.hash_hex()))?;
        let placements = self.placements()?;
        let enc = &model.meta.encoding;
        let bad = |message: String| ScenarioError::Invalid {
            path: model_path.to_path_buf(),
            field: "encoding".into(),
            message,
        };
        if enc.pair {
            return Err(
                bad("a pair (D) model: J^R and J^O need the feasibility model".into()).into(),
            );
        }
        // a model without the placement one-hot (one trained across objects) has no count
        if enc.object_pose && enc.placements != 0 && enc.placements != placements.len() {
            return Err(bad(format!(
                "trained on {} placements, the scenario's object has {}",
                enc.placements,
                placements.len()
            ))
            .into());
        }
        let geometry = self
            .geometry(enc, grasps)
            .ok_or_else(|| bad("the model reads the object's shape: give an object".into()))?;
        let cands = crate::learning::encoding::Candidates {
            grasps,
            geometry: &geometry,
        };
        let scorer = crate::learning::predict::EnergyScorer::new(model.mlp, enc.clone(), cands)
            .map_err(|e| bad(e.to_string()))?;
        let resource = crate::resources::EnergyModelResource {
            scorer,
            thresholds: model.meta.thresholds,
        };
        Ok(self
            .shared_search_with(grasps)
            .with_model(resource, placements.iter().map(|p| p.pose).collect()))
    }
}

/// Loads the robot, with extra packages (from the command line) overriding the scenario's, and
/// `robot.collision_urdf`'s primitives substituted when given.
fn load_robot(
    loaded: &LoadedScenario,
    extra: &PackageMap,
    srdf: Option<&Srdf>,
) -> Result<UrdfRobot, SetupError> {
    let r = &loaded.scenario.robot;
    let mut packages = PackageMap::default();
    for (k, v) in r.packages.iter() {
        packages.insert(k.clone(), loaded.resolve(v));
    }
    for (k, v) in extra.iter() {
        packages.insert(k.clone(), v.clone());
    }
    let spec = chain_spec(loaded, srdf)?;
    let mut robot = UrdfRobot::from_file(&loaded.resolve(&r.urdf), &packages, &spec)?;
    if let Some(file) = &r.collision_urdf {
        let given = UrdfRobot::from_file(&loaded.resolve(file), &packages, &spec)?;
        let report = crate::collision::enclose::substitute(&mut robot, &given, r.grow_primitives)
            .map_err(|source| SetupError::Collision {
            path: loaded.path.clone(),
            source,
        })?;
        for l in report.iter().filter(|l| l.excursion_m > 0.0) {
            eprintln!(
                "warning: {}: robot.collision_urdf: link '{}' has mesh vertices up to \
                 {:.2} mm outside its primitives; {}",
                loaded.path.display(),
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

/// Which chain to take from the URDF: `robot.base` and `robot.tip`, with the SRDF planning
/// group's chain filling in the ones not given. A given one that differs from the chain's is an
/// error naming both.
fn chain_spec(loaded: &LoadedScenario, srdf: Option<&Srdf>) -> Result<ChainSpec, SetupError> {
    let r = &loaded.scenario.robot;
    let mut spec = ChainSpec {
        base: r.base.clone(),
        tip: r.tip.clone(),
    };
    let Some(srdf) = srdf else {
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
                return Err(loaded
                    .invalid_field(
                        field,
                        format!(
                            "'{g}' differs from '{from_srdf}', which the chain of group \
                             '{group}' in {} gives",
                            srdf.path.display()
                        ),
                    )
                    .into());
            }
            Some(_) => {}
            None => *given = Some(from_srdf.clone()),
        }
    }
    Ok(spec)
}

/// See [`Setup::config`].
fn config(
    loaded: &LoadedScenario,
    srdf: Option<&Srdf>,
    robot: &UrdfRobot,
    spec: &ConfigSpec,
    field: &str,
) -> Result<Vec<f64>, SetupError> {
    let dof = robot.chain.dof();
    let q = match spec {
        ConfigSpec::Values(q) => q.clone(),
        ConfigSpec::Named(name) => named_config(loaded, srdf, robot, name, field)?,
    };
    if q.len() != dof {
        return Err(loaded
            .invalid_field(
                field,
                format!("has {} values, the chain has {dof} joints", q.len()),
            )
            .into());
    }
    Ok(q)
}

/// The state `name` of the SRDF's planning group, for the chain's joints.
fn named_config(
    loaded: &LoadedScenario,
    srdf: Option<&Srdf>,
    robot: &UrdfRobot,
    name: &str,
    field: &str,
) -> Result<Vec<f64>, SetupError> {
    let Some(srdf) = srdf else {
        return Err(loaded
            .invalid_field(
                field,
                format!("'{name}' names a group state, but the scenario has no robot.srdf"),
            )
            .into());
    };
    let group = srdf
        .planning_group(loaded.scenario.robot.group.as_deref())?
        .ok_or_else(|| {
            loaded.invalid_field(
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

/// The robot's joint velocity and acceleration limits and scaling factors, from
/// `planning.velocity` / `planning.acceleration`, `robot.joint_limits`, the URDF and the stated
/// defaults, in that order (see [`limits::resolve`]).
fn resolve_limits(
    loaded: &LoadedScenario,
    robot: &UrdfRobot,
) -> Result<ResolvedLimits, SetupError> {
    let yaml = match &loaded.scenario.robot.joint_limits {
        Some(p) => Some(MoveitLimits::from_file(&loaded.resolve(p))?),
        None => None,
    };
    limits::resolve(&robot.chain, yaml.as_ref(), &loaded.scenario.planning).map_err(|e| {
        loaded
            .invalid_field(&format!("planning.{}", e.field), e.message)
            .into()
    })
}

/// The IK solver for the robot's chain.
fn ik_solver(loaded: &LoadedScenario, robot: &UrdfRobot) -> Result<IkSolver, SetupError> {
    let r = &loaded.scenario.robot;
    let mut numeric = r.numeric.clone();
    numeric.seed ^= loaded.scenario.seed;
    let mut solver = IkSolver::new(&robot.chain, r.ik, numeric)
        .map_err(|e| loaded.invalid_field("robot.ik", e.to_string()))?;
    if let (IkSolver::Analytic(g), Some((p, o))) = (&mut solver, r.analytic_tolerance) {
        g.set_tolerance(p, o);
    }
    Ok(solver)
}

/// The object's model and collision shape, if the scenario has an object.
fn object_parts(loaded: &LoadedScenario) -> Result<Option<ObjectParts>, SetupError> {
    let Some(o) = &loaded.scenario.object else {
        return Ok(None);
    };
    let t = o.transform.map(|p| p.iso());
    let model = ObjectModel::load(&loaded.resolve(&o.mesh), o.scale, t.as_ref(), o.density)
        .map_err(|e| loaded.invalid_field("object", e.to_string()))?;
    let shape = crate::collision::shapes::mesh_to_shape(&model.mesh, &model.path, o.mesh_mode)
        .map_err(|source| SetupError::Collision {
            path: loaded.path.clone(),
            source,
        })?;
    Ok(Some(ObjectParts {
        model,
        shape,
        placements: OnceLock::new(),
    }))
}

/// The collision world: robot, gripper, table, obstacles and the object's shape, with the
/// allowed-collision matrix from the cache (or sampled), and the SRDF's exemptions on top.
fn collision_world(
    loaded: &LoadedScenario,
    robot: &UrdfRobot,
    gripper: &Gripper,
    object: Option<PlacedShape>,
    srdf: Option<&Srdf>,
) -> Result<CollisionWorld, SetupError> {
    let s = &loaded.scenario;
    let wrap = |source| SetupError::Collision {
        path: loaded.path.clone(),
        source,
    };
    let mut obstacles = Vec::new();
    for o in &s.scene.obstacles {
        obstacles.push(Obstacle {
            name: o.name.clone(),
            pose: o.pose.iso(),
            shape: o.shape.build(loaded.dir()).map_err(wrap)?,
        });
    }
    let mut world = CollisionWorld::new(
        robot,
        s.robot.mesh_mode,
        Some(gripper.clone()),
        s.scene.table.as_ref(),
        obstacles,
        object,
        |w| cached_or_sampled(w, &s.collision.acm),
    )
    .map_err(wrap)?;
    if let Some(srdf) = srdf {
        let mut acm = world.acm().clone();
        for w in acm.apply_srdf(&world, srdf) {
            eprintln!("warning: {w}");
        }
        world.set_acm(acm);
    }
    Ok(world)
}

//! A robot of your own: load its URDF, solve IK at a TCP target, then plan shared grasps with it
//! over the bundled bottle, from a scenario written in code.
//!
//! Run: `cargo run --release --example custom_robot [URDF] [BASE TIP]`
//! (default: our UR5, `assets/robots/ur5/ur5.urdf`, from its root to its last link).
//!
//! A URDF's `package://` mesh names resolve through `ROS_PACKAGE_PATH` (or a scenario's
//! `robot.packages`); links without `<collision>` geometry are not checked against anything.

use std::path::{Path, PathBuf};

use sharedgrasp::{
    ChainSpec, IkKind, IkSolver, LoadedScenario, Method, NumericOptions, PackageMap, Setup,
    UrdfRobot, iso_from_xyz_rpy,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<String> = std::env::args().skip(1).collect();
    let urdf = args
        .first()
        .map_or_else(|| repo.join("assets/robots/ur5/ur5.urdf"), PathBuf::from);
    let spec = ChainSpec {
        base: args.get(1).cloned(),
        tip: args.get(2).cloned(),
    };

    // the robot alone: its chain, and every IK solution at a target in front of it
    let robot = UrdfRobot::from_file(&urdf, &PackageMap::default(), &spec)?;
    let chain = &robot.chain;
    println!(
        "{}: {} joints from {} to {}: {:?}",
        urdf.display(),
        chain.dof(),
        chain.base_link,
        chain.tip_link,
        chain.joint_names()
    );
    let solver = IkSolver::new(chain, IkKind::Auto, NumericOptions::default())?;
    let target = iso_from_xyz_rpy([0.0, 0.4, 0.25], [std::f64::consts::PI, 0.0, 0.0]);
    let seed = vec![0.0; chain.dof()];
    let solutions = solver.solve(chain, &target, &seed);
    println!(
        "{} IK ({}): {} solutions at the flange target",
        chain.name,
        solver.name(),
        solutions.len()
    );
    if let Some(q) = solutions.first() {
        let (dp, dr) = sharedgrasp::pose_error(&chain.tip_pose(q), &target);
        println!("nearest to zero: {q:.3?} (FK error {dp:.1e} m, {dr:.1e} rad)");
    }

    // the same robot in a whole scene, written as a scenario in code: the WRS gripper on its
    // flange, a table, the bundled bottle with 57 sampled antipodal grasps
    let scenario = format!(
        r#"(
            robot: (urdf: {urdf:?}, base: {base:?}, tip: {tip:?}, ik: auto),
            gripper: (preset: wrs),
            object: (mesh: {mesh:?}, placements: (merge_rolls: true)),
            grasps: Sample((surface_samples: 260, rotation_step_deg: 60.0, count: 57)),
            seed: 1,
        )"#,
        urdf = std::path::absolute(&urdf)?,
        base = spec.base,
        tip = spec.tip,
        mesh = repo.join("assets/objects/bottle.obj"),
    );
    let loaded = LoadedScenario::parse(&scenario, &repo.join("custom_robot.ron"))?;
    let setup = Setup::build(&loaded, &PackageMap::default())?;
    let mut search = setup.shared_search()?;
    let upright = setup.placements()?[0].pose;
    let init = iso_from_xyz_rpy([0.25, 0.35, 0.0], [0.0, 0.0, 0.3]) * upright;
    let goal = iso_from_xyz_rpy([-0.2, 0.4, 0.0], [0.0, 0.0, 1.2]) * upright;
    let a = search.query(&init, &goal, Method::A, 0)?;
    println!(
        "bottle moved across the table: {} of {} grasps feasible at the start, {} at the goal, {} \
         shared; picked {:?}",
        a.feasible_init.len(),
        setup.grasps()?.len(),
        a.feasible_goal.len(),
        a.shared.len(),
        a.selected
    );
    Ok(())
}

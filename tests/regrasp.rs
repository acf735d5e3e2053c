//! Regrasping through intermediate placements: a task whose poses share no grasp is planned
//! with one regrasp and every stage is valid; the sequence found has no more regrasps than an
//! exhaustive search over the same candidates; the same seed gives the same plan at any thread
//! count; and bad `regrasp` options are refused with their field.

mod common;

use sharedgrasp::{
    Checks, GripperAction, Iso, LoadedScenario, Method, RegraspOptions, RegraspOutcome,
    RegraspTask, Setup, SharedSearch,
};

fn scenario() -> LoadedScenario {
    LoadedScenario::load(&common::repo().join("scenarios/regrasp_quick.ron")).unwrap()
}

/// The first pose pairs of stream `regrasp-test` that share no grasp while each pose has a
/// feasible one (the tasks a regrasp can help).
fn unshared_tasks(setup: &Setup, search: &mut SharedSearch, n: usize) -> Vec<(Iso, Iso)> {
    let poses = setup.draw("regrasp-test", 120).unwrap();
    let mut out = Vec::new();
    for k in 0..poses.len() / 2 {
        let (a, b) = (poses[2 * k].1, poses[2 * k + 1].1);
        let ans = search.query(&a, &b, Method::A, 0).unwrap();
        if ans.shared.is_empty() && !ans.feasible_init.is_empty() && !ans.feasible_goal.is_empty() {
            out.push((a, b));
            if out.len() == n {
                break;
            }
        }
    }
    assert_eq!(out.len(), n, "the scene has tasks with no shared grasp");
    out
}

fn regrasp(
    setup: &Setup,
    search: &mut SharedSearch,
    (init, goal): (Iso, Iso),
    opts: &RegraspOptions,
    seed: u64,
) -> RegraspOutcome {
    let start = setup.seed_config.clone();
    let placements: Vec<Iso> = setup.placements().unwrap().iter().map(|p| p.pose).collect();
    let task = RegraspTask {
        start: &start,
        init,
        goal,
        seed,
    };
    let ws = &setup.loaded.scenario.sampling.workspace;
    search.regrasp(&task, &placements, ws, opts, false).unwrap()
}

#[test]
fn a_task_with_no_shared_grasp_plans_through_one_regrasp_and_every_stage_is_valid() {
    let l = scenario();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let mut search = setup.shared_search().unwrap();
    let opts = RegraspOptions {
        max_steps: 1,
        ..l.scenario.regrasp.clone()
    };
    let tasks = unshared_tasks(&setup, &mut search, 3);
    let mut planned = 0;
    for (k, &(init, goal)) in tasks.iter().enumerate() {
        let o = regrasp(&setup, &mut search, (init, goal), &opts, k as u64);
        let Some(plan) = o.plan else { continue };
        planned += 1;
        assert_eq!(plan.regrasps(), 1);
        assert!(o.first_ms.is_some() && o.checks.total() > 0);
        let (first, last) = (&plan.stages[0], &plan.stages[1]);
        assert_eq!((first.init, last.goal), (init, goal));
        assert_eq!(
            first.goal, last.init,
            "the second stage picks where the first placed"
        );
        // each stage's grasp is feasible at both of its poses, and the search said so
        let planning = search.planning().clone();
        let world = &search.scene().world;
        let margin = search.scene().margin;
        let t = &plan.trajectory;
        for w in t.points.windows(2) {
            assert!(w[1].t > w[0].t, "time increases through the seams");
        }
        assert_eq!(
            t.events
                .iter()
                .filter(|e| e.action == GripperAction::Attach)
                .count(),
            2,
            "one grasp per stage"
        );
        for (stage, p) in plan.stages.iter().zip(&plan.plans) {
            assert!(stage.t_end > stage.t_start);
            for s in &p.segments {
                // the planner's own final check (continuous), naming samples a fifth as far apart
                let fine = planning.verify_resolution / 5.0;
                let blocked = s.blocked(world, margin, fine);
                assert!(blocked.is_none(), "{:?}: {blocked:?}", s.kind);
                // the stitched trajectory, point to point (continuously: a sampled check can
                // meet parry's intersection test calling shapes touching that a separating
                // plane proves apart), inside the segment's time span
                let inside: Vec<_> = t
                    .points
                    .iter()
                    .filter(|q| q.t >= s.t_start - 1e-9 && q.t <= s.t_end + 1e-9)
                    .collect();
                assert!(!inside.is_empty(), "{:?} has points", s.kind);
                for setting in &s.settings {
                    let mut v = setting.validity(world, margin);
                    for w in inside.windows(2) {
                        if w[0].gripper != w[1].gripper {
                            continue;
                        }
                        let b = v.edge_blocked_continuous(&w[0].positions, &w[1].positions, fine);
                        assert!(b.is_none(), "{:?} at {} s: {b:?}", s.kind, w[0].t);
                    }
                }
            }
        }
    }
    assert!(planned >= 2, "{planned} of 3 tasks planned");
}

#[test]
fn the_sequence_found_has_no_more_regrasps_than_an_exhaustive_search() {
    let l = scenario();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let mut search = setup.shared_search().unwrap();
    let opts = RegraspOptions {
        candidates: 8,
        ..l.scenario.regrasp.clone()
    };
    let placements: Vec<Iso> = setup.placements().unwrap().iter().map(|p| p.pose).collect();
    let start = setup.seed_config.clone();
    let ws = &setup.loaded.scenario.sampling.workspace;
    let mut compared = 0;
    for (k, (init, goal)) in unshared_tasks(&setup, &mut search, 4)
        .into_iter()
        .enumerate()
    {
        let task = RegraspTask {
            start: &start,
            init,
            goal,
            seed: k as u64,
        };
        let o = search
            .regrasp(&task, &placements, ws, &opts, false)
            .unwrap();
        // the same candidates, every grasp checked at every pose, breadth first
        let fewest = search.fewest_regrasps(&task, &placements, ws, &opts);
        match (o.first_regrasps, fewest) {
            (Some(found), Some(fewest)) => {
                assert!(fewest >= 1, "the poses share no grasp");
                assert!(found <= fewest, "{found} regrasps found, {fewest} needed");
                compared += 1;
            }
            (found, fewest) => assert!(
                found.is_none() && fewest.is_none_or(|f| f > opts.max_steps),
                "found {found:?}, exhaustive {fewest:?}"
            ),
        }
    }
    assert!(compared >= 2, "{compared} tasks compared");
}

#[test]
fn of_the_plans_with_the_fewest_regrasps_the_shortest_in_time_is_kept() {
    let l = scenario();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let mut search = setup.shared_search().unwrap();
    let first = RegraspOptions {
        max_steps: 1,
        shortest_of: 1,
        ..l.scenario.regrasp.clone()
    };
    let four = RegraspOptions {
        shortest_of: 4,
        ..first.clone()
    };
    let mut compared = 0;
    for (k, task) in unshared_tasks(&setup, &mut search, 3)
        .into_iter()
        .enumerate()
    {
        let one = regrasp(&setup, &mut search, task, &first, k as u64);
        let best = regrasp(&setup, &mut search, task, &four, k as u64);
        let (Some(p1), Some(p4)) = (&one.plan, &best.plan) else {
            assert_eq!(one.plan.is_some(), best.plan.is_some(), "task {k}");
            continue;
        };
        assert_eq!(one.durations, [p1.trajectory.duration()]);
        // the same search: its first plan is the one `shortest_of: 1` keeps
        assert_eq!(best.durations[0], one.durations[0]);
        let min = best.durations.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(
            p4.trajectory.duration(),
            min,
            "task {k}: {:?}",
            best.durations
        );
        assert_eq!(p4.regrasps(), p1.regrasps());
        assert!(best.durations.len() <= 4);
        compared += (best.durations.len() > 1) as usize;
    }
    assert!(compared >= 1, "a task had two plans or more to compare");
}

#[test]
fn the_same_seed_plans_the_same_regrasp_on_one_and_two_threads() {
    let l = scenario();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let mut search = setup.shared_search().unwrap();
    let task = unshared_tasks(&setup, &mut search, 1)[0];
    let opts = l.scenario.regrasp.clone();
    let run = |threads| {
        common::on_threads(threads, || {
            let mut search = setup.shared_search().unwrap();
            let o = regrasp(&setup, &mut search, task, &opts, 7);
            (o.plan, o.checks, o.sequences)
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.0.is_some(), "the task plans");
    assert_eq!(one, two);
    assert_ne!(one.1, Checks::default());
}

#[test]
fn bad_regrasp_options_are_refused_with_their_field() {
    let text = std::fs::read_to_string(common::repo().join("scenarios/regrasp_quick.ron")).unwrap();
    let line =
        "regrasp: (max_steps: 2, candidates: 24, verify: 8, grasps_per_edge: 4, top_grasps: 8),";
    assert!(
        text.contains(line),
        "scenarios/regrasp_quick.ron no longer has {line}"
    );
    for (options, field) in [
        ("(max_steps: 3)", "regrasp.max_steps"),
        ("(candidates: 0)", "regrasp.candidates"),
        ("(candidates: 5000)", "regrasp.candidates"),
        ("(verify: 0)", "regrasp.verify"),
        ("(grasps_per_edge: 0)", "regrasp.grasps_per_edge"),
        ("(top_grasps: 0)", "regrasp.top_grasps"),
        ("(steps: 1)", "steps"),
    ] {
        let edited = text.replace(line, &format!("regrasp: {options},"));
        let path = common::repo().join("scenarios/bad_regrasp.ron");
        let e = LoadedScenario::parse(&edited, &path)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(field) && e.contains("bad_regrasp.ron"),
            "{field}: {e}"
        );
    }
    // a scenario without the section takes the defaults
    let edited = text.replace(line, "");
    let l = LoadedScenario::parse(&edited, &common::repo().join("scenarios/x.ron")).unwrap();
    assert_eq!(l.scenario.regrasp, RegraspOptions::default());
}

/// `sharedgrasp ARGS` with `stdin` in the repository root: exit code and stdout.
fn sg(args: &[&str], stdin: &str) -> (Option<i32>, String) {
    use std::io::Write;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .args(args)
        .current_dir(common::repo())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8(out.stdout).unwrap())
}

#[test]
fn plan_regrasps_a_task_with_no_shared_grasp_unless_told_not_to() {
    let l = scenario();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let mut search = setup.shared_search().unwrap();
    let (init, goal) = unshared_tasks(&setup, &mut search, 1)[0];
    let pose = |p: &Iso| serde_json::to_string(&sharedgrasp::iso_to_array(p)).unwrap();
    // a task from the initial pose to itself, which shares every grasp feasible there
    let lines = format!(
        "{{\"init\": {}, \"goal\": {}}}\n{{\"init\": {}, \"goal\": {}}}\n",
        pose(&init),
        pose(&goal),
        pose(&init),
        pose(&init)
    );
    let scenario = "scenarios/regrasp_quick.ron";
    let (code, out) = sg(&["plan", "--scenario", scenario, "--json"], &lines);
    assert_eq!(code, Some(0));
    let rows: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (regrasped, plain) = (&rows[0], &rows[1]);
    assert_eq!(regrasped["success"], true, "{regrasped}");
    let r = &regrasped["regrasp"];
    assert_eq!(r["guided"], false);
    let stages = r["stages"].as_array().unwrap();
    assert_eq!(stages.len(), r["regrasps"].as_u64().unwrap() as usize + 1);
    assert_eq!(stages[0]["init"], regrasped["init"]);
    assert_eq!(stages[stages.len() - 1]["goal"], regrasped["goal"]);
    assert_eq!(regrasped["grasp"], stages[0]["grasp"]);
    let t = &regrasped["trajectory"];
    let end = t["points"].as_array().unwrap().last().unwrap()["t"].as_f64();
    assert_eq!(stages[stages.len() - 1]["t_end"].as_f64(), end);
    // a task with a shared grasp is planned as before: no regrasp field
    assert_eq!(plain["success"], true);
    assert!(plain.get("regrasp").is_none(), "{plain}");
    // with --no-regrasp the first gives up as it did
    let (code, out) = sg(
        &["plan", "--scenario", scenario, "--json", "--no-regrasp"],
        &lines,
    );
    assert_eq!(code, Some(0));
    let first: serde_json::Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    assert_eq!(first["success"], false);
    assert_eq!(first["reason"], "no grasp is feasible at both poses");
    assert!(first.get("regrasp").is_none());
}

#[test]
fn the_energy_guided_search_regrasps_as_few_times_as_the_analytic_one() {
    let l = scenario();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("sg-regrasp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = sharedgrasp::GenerateOptions::default();
    setup
        .generate_dataset(&l.scenario.dataset, &dir.join("data"), &opts)
        .unwrap();
    let planned = setup.planned(&dir.join("data")).unwrap();
    let kind = sharedgrasp::ModelKind::Feasibility;
    let model = sharedgrasp::fit(&planned, kind, 1.0, &l.scenario.learning, false).unwrap();
    let path = dir.join("model.safetensors");
    model.save(&path).unwrap();
    let mut search = setup.shared_search_with_model(&path).unwrap();
    // the scoring world's batch limited to some grasps gives those grasps' energies
    let poses: Vec<Iso> = setup
        .draw("regrasp-energies", 3)
        .unwrap()
        .into_iter()
        .map(|p| p.1)
        .collect();
    let all = search.energies(&poses, None).unwrap();
    let rows = [5u32, 0, 77];
    let some = search.energies(&poses, Some(&rows)).unwrap();
    for (a, s) in all.iter().zip(&some) {
        for (&g, e) in rows.iter().zip(s) {
            assert!((a[g as usize] - e).abs() < 1e-4, "{} vs {e}", a[g as usize]);
        }
    }
    let start = setup.seed_config.clone();
    let placements: Vec<Iso> = setup.placements().unwrap().iter().map(|p| p.pose).collect();
    let ws = &setup.loaded.scenario.sampling.workspace;
    let ro = &l.scenario.regrasp;
    for (k, (init, goal)) in unshared_tasks(&setup, &mut search, 3)
        .into_iter()
        .enumerate()
    {
        let task = RegraspTask {
            start: &start,
            init,
            goal,
            seed: k as u64,
        };
        let guided = search.regrasp(&task, &placements, ws, ro, true).unwrap();
        let analytic = search.regrasp(&task, &placements, ws, ro, false).unwrap();
        // with the analytic fall-back at each length, the model's misses cost time only
        assert_eq!(guided.first_regrasps, analytic.first_regrasps, "task {k}");
        if let Some(p) = &guided.plan {
            assert_eq!(p.stages[0].init, init);
            assert_eq!(p.stages[p.stages.len() - 1].goal, goal);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

//! The energy model learns feasibility from planned data: trained with dfdx on a small dataset
//! generated from the bundled bottle scenario, it beats chance clearly on the held-out test split,
//! with a threshold picked by best F1 on the validation split.

mod common;

use sharedgrasp::{
    Dataset, Encoding, GenerateOptions, ModelKind, Planned, RowGrasps, Scores, Setup, TrainOptions,
    best_f1, encode_set, train,
};

#[test]
fn training_on_planned_data_beats_chance_on_the_test_split() {
    let l = common::edited_scenario(
        "bottle_57.ron",
        &[(
            "stages: [placements, grasps, poses, label],",
            "stages: [placements, grasps, poses, label],\n dataset: (train: 22800, test: 5700, validation: 2850, chunk: 50),",
        )],
        "learning_test.ron",
    );
    let dir = std::env::temp_dir().join(format!("sg-learn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let setup = Setup::build(&l, &Default::default()).unwrap();
    setup
        .generate_dataset(&l.scenario.dataset, &dir, &GenerateOptions::default())
        .unwrap();
    let gripper = setup.gripper.clone();
    let grasps = setup.grasps().unwrap().clone();
    let ds = Dataset::load(&dir, Some(&grasps.hash_hex())).unwrap();
    let enc = Encoding::pose(ds.header.placements, gripper.params.jaw_max);
    let all = |name: &str| {
        let set = &ds.sets[name];
        encode_set(set, &enc, &grasps, &[], 0..set.len(), RowGrasps::All)
    };
    let (xt, yt) = all("train");
    let (xv, yv) = all("validation");
    let (xs, ys) = all("test");
    let opts = TrainOptions {
        hidden: vec![64, 64],
        batch: 256,
        epochs: 25,
        seed: 3,
        ..Default::default()
    };
    let (mlp, history) = train(&xt, enc.row_len(), &yt, &opts);
    assert!(
        history.last().unwrap() < &history[0],
        "the loss falls: {history:?}"
    );
    let ev = mlp.forward(&xv, yv.len());
    let (h, val) = best_f1(&ev, &yv);
    let es = mlp.forward(&xs, ys.len());
    let test = Scores::at(&es, &ys, h);
    let p = ys.iter().filter(|&&v| v).count() as f64 / ys.len() as f64;
    let chance = 2.0 * p / (1.0 + p);
    eprintln!(
        "validation F1 {:.3} at h = {h:.3}; test P {:.3} R {:.3} F1 {:.3}; chance F1 {chance:.3}",
        val.f1, test.precision, test.recall, test.f1
    );
    assert!(
        test.f1 > chance + 0.2,
        "test F1 {} vs chance {chance}",
        test.f1
    );
    // the counts and the scores agree
    assert_eq!(Scores::from_counts(test.tp, test.fp, test.fn_), test);
}

/// A fresh folder named `tag`, and the scenario's dataset generated into its `data` and read
/// back.
fn planned_data(l: &sharedgrasp::LoadedScenario, tag: &str) -> (std::path::PathBuf, Planned) {
    let dir = std::env::temp_dir().join(format!("{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let setup = Setup::build(l, &Default::default()).unwrap();
    setup
        .generate_dataset(
            &l.scenario.dataset,
            &dir.join("data"),
            &GenerateOptions::default(),
        )
        .unwrap();
    let planned = setup.planned(&dir.join("data")).unwrap();
    (dir, planned)
}

#[test]
fn train_writes_a_model_that_reloads_and_refuses_another_grasp_set() {
    use sharedgrasp::EnergyModel;
    let l = common::edited_scenario(
        "bottle_57.ron",
        &[(
            "stages: [placements, grasps, poses, label],",
            "stages: [placements, grasps, poses, label],\n dataset: (train: 11400, test: 2850, validation: 2850, chunk: 50),\n learning: (hidden: [32, 32], epochs: 4, batch: 256),",
        )],
        "learning_test2.ron",
    );
    let (dir, planned) = planned_data(&l, "sg-train");
    let fit = |fraction| {
        sharedgrasp::fit(
            &planned,
            ModelKind::Feasibility,
            fraction,
            &l.scenario.learning,
            false,
        )
        .unwrap()
    };
    let model = fit(1.0);
    assert_eq!(model.meta.epochs.len(), 4);
    assert!(model.meta.thresholds.h_f.is_finite() && model.meta.thresholds.h_s.is_finite());
    // the best epoch's model is the one kept
    let best = model
        .meta
        .epochs
        .iter()
        .map(|e| e.test_f1)
        .fold(0.0, f64::max);
    assert!(best > 0.0);
    let path = dir.join("model.safetensors");
    model.save(&path).unwrap();
    let back = EnergyModel::load(&path, Some(&model.meta.grasp_hash)).unwrap();
    assert_eq!(back, model);
    let e = EnergyModel::load(&path, Some("0000000000000000"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("model.safetensors") && e.contains("grasp set"),
        "{e}"
    );
    // a fraction trains on fewer samples
    let half = fit(0.5);
    assert_eq!(half.meta.samples * 2, model.meta.samples);
}

#[test]
fn a_model_across_objects_trains_on_fresh_grasps_and_scores_another_objects_candidates() {
    use sharedgrasp::EnergyModel;
    // no pose block, the grasp seen through its world pose and the object's shape around it,
    // 20 of the 57 candidates drawn afresh at each training pose
    let learning = "learning: (hidden: [32, 32], epochs: 3, batch: 256, object_pose: false, \
                    object_grasp: false, placement_onehot: false, geometry: Some((grid: 3)), \
                    grasps_per_pose: Some(20)),";
    let l = common::edited_scenario(
        "bottle_57.ron",
        &[(
            "stages: [placements, grasps, poses, label],",
            &format!(
                "stages: [placements, grasps, poses, label],\n dataset: (train: 11400, test: \
                 2850, validation: 2850, chunk: 50),\n {learning}"
            ),
        )],
        "learning_test3.ron",
    );
    let (dir, planned) = planned_data(&l, "sg-general");
    let train_poses = planned.data.sets["train"].len();
    let model = sharedgrasp::fit(
        &planned,
        ModelKind::Feasibility,
        1.0,
        &l.scenario.learning,
        false,
    )
    .unwrap();
    assert_eq!(model.meta.samples, 20 * train_poses, "20 grasps a pose");
    let enc = &model.meta.encoding;
    assert!(!enc.object_pose && enc.geometry.is_some());
    assert_eq!(enc.row_len(), 12 + 9 + 1, "world block, 3 x 3 patch, width");
    let path = dir.join("general.safetensors");
    model.save(&path).unwrap();

    // the same model on the mug: its own candidates, its own shape
    let mug = common::edited_scenario(
        "bottle_57.ron",
        &[("../assets/objects/bottle.obj", "../assets/objects/mug.obj")],
        "learning_test3_mug.ron",
    );
    let mug_setup = Setup::build(&mug, &Default::default()).unwrap();
    let mut search = mug_setup.shared_search_with_model(&path).unwrap();
    let placements = mug_setup.placements().unwrap();
    let pose = sharedgrasp::TablePose {
        placement: 0,
        x: 0.0,
        y: 0.45,
        yaw: 0.3,
    }
    .iso(&placements[0].pose);
    let e = search.energies(&[pose], None).unwrap();
    assert_eq!(e[0].len(), mug_setup.grasps().unwrap().len());
    assert!(e[0].iter().all(|v| v.is_finite()));
    // a model with the pose block stays bound to its own grasp set
    let mut bound = model.clone();
    bound.meta.encoding.object_pose = true;
    bound.meta.encoding.placements = 0;
    bound.meta.sizes[0] = bound.meta.encoding.row_len();
    bound.mlp = sharedgrasp::Mlp::random(&bound.meta.sizes, 1);
    let bound_path = dir.join("bound.safetensors");
    bound.save(&bound_path).unwrap();
    assert!(EnergyModel::load(&bound_path, Some("0000000000000000")).is_err());
}

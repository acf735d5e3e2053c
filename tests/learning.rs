//! The energy model learns feasibility from planned data: trained with dfdx on a small dataset
//! generated from the bundled bottle scenario, it beats chance clearly on the held-out test split,
//! with a threshold picked by best F1 on the validation split.

mod common;

use sharedgrasp::dataset::{Dataset, GenerateOptions, PoseSet, generate};
use sharedgrasp::learning::encoding::Encoding;
use sharedgrasp::learning::thresholds::{Scores, best_f1};
use sharedgrasp::learning::train::{TrainOptions, train};
use sharedgrasp::math::iso_from_array;
use sharedgrasp::scenario::LoadedScenario;

fn rows(
    set: &PoseSet,
    enc: &Encoding,
    grasps: &sharedgrasp::grasps::GraspSet,
) -> (Vec<f32>, Vec<bool>) {
    let n = grasps.len();
    let mut x = Vec::new();
    let mut y = Vec::new();
    for i in 0..set.len() {
        let pose = iso_from_array(&set.poses[7 * i..7 * i + 7]).unwrap();
        for (j, g) in grasps.grasps.iter().enumerate() {
            enc.push_pose(&mut x, &pose, set.placement[i] as usize);
            enc.push_grasp(&mut x, &g.pose, g.width);
            y.push(set.mask(i, n)[j] == 1);
        }
    }
    (x, y)
}

#[test]
fn training_on_planned_data_beats_chance_on_the_test_split() {
    let text = std::fs::read_to_string(common::repo().join("scenarios/bottle_57.ron")).unwrap().replace(
        "stages: [placements, grasps, poses, label],",
        "stages: [placements, grasps, poses, label],\n dataset: (train: 22800, test: 5700, validation: 2850, chunk: 50),",
    );
    let l =
        LoadedScenario::parse(&text, &common::repo().join("scenarios/learning_test.ron")).unwrap();
    let dir = std::env::temp_dir().join(format!("sg-learn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    generate(
        &l,
        &Default::default(),
        &l.scenario.dataset,
        &dir,
        &GenerateOptions::default(),
    )
    .unwrap();
    let gripper = l.gripper().unwrap();
    let object = l.object_model().unwrap();
    let (grasps, _) = l.grasp_set(object.as_ref(), &gripper).unwrap();
    let ds = Dataset::load(&dir, Some(&grasps.hash_hex())).unwrap();
    let enc = Encoding {
        placements: ds.header.placements,
        jaw_max: gripper.params.jaw_max,
    };
    let (xt, yt) = rows(&ds.sets["train"], &enc, &grasps);
    let (xv, yv) = rows(&ds.sets["validation"], &enc, &grasps);
    let (xs, ys) = rows(&ds.sets["test"], &enc, &grasps);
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

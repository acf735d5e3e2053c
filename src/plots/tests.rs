//! Figures drawn from hand-made data: each kind gives a PNG of its size that is not blank and an
//! SVG holding its series, the same bytes every time; and the energy map's truth is the
//! labelling of its poses. (`tests/plots.rs` draws them through `sharedgrasp plot`.)

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use super::canvas::{Figure, render};
use super::data::sweep::sweep;
use super::energy::EnergyGrid;
use super::pr::{PrCurve, PrFigure};
use super::thresholds::{ThresholdCurve, ThresholdsFigure};
use super::timing::{TimingFigure, TimingSeries};
use crate::learning::evaluate::Predictor;
use crate::learning::fit::{ModelKind, fit};
use crate::learning::model::EnergyModel;
use crate::learning::thresholds::Scores;
use crate::setup::Setup;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sg-plots-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Checks the PNG at `path` has `size` and is not blank: a good share of non-white pixels in
/// several colours.
fn assert_drawn(path: &Path, size: (u32, u32)) {
    let (w, h, rgb) = crate::test_support::png_rgb(path);
    assert_eq!((w, h), size, "{}", path.display());
    let pixels: Vec<&[u8]> = rgb.chunks_exact(3).collect();
    let inked = pixels.iter().filter(|p| **p != [255, 255, 255]).count();
    assert!(
        inked * 50 > pixels.len(),
        "{}: only {inked} of {} pixels drawn",
        path.display(),
        pixels.len()
    );
    let mut colours: Vec<&[u8]> = pixels.clone();
    colours.sort();
    colours.dedup();
    assert!(
        colours.len() > 5,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
}

/// Checks the SVG at `path` is one well-formed-looking document holding `texts`.
fn assert_svg(path: &Path, texts: &[&str]) -> String {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(
        s.trim_start().starts_with("<svg"),
        "{}",
        &s[..80.min(s.len())]
    );
    assert!(s.trim_end().ends_with("</svg>"));
    assert_eq!(s.matches('<').count(), s.matches('>').count());
    for t in texts {
        assert!(s.contains(t), "{} lacks {t:?}", path.display());
    }
    s
}

/// Renders `fig` twice: checks both outputs and that they are byte for byte the same.
fn check_figure(fig: &impl Figure, stem: &str, texts: &[&str]) -> String {
    let dir = temp(stem);
    let files = render(fig, &dir, stem).unwrap();
    assert_eq!(
        files,
        [
            dir.join(format!("{stem}.png")),
            dir.join(format!("{stem}.svg"))
        ]
    );
    assert_drawn(&files[0], fig.size());
    let svg = assert_svg(&files[1], texts);
    let png = std::fs::read(&files[0]).unwrap();
    let again = temp(&format!("{stem}-again"));
    render(fig, &again, stem).unwrap();
    assert_eq!(
        std::fs::read(again.join(format!("{stem}.png"))).unwrap(),
        png
    );
    assert_eq!(
        std::fs::read_to_string(again.join(format!("{stem}.svg"))).unwrap(),
        svg
    );
    let leftovers = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(leftovers, 2, "no temporary file left behind");
    svg
}

fn scored(n: usize, shift: f32) -> (Vec<f32>, Vec<bool>) {
    let e: Vec<f32> = (0..n)
        .map(|i| ((i * 37 % 101) as f32) / 25.0 - 2.0 + shift)
        .collect();
    let l: Vec<bool> = (0..n).map(|i| (i * 37 % 101) < 45 + (i % 9) * 4).collect();
    (e, l)
}

#[test]
fn a_thresholds_figure_draws_both_panels() {
    let curve = |symbol: &str, shift| {
        let (e, l) = scored(400, shift);
        let points = sweep(&e, &l);
        let (h, s) = crate::learning::thresholds::best_f1(&e, &l);
        ThresholdCurve {
            symbol: symbol.into(),
            what: format!("{symbol} on a test mix"),
            points,
            chosen: h as f64,
            at_chosen: s,
            best: None,
            samples: e.len(),
        }
    };
    let fig = ThresholdsFigure {
        curves: vec![curve("h_f", 0.0), curve("h_s", 1.0)],
    };
    let svg = check_figure(
        &fig,
        "thresholds",
        &["h_f on a test mix", "precision", "recall"],
    );
    assert!(
        svg.matches("<polyline").count() >= 6,
        "three curves a panel"
    );
}

#[test]
fn a_pr_figure_draws_every_predictor_with_its_operating_point() {
    let curves = [Predictor::J, Predictor::D, Predictor::L, Predictor::F]
        .into_iter()
        .enumerate()
        .map(|(k, p)| {
            let (e, l) = scored(300, 0.3 * k as f32);
            let s = sweep(&e, &l);
            PrCurve {
                predictor: p,
                points: super::data::sweep::pr_points(&s),
                auc: super::data::sweep::average_precision(&s),
                threshold: 0.0,
                operating: Scores::at(&e, &l, 0.0),
                samples: e.len(),
            }
        })
        .collect();
    let svg = check_figure(
        &PrFigure { curves },
        "pr",
        &["J: AUC", "D: AUC", "L: AUC", "F: AUC", "recall"],
    );
    assert!(
        svg.matches("<circle").count() >= 4,
        "an operating point each"
    );
}

#[test]
fn an_energy_map_draws_energy_and_truth_side_by_side() {
    let (nx, ny) = (12, 9);
    let xs: Vec<f64> = (0..nx).map(|i| -0.5 + 0.1 * i as f64).collect();
    let ys: Vec<f64> = (0..ny).map(|i| 0.1 * i as f64).collect();
    let mut energy = Vec::new();
    let mut feasible = Vec::new();
    for y in &ys {
        for x in &xs {
            let r = (x * x + (y - 0.4) * (y - 0.4)).sqrt();
            energy.push((4.0 * r - 1.0) as f32);
            feasible.push(r < 0.3);
        }
    }
    let grid = EnergyGrid {
        grasp: 3,
        placement: 1,
        yaw: 0.5,
        xs,
        ys,
        cell: 0.1,
        energy,
        feasible,
        h_f: 0.0,
        workspace: [-0.3, 0.3, 0.1, 0.6],
        table: Some([-0.55, 0.65, -0.05, 0.85]),
    };
    assert!(grid.agreement() > 0.8);
    check_figure(&grid, "energy", &["grasp 3, placement 1", "h_f", "x (m)"]);
}

#[test]
fn a_timing_figure_draws_each_method() {
    let fig = TimingFigure {
        series: vec![
            TimingSeries {
                method: "A".into(),
                points: vec![(57, 3.0), (109, 6.1), (352, 19.5)],
            },
            TimingSeries {
                method: "J^O".into(),
                points: vec![(57, 0.8), (109, 1.0), (352, 1.9)],
            },
        ],
    };
    check_figure(&fig, "timing", &["J^O", "grasp candidates", "time (ms)"]);
}

/// A tiny bottle-57 dataset with every split and a feasibility model.
struct Fixture {
    setup: Setup,
    data: PathBuf,
    model: PathBuf,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = temp("fixture");
        std::fs::create_dir_all(&dir).unwrap();
        let edits = [
            (
                "dataset: (train: 40000, test: 10000, validation: 6000, d_train: 40000, d_test: 10000, d_validation: 6000, chunk: 100)",
                "dataset: (train: 2850, test: 1140, validation: 1140, d_train: 1140, d_test: 1140, d_validation: 1140, chunk: 50)",
            ),
            (
                "learning: (hidden: [128, 64, 64], epochs: 60,",
                "learning: (hidden: [16, 16], epochs: 4, batch: 256,",
            ),
        ];
        let loaded = crate::test_support::edited_scenario("table2_quick.ron", &edits, "plots_test.ron");
        let data = dir.join("data");
        let setup = Setup::build(&loaded, &Default::default()).unwrap();
        crate::experiment::ensure_dataset(&setup, &data, false).unwrap();
        let planned = setup.planned(&data).unwrap();
        let m = fit(&planned, ModelKind::Feasibility, 1.0, &loaded.scenario.learning, false).unwrap();
        let model = dir.join("model.safetensors");
        m.save(&model).unwrap();
        Fixture { setup, data, model }
    })
}

#[test]
fn the_energy_maps_truth_is_the_labelling_of_the_same_poses() {
    use super::data::grid::{GridSpec, energy_grid};
    use crate::geometry::poses::TablePose;
    let f = fixture();
    let model = EnergyModel::load(&f.model, None).unwrap();
    // the grasp feasible most often in the training split
    let planned = f.setup.planned(&f.data).unwrap();
    let train = &planned.data.sets["train"];
    let g = (0..57)
        .max_by_key(|&j| {
            (0..train.len())
                .filter(|&i| train.mask(i, 57)[j] == 1)
                .count()
        })
        .unwrap();
    let spec = GridSpec {
        grasp: Some(g),
        placement: 0,
        yaw: 1.0,
        cells: 9,
    };
    let grid = energy_grid(&f.setup, &model, &spec).unwrap();
    assert_eq!(grid.grasp, g);
    assert_eq!(grid.energy.len(), grid.xs.len() * grid.ys.len());
    assert_eq!(grid.feasible.len(), grid.energy.len());
    let placements = f.setup.placements().unwrap();
    let poses: Vec<_> = grid
        .ys
        .iter()
        .flat_map(|&y| grid.xs.iter().map(move |&x| (x, y)))
        .map(|(x, y)| {
            TablePose {
                placement: 0,
                x,
                y,
                yaw: 1.0,
            }
            .iso(&placements[0].pose)
        })
        .collect();
    let mut search = f.setup.shared_search().unwrap();
    let labels = search.label(&poses);
    let truth: Vec<bool> = labels.iter().map(|l| l.feasible[g]).collect();
    assert_eq!(grid.feasible, truth);
    assert!(
        truth.contains(&true) && truth.contains(&false),
        "grasp {g}: a map with both answers"
    );
    // and the map's energies are the scorer's at those poses
    let scorer = crate::learning::predict::EnergyScorer::new(
        model.mlp.clone(),
        model.meta.encoding.clone(),
        &planned.grasps,
    )
    .unwrap();
    let e = scorer.energies(&poses.iter().map(|p| (*p, 0)).collect::<Vec<_>>());
    for (i, v) in grid.energy.iter().enumerate() {
        assert!((v - e[i * 57 + g]).abs() < 1e-4, "cell {i}");
    }
}

//! Object poses on the table: a stable placement moved in SE(2), sampled over a workspace.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::math::Iso;
use crate::validate::{FieldError, non_negative};

/// Where object poses are drawn: ranges of x, y (metres, world frame) and yaw (radians), and
/// the grid they are rounded to. Defaults are the paper's. Ranges: see [`Workspace::validate`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Workspace {
    /// `[min, max]`, metres: finite, min <= max.
    pub x: [f64; 2],
    /// `[min, max]`, metres: finite, min <= max.
    pub y: [f64; 2],
    /// `[min, max]`, radians: finite, min <= max.
    pub yaw: [f64; 2],
    /// Position grid, metres, >= 0 (the paper: 1 mm; 0: no grid).
    pub position_resolution: f64,
    /// Yaw grid, radians, >= 0 (the paper: 0.01; 0: no grid).
    pub yaw_resolution: f64,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            x: [-0.45, 0.45],
            y: [0.1, 0.6],
            yaw: [0.0, std::f64::consts::TAU],
            position_resolution: 0.001,
            yaw_resolution: 0.01,
        }
    }
}

/// The most poses one draw may ask for (`sampling.count`, a dataset split, a benchmark's
/// pairs): beyond it the poses alone take gigabytes, and labelling them would take weeks.
pub const MAX_POSES: usize = 1_000_000;

impl Workspace {
    /// Each range `[min, max]` must be finite with `min <= max`; the resolutions finite and >= 0
    /// (0: no grid).
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, r) in [("x", self.x), ("y", self.y), ("yaw", self.yaw)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1] && (r[1] - r[0]).is_finite())
            {
                return Err(FieldError::new(
                    name,
                    format!(
                        "[{}, {}] must be a finite range [min, max] with min <= max",
                        r[0], r[1]
                    ),
                ));
            }
        }
        non_negative("position_resolution", self.position_resolution)?;
        non_negative("yaw_resolution", self.yaw_resolution)
    }

    fn snap(v: f64, step: f64, range: [f64; 2]) -> f64 {
        let s = if step > 0.0 {
            (v / step).round() * step
        } else {
            v
        };
        s.clamp(range[0], range[1])
    }
}

/// How poses are spread over the workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleMethod {
    /// Independent uniform draws.
    #[default]
    Uniform,
    /// Latin hypercube over (x, y, yaw), placements cycled evenly.
    LatinHypercube,
}

/// An object pose: placement `placement` moved to (x, y) and turned by `yaw` about the vertical
/// through its centre of mass (placements put the COM above the origin).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TablePose {
    /// Index of the stable placement, into the object's placement list.
    pub placement: usize,
    /// World x of the placement's origin, under the centre of mass, metres.
    pub x: f64,
    /// World y of the placement's origin, metres.
    pub y: f64,
    /// Rotation about the world z axis through the centre of mass, radians.
    pub yaw: f64,
}

impl TablePose {
    /// The object's pose in the world, given the placement's canonical pose.
    pub fn iso(&self, placement_pose: &Iso) -> Iso {
        Iso::from_parts(
            Translation3::new(self.x, self.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw),
        ) * placement_pose
    }

    /// The table pose of a world pose: the placement whose up direction (world z in the object
    /// frame) is nearest, with the yaw and (x, y) that put it there. `None` when no placement is
    /// within `tolerance` radians (the object is not resting in one of them).
    pub fn of(pose: &Iso, placements: &[Iso], tolerance: f64) -> Option<Self> {
        let up = pose.rotation.inverse() * Vector3::z();
        let (k, angle) = placements
            .iter()
            .map(|p| (p.rotation.inverse() * Vector3::z()).angle(&up))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        // NaN angles (non-finite poses) fail too
        if angle.is_nan() || angle > tolerance {
            return None;
        }
        let turn = pose.rotation * placements[k].rotation.inverse();
        let m = turn.to_rotation_matrix();
        let yaw = m[(1, 0)].atan2(m[(0, 0)]);
        let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let t = pose.translation.vector - rz * placements[k].translation.vector;
        Some(Self {
            placement: k,
            x: t.x,
            y: t.y,
            yaw,
        })
    }
}

/// Draws `count` poses over `placements` placements (at least one). Deterministic for `seed`.
pub fn sample_poses(
    placements: usize,
    ws: &Workspace,
    count: usize,
    method: SampleMethod,
    seed: u64,
) -> Vec<TablePose> {
    assert!(placements > 0, "at least one placement");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draw = |rng: &mut ChaCha8Rng, r: [f64; 2], u: Option<f64>| {
        let u = u.unwrap_or_else(|| rng.random::<f64>());
        r[0] + u * (r[1] - r[0])
    };
    let make = |placement, x, y, yaw| TablePose {
        placement,
        x: Workspace::snap(x, ws.position_resolution, ws.x),
        y: Workspace::snap(y, ws.position_resolution, ws.y),
        // yaw is periodic: snap, then wrap into the range only when it is a full turn
        yaw: Workspace::snap(yaw, ws.yaw_resolution, ws.yaw),
    };
    match method {
        SampleMethod::Uniform => (0..count)
            .map(|_| {
                let p = rng.random_range(0..placements);
                let x = draw(&mut rng, ws.x, None);
                let y = draw(&mut rng, ws.y, None);
                let yaw = draw(&mut rng, ws.yaw, None);
                make(p, x, y, yaw)
            })
            .collect(),
        SampleMethod::LatinHypercube => {
            let mut strata: Vec<Vec<usize>> = (0..3)
                .map(|_| {
                    let mut v: Vec<usize> = (0..count).collect();
                    v.shuffle(&mut rng);
                    v
                })
                .collect();
            let mut order: Vec<usize> = (0..count).map(|i| i % placements).collect();
            order.shuffle(&mut rng);
            let n = count as f64;
            (0..count)
                .map(|i| {
                    let mut u = [0.0; 3];
                    for (d, s) in strata.iter_mut().enumerate() {
                        u[d] = (s[i] as f64 + rng.random::<f64>()) / n;
                    }
                    make(
                        order[i],
                        draw(&mut rng, ws.x, Some(u[0])),
                        draw(&mut rng, ws.y, Some(u[1])),
                        draw(&mut rng, ws.yaw, Some(u[2])),
                    )
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_world_pose_gives_back_its_table_pose() {
        let placements = [
            crate::math::iso_from_xyz_rpy([0.0, 0.0, 0.08], [0.0, 0.0, 0.0]),
            crate::math::iso_from_xyz_rpy(
                [0.0, 0.0, 0.03],
                [std::f64::consts::FRAC_PI_2, 0.0, 0.3],
            ),
        ];
        let tp = TablePose {
            placement: 1,
            x: 0.2,
            y: 0.4,
            yaw: -2.5,
        };
        let back = TablePose::of(&tp.iso(&placements[1]), &placements, 1e-3).unwrap();
        assert_eq!(back.placement, 1);
        assert!((back.x - 0.2).abs() < 1e-9 && (back.y - 0.4).abs() < 1e-9);
        assert!((back.yaw - -2.5).abs() < 1e-9);
        // tipped by 0.2 rad: resting in neither placement
        let tipped = crate::math::iso_from_xyz_rpy([0.0; 3], [0.2, 0.0, 0.0]) * placements[0];
        assert_eq!(TablePose::of(&tipped, &placements, 0.05), None);
    }

    #[test]
    fn poses_stay_in_the_workspace_on_its_grid() {
        let ws = Workspace::default();
        for m in [SampleMethod::Uniform, SampleMethod::LatinHypercube] {
            let poses = sample_poses(5, &ws, 1000, m, 3);
            assert_eq!(poses.len(), 1000);
            for p in &poses {
                assert!(p.x >= -0.45 && p.x <= 0.45 && p.y >= 0.1 && p.y <= 0.6);
                assert!(((p.x / 0.001).round() * 0.001 - p.x).abs() < 1e-9 || p.x == 0.45);
                assert!(p.placement < 5);
            }
            assert_eq!(poses, sample_poses(5, &ws, 1000, m, 3), "deterministic");
            assert_ne!(poses, sample_poses(5, &ws, 1000, m, 4));
        }
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let ws = Workspace {
            position_resolution: 0.0,
            yaw_resolution: 0.0,
            ..Default::default()
        };
        let n = 200;
        let poses = sample_poses(3, &ws, n, SampleMethod::LatinHypercube, 9);
        let mut seen = vec![false; n];
        for p in &poses {
            let k = (((p.x - ws.x[0]) / (ws.x[1] - ws.x[0])) * n as f64).floor() as usize;
            assert!(!seen[k.min(n - 1)], "two poses in one x stratum");
            seen[k.min(n - 1)] = true;
        }
        // placements cycled evenly
        for k in 0..3 {
            let c = poses.iter().filter(|p| p.placement == k).count();
            assert!((66..=67).contains(&c));
        }
    }
}

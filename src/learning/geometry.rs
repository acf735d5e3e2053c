//! The object's shape around a grasp, as the hand sees it: a small depth image in the TCP frame,
//! so that a model can tell what lies behind the fingers (where the palm, the wrist and the
//! forearm go) on an object it was not trained on.
//!
//! A square grid of rays in the TCP frame's x-y plane (y along the jaw's closing axis, x across
//! it) starts `back` metres behind the TCP and runs along the approach axis (+z) to `front`
//! metres past it. Each ray gives the distance to the first surface it meets, as a share of its
//! length: 0 where it starts inside the object, 1 where it meets nothing. The patch depends on
//! the grasp in the object frame only, so it is computed once per candidate and the energy's
//! first layer takes it like the grasp's other pose-independent inputs (see `predict`).

use parry3d::query::Ray;

use crate::collision::shapes::PlacedShape;
use crate::grasps::GraspSet;

/// Where the rays of the depth image run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeometryPatch {
    /// Rays per side of the grid, 1 to 16: `grid`^2 inputs.
    pub grid: usize,
    /// Half the grid's side, metres: the rays span x and y in [-half_width, half_width].
    pub half_width: f64,
    /// Where the rays start, metres behind the TCP (against the approach).
    pub back: f64,
    /// Where they end, metres past the TCP.
    pub front: f64,
}

impl Default for GeometryPatch {
    /// 5 x 5 rays over 16 cm, from 30 cm behind the TCP (past the WRS gripper's palm and the
    /// flange, 16 cm behind it) to 5 cm past it.
    fn default() -> Self {
        Self {
            grid: 5,
            half_width: 0.08,
            back: 0.3,
            front: 0.05,
        }
    }
}

impl GeometryPatch {
    /// Inputs per grasp.
    pub fn len(&self) -> usize {
        self.grid * self.grid
    }

    /// Whether the patch has no rays (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.grid == 0
    }

    /// Refuses a grid outside 1 to 16, or extents that are not positive and finite (`back +
    /// front` is the rays' length).
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=16).contains(&self.grid) {
            return Err(format!(
                "grid must be 1 to 16 rays a side, got {}",
                self.grid
            ));
        }
        for (name, v) in [("half_width", self.half_width), ("back", self.back)] {
            if !(v.is_finite() && v > 0.0 && v <= 2.0) {
                return Err(format!("{name} must be in (0, 2] metres, got {v}"));
            }
        }
        if !(self.front.is_finite() && self.front >= 0.0 && self.front <= 2.0) {
            return Err(format!(
                "front must be in [0, 2] metres, got {}",
                self.front
            ));
        }
        Ok(())
    }

    /// The ray grid's lateral offsets along one side, metres.
    fn offsets(&self) -> Vec<f64> {
        if self.grid == 1 {
            return vec![0.0];
        }
        let step = 2.0 * self.half_width / (self.grid - 1) as f64;
        (0..self.grid)
            .map(|i| -self.half_width + step * i as f64)
            .collect()
    }

    /// Every grasp's patch, grasp by grasp (`len()` values each, row-major over x then y), on
    /// `object` (the object's collision shape, placed in its own frame).
    pub fn describe(&self, object: &PlacedShape, grasps: &GraspSet) -> Vec<f32> {
        let at = crate::math::to_parry(&object.local);
        let length = self.back + self.front;
        let offsets = self.offsets();
        let mut out = Vec::with_capacity(grasps.len() * self.len());
        for g in &grasps.grasps {
            let dir = g.pose.rotation * nalgebra::Vector3::z();
            for &x in &offsets {
                for &y in &offsets {
                    let o = g.pose * nalgebra::Point3::new(x, y, -self.back);
                    let ray = Ray::new(
                        parry3d::math::Vector::new(o.x as f32, o.y as f32, o.z as f32),
                        parry3d::math::Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
                    );
                    let hit = object.shape.cast_ray(&at, &ray, length as f32, true);
                    out.push(hit.map_or(1.0, |t| (t as f64 / length).clamp(0.0, 1.0) as f32));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasps::Grasp;
    use crate::math::{Iso, iso_from_xyz_rpy};
    use parry3d::shape::SharedShape;

    #[test]
    fn a_box_under_the_tcp_reads_as_its_depth_and_misses_read_one() {
        // a 4 cm cube centred 10 cm along the approach from a TCP at the origin
        let cube = PlacedShape {
            local: Iso::identity(),
            shape: SharedShape::cuboid(0.02, 0.02, 0.02),
        };
        let grasps = GraspSet {
            grasps: vec![Grasp {
                pose: iso_from_xyz_rpy([0.0, 0.0, -0.1], [0.0; 3]),
                width: 0.03,
            }],
        };
        let p = GeometryPatch {
            grid: 3,
            half_width: 0.05,
            back: 0.1,
            front: 0.1,
        };
        let d = p.describe(&cube, &grasps);
        assert_eq!(d.len(), 9);
        // the centre ray starts 10 cm behind the TCP (z = -0.2) and meets the cube's near face
        // at z = -0.02: 0.18 m of its 0.2 m
        assert!((d[4] - 0.9).abs() < 1e-5, "{d:?}");
        // the rays 5 cm off the axis pass beside the cube
        for (k, v) in d.iter().enumerate().filter(|(k, _)| *k != 4) {
            assert_eq!(*v, 1.0, "ray {k}");
        }
        // a ray that starts inside reads 0
        let inside = GeometryPatch {
            grid: 1,
            back: 0.005,
            ..p
        };
        let g = GraspSet {
            grasps: vec![Grasp {
                pose: iso_from_xyz_rpy([0.0; 3], [0.0; 3]),
                width: 0.03,
            }],
        };
        assert_eq!(inside.describe(&cube, &g), vec![0.0]);
    }

    #[test]
    fn bad_patches_are_refused() {
        let ok = GeometryPatch::default();
        assert!(ok.validate().is_ok());
        for bad in [
            GeometryPatch { grid: 0, ..ok },
            GeometryPatch { grid: 17, ..ok },
            GeometryPatch {
                half_width: f64::NAN,
                ..ok
            },
            GeometryPatch { back: -0.1, ..ok },
            GeometryPatch { front: 3.0, ..ok },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}

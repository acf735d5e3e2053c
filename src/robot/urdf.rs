//! Reading a serial chain and its collision geometry from a URDF file (urdf-rs).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Unit, Vector3};

use super::RobotError;
use super::chain::{Chain, ChainLink, Joint, JointKind};
use super::packages::{PackageMap, ResolveError};
use crate::math::{Iso, iso_from_xyz_rpy};

/// One collision element of a link, in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub enum GeometrySpec {
    /// Full side lengths (metres).
    Box {
        size: [f64; 3],
    },
    /// Along the element's z axis.
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// Along z; `length` is the straight part, as in URDF.
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A mesh file, already resolved to a path, with its per-axis scale.
    Mesh {
        path: PathBuf,
        scale: [f64; 3],
    },
}

/// The collision elements of one chain link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkCollision {
    /// Index into `Chain::links`.
    pub link: usize,
    pub elements: Vec<(Iso, GeometrySpec)>,
}

/// A chain read from URDF, with the collision geometry of its links and the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfRobot {
    pub chain: Chain,
    pub collision: Vec<LinkCollision>,
    pub path: PathBuf,
}

/// Which chain to pick out of a URDF tree.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChainSpec {
    /// Base link; default: the root of the tree.
    pub base: Option<String>,
    /// Tip link; default: the last link of the longest chain from the base.
    pub tip: Option<String>,
}

impl UrdfRobot {
    /// Reads the URDF at `path`. Mesh filenames resolve relative to the file, or through `packages`.
    pub fn from_file(
        path: &Path,
        packages: &PackageMap,
        spec: &ChainSpec,
    ) -> Result<Self, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str(&text, path, packages, spec)
    }

    /// Reads URDF text; `path` names it in errors and anchors relative mesh filenames.
    pub fn from_str(
        text: &str,
        path: &Path,
        packages: &PackageMap,
        spec: &ChainSpec,
    ) -> Result<Self, RobotError> {
        let parsed = urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        build(&parsed, path, packages, spec)
    }
}

fn xyz_rpy(p: &urdf_rs::Pose) -> Iso {
    iso_from_xyz_rpy(p.xyz.0, p.rpy.0)
}

fn build(
    robot: &urdf_rs::Robot,
    path: &Path,
    packages: &PackageMap,
    spec: &ChainSpec,
) -> Result<UrdfRobot, RobotError> {
    let p = || path.to_path_buf();
    let link_of: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    // parent joint of each link
    let mut parent: Vec<Option<usize>> = vec![None; robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        if !j
            .origin
            .xyz
            .0
            .iter()
            .chain(&j.origin.rpy.0)
            .all(|v| v.is_finite())
        {
            return Err(RobotError::BadJoint {
                path: p(),
                joint: j.name.clone(),
                message: "origin has a non-finite number".into(),
            });
        }
        for (role, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !link_of.contains_key(name.as_str()) {
                return Err(RobotError::MissingLink {
                    path: p(),
                    joint: j.name.clone(),
                    role,
                    link: name.clone(),
                });
            }
        }
        let c = link_of[j.child.link.as_str()];
        if let Some(prev) = parent[c] {
            return Err(RobotError::TwoParents {
                path: p(),
                link: j.child.link.clone(),
                first: robot.joints[prev].name.clone(),
                second: j.name.clone(),
            });
        }
        parent[c] = Some(ji);
    }
    let parent_link = |l: usize| parent[l].map(|j| link_of[robot.joints[j].parent.link.as_str()]);
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent[l].is_none())
        .collect();
    if roots.is_empty() {
        return Err(RobotError::Cycle { path: p() });
    }
    // a cycle elsewhere shows as a link whose ancestry never reaches a root
    for l in 0..robot.links.len() {
        let mut cur = l;
        let mut steps = 0;
        while let Some(up) = parent_link(cur) {
            cur = up;
            steps += 1;
            if steps > robot.links.len() {
                return Err(RobotError::Cycle { path: p() });
            }
        }
    }
    if roots.len() > 1 {
        return Err(RobotError::ManyRoots {
            path: p(),
            count: roots.len(),
            roots: roots
                .iter()
                .map(|&r| robot.links[r].name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let find = |name: &str, role: &'static str| {
        link_of
            .get(name)
            .copied()
            .ok_or_else(|| RobotError::UnknownLink {
                path: p(),
                link: name.to_string(),
                role,
            })
    };
    let base = match &spec.base {
        Some(b) => find(b, "base")?,
        None => roots[0],
    };
    // ancestry path from a link up to (excluding) `base`; None when `base` is not an ancestor
    let path_to_base = |l: usize| -> Option<Vec<usize>> {
        let mut out = Vec::new();
        let mut cur = l;
        while cur != base {
            let j = parent[cur]?;
            out.push(j);
            cur = link_of[robot.joints[j].parent.link.as_str()];
        }
        out.reverse();
        Some(out)
    };
    let tip = match &spec.tip {
        Some(t) => find(t, "tip")?,
        None => {
            // the deepest descendant of the base, counted in movable joints, then in all joints;
            // ties go to the link that comes first in the file
            let mut best = (base, 0usize, 0usize);
            for l in 0..robot.links.len() {
                if let Some(js) = path_to_base(l) {
                    let movable = js
                        .iter()
                        .filter(|&&j| robot.joints[j].joint_type != urdf_rs::JointType::Fixed)
                        .count();
                    if (movable, js.len()) > (best.1, best.2) {
                        best = (l, movable, js.len());
                    }
                }
            }
            best.0
        }
    };
    let chain_joints = path_to_base(tip).ok_or_else(|| RobotError::NoChain {
        path: p(),
        base: robot.links[base].name.clone(),
        tip: robot.links[tip].name.clone(),
    })?;

    // Walk the chain, folding fixed joints into the next movable joint's origin.
    let mut joints = Vec::new();
    let mut pending = Iso::identity();
    // for each URDF link on the chain: (movable joint index carrying it, offset)
    let mut carrier: HashMap<usize, (Option<usize>, Iso)> = HashMap::new();
    carrier.insert(base, (None, Iso::identity()));
    for &ji in &chain_joints {
        let j = &robot.joints[ji];
        let origin = xyz_rpy(&j.origin);
        let child = link_of[j.child.link.as_str()];
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                pending *= origin;
                let carried_by = joints.len().checked_sub(1);
                carrier.insert(child, (carried_by, pending));
                continue;
            }
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(RobotError::UnsupportedJoint {
                    path: p(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        let axis = Vector3::from(j.axis.xyz.0);
        if !axis.iter().all(|v| v.is_finite()) || axis.norm() < 1e-9 {
            return Err(RobotError::BadJoint {
                path: p(),
                joint: j.name.clone(),
                message: "axis is zero or not finite".into(),
            });
        }
        let (lower, upper) = match kind {
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            _ => {
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                if lo.is_nan() || hi.is_nan() || lo > hi {
                    return Err(RobotError::BadJoint {
                        path: p(),
                        joint: j.name.clone(),
                        message: format!("limits [{lo}, {hi}] are empty"),
                    });
                }
                (lo, hi)
            }
        };
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            origin: pending * origin,
            axis: Unit::new_normalize(axis),
            lower,
            upper,
            velocity: if j.limit.velocity.is_finite() {
                j.limit.velocity
            } else {
                0.0
            },
        });
        pending = Iso::identity();
        carrier.insert(child, (Some(joints.len() - 1), Iso::identity()));
    }
    let tip_offset = pending;

    // Every other descendant of the base rides on its nearest chain ancestor; movable joints off the
    // chain are held at zero.
    let mut links = Vec::new();
    let mut index_of_urdf = HashMap::new();
    for l in 0..robot.links.len() {
        let Some(_) = path_to_base(l) else { continue };
        let mut offset = Iso::identity();
        let mut cur = l;
        let (carried_by, base_off) = loop {
            if let Some(&c) = carrier.get(&cur) {
                break c;
            }
            let j = &robot.joints[parent[cur].expect("descendant of base has a parent")];
            offset = xyz_rpy(&j.origin) * offset;
            cur = link_of[j.parent.link.as_str()];
        };
        index_of_urdf.insert(l, links.len());
        links.push(ChainLink {
            name: robot.links[l].name.clone(),
            parent_joint: carried_by,
            offset: base_off * offset,
        });
    }

    let urdf_dir = path.parent().unwrap_or(Path::new("."));
    let mut collision = Vec::new();
    for (l, link) in robot.links.iter().enumerate() {
        let Some(&ci) = index_of_urdf.get(&l) else {
            continue;
        };
        let mut elements = Vec::new();
        for c in &link.collision {
            if !c
                .origin
                .xyz
                .0
                .iter()
                .chain(&c.origin.rpy.0)
                .all(|v| v.is_finite())
            {
                return Err(RobotError::BadGeometry {
                    path: path.to_path_buf(),
                    link: link.name.clone(),
                    message: "collision origin has a non-finite number".into(),
                });
            }
            elements.push((
                xyz_rpy(&c.origin),
                geometry(&c.geometry, &link.name, path, urdf_dir, packages)?,
            ));
        }
        if !elements.is_empty() {
            collision.push(LinkCollision { link: ci, elements });
        }
    }

    Ok(UrdfRobot {
        chain: Chain {
            name: robot.name.clone(),
            base_link: robot.links[base].name.clone(),
            tip_link: robot.links[tip].name.clone(),
            joints,
            tip_offset,
            links,
        },
        collision,
        path: path.to_path_buf(),
    })
}

fn geometry(
    g: &urdf_rs::Geometry,
    link: &str,
    path: &Path,
    urdf_dir: &Path,
    packages: &PackageMap,
) -> Result<GeometrySpec, RobotError> {
    let bad = |message: String| RobotError::BadGeometry {
        path: path.to_path_buf(),
        link: link.to_string(),
        message,
    };
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(format!("{what} must be a positive number, got {v}")))
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Box { size } => GeometrySpec::Box {
            size: [
                positive("box size x", size.0[0])?,
                positive("box size y", size.0[1])?,
                positive("box size z", size.0[2])?,
            ],
        },
        urdf_rs::Geometry::Cylinder { radius, length } => GeometrySpec::Cylinder {
            radius: positive("cylinder radius", *radius)?,
            length: positive("cylinder length", *length)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => GeometrySpec::Capsule {
            radius: positive("capsule radius", *radius)?,
            length: if length.is_finite() && *length >= 0.0 {
                *length
            } else {
                return Err(bad(format!("capsule length must be >= 0, got {length}")));
            },
        },
        urdf_rs::Geometry::Sphere { radius } => GeometrySpec::Sphere {
            radius: positive("sphere radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let resolved = packages.resolve(filename, urdf_dir).map_err(|e| match e {
                ResolveError::UnknownPackage(package) => RobotError::UnknownPackage {
                    path: path.to_path_buf(),
                    link: link.to_string(),
                    filename: filename.clone(),
                    package,
                },
            })?;
            let ext = resolved
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase)
                .unwrap_or_default();
            if !matches!(ext.as_str(), "stl" | "obj") {
                return Err(bad(format!(
                    "collision mesh '{filename}' has format '{ext}'; supported: STL (binary or ASCII) and OBJ"
                )));
            }
            let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
            for (i, s) in scale.iter().enumerate() {
                positive(["mesh scale x", "mesh scale y", "mesh scale z"][i], *s)?;
            }
            GeometrySpec::Mesh {
                path: resolved,
                scale,
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_LINK: &str = r#"<robot name="t">
      <link name="world"/>
      <link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
      <link name="b"/>
      <link name="tool"/>
      <joint name="fix" type="fixed"><parent link="world"/><child link="a"/><origin xyz="0 0 1"/></joint>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="2"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="tool"/><origin xyz="1 0 0"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
    </robot>"#;

    fn load(text: &str) -> Result<UrdfRobot, RobotError> {
        UrdfRobot::from_str(
            text,
            Path::new("t.urdf"),
            &PackageMap::default(),
            &ChainSpec::default(),
        )
    }

    #[test]
    fn folds_fixed_joints_and_picks_defaults() {
        let r = load(TWO_LINK).unwrap();
        assert_eq!(r.chain.base_link, "world");
        assert_eq!(r.chain.tip_link, "tool");
        assert_eq!(r.chain.dof(), 2);
        let p = r.chain.tip_pose(&[std::f64::consts::FRAC_PI_2, 0.25]);
        assert!((p.translation.vector - Vector3::new(0.0, 1.25, 1.0)).norm() < 1e-12);
        assert_eq!(r.collision.len(), 1);
    }

    #[test]
    fn continuous_joints_are_unlimited() {
        let t = TWO_LINK.replace(
            r#"name="j1" type="revolute""#,
            r#"name="j1" type="continuous""#,
        );
        let r = load(&t).unwrap();
        assert_eq!(r.chain.joints[0].kind, JointKind::Continuous);
        assert!(r.chain.joints[0].within_limits(100.0));
        let p = r
            .chain
            .tip_pose(&[std::f64::consts::TAU + std::f64::consts::FRAC_PI_2, 0.25]);
        assert!((p.translation.vector - Vector3::new(0.0, 1.25, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn missing_parent_names_the_joint() {
        let bad = TWO_LINK.replace(r#"<parent link="b"/>"#, r#"<parent link="nope"/>"#);
        let e = load(&bad).unwrap_err().to_string();
        assert!(e.contains("j2") && e.contains("nope"), "{e}");
    }

    #[test]
    fn malformed_xml_is_an_error() {
        assert!(matches!(
            load("<robot name='x'><link"),
            Err(RobotError::Parse { .. })
        ));
        assert!(load("").is_err());
    }

    #[test]
    fn dae_collision_names_the_link() {
        let bad = TWO_LINK.replace(
            r#"<box size="0.1 0.1 0.1"/>"#,
            r#"<mesh filename="arm.dae"/>"#,
        );
        let e = load(&bad).unwrap_err().to_string();
        assert!(e.contains("link 'a'") && e.contains("dae"), "{e}");
    }

    #[test]
    fn unknown_package_is_an_error() {
        let bad = TWO_LINK.replace(
            r#"<box size="0.1 0.1 0.1"/>"#,
            r#"<mesh filename="package://p/a.stl"/>"#,
        );
        assert!(matches!(load(&bad), Err(RobotError::UnknownPackage { .. })));
    }

    #[test]
    fn explicit_tip_and_bad_names() {
        let spec = ChainSpec {
            base: None,
            tip: Some("b".into()),
        };
        let r = UrdfRobot::from_str(TWO_LINK, Path::new("t.urdf"), &PackageMap::default(), &spec)
            .unwrap();
        assert_eq!(r.chain.dof(), 1);
        let spec = ChainSpec {
            base: Some("tool".into()),
            tip: Some("a".into()),
        };
        assert!(matches!(
            UrdfRobot::from_str(TWO_LINK, Path::new("t.urdf"), &PackageMap::default(), &spec),
            Err(RobotError::NoChain { .. })
        ));
    }
}

//! Reading a serial chain and its collision geometry from a URDF file (urdf-rs).

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Unit, Vector3};

use super::RobotError;
use super::chain::{Chain, ChainLink, Joint, JointKind};
use super::outline::{MAX_DEPTH, TooDeep, outline};
use super::packages::{PackageMap, ResolveError};
use crate::math::{Iso, iso_from_xyz_rpy};

/// One collision element of a link, in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub enum GeometrySpec {
    /// Full side lengths (metres).
    Box {
        /// Full lengths along x, y and z.
        size: [f64; 3],
    },
    /// Along the element's z axis.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Length, metres.
        length: f64,
    },
    /// Along z; `length` is the straight part, as in URDF.
    Capsule {
        /// Radius of the ends and of the straight part, metres.
        radius: f64,
        /// Length of the straight part, metres (the whole length is `length + 2 * radius`).
        length: f64,
    },
    /// A sphere about the element origin.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A mesh file, already resolved to a path, with its per-axis scale.
    Mesh {
        /// The mesh file, with `package://` and relative names resolved.
        path: PathBuf,
        /// Scale factors along the mesh's x, y and z.
        scale: [f64; 3],
    },
}

/// The collision elements of one chain link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkCollision {
    /// Index into `Chain::links`.
    pub link: usize,
    /// Each element's pose in the link frame and its shape.
    pub elements: Vec<(Iso, GeometrySpec)>,
}

/// A chain read from URDF, with the collision geometry of its links and the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfRobot {
    /// The serial chain from the chosen base to the chosen tip.
    pub chain: Chain,
    /// The collision elements of the chain's links; links without any are left out.
    pub collision: Vec<LinkCollision>,
    /// The URDF file it was read from; errors and warnings name it.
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
        let p = || path.to_path_buf();
        // checked before parsing: the parser recurses per level, and reads any root as a robot
        let outline = outline(text).map_err(|TooDeep { line }| RobotError::TooDeep {
            path: p(),
            limit: MAX_DEPTH,
            line,
        })?;
        match outline.root.as_deref() {
            None => return Err(RobotError::NoElements { path: p() }),
            Some("robot") => {}
            Some(root) => {
                return Err(RobotError::NotRobot {
                    path: p(),
                    root: root.to_string(),
                });
            }
        }
        let parsed = urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse {
            path: p(),
            message: e.to_string(),
        })?;
        if parsed.joints.len() != outline.joint_has_limit.len() {
            return Err(RobotError::Parse {
                path: p(),
                message: format!(
                    "the parser read {} joints where the text has {} <joint> elements",
                    parsed.joints.len(),
                    outline.joint_has_limit.len()
                ),
            });
        }
        check_names_and_limits(&parsed, &outline.joint_has_limit, path)?;
        build(&parsed, path, packages, spec)
    }
}

fn xyz_rpy(p: &urdf_rs::Pose) -> Iso {
    iso_from_xyz_rpy(p.xyz.0, p.rpy.0)
}

/// Refuses an empty robot, repeated link or joint names, and movable joints whose `<limit>` is
/// missing (revolute, prismatic) or has a negative or NaN effort or velocity.
fn check_names_and_limits(
    robot: &urdf_rs::Robot,
    has_limit: &[bool],
    path: &Path,
) -> Result<(), RobotError> {
    let p = || path.to_path_buf();
    if robot.links.is_empty() {
        return Err(RobotError::NoLinks { path: p() });
    }
    for (what, names) in [
        (
            "link",
            robot.links.iter().map(|l| &l.name).collect::<Vec<_>>(),
        ),
        ("joint", robot.joints.iter().map(|j| &j.name).collect()),
    ] {
        let mut seen = HashSet::with_capacity(names.len());
        if let Some(name) = names.into_iter().find(|n| !seen.insert(n.as_str())) {
            return Err(RobotError::Duplicate {
                path: p(),
                what,
                name: name.clone(),
            });
        }
    }
    for (j, &limit) in robot.joints.iter().zip(has_limit) {
        let bad = |message: String| RobotError::BadJoint {
            path: p(),
            joint: j.name.clone(),
            message,
        };
        use urdf_rs::JointType::{Continuous, Prismatic, Revolute};
        match j.joint_type {
            Revolute | Prismatic if !limit => {
                return Err(bad(format!(
                    "a {} joint needs a <limit> (lower, upper, effort, velocity)",
                    format!("{:?}", j.joint_type).to_lowercase()
                )));
            }
            Revolute | Prismatic | Continuous if limit => {
                for (attr, v) in [("velocity", j.limit.velocity), ("effort", j.limit.effort)] {
                    if v.is_nan() || v < 0.0 {
                        return Err(bad(format!("<limit {attr}> must be >= 0, got {v}")));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Per link: the joint whose child it is.
fn parent_joints(
    robot: &urdf_rs::Robot,
    link_of: &HashMap<&str, usize>,
    path: &Path,
) -> Result<Vec<Option<usize>>, RobotError> {
    let p = || path.to_path_buf();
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
    Ok(parent)
}

/// The links reachable from `start` through child links, parents before children (breadth
/// first): one pass over the tree, however long its chains.
fn descendants(start: &[usize], children: &[Vec<usize>]) -> Vec<usize> {
    let mut order = start.to_vec();
    let mut k = 0;
    while k < order.len() {
        order.extend_from_slice(&children[order[k]]);
        k += 1;
    }
    order
}

fn build(
    robot: &urdf_rs::Robot,
    path: &Path,
    packages: &PackageMap,
    spec: &ChainSpec,
) -> Result<UrdfRobot, RobotError> {
    let p = || path.to_path_buf();
    let n = robot.links.len();
    let link_of: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let parent = parent_joints(robot, &link_of, path)?;
    let parent_link: Vec<Option<usize>> = parent
        .iter()
        .map(|j| j.map(|j| link_of[robot.joints[j].parent.link.as_str()]))
        .collect();
    let mut children = vec![Vec::new(); n];
    for (l, up) in parent_link.iter().enumerate() {
        if let Some(up) = *up {
            children[up].push(l);
        }
    }
    let roots: Vec<usize> = (0..n).filter(|&l| parent[l].is_none()).collect();
    // a link on a cycle (or below one) is never reached from a root
    if roots.is_empty() || descendants(&roots, &children).len() < n {
        return Err(RobotError::Cycle { path: p() });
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
    let below_base = descendants(&[base], &children);
    // (movable, all) joints between the base and each of its descendants
    let mut depth: Vec<Option<(usize, usize)>> = vec![None; n];
    depth[base] = Some((0, 0));
    for &l in &below_base[1..] {
        let j = &robot.joints[parent[l].expect("a descendant has a parent joint")];
        let (m, a) =
            depth[parent_link[l].expect("a descendant has a parent")].expect("parents come first");
        let movable = (j.joint_type != urdf_rs::JointType::Fixed) as usize;
        depth[l] = Some((m + movable, a + 1));
    }
    let tip = match &spec.tip {
        Some(t) => find(t, "tip")?,
        // the deepest descendant of the base, counted in movable joints, then in all joints;
        // ties go to the link that comes first in the file
        None => {
            (0..n)
                .filter_map(|l| depth[l].map(|d| (l, d)))
                .fold(
                    (base, (0, 0)),
                    |best, (l, d)| if d > best.1 { (l, d) } else { best },
                )
                .0
        }
    };
    if depth[tip].is_none() {
        return Err(RobotError::NoChain {
            path: p(),
            base: robot.links[base].name.clone(),
            tip: robot.links[tip].name.clone(),
        });
    }
    let mut chain_joints = Vec::new();
    let mut cur = tip;
    while cur != base {
        chain_joints.push(parent[cur].expect("the tip descends from the base"));
        cur = parent_link[cur].expect("the tip descends from the base");
    }
    chain_joints.reverse();

    // Walk the chain, folding fixed joints into the next movable joint's origin.
    let mut joints = Vec::new();
    let mut pending = Iso::identity();
    // for each URDF link: (movable joint index carrying it, offset from that joint's frame)
    let mut carrier: Vec<Option<(Option<usize>, Iso)>> = vec![None; n];
    carrier[base] = Some((None, Iso::identity()));
    for &ji in &chain_joints {
        let j = &robot.joints[ji];
        let origin = xyz_rpy(&j.origin);
        let child = link_of[j.child.link.as_str()];
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                pending *= origin;
                let carried_by = joints.len().checked_sub(1);
                carrier[child] = Some((carried_by, pending));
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
        carrier[child] = Some((Some(joints.len() - 1), Iso::identity()));
    }
    let tip_offset = pending;

    // Every other descendant of the base rides on its nearest chain ancestor (parents come
    // first in `below_base`); movable joints off the chain are held at zero.
    for &l in &below_base[1..] {
        if carrier[l].is_none() {
            let j = &robot.joints[parent[l].expect("a descendant has a parent joint")];
            let (carried_by, off) = carrier[parent_link[l].expect("a descendant has a parent")]
                .expect("parents come first");
            carrier[l] = Some((carried_by, off * xyz_rpy(&j.origin)));
        }
    }
    let mut links = Vec::new();
    let mut index_of_urdf = vec![None; n];
    for l in 0..n {
        let Some((carried_by, offset)) = carrier[l] else {
            continue;
        };
        index_of_urdf[l] = Some(links.len());
        links.push(ChainLink {
            name: robot.links[l].name.clone(),
            parent_joint: carried_by,
            offset,
        });
    }

    let urdf_dir = path.parent().unwrap_or(Path::new("."));
    let mut collision = Vec::new();
    for (l, link) in robot.links.iter().enumerate() {
        let Some(ci) = index_of_urdf[l] else {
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
                ResolveError::UnknownPackage { package, searched } => RobotError::UnknownPackage {
                    path: path.to_path_buf(),
                    link: link.to_string(),
                    filename: filename.clone(),
                    package,
                    searched,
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
    fn revolute_and_prismatic_joints_need_a_limit() {
        for (joint, kind) in [("j1", "revolute"), ("j2", "prismatic")] {
            let limit_start = TWO_LINK.find(&format!(r#"name="{joint}""#)).unwrap();
            let at = limit_start + TWO_LINK[limit_start..].find("<limit").unwrap();
            let end = at + TWO_LINK[at..].find("/>").unwrap() + 2;
            let bad = format!("{}{}", &TWO_LINK[..at], &TWO_LINK[end..]);
            let e = load(&bad).unwrap_err().to_string();
            assert!(
                e.contains(&format!("joint '{joint}'"))
                    && e.contains(kind)
                    && e.contains("<limit>"),
                "{e}"
            );
        }
        // a continuous joint needs none
        let t = TWO_LINK.replace(
            r#"type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="2"/>"#,
            r#"type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>"#,
        );
        assert_ne!(t, TWO_LINK);
        assert!(load(&t).is_ok());
    }

    #[test]
    fn negative_velocity_or_effort_names_the_joint_and_attribute() {
        for (from, attr) in [
            (r#"velocity="2""#, "velocity"),
            (r#"effort="1" velocity="2""#, "effort"),
        ] {
            let to = from.replacen("=\"", "=\"-", 1);
            let e = load(&TWO_LINK.replace(from, &to)).unwrap_err().to_string();
            assert!(
                e.contains("joint 'j1'") && e.contains(&format!("<limit {attr}>")),
                "{e}"
            );
        }
    }

    #[test]
    fn duplicate_names_are_refused() {
        let e =
            load(&TWO_LINK.replace(r#"<link name="b"/>"#, r#"<link name="b"/><link name="b"/>"#))
                .unwrap_err()
                .to_string();
        assert!(e.contains("two links are named 'b'"), "{e}");
        let e = load(&TWO_LINK.replace(r#"name="j2""#, r#"name="j1""#))
            .unwrap_err()
            .to_string();
        assert!(e.contains("two joints are named 'j1'"), "{e}");
    }

    #[test]
    fn empty_robots_and_other_documents_get_their_own_message() {
        let e = load(r#"<robot name="x"/>"#).unwrap_err().to_string();
        assert_eq!(e, "t.urdf: the robot has no links");
        let e = load("<!DOCTYPE html><html><body><p>hi</p></body></html>")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.urdf: not a URDF: the root element is <html>, not <robot>"
        );
        let e = load("just text").unwrap_err().to_string();
        assert_eq!(e, "t.urdf: not a URDF: the file has no elements");
    }

    #[test]
    fn deep_nesting_is_refused_before_parsing() {
        let t = format!(
            "<robot name=\"x\">\n<link name=\"a\">{}",
            "<visual>".repeat(20_000)
        );
        let e = load(&t).unwrap_err().to_string();
        assert!(
            e.contains("t.urdf") && e.contains("deeper than 100") && e.contains("line 2"),
            "{e}"
        );
    }

    /// A serial chain of `n` revolute joints, each 1 cm above the last.
    fn long_chain(n: usize) -> String {
        let mut s = String::from("<robot name=\"c\">\n<link name=\"l0\"/>\n");
        for i in 1..=n {
            s += &format!(
                "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/>\
                 <child link=\"l{i}\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 0 1\"/>\
                 <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
                i - 1
            );
        }
        s + "</robot>\n"
    }

    #[test]
    fn a_20k_joint_chain_loads_in_one_pass() {
        // was quadratic: every link walked to the root, three times (tens of seconds at 20k)
        let r = load(&long_chain(20_000)).unwrap();
        assert_eq!(r.chain.dof(), 20_000);
        assert_eq!(r.chain.tip_link, "l20000");
        let p = r.chain.tip_pose(&vec![0.0; 20_000]);
        assert!((p.translation.vector.z - 200.0).abs() < 1e-6);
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

//! MoveIt's `joint_limits.yaml`: the robot's joint velocity and acceleration limits and default
//! scaling factors as MoveIt keeps them. [`crate::planning::limits::resolve`] combines them with
//! the planner's overrides, the URDF and stated defaults.
//!
//! A `joint_limits.yaml` (as MoveIt's setup assistant writes it):
//!
//! ```yaml
//! default_velocity_scaling_factor: 0.1
//! default_acceleration_scaling_factor: 0.1
//! joint_limits:
//!   joint1:
//!     has_velocity_limits: true
//!     max_velocity: 3.14
//!     has_acceleration_limits: true
//!     max_acceleration: 6.0
//! ```
//!
//! Each joint may also give `has_position_limits`, `min_position`, `max_position`,
//! `has_jerk_limits`, `max_jerk`, `has_effort_limits` and `max_effort`; they are read and
//! range-checked, and only velocity and acceleration are used (position limits stay the URDF's:
//! a joint whose file sets them gets a warning).

use std::path::{Path, PathBuf};

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_saphyr::Spanned;

use super::RobotError;

/// One joint's entry in a `joint_limits.yaml`. A `max_*` is used only with its `has_*` true,
/// as MoveIt does.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct YamlJoint {
    /// The joint's name, the key under `joint_limits:`.
    pub name: String,
    /// Whether `max_velocity` applies.
    pub has_velocity_limits: bool,
    /// rad/s (m/s), >= 0.
    pub max_velocity: Option<f64>,
    /// Whether `max_acceleration` applies.
    pub has_acceleration_limits: bool,
    /// rad/s^2 (m/s^2), >= 0.
    pub max_acceleration: Option<f64>,
    /// Whether `min_position` and `max_position` apply.
    pub has_position_limits: bool,
    /// rad (m), finite, `min_position <= max_position`.
    pub min_position: Option<f64>,
    /// rad (m), finite, `>= min_position`.
    pub max_position: Option<f64>,
    /// Whether `max_jerk` applies (read and checked, not used by the planner).
    pub has_jerk_limits: bool,
    /// rad/s^3 (m/s^3), >= 0.
    pub max_jerk: Option<f64>,
    /// Whether `max_effort` applies (read and checked, not used by the planner).
    pub has_effort_limits: bool,
    /// N m (N), >= 0.
    pub max_effort: Option<f64>,
    /// What the file says about this joint that is ignored, one line each, naming the file
    /// and line: reported only for joints of the chain.
    pub warnings: Vec<String>,
}

impl YamlJoint {
    /// The velocity limit this entry sets: `max_velocity` where `has_velocity_limits` and > 0.
    pub fn velocity(&self) -> Option<f64> {
        limit(self.has_velocity_limits, self.max_velocity)
    }

    /// The acceleration limit this entry sets: `max_acceleration` where
    /// `has_acceleration_limits` and > 0.
    pub fn acceleration(&self) -> Option<f64> {
        limit(self.has_acceleration_limits, self.max_acceleration)
    }
}

fn limit(has: bool, max: Option<f64>) -> Option<f64> {
    max.filter(|v| has && *v > 0.0)
}

/// A parsed MoveIt `joint_limits.yaml`.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveitLimits {
    /// The file, for messages.
    pub path: PathBuf,
    /// In (0, 1], when given.
    pub default_velocity_scaling_factor: Option<f64>,
    /// In (0, 1], when given.
    pub default_acceleration_scaling_factor: Option<f64>,
    /// In file order.
    pub joints: Vec<YamlJoint>,
    /// Ignored top-level keys, one line each naming the file and line.
    pub warnings: Vec<String>,
}

impl MoveitLimits {
    /// Reads and checks a `joint_limits.yaml`.
    pub fn from_file(path: &Path) -> Result<Self, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str(&text, path)
    }

    /// Parses `joint_limits.yaml` text; `path` names it in errors and warnings.
    ///
    /// Refused, with the file, line and key: text that is not YAML, a value of the wrong type,
    /// a negative, NaN or infinite maximum, a scaling factor outside (0, 1], `min_position >
    /// max_position`, a `has_*: true` without its `max_*`, and a file without `joint_limits`.
    /// Unknown keys are warnings (real files carry extras).
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str, path: &Path) -> Result<Self, RobotError> {
        let options = serde_saphyr::options! { with_snippet: false };
        let root: Spanned<Node> =
            serde_saphyr::from_str_with_options(text, options).map_err(|e| {
                let at = e.location();
                RobotError::LimitsSyntax {
                    path: path.to_path_buf(),
                    line: at.map_or(0, |l| l.line()),
                    col: at.map_or(0, |l| l.column()),
                    message: plain_message(&e.without_snippet().to_string()),
                }
            })?;
        Reader { path }.file(&root)
    }

    /// The entry of joint `name`, if the file has one.
    pub fn joint(&self, name: &str) -> Option<&YamlJoint> {
        self.joints.iter().find(|j| j.name == name)
    }
}

/// serde-saphyr's message without what our error says already (the place) or cannot apply
/// (its advice to change the parser's options).
fn plain_message(message: &str) -> String {
    let m = message
        .split(", set DuplicateKeyPolicy")
        .next()
        .unwrap_or(message);
    match m.rsplit_once(" at line ") {
        Some((head, _)) => head.to_string(),
        None => m.to_string(),
    }
}

// ------------------------------------------------------------------------- the YAML tree

/// A YAML node with the location of every child, so that a value can be refused at its line.
#[derive(Debug, Clone, PartialEq)]
enum Node {
    Null,
    Bool(bool),
    Number(f64),
    Str(String),
    Seq(Vec<Spanned<Node>>),
    Map(Vec<Entry>),
}

/// A key and its value, each with its place.
type Entry = (Spanned<String>, Spanned<Node>);

impl Node {
    /// What the node is, for "must be X, got Y".
    fn describe(&self) -> String {
        match self {
            Self::Null => "nothing".into(),
            Self::Bool(b) => format!("{b}"),
            Self::Number(v) => format!("{v}"),
            Self::Str(s) => format!("'{s}'"),
            Self::Seq(_) => "a list".into(),
            Self::Map(_) => "a mapping".into(),
        }
    }
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a YAML value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Node, E> {
        Ok(Node::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Node, E> {
        Ok(Node::Number(v as f64))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Node, E> {
        Ok(Node::Number(v as f64))
    }

    fn visit_i128<E>(self, v: i128) -> Result<Node, E> {
        Ok(Node::Number(v as f64))
    }

    fn visit_u128<E>(self, v: u128) -> Result<Node, E> {
        Ok(Node::Number(v as f64))
    }

    fn visit_f64<E>(self, v: f64) -> Result<Node, E> {
        Ok(Node::Number(v))
    }

    fn visit_str<E>(self, v: &str) -> Result<Node, E> {
        Ok(Node::Str(v.to_string()))
    }

    fn visit_unit<E>(self) -> Result<Node, E> {
        Ok(Node::Null)
    }

    fn visit_none<E>(self) -> Result<Node, E> {
        Ok(Node::Null)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Node, D::Error> {
        Node::deserialize(d)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element()? {
            items.push(item);
        }
        Ok(Node::Seq(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut entries = Vec::new();
        while let Some(entry) = map.next_entry()? {
            entries.push(entry);
        }
        Ok(Node::Map(entries))
    }
}

fn line(node: &Spanned<impl Sized>) -> u64 {
    node.referenced.line()
}

// ------------------------------------------------------------------------- checking the tree

/// Turns the tree into [`MoveitLimits`], refusing what is out of range at its line and key.
struct Reader<'a> {
    path: &'a Path,
}

impl Reader<'_> {
    fn bad(&self, at: u64, key: &str, message: impl Into<String>) -> RobotError {
        RobotError::BadLimits {
            path: self.path.to_path_buf(),
            line: at,
            key: key.to_string(),
            message: message.into(),
        }
    }

    fn warning(&self, at: u64, key: &str, message: &str) -> String {
        format!("{}:{at}: {key}: {message}", self.path.display())
    }

    fn map<'n>(&self, node: &'n Spanned<Node>, key: &str) -> Result<&'n [Entry], RobotError> {
        match &node.value {
            Node::Map(entries) => Ok(entries),
            other => Err(self.bad(
                line(node),
                key,
                format!("must be a mapping, got {}", other.describe()),
            )),
        }
    }

    fn number(&self, node: &Spanned<Node>, key: &str) -> Result<f64, RobotError> {
        match node.value {
            Node::Number(v) if v.is_finite() => Ok(v),
            ref other => Err(self.bad(
                line(node),
                key,
                format!("must be a finite number, got {}", other.describe()),
            )),
        }
    }

    /// A maximum: >= 0 and finite.
    fn maximum(&self, node: &Spanned<Node>, key: &str) -> Result<f64, RobotError> {
        let v = self.number(node, key)?;
        if v < 0.0 {
            return Err(self.bad(line(node), key, format!("must be >= 0, got {v}")));
        }
        Ok(v)
    }

    fn boolean(&self, node: &Spanned<Node>, key: &str) -> Result<bool, RobotError> {
        match node.value {
            Node::Bool(b) => Ok(b),
            ref other => Err(self.bad(
                line(node),
                key,
                format!("must be true or false, got {}", other.describe()),
            )),
        }
    }

    /// A scaling factor: in (0, 1], as MoveIt's `verifyScalingFactor` accepts.
    fn factor(&self, node: &Spanned<Node>, key: &str) -> Result<f64, RobotError> {
        let v = self.number(node, key)?;
        if !(v > 0.0 && v <= 1.0) {
            return Err(self.bad(line(node), key, format!("must lie in (0, 1], got {v}")));
        }
        Ok(v)
    }

    fn file(&self, root: &Spanned<Node>) -> Result<MoveitLimits, RobotError> {
        let mut out = MoveitLimits {
            path: self.path.to_path_buf(),
            default_velocity_scaling_factor: None,
            default_acceleration_scaling_factor: None,
            joints: Vec::new(),
            warnings: Vec::new(),
        };
        let mut joints = None;
        for (k, v) in self.map(root, "(the file)")? {
            match k.value.as_str() {
                "default_velocity_scaling_factor" => {
                    out.default_velocity_scaling_factor = Some(self.factor(v, &k.value)?)
                }
                "default_acceleration_scaling_factor" => {
                    out.default_acceleration_scaling_factor = Some(self.factor(v, &k.value)?)
                }
                "joint_limits" => joints = Some(v),
                other => out
                    .warnings
                    .push(self.warning(line(k), other, "unknown key, ignored")),
            }
        }
        let Some(joints) = joints else {
            return Err(self.bad(
                line(root),
                "joint_limits",
                "missing: a joint_limits.yaml maps each joint's name to its limits",
            ));
        };
        for (name, entry) in self.map(joints, "joint_limits")? {
            out.joints.push(self.joint(&name.value, entry)?);
        }
        Ok(out)
    }

    fn joint(&self, name: &str, entry: &Spanned<Node>) -> Result<YamlJoint, RobotError> {
        let prefix = format!("joint_limits.{name}");
        let mut j = YamlJoint {
            name: name.to_string(),
            ..YamlJoint::default()
        };
        // where each has_* was given, for the checks across keys below
        let mut given = std::collections::HashSet::new();
        for (k, v) in self.map(entry, &prefix)? {
            let key = format!("{prefix}.{}", k.value);
            let field = k.value.as_str();
            match field {
                "has_velocity_limits" => j.has_velocity_limits = self.boolean(v, &key)?,
                "has_acceleration_limits" => j.has_acceleration_limits = self.boolean(v, &key)?,
                "has_position_limits" => j.has_position_limits = self.boolean(v, &key)?,
                "has_jerk_limits" => j.has_jerk_limits = self.boolean(v, &key)?,
                "has_effort_limits" => j.has_effort_limits = self.boolean(v, &key)?,
                "max_velocity" => j.max_velocity = Some(self.maximum(v, &key)?),
                "max_acceleration" => j.max_acceleration = Some(self.maximum(v, &key)?),
                "max_jerk" => j.max_jerk = Some(self.maximum(v, &key)?),
                "max_effort" => j.max_effort = Some(self.maximum(v, &key)?),
                "min_position" => j.min_position = Some(self.number(v, &key)?),
                "max_position" => j.max_position = Some(self.number(v, &key)?),
                _ => {
                    j.warnings
                        .push(self.warning(line(k), &key, "unknown key, ignored"));
                    continue;
                }
            }
            given.insert(field.to_string());
        }
        let at = line(entry);
        if let (Some(lo), Some(hi)) = (j.min_position, j.max_position)
            && lo > hi
        {
            return Err(self.bad(
                at,
                &format!("{prefix}.min_position"),
                format!("{lo} exceeds max_position {hi}"),
            ));
        }
        for (kind, has, max) in [
            ("velocity", j.has_velocity_limits, j.max_velocity),
            (
                "acceleration",
                j.has_acceleration_limits,
                j.max_acceleration,
            ),
            ("jerk", j.has_jerk_limits, j.max_jerk),
            ("effort", j.has_effort_limits, j.max_effort),
        ] {
            let has_key = format!("has_{kind}_limits");
            match max {
                None if has => {
                    return Err(self.bad(
                        at,
                        &format!("{prefix}.max_{kind}"),
                        format!("missing, while {has_key} is true"),
                    ));
                }
                Some(v) if has && v == 0.0 => j.warnings.push(self.warning(
                    at,
                    &format!("{prefix}.max_{kind}"),
                    &format!("0 with {has_key}: true limits nothing; ignored"),
                )),
                Some(v) if v > 0.0 && !given.contains(&has_key) => j.warnings.push(self.warning(
                    at,
                    &format!("{prefix}.max_{kind}"),
                    &format!("{v} is ignored without {has_key}: true (as MoveIt does)"),
                )),
                _ => {}
            }
        }
        if j.has_position_limits {
            j.warnings.push(self.warning(
                at,
                &format!("{prefix}.has_position_limits"),
                "position limits are not applied: the planner keeps the URDF's",
            ));
        }
        Ok(j)
    }
}

//! Errors of robot description loading and kinematics.

use std::path::PathBuf;

/// Everything that can go wrong while reading a robot description or solving its kinematics.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A robot description file (URDF, SRDF, joint_limits.yaml or mesh) could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file that could not be read.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The URDF is not well-formed XML.
    #[error("{path}: not a valid URDF: {message}")]
    Parse {
        /// The URDF file.
        path: PathBuf,
        /// The XML parser's message.
        message: String,
    },
    /// The URDF nests elements deeper than the reader accepts.
    #[error(
        "{path}: elements nest deeper than {limit} levels at line {line}; a URDF nests about 5"
    )]
    TooDeep {
        /// The URDF file.
        path: PathBuf,
        /// The deepest nesting accepted, in element levels.
        limit: usize,
        /// The 1-based line where the limit was passed.
        line: usize,
    },
    /// The XML's root element is not `<robot>`.
    #[error("{path}: not a URDF: the root element is <{root}>, not <robot>")]
    NotRobot {
        /// The URDF file.
        path: PathBuf,
        /// The root element's tag name.
        root: String,
    },
    /// The file holds no XML element at all.
    #[error("{path}: not a URDF: the file has no elements")]
    NoElements {
        /// The URDF file.
        path: PathBuf,
    },
    /// The `<robot>` element defines no `<link>`.
    #[error("{path}: the robot has no links")]
    NoLinks {
        /// The URDF file.
        path: PathBuf,
    },
    /// Two links or two joints share a name.
    #[error("{path}: two {what}s are named '{name}'; names must be unique")]
    Duplicate {
        /// The URDF file.
        path: PathBuf,
        /// Which kind of element repeats: `"link"` or `"joint"`.
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint's parent or child names a link the file does not define.
    #[error("{path}: joint '{joint}' names {role} link '{link}', which the file does not define")]
    MissingLink {
        /// The URDF file.
        path: PathBuf,
        /// The joint that names the link.
        joint: String,
        /// Which end of the joint: `"parent"` or `"child"`.
        role: &'static str,
        /// The undefined link name.
        link: String,
    },
    /// A link is the child of more than one joint, so the links do not form a tree.
    #[error("{path}: link '{link}' is the child of two joints ('{first}' and '{second}')")]
    TwoParents {
        /// The URDF file.
        path: PathBuf,
        /// The link with two parents.
        link: String,
        /// The first joint, in file order, that has the link as child.
        first: String,
        /// The second such joint.
        second: String,
    },
    /// The links form more than one tree.
    #[error("{path}: the links form {count} separate trees (roots: {roots}); a robot needs one")]
    ManyRoots {
        /// The URDF file.
        path: PathBuf,
        /// How many trees (roots) there are.
        count: usize,
        /// The root link names, comma separated.
        roots: String,
    },
    /// Every link is some joint's child, so the joints form a cycle.
    #[error("{path}: the joints form a cycle, so no link is the root")]
    Cycle {
        /// The URDF file.
        path: PathBuf,
    },
    /// The chain's base or tip link is not in the robot.
    #[error("{path}: no link named '{link}' (given as the chain's {role})")]
    UnknownLink {
        /// The URDF file.
        path: PathBuf,
        /// The link name asked for.
        link: String,
        /// Which end of the chain it was given as: `"base"` or `"tip"`.
        role: &'static str,
    },
    /// The tip link is not below the base link, so no serial chain joins them.
    #[error(
        "{path}: link '{tip}' does not descend from '{base}', so there is no chain between them"
    )]
    NoChain {
        /// The URDF file.
        path: PathBuf,
        /// The chain's base link.
        base: String,
        /// The chain's tip link.
        tip: String,
    },
    /// A joint on the chain has a type a serial chain cannot model (floating, planar).
    #[error("{path}: joint '{joint}' is of type {kind}, which a serial chain cannot use")]
    UnsupportedJoint {
        /// The URDF file.
        path: PathBuf,
        /// The joint's name.
        joint: String,
        /// The joint's `type` attribute as written.
        kind: String,
    },
    /// A joint's attributes are missing or invalid (axis, origin, limits).
    #[error("{path}: joint '{joint}': {message}")]
    BadJoint {
        /// The URDF file.
        path: PathBuf,
        /// The joint's name.
        joint: String,
        /// What is wrong with it.
        message: String,
    },
    /// A link's visual or collision geometry is missing or invalid.
    #[error("{path}: link '{link}': {message}")]
    BadGeometry {
        /// The URDF file.
        path: PathBuf,
        /// The link's name.
        link: String,
        /// What is wrong with its geometry.
        message: String,
    },
    /// A `package://` mesh names a package that is neither in the package map nor on the
    /// search paths.
    #[error(
        "{path}: link '{link}': mesh '{filename}' names package '{package}', which is not in the package map (give --package {package}=DIR) and was not found {searched}"
    )]
    UnknownPackage {
        /// The URDF file.
        path: PathBuf,
        /// The link whose mesh it is.
        link: String,
        /// The mesh's `filename` attribute as written.
        filename: String,
        /// The package name taken from the `package://` URI.
        package: String,
        /// Where the search paths were looked through (see `PackageSearch::describe`).
        searched: String,
    },
    /// A joint_limits.yaml file is not valid YAML.
    #[error("{path}:{line}:{col}: not a valid joint_limits.yaml: {message}")]
    LimitsSyntax {
        /// The joint_limits.yaml file.
        path: PathBuf,
        /// The 1-based line of the error.
        line: u64,
        /// The 1-based column of the error.
        col: u64,
        /// The YAML parser's message.
        message: String,
    },
    /// A joint_limits.yaml entry has a wrong key or value.
    #[error("{path}:{line}: {key}: {message}")]
    BadLimits {
        /// The joint_limits.yaml file.
        path: PathBuf,
        /// The 1-based line of the entry.
        line: u64,
        /// The entry's key path, such as `joint_limits.joint1.max_velocity`.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// An SRDF file is not well-formed XML.
    #[error("{path}:{line}: {message}")]
    SrdfSyntax {
        /// The SRDF file.
        path: PathBuf,
        /// The 1-based line of the error.
        line: usize,
        /// The XML parser's message.
        message: String,
    },
    /// An SRDF file is well-formed but its content does not fit the robot.
    #[error("{path}: {message}")]
    Srdf {
        /// The SRDF file.
        path: PathBuf,
        /// What is wrong, naming the element.
        message: String,
    },
    /// A joint configuration has a different length than the chain has joints.
    #[error("configuration has {got} values, the chain has {expected} joints")]
    WrongDof {
        /// The chain's joint count.
        expected: usize,
        /// The configuration's length.
        got: usize,
    },
    /// A joint configuration holds a NaN or infinite value.
    #[error("configuration value {index} is not finite")]
    NonFinite {
        /// The 0-based index of the first non-finite value.
        index: usize,
    },
}

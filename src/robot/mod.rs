//! Robot descriptions: URDF and SRDF loading, the kinematic chain, FK, the Jacobian, IK and the
//! joint velocity and acceleration limits.

mod chain;
mod errors;
pub mod ik;
pub mod joint_limits;
mod outline;
mod packages;
mod srdf;
mod urdf;

pub use chain::{Chain, ChainLink, Joint, JointKind};
pub use errors::RobotError;
pub use ik::{IkKind, IkSolver, NumericOptions, Solutions};
pub use joint_limits::MoveitLimits;
pub use packages::{PackageMap, PackageSearch, ResolveError};
pub use srdf::{DisabledPair, GroupState, Srdf, SrdfChain, SrdfGroup};
pub use urdf::{ChainSpec, GeometrySpec, LinkCollision, UrdfRobot};

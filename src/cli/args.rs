//! Argument groups several commands flatten into theirs, and the value parsers of library types.

use std::marker::PhantomData;
use std::path::PathBuf;
use std::str::FromStr;

use crate::robot::{ChainSpec, PackageMap, UrdfRobot};
use anyhow::{Context, Result, bail};
use clap::builder::{PossibleValue, StringValueParser, TypedValueParser};

/// What every scenario command takes: the scenario, worker threads, JSON output and ROS packages.
#[derive(clap::Args)]
pub struct ScenarioArgs {
    /// The scenario file (.ron).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub packages: PackageArgs,
}

impl ScenarioArgs {
    /// Starts the thread pool `--threads` asks for.
    pub fn start_threads(&self) -> Result<()> {
        set_threads(self.threads)
    }
}

/// `--package NAME=DIR`, repeatable: ROS package folders for `package://` mesh names.
#[derive(clap::Args)]
pub struct PackageArgs {
    /// ROS package folder for package:// mesh names, as NAME=DIR (repeatable).
    #[arg(long = "package", value_parser = PackageMap::parse_entry)]
    packages: Vec<(String, PathBuf)>,
}

impl PackageArgs {
    /// The packages as the library takes them.
    pub fn map(&self) -> PackageMap {
        let mut m = PackageMap::default();
        for (k, v) in &self.packages {
            m.insert(k.clone(), v.clone());
        }
        m
    }
}

/// The arm of `fk` and `ik`: a URDF file and the chain in it.
#[derive(clap::Args)]
pub struct RobotArgs {
    /// URDF file of the arm.
    #[arg(long)]
    pub robot: PathBuf,
    #[command(flatten)]
    packages: PackageArgs,
    /// Base link of the chain (default: the root).
    #[arg(long)]
    base: Option<String>,
    /// Tip link of the chain (default: the last link of the longest chain).
    #[arg(long)]
    tip: Option<String>,
}

impl RobotArgs {
    /// Reads the URDF and builds the chain.
    pub fn load(&self) -> Result<UrdfRobot> {
        let spec = ChainSpec {
            base: self.base.clone(),
            tip: self.tip.clone(),
        };
        Ok(UrdfRobot::from_file(
            &self.robot,
            &self.packages.map(),
            &spec,
        )?)
    }
}

/// The object mesh of `placements` and `grasps`.
#[derive(clap::Args)]
pub struct MeshArgs {
    /// The object's mesh file (.stl or .obj).
    #[arg(long)]
    pub mesh: PathBuf,
    /// Factor from file units to metres (positive).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub scale: f64,
}

impl MeshArgs {
    /// Refuses a `--scale` that is not positive and finite.
    pub fn check_scale(&self) -> Result<()> {
        let scale = self.scale;
        if scale.is_finite() && scale > 0.0 {
            Ok(())
        } else {
            bail!("--scale must be positive and finite, got {scale}")
        }
    }
}

/// Starts the global thread pool with `threads` workers (rayon's default, all cores, for `None`).
pub fn set_threads(threads: Option<usize>) -> Result<()> {
    if let Some(n) = threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot start the thread pool")?;
    }
    Ok(())
}

/// A value read by its type's `FromStr`, whose error message it keeps, with the spellings it
/// accepts listed in the help (`[possible values: ..]`).
#[derive(Clone)]
pub struct Listed<T> {
    values: &'static [(&'static str, &'static str)],
    value: PhantomData<fn() -> T>,
}

impl<T> Listed<T> {
    /// The parser of a type accepting `values`, each `(spelling, help)`.
    pub const fn new(values: &'static [(&'static str, &'static str)]) -> Self {
        Listed {
            values,
            value: PhantomData,
        }
    }
}

impl<T> TypedValueParser for Listed<T>
where
    T: FromStr<Err = String> + Clone + Send + Sync + 'static,
{
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        StringValueParser::new()
            .try_map(|s| s.parse::<T>())
            .parse_ref(cmd, arg, value)
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(
            self.values
                .iter()
                .map(|&(name, help)| PossibleValue::new(name).help(help)),
        ))
    }
}

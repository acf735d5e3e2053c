//! Resolution of mesh filenames in URDF files: relative paths, `file://` and `package://NAME/...`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Maps ROS package names to folders, as `--package NAME=DIR` or a scenario's `packages` give them.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PackageMap(pub BTreeMap<String, PathBuf>);

/// How a mesh filename failed to resolve.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ResolveError {
    /// `package://NAME/...` with a NAME the map lacks.
    UnknownPackage(String),
}

impl PackageMap {
    /// Parses `NAME=DIR`.
    pub fn parse_entry(s: &str) -> Result<(String, PathBuf), String> {
        match s.split_once('=') {
            Some((name, dir)) if !name.is_empty() && !dir.is_empty() => {
                Ok((name.to_string(), PathBuf::from(dir)))
            }
            _ => Err(format!("expected NAME=DIR, got '{s}'")),
        }
    }

    /// Adds or replaces one package.
    pub fn insert(&mut self, name: impl Into<String>, dir: impl Into<PathBuf>) {
        self.0.insert(name.into(), dir.into());
    }

    /// Resolves a URDF mesh filename. Relative paths are taken from `urdf_dir`, the folder of the
    /// URDF file itself.
    pub fn resolve(&self, filename: &str, urdf_dir: &Path) -> Result<PathBuf, ResolveError> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (name, tail) = rest.split_once('/').unwrap_or((rest, ""));
            let dir = self
                .0
                .get(name)
                .ok_or_else(|| ResolveError::UnknownPackage(name.to_string()))?;
            return Ok(dir.join(tail));
        }
        let plain = filename.strip_prefix("file://").unwrap_or(filename);
        let p = Path::new(plain);
        Ok(if p.is_absolute() {
            p.to_path_buf()
        } else {
            urdf_dir.join(p)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_each_form() {
        let mut m = PackageMap::default();
        m.insert("pkg", "/opt/pkg");
        let d = Path::new("/robots/arm");
        assert_eq!(
            m.resolve("package://pkg/meshes/a.stl", d).unwrap(),
            PathBuf::from("/opt/pkg/meshes/a.stl")
        );
        assert_eq!(
            m.resolve("meshes/a.stl", d).unwrap(),
            PathBuf::from("/robots/arm/meshes/a.stl")
        );
        assert_eq!(
            m.resolve("file:///x/a.stl", d).unwrap(),
            PathBuf::from("/x/a.stl")
        );
        assert_eq!(
            m.resolve("package://other/a.stl", d),
            Err(ResolveError::UnknownPackage("other".into()))
        );
    }

    #[test]
    fn parses_entries() {
        assert_eq!(
            PackageMap::parse_entry("a=/b").unwrap(),
            ("a".to_string(), PathBuf::from("/b"))
        );
        assert!(PackageMap::parse_entry("a").is_err());
        assert!(PackageMap::parse_entry("=b").is_err());
    }
}

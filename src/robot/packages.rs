//! Resolution of mesh filenames in URDF files: relative paths, `file://` and `package://NAME/...`.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use quick_xml::events::Event;

/// Maps ROS package names to folders, as `--package NAME=DIR` or a scenario's `packages` give them.
/// A package the map lacks is looked for through the search paths ([`PackageSearch`]): the
/// explicit map always wins.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct PackageMap {
    dirs: BTreeMap<String, PathBuf>,
    /// Where to look for packages the map lacks; `None`: the environment's search paths
    /// ([`PackageSearch::from_env`]), read when a lookup needs them.
    #[serde(skip)]
    search: Option<PackageSearch>,
}

/// How a mesh filename failed to resolve.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ResolveError {
    /// `package://NAME/...` with a NAME neither the map nor the search paths have; `searched` says
    /// where the search looked ([`PackageSearch::describe`]).
    UnknownPackage {
        /// The package NAME.
        package: String,
        /// Where the search looked.
        searched: String,
    },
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
        self.dirs.insert(name.into(), dir.into());
    }

    /// The explicit packages, by name.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &PathBuf)> {
        self.dirs.iter()
    }

    /// The same map, looking for packages it lacks through `search` instead of the environment.
    pub fn with_search(mut self, search: PackageSearch) -> Self {
        self.search = Some(search);
        self
    }

    /// Resolves a URDF mesh filename. Relative paths are taken from `urdf_dir`, the folder of the
    /// URDF file itself.
    pub fn resolve(&self, filename: &str, urdf_dir: &Path) -> Result<PathBuf, ResolveError> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (name, tail) = rest.split_once('/').unwrap_or((rest, ""));
            return Ok(self.package_dir(name)?.join(tail));
        }
        let plain = filename.strip_prefix("file://").unwrap_or(filename);
        let p = Path::new(plain);
        Ok(if p.is_absolute() {
            p.to_path_buf()
        } else {
            urdf_dir.join(p)
        })
    }

    /// The folder of package `name`: the map's, else the search paths' first.
    fn package_dir(&self, name: &str) -> Result<PathBuf, ResolveError> {
        if let Some(d) = self.dirs.get(name) {
            return Ok(d.clone());
        }
        let env;
        let search = match &self.search {
            Some(s) => s,
            None => {
                env = PackageSearch::from_env();
                &env
            }
        };
        search
            .find(name)
            .ok_or_else(|| ResolveError::UnknownPackage {
                package: name.to_string(),
                searched: search.describe(),
            })
    }
}

/// How deep below a `ROS_PACKAGE_PATH` entry packages are looked for (the entry itself is depth
/// 0): a catkin workspace's `src/group/package` is depth 2.
pub const MAX_SEARCH_DEPTH: usize = 4;

/// The ROS search paths for packages, as the environment gives them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PackageSearch {
    /// `ROS_PACKAGE_PATH`: folders that are, or hold (down to `MAX_SEARCH_DEPTH`, 4 levels),
    /// packages. A folder is package NAME when its `package.xml` says `<name>NAME</name>`, or,
    /// lacking a readable one, when the folder is named NAME. Packages do not nest: the search
    /// does not enter a folder with a readable `package.xml`, nor hidden folders.
    pub ros_package_path: Vec<PathBuf>,
    /// `AMENT_PREFIX_PATH`: install prefixes; package NAME is the folder `PREFIX/share/NAME`.
    pub ament_prefix_path: Vec<PathBuf>,
}

impl PackageSearch {
    /// The search paths of this process's environment (unset or empty variables give none).
    pub fn from_env() -> Self {
        let paths = |var: &str| -> Vec<PathBuf> {
            std::env::var_os(var)
                .map(|v| {
                    std::env::split_paths(&v)
                        .filter(|p| !p.as_os_str().is_empty())
                        .collect()
                })
                .unwrap_or_default()
        };
        Self {
            ros_package_path: paths("ROS_PACKAGE_PATH"),
            ament_prefix_path: paths("AMENT_PREFIX_PATH"),
        }
    }

    /// The folder of package `name`: the first match through `ros_package_path`, in order, then
    /// through the share folders of `ament_prefix_path`.
    pub fn find(&self, name: &str) -> Option<PathBuf> {
        // a name with a separator or `..` could reach outside the search paths
        if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
            return None;
        }
        let mut visited = HashSet::new();
        (self.ros_package_path.iter())
            .find_map(|root| find_under(root, name, 0, &mut visited))
            .or_else(|| {
                (self.ament_prefix_path.iter())
                    .map(|prefix| prefix.join("share").join(name))
                    .find(|d| d.is_dir())
            })
    }

    /// Where [`PackageSearch::find`] looks, for an error message.
    pub fn describe(&self) -> String {
        let list = |v: &[PathBuf]| {
            v.iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let ros = (!self.ros_package_path.is_empty()).then(|| {
            format!(
                "under ROS_PACKAGE_PATH ({}, to {MAX_SEARCH_DEPTH} folders deep)",
                list(&self.ros_package_path)
            )
        });
        let shares: Vec<PathBuf> = (self.ament_prefix_path.iter())
            .map(|p| p.join("share"))
            .collect();
        let ament = (!shares.is_empty()).then(|| {
            format!(
                "in the share folders of AMENT_PREFIX_PATH ({})",
                list(&shares)
            )
        });
        match (ros, ament) {
            (Some(r), Some(a)) => format!("{r} nor {a}"),
            (Some(r), None) => format!("{r}; AMENT_PREFIX_PATH is unset"),
            (None, Some(a)) => format!("{a}; ROS_PACKAGE_PATH is unset"),
            (None, None) => {
                "through ROS_PACKAGE_PATH or AMENT_PREFIX_PATH: both are unset".to_string()
            }
        }
    }
}

/// Package `name` at or below `dir`, `depth` levels below a search root. `visited` holds the
/// folders already seen (canonical), so symlink loops end.
fn find_under(
    dir: &Path,
    name: &str,
    depth: usize,
    visited: &mut HashSet<PathBuf>,
) -> Option<PathBuf> {
    if !visited.insert(dir.canonicalize().ok()?) {
        return None;
    }
    match package_name(dir) {
        Some(n) => return (n == name).then(|| dir.to_path_buf()),
        None if dir.file_name().is_some_and(|f| f == name) => return Some(dir.to_path_buf()),
        None => {}
    }
    if depth >= MAX_SEARCH_DEPTH {
        return None;
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    // directory order is the file system's; sorted, the first match is the same everywhere
    subs.sort();
    subs.iter()
        .find_map(|d| find_under(d, name, depth + 1, visited))
}

/// The `<name>` of the `package.xml` in `dir`, when there is a readable one that gives it.
fn package_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("package.xml")).ok()?;
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut depth = 0usize;
    let mut name: Option<String> = None;
    loop {
        match reader.read_event().ok()? {
            Event::Start(e) => {
                depth += 1;
                if depth == 2 && e.local_name().as_ref() == b"name" {
                    name = Some(String::new());
                }
            }
            Event::Text(t) if depth == 2 => {
                if let Some(n) = &mut name {
                    n.push_str(&t.decode().ok()?);
                }
            }
            Event::End(_) => {
                if depth == 2
                    && let Some(n) = name.take()
                {
                    let n = n.trim();
                    return (!n.is_empty()).then(|| n.to_string());
                }
                depth = depth.saturating_sub(1);
            }
            Event::Eof => return None,
            _ => {}
        }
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
            m.clone()
                .with_search(PackageSearch::default())
                .resolve("package://other/a.stl", d),
            Err(ResolveError::UnknownPackage {
                package: "other".into(),
                searched: "through ROS_PACKAGE_PATH or AMENT_PREFIX_PATH: both are unset".into()
            })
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

    /// A fresh scratch folder for one test.
    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sg-pkg-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn package(dir: &Path, name: &str) {
        std::fs::create_dir_all(dir).unwrap();
        let xml = format!(
            "<?xml version=\"1.0\"?>\n<package format=\"3\">\n  <name> {name} </name>\n  \
             <export><name>not-this</name></export>\n</package>\n"
        );
        std::fs::write(dir.join("package.xml"), xml).unwrap();
    }

    #[test]
    fn ros_package_path_finds_packages_by_their_xml_name_or_folder() {
        let root = scratch("ros");
        // the folder's name is not the package's
        package(
            &root.join("ws/src/group/robot_description-1.2"),
            "robot_description",
        );
        // no package.xml: the folder's name counts
        std::fs::create_dir_all(root.join("meshes_only/plain_pkg")).unwrap();
        // a broken package.xml counts as none
        std::fs::create_dir_all(root.join("broken_pkg")).unwrap();
        std::fs::write(root.join("broken_pkg/package.xml"), "<package><name>").unwrap();
        // packages do not nest, hidden folders are skipped, the depth is bounded
        package(&root.join("outer"), "outer");
        package(&root.join("outer/inner"), "inner");
        package(&root.join(".hidden/secret"), "secret");
        package(&root.join("a/b/c/d/e/deep"), "deep");
        package(&root.join("a/b/c/shallow"), "shallow");
        let s = PackageSearch {
            ros_package_path: vec![root.join("missing"), root.clone()],
            ament_prefix_path: vec![],
        };
        assert_eq!(
            s.find("robot_description"),
            Some(root.join("ws/src/group/robot_description-1.2"))
        );
        assert_eq!(s.find("robot_description-1.2"), None);
        assert_eq!(
            s.find("plain_pkg"),
            Some(root.join("meshes_only/plain_pkg"))
        );
        assert_eq!(s.find("broken_pkg"), Some(root.join("broken_pkg")));
        assert_eq!(s.find("outer"), Some(root.join("outer")));
        assert_eq!(s.find("inner"), None);
        assert_eq!(s.find("secret"), None);
        assert_eq!(s.find("shallow"), Some(root.join("a/b/c/shallow")));
        assert_eq!(s.find("deep"), None);
        assert_eq!(s.find("not-this"), None);
        assert_eq!(s.find(".."), None);
        // an entry may be the package itself
        let itself = PackageSearch {
            ros_package_path: vec![root.join("outer")],
            ament_prefix_path: vec![],
        };
        assert_eq!(itself.find("outer"), Some(root.join("outer")));
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn symlink_loops_end() {
        let root = scratch("loop");
        std::fs::create_dir_all(root.join("a")).unwrap();
        std::os::unix::fs::symlink(&root, root.join("a/back")).unwrap();
        std::os::unix::fs::symlink(root.join("a"), root.join("a/self")).unwrap();
        let s = PackageSearch {
            ros_package_path: vec![root.clone()],
            ament_prefix_path: vec![],
        };
        assert_eq!(s.find("nowhere"), None);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn the_map_wins_then_ros_then_ament() {
        let root = scratch("order");
        package(&root.join("ros/pkg"), "pkg");
        std::fs::create_dir_all(root.join("prefix/share/pkg")).unwrap();
        std::fs::create_dir_all(root.join("prefix/share/only_ament")).unwrap();
        let search = PackageSearch {
            ros_package_path: vec![root.join("ros")],
            ament_prefix_path: vec![root.join("empty_prefix"), root.join("prefix")],
        };
        let d = Path::new("/robots/arm");
        let m = PackageMap::default().with_search(search.clone());
        assert_eq!(
            m.resolve("package://pkg/meshes/a.stl", d).unwrap(),
            root.join("ros/pkg/meshes/a.stl")
        );
        assert_eq!(
            m.resolve("package://only_ament/a.stl", d).unwrap(),
            root.join("prefix/share/only_ament/a.stl")
        );
        let mut explicit = PackageMap::default();
        explicit.insert("pkg", "/mine");
        let explicit = explicit.with_search(search);
        assert_eq!(
            explicit.resolve("package://pkg/a.stl", d).unwrap(),
            PathBuf::from("/mine/a.stl")
        );
        let Err(ResolveError::UnknownPackage { package, searched }) =
            explicit.resolve("package://absent/a.stl", d)
        else {
            panic!("an absent package resolved");
        };
        assert_eq!(package, "absent");
        let ros = root.join("ros").display().to_string();
        let share = root.join("prefix/share").display().to_string();
        assert!(
            searched.contains("ROS_PACKAGE_PATH")
                && searched.contains(&ros)
                && searched.contains("AMENT_PREFIX_PATH")
                && searched.contains(&share),
            "{searched}"
        );
        std::fs::remove_dir_all(&root).unwrap();
    }
}

//! Grasp set files: our RON format and the paper's CSV.
//!
//! RON (`.ron`): `GraspFile(hash: "16 hex digits", grasps: [(p: (x, y, z), r: (r00, .., r22),
//! width: w), ..])`, with `p` the TCP position in the object frame (metres) and `r` the row-major
//! rotation of the TCP frame. CSV (`.csv`, the paper's): a header
//! `id,jaw_width,px,py,pz,r00,r01,r02,r10,r11,r12,r20,r21,r22`, then one row per grasp, ids 0..n.
//! A RON file's hash must match its grasps; CSV files carry none, and get theirs on reading.

use std::path::{Path, PathBuf};

use super::{Grasp, GraspSet, rotation_from_rows};
use crate::math::Iso;

/// Why a grasp file was refused.
#[derive(Debug, thiserror::Error)]
pub enum GraspFileError {
    /// The grasp file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The grasp file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The grasp file could not be written.
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The grasp file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file's content is not a grasp set: a syntax error, a wrong header or column, or a
    /// grasp whose numbers are not finite or whose rotation is not one.
    #[error("{path}:{line}: {message}")]
    Bad {
        /// The grasp file.
        path: PathBuf,
        /// The 1-based line of the error; 0 for a RON grasp refused after parsing.
        line: usize,
        /// What is wrong, naming the grasp or column.
        message: String,
    },
    /// A RON file's stored hash differs from the hash of the grasps it holds.
    #[error("{path}: the file says hash {stored} but its grasps hash to {actual}")]
    Hash {
        /// The grasp file.
        path: PathBuf,
        /// The hash the file states, as written.
        stored: String,
        /// The hash of its grasps, 16 hex digits.
        actual: String,
    },
    /// The file parses but holds no grasp.
    #[error("{path}: the file holds no grasps")]
    Empty {
        /// The grasp file.
        path: PathBuf,
    },
    /// The file's extension is neither `.ron` nor `.csv`.
    #[error("{path}: unknown grasp file type (use .ron or .csv)")]
    Extension {
        /// The grasp file.
        path: PathBuf,
    },
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename = "GraspFile", deny_unknown_fields)]
struct RonFile {
    hash: String,
    grasps: Vec<RonGrasp>,
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RonGrasp {
    p: [f64; 3],
    r: [f64; 9],
    width: f64,
}

/// The rows of the rotation the hash is computed from, so that reading them back hashes alike.
fn rows(pose: &Iso) -> [f64; 9] {
    let m = super::stored_rotation(&pose.rotation).to_rotation_matrix();
    let m = m.matrix();
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
    ]
}

fn grasp(p: [f64; 3], r: &[f64; 9], width: f64) -> Result<Grasp, String> {
    if !p.iter().all(|v| v.is_finite()) || !width.is_finite() || width < 0.0 {
        return Err("position or width is not a finite, non-negative number".into());
    }
    let rot = rotation_from_rows(r).ok_or("the 3x3 matrix is not a rotation")?;
    Ok(Grasp {
        pose: Iso::from_parts(p.into(), rot),
        width,
    })
}

impl GraspSet {
    /// Reads a `.ron` or `.csv` grasp file.
    pub fn load(path: &Path) -> Result<Self, GraspFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| GraspFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("ron") => Self::from_ron(&text, path),
            Some("csv") => Self::from_csv(&text, path),
            _ => Err(GraspFileError::Extension {
                path: path.to_path_buf(),
            }),
        }
    }

    /// Writes a `.ron` or `.csv` file atomically.
    pub fn save(&self, path: &Path) -> Result<(), GraspFileError> {
        let text = match path.extension().and_then(|e| e.to_str()) {
            Some("ron") => self.to_ron(),
            Some("csv") => self.to_csv(),
            _ => {
                return Err(GraspFileError::Extension {
                    path: path.to_path_buf(),
                });
            }
        };
        crate::output::write_atomic(path, text.as_bytes()).map_err(|source| GraspFileError::Write {
            path: path.to_path_buf(),
            source,
        })
    }

    /// The set in our RON format, with its hash (see the module documentation).
    pub fn to_ron(&self) -> String {
        let file = RonFile {
            hash: self.hash_hex(),
            grasps: self
                .grasps
                .iter()
                .map(|g| RonGrasp {
                    p: g.pose.translation.vector.into(),
                    r: rows(&g.pose),
                    width: g.width,
                })
                .collect(),
        };
        let cfg = ron::ser::PrettyConfig::new()
            .depth_limit(2)
            .struct_names(true);
        ron::ser::to_string_pretty(&file, cfg).expect("grasp files serialise")
    }

    /// Parses our RON format, checking the stored hash; `path` names the source in errors.
    pub fn from_ron(text: &str, path: &Path) -> Result<Self, GraspFileError> {
        let file: RonFile = ron::from_str(text).map_err(|e| GraspFileError::Bad {
            path: path.to_path_buf(),
            line: e.span.start.line,
            message: e.code.to_string(),
        })?;
        let mut set = GraspSet::default();
        for (i, g) in file.grasps.iter().enumerate() {
            set.grasps.push(
                grasp(g.p, &g.r, g.width).map_err(|message| GraspFileError::Bad {
                    path: path.to_path_buf(),
                    line: 0,
                    message: format!("grasp {i}: {message}"),
                })?,
            );
        }
        if set.is_empty() {
            return Err(GraspFileError::Empty {
                path: path.to_path_buf(),
            });
        }
        if set.hash_hex() != file.hash {
            return Err(GraspFileError::Hash {
                path: path.to_path_buf(),
                stored: file.hash,
                actual: set.hash_hex(),
            });
        }
        Ok(set)
    }

    /// The set in the paper's CSV format, ids 0..n.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("id,jaw_width,px,py,pz,r00,r01,r02,r10,r11,r12,r20,r21,r22\n");
        for (i, g) in self.grasps.iter().enumerate() {
            let t = g.pose.translation.vector;
            let r = rows(&g.pose);
            s += &format!("{i},{:?},{:?},{:?},{:?}", g.width, t.x, t.y, t.z);
            for v in r {
                s += &format!(",{v:?}");
            }
            s += "\n";
        }
        s
    }

    /// Parses the paper's CSV format (header, then one row per grasp); `path` names the source in
    /// errors.
    pub fn from_csv(text: &str, path: &Path) -> Result<Self, GraspFileError> {
        let bad = |line: usize, message: String| GraspFileError::Bad {
            path: path.to_path_buf(),
            line,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or_else(|| bad(1, "empty file".into()))?;
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        let want = [
            "id",
            "jaw_width",
            "px",
            "py",
            "pz",
            "r00",
            "r01",
            "r02",
            "r10",
            "r11",
            "r12",
            "r20",
            "r21",
            "r22",
        ];
        if cols != want {
            return Err(bad(1, format!("header must be {}", want.join(","))));
        }
        let mut set = GraspSet::default();
        for (i, line) in lines {
            let n = i + 1;
            let v: Vec<f64> = line
                .split(',')
                .map(|c| c.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| bad(n, format!("not a number: {e}")))?;
            if v.len() != 14 {
                return Err(bad(n, format!("{} columns, expected 14", v.len())));
            }
            if v[0] != set.grasps.len() as f64 {
                return Err(bad(
                    n,
                    format!(
                        "id {} out of sequence (expected {})",
                        v[0],
                        set.grasps.len()
                    ),
                ));
            }
            let r: [f64; 9] = v[5..14].try_into().expect("nine entries");
            set.grasps
                .push(grasp([v[2], v[3], v[4]], &r, v[1]).map_err(|m| bad(n, m))?);
        }
        if set.is_empty() {
            return Err(GraspFileError::Empty {
                path: path.to_path_buf(),
            });
        }
        Ok(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::iso_from_xyz_rpy;

    fn sample() -> GraspSet {
        GraspSet {
            grasps: (0..5)
                .map(|i| Grasp {
                    pose: iso_from_xyz_rpy(
                        [0.01 * i as f64, -0.02, 0.1],
                        [0.3 * i as f64, 0.2, -1.0],
                    ),
                    width: 0.05 + 0.001 * i as f64,
                })
                .collect(),
        }
    }

    #[test]
    fn ron_and_csv_round_trip_with_the_same_hash() {
        let s = sample();
        let p = Path::new("g.ron");
        let r = GraspSet::from_ron(&s.to_ron(), p).unwrap();
        let c = GraspSet::from_csv(&s.to_csv(), Path::new("g.csv")).unwrap();
        assert_eq!(r.hash(), s.hash());
        assert_eq!(c.hash(), s.hash());
        for (a, b) in r.grasps.iter().zip(&s.grasps) {
            let (dp, dr) = crate::math::pose_error(&a.pose, &b.pose);
            assert!(dp < 1e-12 && dr < 1e-9);
        }
    }

    #[test]
    fn an_empty_ron_set_is_refused() {
        let empty = GraspSet::default().to_ron();
        let e = GraspSet::from_ron(&empty, Path::new("e.ron"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "e.ron: the file holds no grasps");
    }

    #[test]
    fn bad_numbers_in_a_grasp_are_refused() {
        let row = |w: &str, r00: &str| {
            format!(
                "id,jaw_width,px,py,pz,r00,r01,r02,r10,r11,r12,r20,r21,r22\n0,{w},0,0,0,{r00},0,0,0,1,0,0,0,1\n"
            )
        };
        for (w, r00) in [
            ("-0.01", "1"),
            ("nan", "1"),
            ("inf", "1"),
            ("0.05", "nan"),
            ("0.05", "1.5"),
            ("0.05", "-1"),
        ] {
            let e = GraspSet::from_csv(&row(w, r00), Path::new("b.csv"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("b.csv:2:"), "{w} {r00}: {e}");
        }
        assert!(GraspSet::from_csv(&row("0.05", "1"), Path::new("b.csv")).is_ok());
    }

    #[test]
    fn tampered_ron_fails_its_hash() {
        let text = sample().to_ron().replacen("width: 0.05", "width: 0.06", 1);
        assert!(matches!(
            GraspSet::from_ron(&text, Path::new("g.ron")),
            Err(GraspFileError::Hash { .. })
        ));
    }

    #[test]
    fn bad_csv_rows_name_the_line() {
        let mut t = sample().to_csv();
        t = t.replacen("\n2,", "\n2,x", 1);
        let e = GraspSet::from_csv(&t, Path::new("g.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.csv:4:"), "{e}");
        let header_only = "id,jaw_width,px,py,pz,r00,r01,r02,r10,r11,r12,r20,r21,r22\n";
        let e = GraspSet::from_csv(header_only, Path::new("h.csv"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "h.csv: the file holds no grasps");
        let not_rot = "id,jaw_width,px,py,pz,r00,r01,r02,r10,r11,r12,r20,r21,r22\n0,0.05,0,0,0,1,0,0,0,2,0,0,0,1\n";
        assert!(GraspSet::from_csv(not_rot, Path::new("g.csv")).is_err());
    }
}

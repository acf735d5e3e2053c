//! Writing result files atomically: a temporary file beside the target, then a rename, so a crash
//! never leaves a half-written result.
//!
//! A process killed between the two leaves its temporary file behind, so the first write of a
//! process into a folder removes the stale ones there (see [`is_stale`]).

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

/// A temporary file of another host (whose processes cannot be asked about) is stale once it is
/// this old: far longer than any write of ours takes between creating it and renaming it.
pub const STALE_AGE: Duration = Duration::from_secs(3600);

/// Marks our temporary files: `.NAME.tmp-HOST-PID`.
const TEMP_TAG: &str = ".tmp-";

/// Writes `bytes` to `path` through a temporary file in the same folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    remove_stale_once(dir);
    let tmp = temp_path(path, std::process::id())
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"))?;
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// The temporary file process `pid` of this machine writes `path` through:
/// `.NAME.tmp-HOST-PID` beside it. `None` when `path` has no file name.
pub fn temp_path(path: &Path, pid: u32) -> Option<PathBuf> {
    let name = path.file_name()?.to_string_lossy();
    Some(path.with_file_name(format!(".{name}{TEMP_TAG}{}-{pid}", host())))
}

/// This machine's name, as temporary file names carry it: shards of one dataset may write into
/// a shared folder from several machines, and a PID means something only on its own machine.
fn host() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_default();
        let clean: String = raw
            .trim()
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if clean.is_empty() {
            "unknown".into()
        } else {
            clean
        }
    })
}

/// Whether process `pid` of this machine is alive; `None` where the system cannot say (no
/// `/proc`).
fn pid_alive(pid: u32) -> Option<bool> {
    Path::new("/proc/self")
        .exists()
        .then(|| Path::new("/proc").join(pid.to_string()).exists())
}

/// Whether `file_name` is a temporary file of ours that no process will rename any more: one of
/// this machine whose process has ended, or one older than [`STALE_AGE`] (any machine's, and
/// those of earlier versions, named `.NAME.tmp-PID`). Never one of this process: another thread
/// may be writing it.
pub fn is_stale(file_name: &str, age: Option<Duration>) -> bool {
    let Some(at) = file_name
        .rfind(TEMP_TAG)
        .filter(|_| file_name.starts_with('.'))
    else {
        return false;
    };
    let tail = &file_name[at + TEMP_TAG.len()..];
    let (writer_host, pid) = tail.rsplit_once('-').unwrap_or(("", tail));
    let Ok(pid) = pid.parse::<u32>() else {
        return false;
    };
    if writer_host == host() {
        if pid == std::process::id() {
            return false;
        }
        if let Some(alive) = pid_alive(pid) {
            return !alive;
        }
    }
    age.is_some_and(|a| a > STALE_AGE)
}

/// Removes the stale temporary files of `dir` (see [`is_stale`]).
pub fn remove_stale(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let age = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok());
        if e.file_type().is_ok_and(|t| t.is_file()) && is_stale(name, age) {
            // another process may have removed it first
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// [`remove_stale`], the first time this process writes into `dir`.
fn remove_stale_once(dir: &Path) {
    static CLEANED: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());
    let first = CLEANED
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .insert(dir.to_path_buf());
    if first {
        remove_stale(dir);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sg-out-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The PID of a process that has ended.
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        c.wait().unwrap();
        c.id()
    }

    #[test]
    fn writes_and_replaces() {
        let dir = tmp("replace");
        let p = dir.join("a/b.json");
        write_atomic(&p, b"1").unwrap();
        write_atomic(&p, b"22").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"22");
        let leftovers = std::fs::read_dir(p.parent().unwrap()).unwrap().count();
        assert_eq!(leftovers, 1, "no temporary file left behind");
    }

    #[test]
    fn staleness_follows_host_pid_and_age() {
        let me = std::process::id();
        let h = host();
        let old = Some(STALE_AGE * 2);
        let dead = dead_pid();
        assert!(is_stale(&format!(".a.npy.tmp-{h}-{dead}"), None));
        assert!(!is_stale(&format!(".a.npy.tmp-{h}-{me}"), old), "our own");
        assert!(!is_stale(
            ".a.npy.tmp-elsewhere-1",
            Some(Duration::from_secs(5))
        ));
        assert!(is_stale(".a.npy.tmp-elsewhere-1", old));
        assert!(
            is_stale(&format!(".a.npy.tmp-{dead}"), old),
            "the old naming"
        );
        assert!(
            !is_stale(&format!("a.npy.tmp-{h}-{dead}"), old),
            "not hidden"
        );
        assert!(!is_stale(&format!(".a.npy.tmp-{h}-x"), old));
        assert!(!is_stale(".a.npy", old));
    }

    #[test]
    fn the_first_write_into_a_folder_removes_stale_temporary_files() {
        let dir = tmp("stale");
        let stale = temp_path(&dir.join("b.json"), dead_pid()).unwrap();
        let foreign = dir.join(".b.json.tmp-elsewhere-1");
        let mine = temp_path(&dir.join("c.json"), std::process::id()).unwrap();
        for f in [&stale, &foreign, &mine] {
            std::fs::write(f, b"x").unwrap();
        }
        write_atomic(&dir.join("b.json"), b"1").unwrap();
        assert!(!stale.exists(), "a dead process's file is removed");
        assert!(foreign.exists(), "a recent file of another machine is kept");
        assert!(mine.exists(), "this process's own file is kept");
    }
}

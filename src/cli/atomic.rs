//! Atomic file output: write to a temporary name in the target's directory, flush and sync, then
//! rename over the target. Readers see either the old file or the complete new one, never a
//! half-written file; on any error the temporary file is removed and the target is untouched.
//!
//! The temporary name is `.<file name>.<pid>.<n>.tmp` (hidden, unique within the process). Only
//! a process killed in the middle of a write can leave one behind, never a partial target.

use std::fs::{self, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary path used for writing `path`.
fn temp_path(path: &Path) -> io::Result<PathBuf> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("not a file path: {}", path.display()),
        )
    })?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp = std::ffi::OsString::from(".");
    tmp.push(name);
    tmp.push(format!(".{}.{n}.tmp", std::process::id()));
    Ok(path.with_file_name(tmp))
}

/// Writes `path` atomically with the bytes `write` produces.
pub fn write_atomic<F>(path: &Path, write: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let tmp = temp_path(path)?;
    let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
    let result = (|| {
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::testutil::TempDir;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_and_replaces_leaving_no_temp_file() {
        let dir = TempDir::new("atomic-ok");
        let target = dir.path().join("out.json");
        write_atomic_bytes(&target, b"first").unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"first");
        write_atomic(&target, |w| {
            w.write_all(b"sec")?;
            w.write_all(b"ond")
        })
        .unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"second");
        assert_eq!(names(dir.path()), vec!["out.json"]);
    }

    #[test]
    fn failure_keeps_the_old_file_and_removes_the_temp_file() {
        let dir = TempDir::new("atomic-fail");
        let target = dir.path().join("summary.json");
        write_atomic_bytes(&target, b"old").unwrap();
        let err = write_atomic(&target, |w| {
            w.write_all(&[b'x'; 100_000])?;
            Err(io::Error::other("disk on fire"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "disk on fire");
        assert_eq!(fs::read(&target).unwrap(), b"old");
        assert_eq!(names(dir.path()), vec!["summary.json"]);
        // A new target that fails is never created.
        let fresh = dir.path().join("fresh.png");
        assert!(write_atomic(&fresh, |_| Err(io::Error::other("no"))).is_err());
        assert!(!fresh.exists());
        assert_eq!(names(dir.path()), vec!["summary.json"]);
    }

    #[test]
    fn missing_directory_is_an_error() {
        let dir = TempDir::new("atomic-missing");
        let target = dir.path().join("nope").join("x.json");
        assert!(write_atomic_bytes(&target, b"x").is_err());
        assert!(write_atomic_bytes(Path::new("/"), b"x").is_err());
    }
}

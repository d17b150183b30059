//! Output files written whole or not at all, and one process per output directory.
//!
//! Every output goes to a temporary file in its own directory and is renamed into place when
//! complete ([`write`], [`write_with`], [`render`]), so a killed process leaves either the old
//! file or the new one, never a half-written one. The temporary files carry one prefix
//! ([`TEMP_PREFIX`]); [`remove_stale`] deletes the leftovers of killed processes, which is
//! safe while the directory's [`DirLock`] is held. The lock is advisory (`flock` on Linux) and
//! is released when the process ends, however it ends.

use std::ffi::OsStr;
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// File-name prefix of every temporary output file.
pub const TEMP_PREFIX: &str = ".quadform-partial-";
/// The lock file of an output directory.
pub const LOCK_FILE: &str = ".quadform.lock";

/// The directory a file is written in (`.` for a bare file name).
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// A temporary file beside `path`, with `path`'s extension (some writers choose the format
/// from it).
fn temp_beside(path: &Path) -> io::Result<tempfile::NamedTempFile> {
    let suffix = match path.extension().and_then(OsStr::to_str) {
        Some(ext) => format!(".{ext}"),
        None => String::new(),
    };
    let mut b = tempfile::Builder::new();
    b.prefix(TEMP_PREFIX).suffix(&suffix);
    // An output is a normal file: readable as the umask allows, not 0600 like a secret.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(parent(path))
}

/// Moves a complete temporary file into place.
fn finish(tmp: tempfile::NamedTempFile, path: &Path) -> io::Result<()> {
    tmp.as_file().sync_all()?;
    tmp.persist(path).map(drop).map_err(|e| e.error)
}

/// Writes `bytes` to `path` whole or not at all.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> io::Result<()> {
    write_with(path, |w| w.write_all(bytes.as_ref()))
}

/// Streams a file's content through `fill` into a temporary file, then renames it to `path`.
/// On an error the temporary file is removed and `path` is untouched.
pub fn write_with<E: From<io::Error>>(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), E>,
) -> Result<(), E> {
    let mut tmp = temp_beside(path)?;
    {
        let mut w = io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w)?;
        w.flush()?;
    }
    finish(tmp, path)?;
    Ok(())
}

/// For writers that need a path (an image encoder): `draw` writes a temporary file of the same
/// extension beside `path`, which is renamed to `path` when `draw` succeeds.
pub fn render<E: From<io::Error>>(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temp_beside(path)?;
    draw(tmp.path())?;
    finish(tmp, path)?;
    Ok(())
}

/// Removes the temporary files killed processes left in `dir` (not recursively). Call it only
/// while holding the directory's [`DirLock`]. Returns how many were removed.
pub fn remove_stale(dir: &Path) -> io::Result<usize> {
    let mut removed = 0;
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let entry = entry?;
        let stale = entry
            .file_name()
            .to_str()
            .is_some_and(|n| n.starts_with(TEMP_PREFIX));
        if stale && entry.file_type()?.is_file() {
            std::fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Exclusive use of an output directory by one process, held until dropped.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    dir: PathBuf,
}

/// Why a directory could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds it.
    Busy(PathBuf),
    /// The directory or its lock file could not be created.
    Io(PathBuf, io::Error),
}

impl std::fmt::Display for LockError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LockError::Busy(d) => write!(
                f,
                "{} is in use by another quadform process (lock {}); wait for it to finish or \
                 choose another output directory",
                d.display(),
                d.join(LOCK_FILE).display()
            ),
            LockError::Io(d, e) => write!(f, "cannot lock {}: {e}", d.display()),
        }
    }
}

impl std::error::Error for LockError {}

impl DirLock {
    /// Creates `dir` if needed and takes its lock without waiting; then removes the temporary
    /// files earlier, killed runs left there.
    pub fn acquire(dir: &Path) -> Result<DirLock, LockError> {
        let io_err = |e| LockError::Io(dir.to_path_buf(), e);
        std::fs::create_dir_all(dir).map_err(io_err)?;
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(dir.join(LOCK_FILE))
            .map_err(io_err)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(LockError::Busy(dir.to_path_buf()))
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(e)),
        }
        remove_stale(dir).map_err(io_err)?;
        Ok(DirLock {
            _file: file,
            dir: dir.to_path_buf(),
        })
    }

    /// The locked directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("quadform-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let d = scratch("fail");
        let p = d.join("report.json");
        write(&p, "old").unwrap();
        let r: Result<(), io::Error> = write_with(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("killed"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(names(&d), ["report.json"]);
        write(&p, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // The same mode as a file std creates directly (0666 less the umask).
            let plain = d.join("plain");
            std::fs::write(&plain, "x").unwrap();
            let mode = |f: &Path| std::fs::metadata(f).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(&p), mode(&plain));
            std::fs::remove_file(plain).unwrap();
        }
    }

    #[test]
    fn render_gives_the_writer_a_path_with_the_extension() {
        let d = scratch("render");
        let p = d.join("plot.png");
        render(&p, |tmp: &Path| {
            assert_eq!(tmp.extension().unwrap(), "png");
            assert_eq!(tmp.parent().unwrap(), d.as_path());
            std::fs::write(tmp, b"png bytes")
        })
        .unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"png bytes");
        assert_eq!(names(&d), ["plot.png"]);
    }

    #[test]
    fn the_lock_excludes_a_second_holder_and_cleans_stale_temporaries() {
        let d = scratch("lock");
        // A leftover of a killed run.
        std::fs::write(d.join(format!("{TEMP_PREFIX}abc.json")), "partial").unwrap();
        std::fs::write(d.join("keep.txt"), "x").unwrap();
        let held = DirLock::acquire(&d).unwrap();
        assert_eq!(names(&d), [LOCK_FILE, "keep.txt"]);
        match DirLock::acquire(&d) {
            Err(LockError::Busy(p)) => assert_eq!(p, d),
            other => panic!("second lock: {other:?}"),
        }
        drop(held);
        DirLock::acquire(&d).unwrap();
    }
}

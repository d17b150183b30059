//! Unpacking an .fmu into a private temporary directory.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::FmiError;

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// An unpacked archive; the directory is removed on drop.
#[derive(Debug)]
pub struct Unpacked {
    dir: PathBuf,
}

impl Unpacked {
    /// Extracts `archive` (entries with unsafe paths are rejected).
    pub fn new(archive: &Path) -> Result<Self, FmiError> {
        let file = std::fs::File::open(archive).map_err(|source| FmiError::Io {
            path: archive.to_path_buf(),
            source,
        })?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| FmiError::Archive {
            path: archive.to_path_buf(),
            message: e.to_string(),
        })?;
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!(
            "quadform-fmu-{}-{nanos}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).map_err(|source| FmiError::Io {
            path: dir.clone(),
            source,
        })?;
        let me = Unpacked { dir };
        zip.extract(&me.dir).map_err(|e| FmiError::Archive {
            path: archive.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(me)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for Unpacked {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

//! The JSONL trace of a search, `trace-<hash>.jsonl`: one line per evaluation, in order, with
//! `eval` (0-based), `phase` (`swarm` | `polish`), `cost`, `u` and the objective's detail
//! fields. A checkpoint records the trace's length, and a resumed search reopens it there
//! ([`crate::checkpoint`]), so a resumed trace equals an uninterrupted one byte for byte.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde_json::{json, Map, Value};

use crate::checkpoint::open_at;
use crate::error::TuneError;
use crate::observe::{Observation, Observe};

/// Writes the trace.
pub struct TraceWriter {
    path: PathBuf,
    file: BufWriter<File>,
}

impl TraceWriter {
    /// Opens the trace at `path`, truncated to `len` bytes (what the checkpoint recorded; 0 for
    /// a fresh search).
    pub fn open(path: &Path, len: u64) -> Result<TraceWriter, TuneError> {
        Ok(TraceWriter {
            path: path.to_path_buf(),
            file: BufWriter::new(open_at(path, len)?),
        })
    }

    /// The trace's length on disk, bytes (after [`Observe::persist`], everything observed).
    pub fn bytes(&self) -> Result<u64, TuneError> {
        let m = self.file.get_ref().metadata();
        m.map(|m| m.len()).map_err(|e| self.fail(e))
    }

    fn fail(&self, e: std::io::Error) -> TuneError {
        TuneError::io(&self.path, e)
    }
}

impl Observe for TraceWriter {
    fn observe(&mut self, batch: &[Observation<'_>], _best: f64) -> Result<(), TuneError> {
        for o in batch {
            let mut line = Map::new();
            line.insert("eval".into(), o.index.into());
            line.insert("phase".into(), o.stage.name().into());
            line.insert("cost".into(), json!(o.cost));
            line.insert("u".into(), json!(o.u));
            line.extend(o.detail.iter().map(|(k, v)| (k.clone(), v.clone())));
            writeln!(self.file, "{}", Value::Object(line)).map_err(|e| self.fail(e))?;
        }
        self.file.flush().map_err(|e| self.fail(e))
    }

    fn persist(&mut self) -> Result<(), TuneError> {
        self.file.flush().map_err(|e| self.fail(e))?;
        self.file.get_ref().sync_data().map_err(|e| self.fail(e))
    }
}

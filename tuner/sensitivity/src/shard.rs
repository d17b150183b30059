//! Sharded evaluation (design §12): shard k of N (1-based) takes the design rows i with
//! i mod N = k − 1, so any job array or Dask cluster can run the shards independently.
//!
//! A shard file is JSON Lines. The first line is a header naming the plan and shard,
//! `{"job_hash": "<hex>", "shard": k, "shards": N, "rows": <plan rows>}`; every other line is one
//! evaluated row, `{"row": i, "outputs": [y_1, …]}` (floats in shortest round-trip form; a
//! non-finite output is written as `null`, and the analysis refuses it, naming the row). Lines
//! are appended and flushed one per row as results arrive, in any order. Running a shard again
//! on its file resumes it: rows already present are skipped, and a truncated last line (an
//! interrupted write) is dropped and its row evaluated again. Merging checks that every row is
//! present exactly once and gives the unsharded outputs bit for bit.
//!
//! One process evaluates a shard file at a time: [`eval_shard`] holds the file's own advisory
//! lock (`flock`) while it reads and appends, and a second process on the same file is refused
//! ([`SensitivityError::Busy`]) rather than evaluating the same rows twice. The lock is on the
//! file, not its directory, so the shards of a job array can share one directory.

use std::collections::HashSet;
use std::fmt;
use std::fs::OpenOptions;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

use quadform_model::ConfigError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::{analyze, analyze_with};
use crate::error::{Result, SensitivityError};
use crate::methods::{Analysis, Method};
use crate::plan::Plan;
use crate::progress::Progress;

/// Shard `index` of `count` (1-based): the rows i with i mod count = index − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// 1-based shard number k.
    pub index: usize,
    /// Number of shards N.
    pub count: usize,
}

impl Shard {
    /// Shard k of N; errors unless 1 ≤ k ≤ N.
    pub fn new(index: usize, count: usize) -> Result<Shard, ConfigError> {
        if count == 0 || index == 0 || index > count {
            return Err(ConfigError::new(
                "shard",
                format!("{index}/{count}"),
                "must be k/N with 1 <= k <= N",
            ));
        }
        Ok(Shard { index, count })
    }

    /// The whole plan as one shard (1/1).
    pub fn whole() -> Shard {
        Shard { index: 1, count: 1 }
    }

    /// Whether design row `row` belongs to this shard.
    pub fn contains(&self, row: usize) -> bool {
        row % self.count == self.index - 1
    }

    /// The rows of this shard in a plan of `total` rows, ascending.
    pub fn rows(&self, total: usize) -> impl Iterator<Item = usize> {
        (self.index - 1..total).step_by(self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ConfigError;

    /// Parses `k/N`.
    fn from_str(s: &str) -> Result<Shard, ConfigError> {
        let bad = || ConfigError::new("shard", s, "must be k/N with 1 <= k <= N");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k = k.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(k, n)
    }
}

/// First line of a shard file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    job_hash: String,
    shard: usize,
    shards: usize,
    rows: usize,
}

#[derive(Serialize)]
struct RowOut<'a> {
    row: usize,
    outputs: &'a [f64],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RowIn {
    row: usize,
    outputs: Vec<Option<f64>>,
}

/// The content of a shard file.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardFile {
    /// The plan's job hash, from the header.
    pub job_hash: String,
    /// Which shard the file holds.
    pub shard: Shard,
    /// Number of rows of the whole plan.
    pub plan_rows: usize,
    /// The evaluated rows in file order: (row index, outputs; `null` read as NaN).
    pub rows: Vec<(usize, Vec<f64>)>,
    /// Bytes of the file that hold complete lines (a truncated tail starts here).
    valid_len: u64,
    /// The last complete line lacks its newline.
    needs_newline: bool,
}

/// Parses shard file bytes; `None` when not even the header line is complete.
fn parse(path: &Path, bytes: &[u8]) -> Result<Option<ShardFile>> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| SensitivityError::format(path, format!("not UTF-8: {e}")))?;
    let mut lines: Vec<(usize, &str)> = Vec::new(); // (end offset, line)
    let mut start = 0;
    for (k, piece) in text.split_inclusive('\n').enumerate() {
        let end = start + piece.len();
        let complete = piece.ends_with('\n');
        let line = piece.trim_end_matches(['\n', '\r']);
        if !complete {
            // A tail without newline: keep it only if it is a whole record (an interrupted
            // write can never end in the closing brace).
            let whole = if k == 0 {
                serde_json::from_str::<Header>(line).is_ok()
            } else {
                serde_json::from_str::<RowIn>(line).is_ok()
            };
            if whole {
                lines.push((end, line));
            }
            break;
        }
        lines.push((end, line));
        start = end;
    }
    let Some(&(header_end, header_line)) = lines.first() else {
        return Ok(None);
    };
    let header: Header = serde_json::from_str(header_line).map_err(|e| {
        SensitivityError::format(path, format!("line 1 is not a shard header: {e}"))
    })?;
    let shard = Shard::new(header.shard, header.shards)
        .map_err(|e| SensitivityError::format(path, format!("header: {e}")))?;
    let mut rows = Vec::with_capacity(lines.len().saturating_sub(1));
    for (n, &(_, line)) in lines.iter().enumerate().skip(1) {
        let rec: RowIn = serde_json::from_str(line)
            .map_err(|e| SensitivityError::format(path, format!("line {}: {e}", n + 1)))?;
        rows.push((
            rec.row,
            rec.outputs
                .into_iter()
                .map(|v| v.unwrap_or(f64::NAN))
                .collect(),
        ));
    }
    let valid_len = lines.last().map_or(header_end, |l| l.0) as u64;
    Ok(Some(ShardFile {
        job_hash: header.job_hash,
        shard,
        plan_rows: header.rows,
        rows,
        valid_len,
        needs_newline: !text[..valid_len as usize].ends_with('\n'),
    }))
}

/// Reads a shard file (a truncated last line is ignored).
pub fn read_shard(path: &Path) -> Result<ShardFile> {
    let bytes = std::fs::read(path).map_err(|e| SensitivityError::io(path, e))?;
    parse(path, &bytes)?
        .ok_or_else(|| SensitivityError::format(path, "no complete header line: not a shard file"))
}

/// Checks a shard file against the plan (job hash, row count, row membership and width, no
/// repeats); with `expect`, also that it holds that shard.
fn check_against(path: &Path, file: &ShardFile, plan: &Plan, expect: Option<Shard>) -> Result<()> {
    if file.job_hash != plan.job_hash {
        return Err(SensitivityError::format(
            path,
            format!(
                "shard of job {}, but the plan is job {}",
                file.job_hash, plan.job_hash
            ),
        ));
    }
    if file.plan_rows != plan.rows.len() {
        return Err(SensitivityError::format(
            path,
            format!(
                "header says {} plan rows, the plan has {}",
                file.plan_rows,
                plan.rows.len()
            ),
        ));
    }
    if let Some(s) = expect {
        if file.shard != s {
            return Err(SensitivityError::format(
                path,
                format!("holds shard {}, not shard {s}", file.shard),
            ));
        }
    }
    let mut seen = HashSet::with_capacity(file.rows.len());
    for (row, y) in &file.rows {
        if *row >= plan.rows.len() || !file.shard.contains(*row) {
            return Err(SensitivityError::format(
                path,
                format!("row {row} does not belong to shard {}", file.shard),
            ));
        }
        if y.len() != plan.outputs.len() {
            return Err(SensitivityError::format(
                path,
                format!(
                    "row {row} has {} outputs, the plan names {}",
                    y.len(),
                    plan.outputs.len()
                ),
            ));
        }
        if expect.is_some() && !seen.insert(*row) {
            return Err(SensitivityError::format(
                path,
                format!("row {row} appears twice"),
            ));
        }
    }
    Ok(())
}

/// What a shard run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardRun {
    /// The shard.
    pub shard: Shard,
    /// Rows of the plan in this shard.
    pub rows: usize,
    /// Rows already in the file (skipped).
    pub skipped: usize,
    /// Rows evaluated and written now.
    pub evaluated: usize,
}

/// Evaluates shard `shard` of the plan into the JSONL file `out`, in parallel (rayon), writing
/// and flushing each row as it completes and telling `progress`. If `out` already holds part
/// of this shard, only the missing rows are evaluated (resume); a file of another plan or shard
/// is refused.
pub fn eval_shard<F>(
    plan: &Plan,
    shard: Shard,
    out: &Path,
    f: F,
    progress: &dyn Progress,
) -> Result<ShardRun>
where
    F: Fn(&[f64]) -> Vec<f64> + Sync,
{
    plan.check()?;
    Shard::new(shard.index, shard.count)?;
    let total = plan.rows.len();
    let io = |e| SensitivityError::io(out, e);
    // The file is opened (created if missing, never truncated here) and locked before it is
    // read: a second process on the same shard file is refused instead of evaluating the same
    // rows again, while shards in one directory do not exclude each other.
    let mut file = OpenOptions::new()
        .read(true)
        .append(true)
        .create(true)
        .open(out)
        .map_err(io)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(SensitivityError::Busy(format!(
                "{}: shard {shard} is being evaluated by another process (it holds the file's \
                 lock); wait for it to finish, or resume the shard when it has stopped",
                out.display()
            )))
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
    }
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes).map_err(io)?;
    let mut done = HashSet::new();
    match parse(out, &bytes)? {
        Some(existing) => {
            check_against(out, &existing, plan, Some(shard))?;
            done.extend(existing.rows.iter().map(|r| r.0));
            file.set_len(existing.valid_len).map_err(io)?;
            if existing.needs_newline {
                file.write_all(b"\n").map_err(io)?;
            }
        }
        None => {
            // Empty, new, or not even a complete header: start the file afresh.
            file.set_len(0).map_err(io)?;
            let header = Header {
                job_hash: plan.job_hash.clone(),
                shard: shard.index,
                shards: shard.count,
                rows: total,
            };
            let line = serde_json::to_string(&header)
                .map_err(|e| SensitivityError::format(out, e.to_string()))?;
            file.write_all(line.as_bytes())
                .and_then(|()| file.write_all(b"\n"))
                .map_err(io)?;
        }
    }
    let todo: Vec<usize> = shard.rows(total).filter(|r| !done.contains(r)).collect();
    let expected = plan.outputs.len();
    progress.start(shard.rows(total).count(), done.len());
    let (tx, rx) = std::sync::mpsc::channel::<(usize, Vec<f64>)>();
    let written = std::thread::scope(|scope| {
        let writer = scope.spawn(move || -> Result<usize> {
            let mut w = BufWriter::new(file);
            let mut n = 0;
            for (row, outputs) in rx {
                serde_json::to_writer(
                    &mut w,
                    &RowOut {
                        row,
                        outputs: &outputs,
                    },
                )
                .map_err(|e| SensitivityError::io(out, e.into()))?;
                w.write_all(b"\n")
                    .and_then(|()| w.flush())
                    .map_err(|e| SensitivityError::io(out, e))?;
                n += 1;
            }
            Ok(n)
        });
        let evaluated = todo.par_iter().try_for_each_with(tx, |tx, &row| {
            let y = f(&plan.rows[row]);
            progress.row_done();
            if y.len() != expected {
                return Err(SensitivityError::OutputCount {
                    row,
                    got: y.len(),
                    expected,
                });
            }
            tx.send((row, y))
                .map_err(|_| SensitivityError::format(out, "the writer stopped"))
        });
        let written = writer
            .join()
            .map_err(|_| SensitivityError::format(out, "the writer thread panicked"))??;
        evaluated.map(|()| written)
    });
    progress.finish();
    let written = written?;
    Ok(ShardRun {
        shard,
        rows: shard.rows(total).count(),
        skipped: done.len(),
        evaluated: written,
    })
}

/// Merges shard files into the outputs of every plan row, in row order. Every row must be
/// present exactly once across the files (errors list the missing or repeated rows); files must
/// belong to the plan. The result is bit-identical to the unsharded evaluation.
pub fn merge_shards<P: AsRef<Path>>(plan: &Plan, paths: &[P]) -> Result<Vec<Vec<f64>>> {
    plan.check()?;
    let mut slots: Vec<Option<Vec<f64>>> = vec![None; plan.rows.len()];
    let mut duplicates = Vec::new();
    for path in paths {
        let path = path.as_ref();
        let file = read_shard(path)?;
        check_against(path, &file, plan, None)?;
        for (row, y) in file.rows {
            if slots[row].is_some() {
                duplicates.push(row);
            } else {
                slots[row] = Some(y);
            }
        }
    }
    if !duplicates.is_empty() {
        duplicates.sort_unstable();
        duplicates.dedup();
        return Err(SensitivityError::DuplicateRows { rows: duplicates });
    }
    let missing: Vec<usize> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| i)
        .collect();
    if !missing.is_empty() {
        return Err(SensitivityError::MissingRows { rows: missing });
    }
    Ok(slots.into_iter().flatten().collect())
}

/// Merges the shard files and analyses them ([`merge_shards`] then [`analyze`]).
pub fn analyze_files<P: AsRef<Path>>(plan: &Plan, paths: &[P]) -> Result<Analysis> {
    analyze(plan, &merge_shards(plan, paths)?)
}

/// [`analyze_files`] with another method than the plan's ([`analyze_with`]: a given-data
/// method on the plan's random sample).
pub fn analyze_files_with<P: AsRef<Path>>(
    plan: &Plan,
    paths: &[P],
    method: Option<Method>,
) -> Result<Analysis> {
    analyze_with(plan, &merge_shards(plan, paths)?, method)
}

/// The conventional file name of shard k in `dir`: `shard-k.jsonl`.
pub fn shard_path(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(format!("shard-{}.jsonl", shard.index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs_parse_and_partition_the_rows() {
        let s: Shard = "2/5".parse().expect("2/5");
        assert_eq!((s.index, s.count), (2, 5));
        assert_eq!(s.to_string(), "2/5");
        for bad in ["0/3", "4/3", "1/0", "a/b", "3", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad:?} should be refused");
        }
        // Every row of a 23-row plan is in exactly one of 4 shards, and rows() agrees with
        // contains().
        let shards: Vec<Shard> = (1..=4).map(|k| Shard::new(k, 4).expect("shard")).collect();
        for row in 0..23 {
            assert_eq!(shards.iter().filter(|s| s.contains(row)).count(), 1);
        }
        for s in &shards {
            let rows: Vec<usize> = s.rows(23).collect();
            assert_eq!(rows, (0..23).filter(|&r| s.contains(r)).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_whole_last_record_without_newline_is_kept_a_cut_one_dropped() {
        let path = Path::new("mem.jsonl");
        let head = "{\"job_hash\":\"h\",\"shard\":1,\"shards\":1,\"rows\":3}\n{\"row\":0,\"outputs\":[1.5]}\n";
        let whole = format!("{head}{{\"row\":1,\"outputs\":[null]}}");
        let f = parse(path, whole.as_bytes())
            .expect("parse")
            .expect("header");
        assert_eq!(f.rows.len(), 2);
        assert!(f.rows[1].1[0].is_nan(), "null reads as NaN");
        assert!(f.needs_newline);
        assert_eq!(f.valid_len as usize, whole.len());
        let cut = format!("{head}{{\"row\":1,\"outpu");
        let f = parse(path, cut.as_bytes()).expect("parse").expect("header");
        assert_eq!(
            (f.rows.len(), f.valid_len as usize, f.needs_newline),
            (1, head.len(), false)
        );
        // A damaged line in the middle is an error naming the line; a cut header is no file.
        let bad = format!("{head}{{\"row\":1,\n{{\"row\":2,\"outputs\":[0.0]}}\n");
        let err = parse(path, bad.as_bytes()).expect_err("damaged middle line");
        assert!(err.to_string().contains("line 3"), "{err}");
        assert!(parse(path, b"{\"job_hash\":\"h\",\"sh")
            .expect("parse")
            .is_none());
    }
}

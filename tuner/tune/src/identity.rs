//! A job's identity (design §11): the hash that names its checkpoint and trace and heads its
//! reports, and the versions of the crates that decide a result.

use quadform_model::Scenario;
use sha2::{Digest, Sha256};

use crate::checkpoint::CHECKPOINT_VERSION;
use crate::job::{Backend, Job};

/// Versions of the crates that decide a result, read from the workspace's Cargo.lock at build
/// time (name, version).
pub fn crate_versions() -> Vec<(String, String)> {
    const LOCK: &str = include_str!("../../../Cargo.lock");
    const WANTED: [&str; 7] = [
        "quadform-model",
        "quadform-tuner",
        "argmin",
        "argmin-math",
        "rayon",
        "rand_chacha",
        "clarabel",
    ];
    let mut out = Vec::new();
    let mut name: Option<&str> = None;
    for line in LOCK.lines() {
        if let Some(n) = line
            .strip_prefix("name = \"")
            .and_then(|s| s.strip_suffix('"'))
        {
            name = Some(n);
        } else if let Some(v) = line
            .strip_prefix("version = \"")
            .and_then(|s| s.strip_suffix('"'))
        {
            if let Some(n) = name.take() {
                if WANTED.contains(&n) && !out.iter().any(|(m, _): &(String, String)| m == n) {
                    out.push((n.to_string(), v.to_string()));
                }
            }
        }
    }
    out.sort();
    out
}

/// The job's identity: SHA-256 (first 16 hex digits) of the job with its base patch replaced
/// by the full base scenario, the crate versions, the checkpoint format and, for the `fmu:`
/// backend, the SHA-256 of the FMU file (a rebuilt FMU is another job). The time limit, thread
/// count and output paths are not part of it: they do not change the result.
pub fn job_hash(job: &Job, base: &Scenario) -> String {
    let mut v = match serde_json::to_value(job) {
        Ok(v) => v,
        Err(e) => unreachable!("a job always serialises: {e}"),
    };
    if let Some(o) = v.as_object_mut() {
        o.insert("base".into(), serde_json::Value::String(base.to_toml()));
        o.insert("versions".into(), serde_json::json!(crate_versions()));
        o.insert(
            "checkpoint_format".into(),
            serde_json::json!(CHECKPOINT_VERSION),
        );
        if let Backend::Fmu(p) = &job.backend {
            // Unreadable: the backend fails to open right after, with the reason.
            let content = std::fs::read(p)
                .map(|b| format!("{:x}", Sha256::digest(&b)))
                .unwrap_or_default();
            o.insert("fmu_sha256".into(), serde_json::Value::String(content));
        }
    }
    let digest = Sha256::digest(v.to_string().as_bytes());
    digest.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

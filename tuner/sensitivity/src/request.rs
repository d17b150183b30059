//! A job as a front end asks for it: a file, a built-in function or the built-in model job,
//! then the method, design size and seed it overrides.

use std::path::PathBuf;

use crate::error::Result;
use crate::functions::TestFunction;
use crate::job::Job;
use crate::methods::Method;
use crate::model::builtin::default_job;

/// Where a job comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum JobSource {
    /// A job file.
    File(PathBuf),
    /// A built-in test function with its own factors.
    Function(TestFunction),
    /// The built-in model job ([`crate::model::default_job`]).
    Builtin,
}

/// A job as a front end asks for it: a source, then settings that override the source's.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRequest {
    pub source: JobSource,
    /// The method (default: the file's, else [`Method::DEFAULT`]; the built-in job has
    /// settings for each method).
    pub method: Option<Method>,
    /// The design size of the method ([`Job::set_design_size`]).
    pub design_size: Option<usize>,
    /// Seed of the design and the bootstrap.
    pub seed: Option<u64>,
}

impl JobRequest {
    /// The job: read or built from the source, then overridden, then checked (errors name the
    /// field).
    pub fn job(&self) -> Result<Job> {
        let method = self.method.unwrap_or(Method::DEFAULT);
        let mut job = match &self.source {
            JobSource::File(path) => Job::load(path)?,
            JobSource::Function(f) => Job::function(method, *f),
            JobSource::Builtin => default_job(method)?,
        };
        if let Some(m) = self.method {
            job.method = m;
        }
        if let Some(n) = self.design_size {
            job.set_design_size(n);
        }
        if let Some(s) = self.seed {
            job.seed = Some(s);
        }
        job.resolve()?;
        Ok(job)
    }
}

//! The command line: clap's definitions (this file), one file per command turning flags into
//! the libraries' typed arguments, and [`exit`] for errors, exit codes and standard output.
//! Nothing outside this module knows a flag.

pub mod calibrate;
pub mod config;
pub mod exit;
pub mod fis;
pub mod paper;
pub mod sensitivity;
pub mod simulate;
pub mod tune;
pub mod tune_fmu;

use std::path::PathBuf;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::fuzzy::FisFormat;
use quadform_model::reference::ReferenceKind;
use quadform_model::{Channel, Named, Preset};
use quadform_sensitivity::{Method, TestFunction};

use quadform_tuner::study::Levels;

/// A value parser for a named choice of the libraries (its names and help from the owner's
/// table), leaving out `skip`.
fn choice_except<T>(skip: &'static [T]) -> impl TypedValueParser<Value = T>
where
    T: Named + Clone + Send + Sync + 'static,
{
    let values = T::CHOICES
        .iter()
        .filter(|c| !skip.contains(&c.value))
        .map(|c| {
            // `sobol_g` may also be written `sobol-g`.
            let v = PossibleValue::new(c.name).help(c.help);
            if c.name.contains('_') {
                v.alias(c.name.replace('_', "-"))
            } else {
                v
            }
        });
    PossibleValuesParser::new(values).try_map(|s: String| {
        T::parse_name(&s).or_else(|e| T::from_name(&s.replace('-', "_")).ok_or(e))
    })
}

/// A value parser for every value of a named choice.
fn choice<T>() -> impl TypedValueParser<Value = T>
where
    T: Named + Clone + Send + Sync + 'static,
{
    choice_except::<T>(&[])
}

/// quadform: leader–follower quadcopter formations under a Mamdani fuzzy PID controller.
#[derive(Debug, Parser)]
#[command(name = "quadform", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The paper study: {nominal, noise, wind} × {pid, fuzzy}, tables, traces and plots.
    Paper(PaperArgs),
    /// One simulation run: CSV trace and metrics.
    Simulate(SimulateArgs),
    /// Show or check configurations.
    #[command(subcommand)]
    Config(ConfigCommand),
    /// Export, evaluate and plot a channel's fuzzy inference system.
    #[command(subcommand)]
    Fis(FisCommand),
    /// Tune the fuzzy controller (or, with --controller pid, the PID baseline) over the
    /// training scenarios and seeds; report before/after on held-out seeds.
    Tune(TuneArgs),
    /// Find the noise scales of the noise-paper and wind-paper presets (design §7).
    Calibrate(CalibrateArgs),
    /// Sensitivity analysis of the membership functions (design §12): run a job, or plan /
    /// eval / analyze it in shards.
    Sensitivity(SensitivityArgs),
}

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Bisection steps per case.
    #[arg(long, default_value_t = 12)]
    pub iterations: u32,
    /// Largest noise scale tried.
    #[arg(long, default_value_t = 512.0)]
    pub max_scale: f64,
}

#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Number of seeds per noisy case (seeds S..S+N−1).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub seeds: u64,
    /// First seed S.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fuzzy parameter preset.
    #[arg(long, value_parser = choice::<Preset>())]
    pub preset: Option<Preset>,
    /// Noise levels of the noisy cases.
    #[arg(long, value_parser = choice::<Levels>(), default_value = "realistic")]
    pub levels: Levels,
    /// Output directory for report.md, report.json, traces and plots.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Print report.json to standard output instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Simulated time per run, s.
    #[arg(long, default_value_t = 60.0)]
    pub duration: f64,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario TOML (partial tables are completed from the defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Disturbance case.
    #[arg(long, value_parser = choice::<DisturbanceKind>())]
    pub scenario: Option<DisturbanceKind>,
    /// Controller on every channel.
    #[arg(long, value_parser = choice::<ControllerKind>())]
    pub controller: Option<ControllerKind>,
    /// Leader reference.
    #[arg(long, value_parser = choice_except(&[ReferenceKind::External]))]
    pub reference: Option<ReferenceKind>,
    /// Seed of every random process.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Simulated time, s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Parameter preset.
    #[arg(long, value_parser = choice::<Preset>())]
    pub preset: Option<Preset>,
    /// Any configuration key, e.g. `--set fuzzy.z.kp_max=2.5` (repeatable, applied last).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// CSV trace file (`-` for standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Time between CSV rows, s (a multiple of sim.dt).
    #[arg(long, default_value_t = 0.01)]
    pub output_interval: f64,
    /// Print the metrics as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print the full default configuration as commented TOML.
    Show {
        /// Parameter preset.
        #[arg(long, value_parser = choice::<Preset>())]
        preset: Option<Preset>,
    },
    /// Validate a configuration file.
    Check {
        /// The TOML file.
        file: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
pub enum FisCommand {
    /// Write a channel's fuzzy system as .fis or .fll.
    Export {
        #[arg(long, value_parser = choice::<Channel>())]
        channel: Channel,
        #[arg(long, value_parser = choice::<FisFormat>(), default_value = "fis")]
        format: FisFormat,
        /// Scenario TOML whose fuzzy settings to export.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output file (standard output when absent).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Evaluate a fuzzy system on a grid of normalised inputs: CSV e,de → e,de,kp,kd,alpha.
    Eval {
        #[arg(
            long,
            value_parser = choice::<Channel>(),
            conflicts_with = "file",
            required_unless_present = "file"
        )]
        channel: Option<Channel>,
        /// A .fis or .fll file.
        #[arg(long)]
        file: Option<PathBuf>,
        /// CSV with columns e,de (normalised, on [−2, 2]).
        #[arg(long)]
        grid: PathBuf,
        /// Scenario TOML (with --channel).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output CSV (standard output when absent).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Plot a channel's control surface (kp, kd, alpha over e, de) as MATLAB's gensurf does.
    Surface {
        #[arg(long, value_parser = choice::<Channel>())]
        channel: Channel,
        #[arg(long)]
        out: PathBuf,
        /// Scenario TOML.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

/// `quadform sensitivity`: without a subcommand, plans, evaluates and analyses a job in one
/// process (the built-in job when no JOB.toml is given).
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SensitivityArgs {
    #[command(subcommand)]
    pub command: Option<SensitivityCommand>,
    #[command(flatten)]
    pub job: SensitivityJobArgs,
    /// Output directory for job.toml, plan.json, report.json, report.md and the plot.
    #[arg(long, default_value = "out/sensitivity")]
    pub out: PathBuf,
    /// Print report.json to standard output instead of the tables.
    #[arg(long)]
    pub json: bool,
}

/// Which job, and settings that override it.
#[derive(Debug, Args)]
pub struct SensitivityJobArgs {
    /// Job TOML (see the README); default: the built-in job (the input MFs of the paper
    /// preset per channel group, 9 factors).
    #[arg(value_name = "JOB.toml")]
    pub job_file: Option<PathBuf>,
    /// Method (overrides the job's; the built-in job has settings for each).
    #[arg(long, value_parser = choice::<Method>())]
    pub method: Option<Method>,
    /// Analyse a built-in test function instead of the model.
    #[arg(long, value_parser = choice::<TestFunction>(), conflicts_with = "job_file")]
    pub function: Option<TestFunction>,
    /// Design size: sobol the Saltelli base size N (evaluations N (D + 2)), morris the number
    /// of trajectories r, oat the levels per factor.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the design and the bootstrap (the model's noise seeds are the job's
    /// target.model.seeds).
    #[arg(long)]
    pub seed: Option<u64>,
}

#[derive(Debug, Subcommand)]
pub enum SensitivityCommand {
    /// Write the design of a job (rows, seeds, job hash) as JSON.
    Plan {
        #[command(flatten)]
        job: SensitivityJobArgs,
        /// The plan file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Evaluate shard k of N of a plan into a JSONL file (resumes: rows already in the file
    /// are skipped).
    Eval {
        /// The plan file.
        #[arg(long)]
        plan: PathBuf,
        /// k/N: the rows i with i mod N = k - 1 (1-based k).
        #[arg(long, default_value = "1/1")]
        shard: String,
        /// The shard file (JSON Lines) to write or resume.
        #[arg(long)]
        out: PathBuf,
    },
    /// Merge shard files and compute the indices.
    Analyze {
        /// The plan file.
        #[arg(long)]
        plan: PathBuf,
        /// Write report.json, report.md and the plot into this directory.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print report.json to standard output instead of the tables.
        #[arg(long)]
        json: bool,
        /// Analyse with this method instead of the plan's: a given-data method (delta) on the
        /// plan's random sample (every row of a delta design, a Sobol design's A and B rows).
        #[arg(long, value_parser = choice::<Method>())]
        method: Option<Method>,
        /// The shard files.
        #[arg(required = true, value_name = "SHARD.jsonl")]
        shards: Vec<PathBuf>,
    },
}

#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Tuning job TOML, merged over the built-in defaults (see --print-job).
    #[arg(long)]
    pub job: Option<PathBuf>,
    /// Evaluation budget (overrides the job's max_evals).
    #[arg(long)]
    pub max_evals: Option<u64>,
    /// Stop after the iteration that ends past this wall time, s; --resume continues.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Controller to tune (overrides the job's; pid uses the PID free set unless the job names one).
    #[arg(long, value_parser = choice::<ControllerKind>())]
    pub controller: Option<ControllerKind>,
    /// Seed of the search (overrides the job's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Continue this job from its checkpoint in --out (with --write-fmu, a finished job is
    /// packaged from its recorded result without searching again).
    #[arg(long, conflicts_with = "fresh")]
    pub resume: bool,
    /// Delete this job's checkpoint and trace in --out and start over.
    #[arg(long)]
    pub fresh: bool,
    /// Output directory: checkpoint, trace, report.json, report.md, convergence.png, tuned.toml.
    #[arg(long, default_value = "out/tune")]
    pub out: PathBuf,
    /// Print report.json to standard output (and no progress bar).
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also write a QuadFormation.fmu whose start values are the result (its binary: the fmu
    /// backend's, else $QUADFORM_FMU_LIBRARY, else the libquadform_fmu.so built with quadform).
    #[arg(long, value_name = "OUT.fmu")]
    pub write_fmu: Option<PathBuf>,
    /// Print the job as TOML and exit (the commented built-in job when nothing overrides it).
    #[arg(long)]
    pub print_job: bool,
    /// With `objectives` in the job: the point of the Pareto front packaged as tuned.toml and
    /// --write-fmu: `knee` (closest to the ideal point, objectives scaled over the front) or
    /// `weights:w1,w2[,w3]` (least weighted sum of the scaled objectives).
    #[arg(long, default_value = "knee", value_parser = parse_pick, value_name = "knee|weights:W1,W2")]
    pub pick: quadform_tune::front::Pick,
    /// Have an external runner evaluate the search's batches (each swarm generation, each
    /// Nelder–Mead start simplex and step; with `objectives`, each NSGA-II generation):
    /// COMMAND is run once by `sh -c` and answers one JSON line per batch, for example
    /// `python3 tools/dask/tune_batches.py --scheduler ADDR` (a Dask cluster). The search and
    /// its checkpoint stay here; the result is identical.
    #[arg(long, value_name = "COMMAND")]
    pub evaluator: Option<String>,
    /// What an evaluator's tasks run: evaluate chunk --chunk of this batch file (written by a
    /// run with --evaluator) and write its costs to --result; nothing else is done.
    #[arg(
        long,
        value_name = "BATCH.json",
        requires = "result",
        conflicts_with = "evaluator"
    )]
    pub evaluate_batch: Option<PathBuf>,
    /// With --evaluate-batch: the chunk k/K of the batch (default 1/1, all of it).
    #[arg(long, value_name = "k/K", requires = "evaluate_batch")]
    pub chunk: Option<String>,
    /// With --evaluate-batch: the result file (JSON Lines, one cost per point) to write.
    #[arg(long, value_name = "OUT.jsonl", requires = "evaluate_batch")]
    pub result: Option<PathBuf>,
}

fn parse_pick(s: &str) -> Result<quadform_tune::front::Pick, String> {
    quadform_tune::front::Pick::parse(s)
}

/// Runs the parsed command.
pub fn run(cli: &Cli) -> exit::CliResult<()> {
    match &cli.command {
        Command::Simulate(a) => simulate::run(a),
        Command::Config(c) => config::run(c),
        Command::Fis(f) => fis::run(f),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Paper(a) => paper::run(a),
        Command::Sensitivity(a) => sensitivity::run(a),
        Command::Tune(a) => tune::run(a),
    }
}

//! `quadform sensitivity` end to end, through the built binary: the issue's JSON shapes,
//! Ishigami indices against their analytic values, sharded plan/eval/analyze equal to the
//! one-process run, resume, exit codes of bad input, and a model row against
//! `quadform simulate`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_quadform");

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadform-clisens-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run quadform")
}

/// Runs and expects success; returns stdout.
fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "quadform {args:?} failed ({:?}): {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

/// Runs and expects exit code `code`; returns stderr.
fn fails(args: &[&str], code: i32) -> String {
    let out = run(args);
    assert_eq!(
        out.status.code(),
        Some(code),
        "quadform {args:?}: stdout {} stderr {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stderr).expect("utf-8")
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

fn floats(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} is not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

#[test]
fn ishigami_sobol_json_matches_the_analytic_indices() {
    let dir = scratch("ishigami");
    let out = dir.join("out");
    let stdout = ok(&[
        "sensitivity",
        "--function",
        "ishigami",
        "--method",
        "sobol",
        "--samples",
        "16384",
        "--seed",
        "1",
        "--json",
        "--out",
        p(&out),
    ]);
    let v = json(&stdout);
    for key in [
        "method",
        "factors",
        "S1",
        "S1_conf",
        "ST",
        "ST_conf",
        "evaluations",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["method"], "sobol");
    assert_eq!(v["factors"], serde_json::json!(["x1", "x2", "x3"]));
    assert_eq!(v["evaluations"], 16384 * 5);
    // Analytic values (Ishigami a = 7, b = 0.1; design §12).
    let (s1, st) = (floats(&v, "S1"), floats(&v, "ST"));
    for (got, want) in s1.iter().zip([0.3139, 0.4424, 0.0]) {
        assert!((got - want).abs() < 0.01, "S1 {s1:?}");
    }
    for (got, want) in st.iter().zip([0.5576, 0.4424, 0.2437]) {
        assert!((got - want).abs() < 0.01, "ST {st:?}");
    }
    for c in floats(&v, "S1_conf").iter().chain(&floats(&v, "ST_conf")) {
        assert!(*c > 0.0 && *c < 0.05, "half-width {c}");
    }
    // The same report on disk, with the Markdown table, the plot, the job and the plan.
    let on_disk = std::fs::read_to_string(out.join("report.json")).expect("report.json");
    assert_eq!(json(&on_disk), v);
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(md.contains("| x1 | 0.3"), "{md}");
    let png = std::fs::read(out.join("sobol.png")).expect("sobol.png");
    assert_eq!(&png[1..4], b"PNG");
    let job = std::fs::read_to_string(out.join("job.toml")).expect("job.toml");
    assert!(job.contains("samples = 16384") && job.contains("function = \"ishigami\""));
    assert!(out.join("plan.json").exists());
}

#[test]
fn morris_json_has_the_issue_keys_and_ranks_the_g_function() {
    let dir = scratch("morris");
    let stdout = ok(&[
        "sensitivity",
        "--function",
        "sobol-g",
        "--method",
        "morris",
        "--samples",
        "40",
        "--seed",
        "2",
        "--json",
        "--out",
        p(&dir),
    ]);
    let v = json(&stdout);
    for key in [
        "method",
        "factors",
        "mu",
        "mu_star",
        "sigma",
        "mu_star_conf",
        "evaluations",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["method"], "morris");
    assert_eq!(v["evaluations"], 40 * 9);
    // G-function a = (0, 1, 4.5, 9, 99, ...): importance falls with a.
    let mu_star = floats(&v, "mu_star");
    assert!(
        mu_star.windows(2).take(4).all(|w| w[0] > w[1]),
        "{mu_star:?}"
    );
    assert!(dir.join("morris.png").exists());
}

#[test]
fn method_and_function_values_are_the_library_names_with_their_help() {
    // clap pads the names into a column; compare with single spaces.
    let help = ok(&["sensitivity", "--help"])
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    for line in [
        "oat: One-at-a-time sweeps around a point",
        "morris: Morris elementary effects (screening)",
        "sobol: Sobol first-order and total indices (Saltelli design)",
        "ishigami: Ishigami-Homma (a = 7, b = 0.1), 3 factors",
        "sobol_g: Sobol' G-function, 8 factors",
    ] {
        assert!(help.contains(line), "--help lacks {line:?}: {help}");
    }
    // The job file's name and the hyphenated spelling name the same function.
    let dir = scratch("names");
    let report = |function: &str| {
        ok(&[
            "sensitivity",
            "--function",
            function,
            "--method",
            "oat",
            "--json",
            "--out",
            p(&dir),
        ])
    };
    assert_eq!(report("sobol_g"), report("sobol-g"));
    let err = fails(&["sensitivity", "--method", "sobel"], 2);
    assert!(
        err.contains("sobel") && err.contains("oat, morris, sobol"),
        "{err}"
    );
}

const SHARD_JOB: &str = "method = \"sobol\"\nsamples = 256\nseed = 3\nbootstrap = 200\n[target]\nfunction = \"ishigami\"\n";

/// A small model job (two factors, 1 s runs) so the sharded path runs real simulations.
const MODEL_JOB: &str = r#"
method = "morris"
trajectories = 3
seed = 4
bootstrap = 100
[[factors]]
name = "shift_z"
lo = -1.0
hi = 1.0
[[factors]]
name = "width_att"
lo = 0.5
hi = 1.5
[target.model]
scenarios = ["nominal", "noise"]
seeds = [1]
duration = 1.0
[[target.model.factors]]
factor = "shift_z"
parameter = "center_shift"
channels = ["z"]
[[target.model.factors]]
factor = "width_att"
parameter = "width_scale"
channels = ["roll", "pitch", "yaw"]
"#;

/// One-process JSON report vs plan + 3 shards (evaluated in a scrambled order) + analyze.
fn sharded_equals_one_process(name: &str, job_text: &str) {
    let dir = scratch(name);
    let job = dir.join("job.toml");
    std::fs::write(&job, job_text).expect("job");
    let single = ok(&[
        "sensitivity",
        p(&job),
        "--json",
        "--out",
        p(&dir.join("single")),
    ]);
    let plan = dir.join("plan.json");
    let said = ok(&["sensitivity", "plan", p(&job), "--out", p(&plan)]);
    assert!(said.contains("wrote"), "{said}");
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| dir.join(format!("shard-{k}.jsonl")))
        .collect();
    for k in [3, 1, 2] {
        let spec = format!("{k}/3");
        ok(&[
            "sensitivity",
            "eval",
            "--plan",
            p(&plan),
            "--shard",
            &spec,
            "--out",
            p(&shards[k - 1]),
        ]);
    }
    let mut args = vec!["sensitivity", "analyze", "--plan", p(&plan), "--json"];
    let out_dir = dir.join("merged");
    args.extend(["--out", p(&out_dir)]);
    args.extend(shards.iter().map(|s| p(s)));
    let merged = ok(&args);
    assert_eq!(
        merged, single,
        "sharded analysis differs from the one-process run"
    );
    // The plan of the one-process run is the same plan.
    let a = std::fs::read_to_string(&plan).expect("plan");
    let b = std::fs::read_to_string(dir.join("single/plan.json")).expect("plan");
    assert_eq!(a, b);
    assert!(out_dir.join("report.md").exists());
}

/// A model job over scenario keys with non-uniform distributions: a normal mass (truncated
/// to plant.m's valid range at plan time), a triangular mean wind, a discrete control period.
const KEY_JOB: &str = r#"
method = "sobol"
samples = 4
seed = 6
bootstrap = 100
[[factors]]
name = "mass"
distribution = "normal"
mean = 0.468
sd = 0.3
[[factors]]
name = "wind"
distribution = "triangular"
lo = 0.0
mode = 2.0
hi = 8.0
[[factors]]
name = "period"
distribution = "discrete"
values = [0.001, 0.002, 0.004]
[target.model]
scenarios = ["nominal", "wind"]
seeds = [1]
duration = 1.0
[[target.model.factors]]
factor = "mass"
key = "plant.m"
[[target.model.factors]]
factor = "wind"
key = "disturbance.wind.w20"
[[target.model.factors]]
factor = "period"
key = "ctrl.period"
"#;

#[test]
fn plan_eval_analyze_in_three_shards_equals_the_one_process_run() {
    sharded_equals_one_process("shards-ishigami", SHARD_JOB);
    sharded_equals_one_process("shards-model", MODEL_JOB);
    sharded_equals_one_process("shards-keys", KEY_JOB);
}

#[test]
fn resume_skips_completed_rows() {
    let dir = scratch("resume");
    let job = dir.join("job.toml");
    std::fs::write(&job, SHARD_JOB).expect("job");
    let plan = dir.join("plan.json");
    ok(&["sensitivity", "plan", p(&job), "--out", p(&plan)]);
    let full = dir.join("full.jsonl");
    let shard = ["--shard", "2/3"];
    let eval = |out: &Path| {
        let mut a = vec!["sensitivity", "eval", "--plan", p(&plan), "--out", p(out)];
        a.extend(shard);
        ok(&a)
    };
    eval(&full);
    let full_text = std::fs::read_to_string(&full).expect("full");
    let lines: Vec<&str> = full_text.lines().collect();
    let rows = lines.len() - 1;
    assert_eq!(rows, (1..256 * 5).step_by(3).count());
    // A partial file: the header and 5 rows, the third of them tampered with (a resumed run
    // must keep it, proving the row is skipped, not evaluated again), plus a cut-off line.
    // Rows are appended as they finish, so the third line's row number is read, not assumed.
    let row3: u64 = lines[3]
        .strip_prefix("{\"row\":")
        .and_then(|r| r.split(',').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{}", lines[3]));
    let tampered_line = format!("{{\"row\":{row3},\"outputs\":[12345.5]}}");
    let tampered = tampered_line.as_str();
    let mut kept: Vec<&str> = lines[..6].to_vec();
    kept[3] = tampered;
    let partial = dir.join("partial.jsonl");
    let head = kept.join("\n") + "\n";
    std::fs::write(&partial, format!("{head}{{\"row\":16,\"outp")).expect("partial");
    let said = eval(&partial);
    assert!(
        said.contains(&format!("{rows} rows, 5 already in")),
        "{said}"
    );
    assert!(said.contains(&format!("{} evaluated", rows - 5)), "{said}");
    let resumed = std::fs::read_to_string(&partial).expect("resumed");
    assert!(resumed.starts_with(&head), "completed lines were rewritten");
    assert!(resumed.contains(tampered));
    // Every other row equals the uninterrupted run's, each row once.
    let mut got: Vec<&str> = resumed.lines().skip(1).filter(|l| *l != tampered).collect();
    let mut want: Vec<&str> = lines[1..]
        .iter()
        .copied()
        .filter(|l| l != &lines[3])
        .collect();
    got.sort_unstable();
    want.sort_unstable();
    assert_eq!(got, want);
    // Running it again evaluates nothing.
    let said = eval(&partial);
    assert!(said.contains(&format!("{rows} already in")) && said.contains(" 0 evaluated"));
}

#[test]
fn bad_input_exits_2_naming_the_field() {
    let dir = scratch("bad");
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write");
        path
    };
    let out = dir.join("out");
    let cases = [
        ("samples.toml", "method = \"sobol\"\nsamples = 1\n[target]\nfunction = \"ishigami\"\n", "samples"),
        ("typo.toml", "method = \"sobol\"\nsampels = 64\n[target]\nfunction = \"ishigami\"\n", "sampels"),
        ("levels.toml", "method = \"morris\"\nlevels = 3\n[target]\nfunction = \"ishigami\"\n", "levels"),
        (
            "model.toml",
            "method = \"morris\"\n[[factors]]\nname = \"o\"\nlo = 0.0\nhi = 1.0\n[target.model]\n[[target.model.factors]]\nfactor = \"o\"\nparameter = \"overlap_ratio\"\nchannels = [\"z\"]\n",
            "fuzzy.z.e_mf.overlap",
        ),
    ];
    for (name, text, field) in cases {
        let path = write(name, text);
        let err = fails(&["sensitivity", p(&path), "--out", p(&out)], 2);
        assert!(err.contains(field), "{name}: {err}");
        let err = fails(
            &[
                "sensitivity",
                "plan",
                p(&path),
                "--out",
                p(&dir.join("p.json")),
            ],
            2,
        );
        assert!(err.contains(field), "{name} (plan): {err}");
    }
    // The model case names the row too.
    let err = fails(
        &["sensitivity", p(&dir.join("model.toml")), "--out", p(&out)],
        2,
    );
    assert!(err.contains("row "), "{err}");
    // Missing job file; --samples out of range through the flag; a bad shard spec.
    let err = fails(
        &["sensitivity", p(&dir.join("none.toml")), "--out", p(&out)],
        2,
    );
    assert!(err.contains("none.toml"), "{err}");
    let err = fails(
        &[
            "sensitivity",
            "--function",
            "ishigami",
            "--method",
            "sobol",
            "--samples",
            "1",
            "--out",
            p(&out),
        ],
        2,
    );
    assert!(err.contains("samples"), "{err}");
    let good = write("good.toml", SHARD_JOB);
    let plan = dir.join("plan.json");
    ok(&["sensitivity", "plan", p(&good), "--out", p(&plan)]);
    let err = fails(
        &[
            "sensitivity",
            "eval",
            "--plan",
            p(&plan),
            "--shard",
            "4/3",
            "--out",
            p(&dir.join("s.jsonl")),
        ],
        2,
    );
    assert!(err.contains("shard"), "{err}");
    // Analyze with a shard missing names the missing rows.
    let s1 = dir.join("s1.jsonl");
    ok(&[
        "sensitivity",
        "eval",
        "--plan",
        p(&plan),
        "--shard",
        "1/2",
        "--out",
        p(&s1),
    ]);
    let err = fails(&["sensitivity", "analyze", "--plan", p(&plan), p(&s1)], 2);
    assert!(err.contains("missing") && err.contains("1, 3, 5"), "{err}");
    // An edited plan is refused.
    let text = std::fs::read_to_string(&plan).expect("plan");
    let edited = write(
        "edited.json",
        &text.replacen("\"seed\": 3", "\"seed\": 4", 1),
    );
    let err = fails(&["sensitivity", "analyze", "--plan", p(&edited), p(&s1)], 2);
    assert!(err.contains("job_hash"), "{err}");
}

/// The formation RMSE of `quadform simulate --json`: mean of aggregate.rmse x, y, z.
fn simulate_rmse(sets: &[String]) -> f64 {
    let mut args = vec![
        "simulate",
        "--preset",
        "paper",
        "--scenario",
        "nominal",
        "--duration",
        "2",
        "--json",
    ];
    for s in sets {
        args.extend(["--set", s.as_str()]);
    }
    let v = json(&ok(&args));
    let r = &v["aggregate"]["rmse"];
    ["x", "y", "z"]
        .iter()
        .map(|a| r[a].as_f64().expect("rmse"))
        .sum::<f64>()
        / 3.0
}

#[test]
fn a_model_row_equals_quadform_simulate_with_the_same_keys() {
    let dir = scratch("model-row");
    let job = dir.join("job.toml");
    std::fs::write(
        &job,
        r#"
method = "oat"
levels = 3
nominal = [0.0]
outputs = ["rmse.nominal"]
[[factors]]
name = "shift_z"
lo = -1.0
hi = 1.0
[target.model]
scenarios = ["nominal"]
duration = 2.0
[[target.model.factors]]
factor = "shift_z"
parameter = "center_shift"
channels = ["z"]
"#,
    )
    .expect("job");
    let v = json(&ok(&[
        "sensitivity",
        p(&job),
        "--json",
        "--out",
        p(&dir.join("out")),
    ]));
    assert_eq!(v["method"], "oat");
    let values: Vec<f64> = v["values"][0]
        .as_array()
        .expect("values")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    for (value, shift) in values.iter().zip([-1.0, 0.0, 1.0]) {
        let sets: Vec<String> = ["e_mf", "de_mf"]
            .iter()
            .map(|i| format!("fuzzy.z.{i}.shift={shift:?}"))
            .collect();
        let want = simulate_rmse(&sets);
        assert!(
            (value - want).abs() <= 1e-12 * want,
            "shift {shift}: sensitivity {value} vs simulate {want}"
        );
    }
    assert!(values[0] != values[2], "the shift changes the RMSE");
}

#[test]
fn an_output_directory_or_shard_file_in_use_is_refused_with_exit_2() {
    let dir = scratch("locked");
    let out = dir.join("out");
    // Another process holds the output directory.
    let held = quadform_output::DirLock::acquire(&out).expect("lock");
    let args = [
        "sensitivity",
        "--function",
        "ishigami",
        "--method",
        "sobol",
        "--samples",
        "8",
        "--out",
        p(&out),
    ];
    let err = fails(&args, 2);
    assert!(
        err.contains("in use by another quadform process") && err.contains(".quadform.lock"),
        "{err}"
    );
    assert!(
        !out.join("report.json").exists(),
        "a refused run wrote its report"
    );
    // analyze --out takes the same lock.
    let job = dir.join("job.toml");
    std::fs::write(&job, SHARD_JOB).expect("job");
    let plan = dir.join("plan.json");
    ok(&["sensitivity", "plan", p(&job), "--out", p(&plan)]);
    let shard = dir.join("shard.jsonl");
    ok(&[
        "sensitivity",
        "eval",
        "--plan",
        p(&plan),
        "--out",
        p(&shard),
    ]);
    let err = fails(
        &[
            "sensitivity",
            "analyze",
            "--plan",
            p(&plan),
            "--out",
            p(&out),
            p(&shard),
        ],
        2,
    );
    assert!(err.contains("in use by another quadform process"), "{err}");
    drop(held);
    ok(&args);
    assert!(out.join("report.json").exists());

    // A shard file another process is evaluating (it holds the file's lock).
    let file = std::fs::File::options()
        .read(true)
        .write(true)
        .open(&shard)
        .expect("shard");
    file.lock().expect("lock the shard file");
    let err = fails(
        &[
            "sensitivity",
            "eval",
            "--plan",
            p(&plan),
            "--out",
            p(&shard),
        ],
        2,
    );
    assert!(
        err.contains("shard.jsonl") && err.contains("another process"),
        "{err}"
    );
}

#[test]
fn plan_out_replaces_the_file_whole() {
    // A hard link of the old plan keeps the old content: the new plan was written beside and
    // renamed into place, not rewritten in place.
    let dir = scratch("plan-whole");
    let job = dir.join("job.toml");
    std::fs::write(&job, SHARD_JOB).expect("job");
    let plan = dir.join("plan.json");
    std::fs::write(&plan, "old").expect("old plan");
    std::fs::hard_link(&plan, dir.join("witness")).expect("link");
    ok(&["sensitivity", "plan", p(&job), "--out", p(&plan)]);
    assert_eq!(
        std::fs::read_to_string(dir.join("witness")).expect("witness"),
        "old"
    );
    let text = std::fs::read_to_string(&plan).expect("plan");
    assert!(text.starts_with('{') && text.ends_with("}\n"), "{text}");
}

#[test]
fn a_design_too_large_for_memory_is_refused_at_plan_time() {
    // The built-in job (9 factors, 4 outputs) with 10^6 Morris trajectories: 10^7 rows of 13
    // numbers, above 2^26; refused before a row is made.
    let dir = scratch("huge");
    let err = fails(
        &[
            "sensitivity",
            "plan",
            "--method",
            "morris",
            "--samples",
            "1000000",
            "--out",
            p(&dir.join("plan.json")),
        ],
        2,
    );
    assert!(
        err.contains("trajectories = 1000000")
            && err.contains("2^26")
            && err.contains("must be in [2, 516222] with 9 factors and 4 outputs"),
        "{err}"
    );
    assert!(!dir.join("plan.json").exists());
}

#[test]
fn analyze_with_delta_gives_a_second_opinion_on_a_sobol_plan() {
    let dir = scratch("delta");
    let job = dir.join("job.toml");
    std::fs::write(&job, SHARD_JOB).expect("job");
    let plan = dir.join("plan.json");
    ok(&["sensitivity", "plan", p(&job), "--out", p(&plan)]);
    let shards: Vec<PathBuf> = (1..=2).map(|k| dir.join(format!("s{k}.jsonl"))).collect();
    for (k, s) in shards.iter().enumerate() {
        let spec = format!("{}/2", k + 1);
        ok(&[
            "sensitivity",
            "eval",
            "--plan",
            p(&plan),
            "--shard",
            &spec,
            "--out",
            p(s),
        ]);
    }
    let out = dir.join("report");
    let v = json(&ok(&[
        "sensitivity",
        "analyze",
        "--method",
        "delta",
        "--plan",
        p(&plan),
        "--out",
        p(&out),
        "--json",
        p(&shards[0]),
        p(&shards[1]),
    ]));
    assert_eq!(v["method"], "delta");
    assert_eq!(
        (v["samples"].as_u64(), v["evaluations"].as_u64()),
        (Some(512), Some(256 * 5))
    );
    for key in ["delta", "delta_conf", "delta_hat", "S1", "S1_conf"] {
        assert_eq!(floats(&v, key).len(), 3, "{key}: {v}");
    }
    assert!(out.join("delta.png").exists());
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(
        md.starts_with("# Sensitivity analysis (delta)") && md.contains("as given data"),
        "{md}"
    );
    // Without --method the plan's own analysis, unchanged.
    let sobol = json(&ok(&[
        "sensitivity",
        "analyze",
        "--plan",
        p(&plan),
        "--json",
        p(&shards[0]),
        p(&shards[1]),
    ]));
    assert_eq!(sobol["method"], "sobol");
    // A Morris plan has no random sample: refused with exit 2, saying why.
    let morris = dir.join("morris.toml");
    std::fs::write(
        &morris,
        "method = \"morris\"\ntrajectories = 4\n[target]\nfunction = \"ishigami\"\n",
    )
    .expect("job");
    let mplan = dir.join("mplan.json");
    ok(&["sensitivity", "plan", p(&morris), "--out", p(&mplan)]);
    let ms = dir.join("m.jsonl");
    ok(&["sensitivity", "eval", "--plan", p(&mplan), "--out", p(&ms)]);
    let err = fails(
        &[
            "sensitivity",
            "analyze",
            "--method",
            "delta",
            "--plan",
            p(&mplan),
            p(&ms),
        ],
        2,
    );
    assert!(
        err.contains("cannot analyse this morris plan") && err.contains("grid"),
        "{err}"
    );
}

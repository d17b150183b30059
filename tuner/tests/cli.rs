//! The `quadform` binary end to end: every command's happy path and its errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn quadform() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quadform"))
}

fn run(args: &[&str]) -> Output {
    quadform().args(args).output().expect("binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadform-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

const STEP_KEYS: [&str; 5] = [
    "rise_time",
    "settling_time",
    "overshoot_pct",
    "steady_state_error",
    "settled",
];

fn check_step(v: &Value) {
    for k in STEP_KEYS {
        assert!(v.get(k).is_some(), "STEP lacks {k}: {v}");
    }
}

fn check_axes(v: &Value) {
    for a in ["x", "y", "z"] {
        assert!(num(&v[a]).is_finite(), "axis {a}: {v}");
    }
}

#[test]
fn simulate_json_has_every_field() {
    let out = ok(&["simulate", "--duration", "5", "--json"]);
    let j: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["scenario"], "nominal");
    assert_eq!(j["controller"], "fuzzy");
    assert_eq!(j["reference"], "step");
    assert_eq!(j["seed"], 1);
    assert_eq!(num(&j["duration"]), 5.0);
    let uavs = j["uavs"].as_array().unwrap();
    assert_eq!(uavs.len(), 3);
    for (i, u) in uavs.iter().enumerate() {
        assert_eq!(u["id"], i + 1);
        check_axes(&u["mse"]);
        check_axes(&u["rmse"]);
        for a in ["x", "y", "z"] {
            check_step(&u["step"][a]);
        }
    }
    check_axes(&j["aggregate"]["mse"]);
    check_axes(&j["aggregate"]["rmse"]);
    for a in ["x", "y", "z"] {
        check_step(&j["aggregate"]["step"][a]);
    }
    for k in ["side_rms_error", "side_max_error", "min_distance"] {
        assert!(num(&j["formation"][k]).is_finite(), "{k}");
    }
    assert_eq!(j["formation"]["keeping_rmse"].as_array().unwrap().len(), 2);
    for k in ["saturation_fraction", "qp_fallbacks", "energy"] {
        assert!(num(&j["effort"][k]).is_finite(), "{k}");
    }
    // RMSE is the mean of the vehicles' RMSEs (design §8).
    let mean_rmse_x = uavs.iter().map(|u| num(&u["rmse"]["x"])).sum::<f64>() / 3.0;
    assert!((mean_rmse_x - num(&j["aggregate"]["rmse"]["x"])).abs() < 1e-12);
}

#[test]
fn mse_from_a_full_rate_csv_equals_the_json() {
    let csv_path = tmp("full.csv");
    let out = ok(&[
        "simulate",
        "--duration",
        "3",
        "--scenario",
        "noise",
        "--output-interval",
        "0.001",
        "--json",
        "--out",
        csv_path.to_str().unwrap(),
    ]);
    let j: Value = serde_json::from_str(&out).unwrap();
    let mut rdr = csv::Reader::from_path(&csv_path).unwrap();
    let headers = rdr.headers().unwrap().clone();
    assert_eq!(&headers[0], "time");
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let err_cols: Vec<Vec<usize>> = (1..=3)
        .map(|i| {
            ["x", "y", "z"]
                .iter()
                .map(|a| col(&format!("uav{i}.err.{a}")))
                .collect()
        })
        .collect();
    let rows: Vec<Vec<f64>> = rdr
        .records()
        .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(
        rows.len(),
        3001,
        "t = 0 row included, one row per physics step"
    );
    assert_eq!(rows[0][0], 0.0);
    for (a, axis) in ["x", "y", "z"].iter().enumerate() {
        let mut sum = 0.0;
        for cols in &err_cols {
            let mut integral = 0.0;
            for w in rows.windows(2) {
                let (e0, e1) = (w[0][cols[a]], w[1][cols[a]]);
                integral += 0.5 * (e0 * e0 + e1 * e1) * (w[1][0] - w[0][0]);
            }
            sum += integral / 3.0;
        }
        let mse = sum / 3.0;
        let reported = num(&j["aggregate"]["mse"][axis]);
        assert!(
            (mse - reported).abs() < 1e-9,
            "{axis}: CSV {mse} vs JSON {reported}"
        );
    }
    // The running mse column at the end equals the aggregate too.
    let last = rows.last().unwrap();
    assert!((last[col("mse.z")] - num(&j["aggregate"]["mse"]["z"])).abs() < 1e-12);
}

#[test]
fn csv_rows_follow_the_output_interval() {
    let csv_path = tmp("coarse.csv");
    ok(&[
        "simulate",
        "--duration",
        "1",
        "--out",
        csv_path.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 101);
    assert!(lines[0].starts_with("time,uav1.x,uav1.y,uav1.z,uav1.roll"));
    assert!(
        lines[0].contains("uav2.setpoint.x")
            && lines[0].contains("formation.pair23")
            && lines[0].contains("uav3.gain.z.kp")
    );
    assert!(lines[1].starts_with("0,"));
    assert!(lines[2].starts_with("0.01,"));
    let out = run(&["simulate", "--output-interval", "0.0015"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--output-interval"));
}

#[test]
fn config_show_parses_back_to_the_defaults() {
    let shown = ok(&["config", "show"]);
    assert!(shown.contains("# mass (kg)"), "commented TOML");
    let path = tmp("shown.toml");
    std::fs::write(&path, &shown).unwrap();
    // It shows the default preset (`paper`, the paper's system), and parses back to exactly it.
    let parsed = quadform_model::Scenario::from_toml_str(&shown).unwrap();
    assert_eq!(
        quadform_model::Preset::DEFAULT,
        quadform_model::Preset::Paper
    );
    assert_eq!(parsed, quadform_model::Scenario::default());
    let tuned = ok(&["config", "show", "--preset", "tuned"]);
    assert_eq!(
        quadform_model::Scenario::from_toml_str(&tuned).unwrap(),
        quadform_model::Preset::Tuned.scenario().unwrap()
    );
    let out = ok(&["config", "check", path.to_str().unwrap()]);
    assert!(out.contains("valid"));
}

#[test]
fn bad_configuration_exits_2_naming_the_field() {
    let bad = tmp("bad.toml");
    std::fs::write(&bad, "[fuzzy.z]\nkp_min = -1.0\n").unwrap();
    let out = run(&["config", "check", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("fuzzy.z.kp_min") && err.contains("-1"),
        "{err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );

    let out = run(&["simulate", "--set", "plant.w_max=50"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("plant.w_max"));

    let out = run(&["simulate", "--set", "nonsense"]);
    assert_eq!(out.status.code(), Some(2));

    let out = run(&["simulate", "--config", "/nonexistent/x.toml"]);
    assert_eq!(out.status.code(), Some(2));

    let out = run(&["simulate", "--controller", "lqr"]);
    assert_eq!(out.status.code(), Some(2), "clap usage errors exit 2");

    let out = run(&["simulate", "--preset", "tuned"]);
    if !out.status.success() {
        assert_eq!(out.status.code(), Some(2));
    }
}

/// Every `--set` joins one patch over the file and the preset, validated once: settings that
/// are only valid together pass in any order, a key given twice is a usage error, and messages
/// show the value given.
#[test]
fn set_options_form_one_patch_validated_once() {
    let lone = [
        "--set",
        "formation.shape=custom",
        "--set",
        "formation.offsets=[[0,0,0]]",
        "--set",
        "formation.vehicles=1",
    ];
    let mut reversed = lone;
    reversed.swap(1, 5);
    for sets in [lone, reversed] {
        let mut args = vec!["simulate", "--duration", "1", "--json"];
        args.extend(sets);
        let j: Value = serde_json::from_str(&ok(&args)).unwrap();
        assert_eq!(j["uavs"].as_array().unwrap().len(), 1, "{args:?}");
    }
    for sets in [
        ["--set", "sim.dt=0.0015", "--set", "ctrl.period=0.003"],
        ["--set", "ctrl.period=0.003", "--set", "sim.dt=0.0015"],
    ] {
        let mut args = vec![
            "simulate",
            "--duration",
            "0.3",
            "--output-interval",
            "0.003",
        ];
        args.extend(sets);
        ok(&args);
    }
    let bad = |args: &[&str], needle: &str| {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    };
    bad(
        &["simulate", "--set", "seed=2", "--set", "seed=3"],
        "seed = 3: is given twice",
    );
    bad(
        &["simulate", "--set", "fuzzy.z.e_mf.centers[9]=1.5"],
        "fuzzy.z.e_mf.centers[9] = 1.5: index must be below 5",
    );
    bad(
        &["simulate", "--set", "plant.m.x=1"],
        "plant.m.x = 1: is not a configuration key",
    );
    bad(
        &["simulate", "--duration", "0"],
        "duration = 0: must be in (0, 1e6] s",
    );
    bad(
        &["paper", "--duration", "0"],
        "duration = 0: must be in (0, 1e6] s",
    );
}

#[test]
fn fis_export_then_eval_file_equals_eval_channel() {
    let grid = tmp("grid.csv");
    let mut text = String::from("e,de\n");
    for i in 0..21 {
        for j in 0..21 {
            text.push_str(&format!(
                "{},{}\n",
                -2.0 + 0.2 * i as f64,
                -2.0 + 0.2 * j as f64
            ));
        }
    }
    std::fs::write(&grid, text).unwrap();
    for (ch, fmt) in [("z", "fis"), ("roll", "fll")] {
        let file = tmp(&format!("{ch}.{fmt}"));
        ok(&[
            "fis",
            "export",
            "--channel",
            ch,
            "--format",
            fmt,
            "--out",
            file.to_str().unwrap(),
        ]);
        let from_file = ok(&[
            "fis",
            "eval",
            "--file",
            file.to_str().unwrap(),
            "--grid",
            grid.to_str().unwrap(),
        ]);
        let from_channel = ok(&[
            "fis",
            "eval",
            "--channel",
            ch,
            "--grid",
            grid.to_str().unwrap(),
        ]);
        let a: Vec<Vec<f64>> = parse_csv(&from_file);
        let b: Vec<Vec<f64>> = parse_csv(&from_channel);
        assert_eq!(a.len(), 441);
        for (ra, rb) in a.iter().zip(&b) {
            for (x, y) in ra.iter().zip(rb) {
                assert!((x - y).abs() < 1e-12, "{ch}: {ra:?} vs {rb:?}");
            }
        }
        assert!(from_channel.starts_with("e,de,kp,kd,alpha"));
    }
    let bad = tmp("bad.fis");
    std::fs::write(&bad, "[System]\nName='x'\nType='sugeno'\n").unwrap();
    let out = run(&[
        "fis",
        "eval",
        "--file",
        bad.to_str().unwrap(),
        "--grid",
        grid.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("line"));
}

fn parse_csv(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn fis_surface_writes_a_png() {
    let png = tmp("surface.png");
    ok(&[
        "fis",
        "surface",
        "--channel",
        "x",
        "--out",
        png.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
}

fn check_improvement(j: &Value) {
    for scen in ["nominal", "noise", "wind"] {
        for metric in ["rmse", "mse"] {
            for a in ["x", "y", "z"] {
                let p = num(&j["runs"][scen]["pid"][metric][a]);
                let f = num(&j["runs"][scen]["fuzzy"][metric][a]);
                let imp = num(&j["improvement_pct"][scen][metric][a]);
                assert!(
                    (imp - 100.0 * (p - f) / p).abs() < 1e-9,
                    "{scen} {metric} {a}"
                );
            }
        }
        let ps = &j["runs"][scen]["pid"]["z_step"];
        let fs = &j["runs"][scen]["fuzzy"]["z_step"];
        for k in [
            "rise_time",
            "settling_time",
            "overshoot_pct",
            "steady_state_error",
        ] {
            let imp = &j["improvement_pct"][scen]["z_step"][k];
            match (ps[k].as_f64(), fs[k].as_f64()) {
                (Some(p), Some(f)) if p != 0.0 => {
                    assert!((num(imp) - 100.0 * (p - f) / p).abs() < 1e-9)
                }
                _ => assert!(imp.is_null()),
            }
        }
        check_step(&j["runs"][scen]["pid"]["uav1_z_step"]);
        assert!(j["paper"][scen]["fuzzy"]["rmse"]["z"].is_number());
    }
}

#[test]
fn paper_study_json_report_and_files() {
    let dir = tmp("paper");
    let out = ok(&[
        "paper",
        "--duration",
        "6",
        "--seeds",
        "2",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let j: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["seeds"], 2);
    assert_eq!(j["seed"], 1);
    assert!(j["preset"].is_string());
    check_improvement(&j);
    // N > 1: std present for noisy cases.
    assert!(j["runs"]["noise"]["fuzzy"]["std"]["rmse"]["z"].is_number());
    assert_eq!(
        num(&j["runs"]["nominal"]["pid"]["std"]["rmse"]["z"]),
        0.0,
        "nominal runs once"
    );
    // The published table values.
    assert_eq!(num(&j["paper"]["wind"]["pid"]["rmse"]["z"]), 1.1538);
    assert_eq!(
        num(&j["paper"]["nominal"]["fuzzy"]["z_step"]["rise_time"]),
        2.03
    );
    for f in [
        "report.md",
        "report.json",
        "responses_nominal.png",
        "trajectories_wind.png",
        "errors_noise.png",
        "sides_wind.png",
    ] {
        assert!(Path::new(&dir.join(f)).exists(), "{f} missing");
    }
    let traces = std::fs::read_dir(dir.join("traces")).unwrap().count();
    assert_eq!(traces, 2 + 2 * 2 + 2 * 2, "one CSV per run");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("Table 5") && md.contains("Table 10") && md.contains("paper PID"));
}

/// A calibration regression, not a check against a published figure: the paper-level noise
/// scales were fitted by bisection (`quadform calibrate`) on exactly this figure, the PID's
/// formation z steady-state error over seeds 1..5, to the paper's Table 7 (1.0272 m) and
/// Table 9 (0.7136 m). Agreement is by construction; the test catches a change that moves the
/// fitted figure (the next scale up, 10.0078, already gives 1.187 m: the error of the noisy
/// loop is chaotic in the scale), after which the scales must be re-derived.
#[test]
fn calibration_regression_paper_level_scales_still_give_their_fitted_errors() {
    let dir = tmp("paper-levels");
    let out = ok(&[
        "paper",
        "--seeds",
        "5",
        "--levels",
        "paper",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let j: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["levels"], "paper");
    for (scen, published) in [("noise", 1.0272), ("wind", 0.7136)] {
        let sse = num(&j["runs"][scen]["pid"]["z_step"]["steady_state_error"]);
        assert!(
            (sse - published).abs() < 0.03 * published,
            "{scen}: PID z SSE {sse} vs paper {published}"
        );
    }
}

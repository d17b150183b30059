#!/usr/bin/env python3
"""Golden outputs: a regression net that holds every user-visible result of quadform fixed.

This is a regression test, not an oracle: the committed files are the project's own earlier
output. It makes restructuring safe (the outputs must stay bit for bit what they were) and
makes a change that alters results visible. A change meant to alter results regenerates the
files with

    tests/golden/regenerate

and its commit says why the numbers moved.

What is held (all produced by the release `quadform` binary and the FMUs `build-fmu` writes):
- `quadform simulate --json --out trace.csv` in the four disturbance cases for both
  controllers: the metrics JSON whole, the SHA-256 of the full 0.01 s trace, and every
  100th trace row as CSV (to see where a difference starts);
- `quadform paper --json --seeds 2`: report.json, report.md and the SHA-256 of every trace;
- `quadform paper --seeds 5 --preset paper --json`: the JSON behind the README's headline
  table (tests/python/test_golden.py also checks that the README quotes it);
- a short `quadform tune` (tests/golden/tune-job.toml): report.json and report.md with the
  wall-clock, rate, thread-count and version fields masked, tuned.toml and the trace;
- a short `quadform sensitivity` (tests/golden/sensitivity-job.toml): plan.json, report.json,
  report.md;
- fmpy runs of both FMUs: QuadFormation's default experiment (every output), QuadPlant in
  Co-Simulation and in Model Exchange (fmpy's fixed-step Euler) under a varied motor-speed
  profile: the SHA-256 of the result array and every 100th row.

Usage: golden.py check | bless   (environment: QUADFORM_BIN, QUADFORM_FMU_DIR)
"""

import csv
import hashlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
DATA = HERE / "data"

SCENARIOS = ["nominal", "noise", "wind", "wind-strong"]
CONTROLLERS = ["pid", "fuzzy"]
# Fields of a tune report that depend on the machine, the clock or the build, not the result.
TUNE_VOLATILE = {"wall_time_s", "search_time_s", "evaluations_per_second", "threads", "versions"}
MASK = "<masked>"


def quadform():
    return str(Path(os.environ.get("QUADFORM_BIN", ROOT / "target" / "release" / "quadform")).resolve())


def fmu_dir():
    return Path(os.environ.get("QUADFORM_FMU_DIR", ROOT / "target" / "fmu")).resolve()


def run(args, cwd):
    done = subprocess.run([quadform(), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=900)
    if done.returncode != 0:
        raise RuntimeError(f"quadform {' '.join(args)} exited {done.returncode}: {done.stderr}")
    return done.stdout


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def every_100th_row(text: str) -> str:
    lines = text.splitlines(keepends=True)
    return "".join([lines[0], *lines[1::100]])


def mask_tune_report(text: str) -> str:
    report = json.loads(text)
    for key in TUNE_VOLATILE:
        if key in report:
            report[key] = MASK
    return json.dumps(report, indent=2, sort_keys=True) + "\n"


def mask_tune_markdown(text: str) -> str:
    return re.sub(r"Search [0-9.]+ s \([^)]*\); whole command [0-9.]+ s\.", MASK, text)


# --- the cases: each returns {relative file name: text} ---------------------------------------

def simulate_case(scenario, controller):
    def make(tmp):
        out = run(["simulate", "--scenario", scenario, "--controller", controller, "--json",
                   "--out", "trace.csv"], tmp)
        trace = (tmp / "trace.csv").read_bytes()
        name = f"simulate/{scenario}-{controller}"
        return {
            f"{name}.json": out,
            f"{name}.rows.csv": every_100th_row(trace.decode()),
            f"{name}.sha256": sha256(trace) + "  trace.csv\n",
        }
    return make


def paper_case(tmp):
    out = run(["paper", "--json", "--seeds", "2", "--out", "P"], tmp)
    files = {"paper/stdout.json": out,
             "paper/report.json": (tmp / "P" / "report.json").read_text(),
             "paper/report.md": (tmp / "P" / "report.md").read_text()}
    traces = sorted((tmp / "P" / "traces").glob("*.csv"))
    if not traces:
        raise RuntimeError("quadform paper wrote no traces")
    files["paper/traces.sha256"] = "".join(
        f"{sha256(p.read_bytes())}  {p.name}\n" for p in traces)
    return files


def headline_case(tmp):
    """The study the README's headline table quotes."""
    out = run(["paper", "--seeds", "5", "--preset", "paper", "--json", "--out", "P"], tmp)
    return {"headline/paper-seeds5.json": out}


def tune_case(tmp):
    shutil.copy(HERE / "tune-job.toml", tmp / "job.toml")
    out = run(["tune", "--job", "job.toml", "--out", "T", "--json", "--threads", "2"], tmp)
    traces = list((tmp / "T").glob("trace-*.jsonl"))
    if len(traces) != 1:
        raise RuntimeError(f"expected one tune trace, found {traces}")
    return {
        "tune/stdout.json": mask_tune_report(out),
        "tune/report.json": mask_tune_report((tmp / "T" / "report.json").read_text()),
        "tune/report.md": mask_tune_markdown((tmp / "T" / "report.md").read_text()),
        "tune/tuned.toml": (tmp / "T" / "tuned.toml").read_text(),
        "tune/trace.jsonl": traces[0].read_text(),
    }


def sensitivity_case(tmp):
    shutil.copy(HERE / "sensitivity-job.toml", tmp / "job.toml")
    out = run(["sensitivity", "job.toml", "--out", "S", "--json"], tmp)
    return {
        "sensitivity/stdout.json": out,
        "sensitivity/plan.json": (tmp / "S" / "plan.json").read_text(),
        "sensitivity/report.json": (tmp / "S" / "report.json").read_text(),
        "sensitivity/report.md": (tmp / "S" / "report.md").read_text(),
    }


def result_files(name, result):
    """A numpy structured result as a hash of its bytes and every 100th row as CSV."""
    import numpy as np
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(result.dtype.names)
    for row in result[::100]:
        w.writerow([repr(float(v)) for v in row])
    data = np.ascontiguousarray(result).tobytes()
    return {f"fmu/{name}.rows.csv": buf.getvalue(),
            f"fmu/{name}.sha256": f"{sha256(data)}  {name} ({len(result)} rows)\n"}


PLANT_STATES = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz",
                "roll_rate", "pitch_rate", "yaw_rate"]


def plant_inputs():
    """A motor-speed profile that climbs, rolls, pitches and yaws (fmpy input signal)."""
    import numpy as np
    t = np.linspace(0.0, 3.0, 301)
    base = 640.0 + 10.0 * np.sin(2.0 * t)
    sig = np.zeros(len(t), dtype=[("time", np.float64), ("motor.w1", np.float64),
                                  ("motor.w2", np.float64), ("motor.w3", np.float64),
                                  ("motor.w4", np.float64), ("wind.x", np.float64),
                                  ("wind.y", np.float64), ("wind.z", np.float64)])
    sig["time"] = t
    sig["motor.w1"] = base + 6.0 * np.sin(3.0 * t)
    sig["motor.w2"] = base - 4.0 * np.cos(2.5 * t)
    sig["motor.w3"] = base - 6.0 * np.sin(3.0 * t) + 3.0
    sig["motor.w4"] = base + 4.0 * np.cos(2.5 * t)
    sig["wind.x"] = 1.0
    sig["wind.y"] = -0.5 * np.sin(t)
    return sig


def fmu_case(tmp):
    from fmpy import simulate_fmu
    formation = str(fmu_dir() / "QuadFormation.fmu")
    plant = str(fmu_dir() / "QuadPlant.fmu")
    files = {}
    files.update(result_files("QuadFormation-default", simulate_fmu(formation)))
    cs = simulate_fmu(plant, stop_time=3.0, output_interval=0.001, input=plant_inputs(),
                      output=PLANT_STATES)
    files.update(result_files("QuadPlant-cs", cs))
    me = simulate_fmu(plant, fmi_type="ModelExchange", solver="Euler", step_size=1e-3,
                      stop_time=3.0, output_interval=0.001, input=plant_inputs(),
                      output=PLANT_STATES)
    files.update(result_files("QuadPlant-me-euler", me))
    return files


def cases():
    out = {}
    for s in SCENARIOS:
        for c in CONTROLLERS:
            out[f"simulate-{s}-{c}"] = simulate_case(s, c)
    out["paper"] = paper_case
    out["headline"] = headline_case
    out["tune"] = tune_case
    out["sensitivity"] = sensitivity_case
    out["fmu"] = fmu_case
    return out


def produce(name):
    with tempfile.TemporaryDirectory(prefix=f"golden-{name}-") as tmp:
        return cases()[name](Path(tmp))


def compare(name):
    """Differences between the committed files of a case and a fresh run: [] when equal."""
    problems = []
    fresh = produce(name)
    if not fresh:
        return [f"{name}: produced no files"]
    for rel, text in fresh.items():
        path = DATA / rel
        if not path.exists():
            problems.append(f"{rel}: not committed (run tests/golden/regenerate)")
            continue
        want = path.read_text()
        if want != text:
            problems.append(f"{rel}: differs\n{first_difference(want, text)}")
    return problems


def first_difference(want, got):
    a, b = want.splitlines(), got.splitlines()
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"  line {i + 1}:\n  - {x[:300]}\n  + {y[:300]}"
    return f"  {len(a)} committed lines, {len(b)} now"


def bless():
    if DATA.exists():
        shutil.rmtree(DATA)
    for name in cases():
        for rel, text in produce(name).items():
            path = DATA / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        print(f"wrote {name}")


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "check"
    if mode == "bless":
        bless()
    elif mode == "check":
        bad = [p for name in cases() for p in compare(name)]
        print("\n".join(bad) if bad else "golden outputs unchanged")
        sys.exit(1 if bad else 0)
    else:
        sys.exit(f"usage: {sys.argv[0]} check | bless")


if __name__ == "__main__":
    main()

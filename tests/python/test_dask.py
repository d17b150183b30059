"""tools/dask/run_shards.py driving the real `quadform sensitivity` on Dask clusters of two worker
processes on 127.0.0.1. Checks: the indices from the sharded cluster run are identical to the
single-machine run (`quadform sensitivity JOB --json`), for a built-in function, MF factors of
the model and factors over scenario keys with non-uniform distributions; every row lands in its
shard exactly once, a shard that fails half-way is retried and resumes from its file (keeping the rows it had
written), and failures are reported.

quadform is `$QUADFORM_BIN` (tests/run exports the release binary), else `cargo run --release`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from dask.distributed import LocalCluster

ROOT = Path(__file__).resolve().parents[2]
DASK_DIR = ROOT / "tools" / "dask"
sys.path.insert(0, str(DASK_DIR))
import run_shards  # noqa: E402

QUADFORM = run_shards.default_quadform()

ISHIGAMI_JOB = """\
method = "sobol"
samples = 512
seed = 11
bootstrap = 300
[target]
function = "ishigami"
"""

# Real simulations: two MF factors, the nominal and noise cases, 1 s runs.
MODEL_JOB = """\
method = "morris"
trajectories = 4
seed = 2
bootstrap = 100
[[factors]]
name = "shift_xy"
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
factor = "shift_xy"
parameter = "center_shift"
channels = ["x", "y"]
[[target.model.factors]]
factor = "width_att"
parameter = "width_scale"
channels = ["roll", "pitch", "yaw"]
"""


# Real simulations over scenario keys with non-uniform distributions: a normal mass (truncated
# to plant.m's valid range when the plan is made), a triangular mean wind, a discrete control
# period, and an MF factor beside them.
KEY_JOB = """\
method = "sobol"
samples = 4
seed = 3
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
[[factors]]
name = "shift_z"
lo = -1.0
hi = 1.0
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
[[target.model.factors]]
factor = "shift_z"
parameter = "center_shift"
channels = ["z"]
"""


def quadform(*args: str) -> str:
    done = subprocess.run([*QUADFORM, *args], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"quadform {args} failed: {done.stderr}"
    return done.stdout


def make_plan(tmp: Path, job_text: str) -> tuple[Path, Path, dict]:
    job = tmp / "job.toml"
    job.write_text(job_text)
    plan = tmp / "plan.json"
    quadform("sensitivity", "plan", str(job), "--out", str(plan))
    return job, plan, json.loads(plan.read_text())


def single_machine(job: Path, tmp: Path) -> dict | list:
    """The unsharded run in one process."""
    return json.loads(quadform("sensitivity", str(job), "--json", "--out", str(tmp / "single")))


def shard_rows(path: Path) -> list[int]:
    lines = path.read_text().splitlines()
    return [json.loads(line)["row"] for line in lines[1:]]


def check_shards(paths: list[Path], n: int, total: int) -> None:
    for k, path in enumerate(paths, start=1):
        rows = shard_rows(path)
        assert sorted(rows) == list(range(k - 1, total, n)), f"shard {k} rows"
        assert len(rows) == len(set(rows)), f"shard {k} repeats a row"


@pytest.mark.parametrize(
    "job_text", [ISHIGAMI_JOB, MODEL_JOB, KEY_JOB], ids=["ishigami", "model", "keys"]
)
def test_local_cluster_gives_the_single_machine_indices(tmp_path: Path, job_text: str) -> None:
    job, plan_path, plan = make_plan(tmp_path, job_text)
    paths, merged = run_shards.run_shards(
        plan_path, 4, tmp_path / "shards", quadform=QUADFORM, workers=2, report_dir=tmp_path / "report"
    )
    assert [p.name for p in paths] == [f"shard-{k}.jsonl" for k in range(1, 5)]
    check_shards(paths, 4, len(plan["rows"]))
    # Identical, not close: the merge is exact and the analysis deterministic.
    assert merged == single_machine(job, tmp_path)
    assert json.loads((tmp_path / "report" / "report.json").read_text()) == merged
    if job_text is KEY_JOB:
        # The plan holds the mass truncated to plant.m's valid range, every row inside it.
        mass = plan["factors"][0]
        assert mass["distribution"] == "normal" and mass["lo"] == 0.001 and 1.2 < mass["hi"] < 1.22
        assert all(mass["lo"] <= row[0] <= mass["hi"] for row in plan["rows"])
    if job_text is ISHIGAMI_JOB:
        # And the indices are Ishigami's (the analytic total indices), within 1.5 bootstrap
        # half-widths (N = 512 is small).
        assert len(merged["ST"]) == len(merged["ST_conf"]) == 3
        for got, conf, want in zip(merged["ST"], merged["ST_conf"], [0.5576, 0.4424, 0.2437]):
            assert abs(got - want) <= 1.5 * conf, (got, conf, want)


FLAKY = """\
import json, os, subprocess, sys
from pathlib import Path

# Runs the real quadform; the first eval of each shard then loses the second half of its rows
# and a cut-off line is left behind, as if the worker had been killed, and exits 3.
real = json.loads(os.environ["QUADFORM_REAL"])
args = sys.argv[1:]
done = subprocess.run([*real, *args])
if done.returncode != 0 or args[:2] != ["sensitivity", "eval"]:
    sys.exit(done.returncode)
shard = args[args.index("--shard") + 1].replace("/", "-of-")
out = Path(args[args.index("--out") + 1])
marker = Path(os.environ["QUADFORM_MARKERS"]) / f"failed-{shard}"
if marker.exists():
    sys.exit(0)
marker.touch()
lines = out.read_text().splitlines(keepends=True)
keep = lines[: 1 + (len(lines) - 1) // 2]
out.write_text("".join(keep) + '{"row": 1')
(marker.parent / f"kept-{shard}").write_text("".join(keep))
sys.exit(3)
"""


def test_scheduler_address_retries_and_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The workers' children inherit this environment.
    markers = tmp_path / "markers"
    markers.mkdir()
    flaky = tmp_path / "flaky.py"
    flaky.write_text(FLAKY)
    monkeypatch.setenv("QUADFORM_REAL", json.dumps(QUADFORM))
    monkeypatch.setenv("QUADFORM_MARKERS", str(markers))
    job, plan_path, plan = make_plan(tmp_path, ISHIGAMI_JOB)
    report = tmp_path / "report"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert len(cluster.workers) == 2
        done = subprocess.run(
            [
                sys.executable,
                str(DASK_DIR / "run_shards.py"),
                "--plan", str(plan_path),
                "--shards", "3",
                "--out-dir", str(tmp_path / "shards"),
                "--scheduler", cluster.scheduler_address,
                "--quadform", f"{sys.executable} {flaky}",
                "--report-dir", str(report),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
    assert done.returncode == 0, done.stderr
    assert sorted(m.name for m in markers.glob("failed-*")) == [f"failed-{k}-of-3" for k in (1, 2, 3)]
    paths = [tmp_path / "shards" / f"shard-{k}.jsonl" for k in (1, 2, 3)]
    check_shards(paths, 3, len(plan["rows"]))
    for k, path in enumerate(paths, start=1):
        kept = (markers / f"kept-{k}-of-3").read_text()
        assert path.read_text().startswith(kept), f"shard {k}: the resumed run rewrote its rows"
    assert json.loads((report / "report.json").read_text()) == single_machine(job, tmp_path)


def test_a_failing_shard_is_reported(tmp_path: Path) -> None:
    _, plan_path, _ = make_plan(tmp_path, ISHIGAMI_JOB)
    failing = [sys.executable, "-c", "import sys; print('no such plan', file=sys.stderr); sys.exit(5)"]
    with pytest.raises(RuntimeError, match=r"exited with 5: no such plan"):
        run_shards.run_shards(plan_path, 2, tmp_path / "shards", quadform=failing, workers=2, retries=0)
    # The real CLI refuses a shard spec outside the plan's count with exit 2, naming it.
    with pytest.raises(RuntimeError, match=r"exited with 2: .*shard"):
        run_shards.run_command(run_shards.eval_command(QUADFORM, plan_path, 3, 2, tmp_path / "x.jsonl"))
    assert run_shards.main(["--plan", str(plan_path), "--shards", "0", "--out-dir", str(tmp_path)]) == 1

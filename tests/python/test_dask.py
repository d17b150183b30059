"""tools/dask/run_shards.py on real Dask clusters (two worker processes on 127.0.0.1), with a
Python stand-in for `quadform sensitivity` (tools/dask/fake_quadform.py) that writes the same
JSONL shard format for Ishigami rows. Checks: the merged shards equal the single-process run and
the directly computed function, every row lands in its shard exactly once, failed shards are
retried and resume, and failures are reported."""

from __future__ import annotations

import json
import math
import random
import subprocess
import sys
from pathlib import Path

import pytest
from dask.distributed import LocalCluster

ROOT = Path(__file__).resolve().parents[2]
DASK_DIR = ROOT / "tools" / "dask"
FAKE = [sys.executable, str(DASK_DIR / "fake_quadform.py")]
sys.path.insert(0, str(DASK_DIR))
import run_shards  # noqa: E402


def ishigami(x1: float, x2: float, x3: float) -> float:
    """Independent of the stand-in: the textbook form with a = 7, b = 0.1."""
    return math.sin(x1) + 7.0 * math.sin(x2) ** 2 + 0.1 * x3**4 * math.sin(x1)


def make_plan(path: Path, rows: int = 47, seed: int = 3) -> dict:
    """A plan file with the fields the shard tools read (the Rust Plan has these and more)."""
    rng = random.Random(seed)
    plan = {
        "format": 1,
        "method": "sobol",
        "job_hash": f"python-test-{seed}",
        "outputs": ["y"],
        "factors": [{"name": f"x{i}", "lo": -math.pi, "hi": math.pi} for i in (1, 2, 3)],
        "rows": [[rng.uniform(-math.pi, math.pi) for _ in range(3)] for _ in range(rows)],
    }
    path.write_text(json.dumps(plan))
    return plan


def shard_rows(path: Path) -> list[int]:
    lines = path.read_text().splitlines()
    return [json.loads(line)["row"] for line in lines[1:]]


def single_process(plan_path: Path, tmp: Path) -> list:
    """The unsharded run: shard 1/1 in this process's child, then the stand-in's merge."""
    single = tmp / "single.jsonl"
    subprocess.run([*FAKE, "sensitivity", "eval", "--plan", str(plan_path), "--shard", "1/1", "--out", str(single)], check=True)
    report = tmp / "single.json"
    subprocess.run([*FAKE, "sensitivity", "analyze", "--plan", str(plan_path), "--out", str(report), str(single)], check=True)
    return json.loads(report.read_text())["outputs"]


def check_shards(paths: list[Path], n: int, total: int) -> None:
    for k, path in enumerate(paths, start=1):
        rows = shard_rows(path)
        assert sorted(rows) == list(range(k - 1, total, n)), f"shard {k} rows"
        assert len(rows) == len(set(rows)), f"shard {k} repeats a row"


def test_local_cluster_shards_merge_to_the_single_process_run(tmp_path: Path) -> None:
    plan_path = tmp_path / "plan.json"
    plan = make_plan(plan_path)
    report = tmp_path / "merged.json"
    paths = run_shards.run_shards(
        plan_path, 4, tmp_path / "shards", quadform=FAKE, workers=2, report=report
    )
    assert [p.name for p in paths] == [f"shard-{k}.jsonl" for k in range(1, 5)]
    check_shards(paths, 4, len(plan["rows"]))
    merged = json.loads(report.read_text())["outputs"]
    assert merged == single_process(plan_path, tmp_path)
    for y, x in zip(merged, plan["rows"]):
        assert y[0] == pytest.approx(ishigami(*x), rel=1e-12, abs=1e-12)


def test_scheduler_address_retries_and_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Every shard fails once half-way (the workers' children inherit this environment); Dask
    # retries it and the stand-in resumes from its file.
    markers = tmp_path / "markers"
    markers.mkdir()
    monkeypatch.setenv("FAKE_QUADFORM_FAIL_ONCE", str(markers))
    plan_path = tmp_path / "plan.json"
    plan = make_plan(plan_path, rows=60, seed=8)
    report = tmp_path / "merged.json"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        done = subprocess.run(
            [
                sys.executable,
                str(DASK_DIR / "run_shards.py"),
                "--plan", str(plan_path),
                "--shards", "3",
                "--out-dir", str(tmp_path / "shards"),
                "--scheduler", cluster.scheduler_address,
                "--quadform", " ".join(FAKE),
                "--report", str(report),
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert done.returncode == 0, done.stderr
    assert sorted(m.name for m in markers.iterdir()) == [f"failed-{k}-of-3" for k in (1, 2, 3)]
    paths = [tmp_path / "shards" / f"shard-{k}.jsonl" for k in (1, 2, 3)]
    check_shards(paths, 3, len(plan["rows"]))
    monkeypatch.delenv("FAKE_QUADFORM_FAIL_ONCE")
    assert json.loads(report.read_text())["outputs"] == single_process(plan_path, tmp_path)


def test_a_failing_shard_is_reported(tmp_path: Path) -> None:
    plan_path = tmp_path / "plan.json"
    make_plan(plan_path, rows=4)
    failing = [sys.executable, "-c", "import sys; print('no such plan', file=sys.stderr); sys.exit(5)"]
    with pytest.raises(RuntimeError, match=r"exited with 5: no such plan"):
        run_shards.run_shards(plan_path, 2, tmp_path / "shards", quadform=failing, workers=2, retries=0)
    assert run_shards.main(["--plan", str(plan_path), "--shards", "0", "--out-dir", str(tmp_path)]) == 1

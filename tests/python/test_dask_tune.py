"""`quadform tune --evaluator` with tools/dask/tune_batches.py on a Dask LocalCluster of two
worker processes on 127.0.0.1, against the same job run in one process.

Oracle: the single-process run of the same job (`quadform tune` without --evaluator). Where the
candidates' costs are computed must not change a bit of the search, so the trace, the
checkpoint, the evaluation records and the report (less its timings, paths and command line)
must be identical — also when a worker is killed in the middle of a batch (its chunk reruns on
the other worker) and when the run is stopped by its time limit and resumed, in this process
and on the cluster. The same for a job with a Pareto front (`objectives`, one batch per NSGA-II
generation), also over sampled plants (`[uncertainty]`): its pareto.json and front checkpoint
byte for byte, its report less the VOLATILE fields.

quadform is `$QUADFORM_BIN` (tests/run exports the release binary), else `cargo run --release`.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from dask.distributed import Client, LocalCluster

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "python"))
from helpers import quadform_cmd  # noqa: E402

QUADFORM = quadform_cmd()
RUNNER = ROOT / "tools" / "dask" / "tune_batches.py"

# Two free gains, 1 s runs: 3 swarm generations of 4 (12 evaluations), then Nelder–Mead (a
# start simplex of 3, then single steps) up to 22 evaluations.
JOB = """\
max_evals = 22
seed = 9
[training]
scenarios = ["nominal", "noise"]
seeds = [5]
duration = 1.0
[validation]
seeds = [7]
duration = 1.0
[solver]
particles = 4
pso_fraction = 0.6
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
"""

# Report fields that say how and how fast the run went, not what it found.
VOLATILE = {"wall_time_s", "search_time_s", "evaluations_per_second", "command", "threads", "files", "resumed_at"}

# Runs the real quadform; the first task of chunk 1 of the second swarm generation kills the Dask
# worker running it (its parent process) and leaves no result, so the scheduler reruns the chunk
# on the other worker. (The workers' environment is the cluster's: the settings are written in.)
KILLER = """\
import json, os, signal, subprocess, sys, time
from pathlib import Path

MARKERS = @MARKERS@
REAL = @REAL@

args = sys.argv[1:]
batch = Path(args[args.index("--evaluate-batch") + 1])
chunk = args[args.index("--chunk") + 1]
markers = Path(MARKERS)
first = json.loads(batch.read_text())["first"]
marker = markers / f"killed-{first}-{chunk.replace('/', '-of-')}"
if first == 4 and chunk.startswith("1/") and not marker.exists():
    marker.write_text(str(os.getppid()))
    os.kill(os.getppid(), signal.SIGKILL)
    time.sleep(5)
    sys.exit(1)
(markers / f"ran-{first}-{chunk.replace('/', '-of-')}-{os.getppid()}").touch()
sys.exit(subprocess.run([*REAL, *args]).returncode)
"""


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as c:
        assert c.scheduler_address.startswith("tcp://127.0.0.1:")
        yield c


def tune(job: Path, out: Path, *extra: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*QUADFORM, "tune", "--job", str(job), "--out", str(out), "--json", *extra],
        capture_output=True, text=True, timeout=300, env=env,
    )


def evaluator(cluster, *extra: str) -> str:
    return shlex.join([sys.executable, str(RUNNER), "--scheduler", cluster.scheduler_address, *extra])


def strip(v):
    """`v` less its VOLATILE fields, at any depth."""
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in VOLATILE}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def outcome(out: Path) -> dict:
    """What must be identical: the trace, checkpoint and evaluation records byte for byte, the
    report less its VOLATILE fields, tuned.toml less its reproduce-with line."""
    (trace,) = out.glob("trace-*.jsonl")
    (checkpoint,) = out.glob("checkpoint-*.bin")
    (records,) = out.glob("evaluations-*.bin")
    toml = [l for l in (out / "tuned.toml").read_text().splitlines() if "quadform tune" not in l]
    return {
        "trace": trace.read_bytes(),
        "checkpoint": checkpoint.read_bytes(),
        "records": records.read_bytes(),
        "report": strip(json.loads((out / "report.json").read_text())),
        "tuned.toml": toml,
    }


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> tuple[Path, dict]:
    tmp = tmp_path_factory.mktemp("local")
    job = tmp / "job.toml"
    job.write_text(JOB)
    done = tune(job, tmp / "out")
    assert done.returncode == 0, done.stderr
    return job, outcome(tmp / "out")


def test_cluster_run_is_the_local_run(cluster, local, tmp_path: Path) -> None:
    job, want = local
    out = tmp_path / "out"
    # What a killed driver of this job left: a stale chunk result, with a wrong cost.
    (out / "batches").mkdir(parents=True)
    stale = out / "batches" / f"batch-{want['report']['job_hash']}-12.chunk-1-of-2.jsonl"
    stale.write_text('{"eval": 12, "cost": 0.0}\n')
    done = tune(job, out, "--evaluator", evaluator(cluster))
    assert done.returncode == 0, done.stderr
    got = outcome(out)
    assert got["report"]["evaluations"] == 22
    assert got == want
    # The batches' files (and the leftover) are gone once their costs are read.
    assert list((out / "batches").iterdir()) == []


def test_a_worker_killed_mid_batch_changes_nothing(cluster, local, tmp_path: Path) -> None:
    job, want = local
    markers = tmp_path / "markers"
    markers.mkdir()
    killer = tmp_path / "killer.py"
    killer.write_text(KILLER.replace("@MARKERS@", repr(str(markers))).replace("@REAL@", repr(QUADFORM)))
    before = set(Client(cluster).scheduler_info()["workers"])
    done = tune(job, tmp_path / "out", "--evaluator", evaluator(cluster, "--quadform", f"{sys.executable} {killer}", "--task-threads", "1"))
    assert done.returncode == 0, done.stderr
    (killed,) = markers.glob("killed-*")
    assert killed.name == "killed-4-1-of-2"
    # The killed worker's chunk ran again, in another (living) worker process.
    reran = [m for m in markers.glob("ran-4-1-of-2-*")]
    assert len(reran) == 1 and reran[0].name.rsplit("-", 1)[1] != killed.read_text()
    assert outcome(tmp_path / "out") == want
    # The nanny has replaced the killed worker: two workers, one of them new.
    client = Client(cluster)
    client.wait_for_workers(2, timeout=60)
    assert set(client.scheduler_info()["workers"]) != before


def stop_on_cluster_then_here(job: Path, out: Path, cluster) -> list[int]:
    """Runs `job` into `out` on the cluster until a 1 µs time limit, then resumes it in this
    process under the same limit; each run must stop. The evaluation counts at the stops."""
    counts = []
    for extra in (
        ["--evaluator", evaluator(cluster), "--time-limit", "1e-6"],
        ["--resume", "--time-limit", "1e-6"],
    ):
        done = tune(job, out, *extra)
        assert done.returncode == 0, done.stderr
        stopped = json.loads(done.stdout)
        assert stopped["status"] == "stopped", stopped
        counts.append(stopped["evaluations"])
    return counts


def test_stopped_and_resumed_here_and_on_the_cluster_is_the_local_run(cluster, local, tmp_path: Path) -> None:
    job, want = local
    out = tmp_path / "out"
    # On the cluster until the time limit, one more iteration in this process, the rest on the
    # cluster again: the driver's checkpoint is the same whoever evaluated.
    counts = stop_on_cluster_then_here(job, out, cluster)
    assert 0 < counts[0] < counts[1] < 22, counts
    rest = tune(job, out, "--evaluator", evaluator(cluster), "--resume")
    assert rest.returncode == 0, rest.stderr
    assert json.loads(rest.stdout)["resumed_at"] == counts[1]
    assert outcome(out) == want


# The same runs with two objectives: 4 members, the initial population and 3 generations, one
# batch of 4 each (evaluations 0, 4, 8 and 12 on). The energy bound rules out part of the box
# (the unconstrained job ends elsewhere), so the violations that cross the wire steer it.
FRONT_FREE = JOB.replace("max_evals = 22\n", 'max_evals = 16\nobjectives = ["rmse", "effort.energy"]\n')
FRONT_JOB = FRONT_FREE + """\
[[constraints]]
figure = "effort.energy"
max = 5.2e6
"""


def front_outcome(out: Path) -> dict:
    """What must be identical for a front job: pareto.json and the front checkpoint byte for
    byte, the report less its VOLATILE fields, tuned.toml less its reproduce-with line."""
    (checkpoint,) = out.glob("front-*.bin")
    report = strip(json.loads((out / "report.json").read_text()))
    toml = [l for l in (out / "tuned.toml").read_text().splitlines() if "quadform tune" not in l]
    return {
        "pareto.json": (out / "pareto.json").read_bytes(),
        "checkpoint": checkpoint.read_bytes(),
        "report": report,
        "tuned.toml": toml,
    }


@pytest.fixture(scope="module")
def local_front(tmp_path_factory) -> tuple[Path, dict]:
    tmp = tmp_path_factory.mktemp("local-front")
    job = tmp / "job.toml"
    job.write_text(FRONT_JOB)
    done = tune(job, tmp / "out")
    assert done.returncode == 0, done.stderr
    got = front_outcome(tmp / "out")
    pareto = json.loads(got["pareto.json"])
    assert len(pareto["population"]) == 4 and pareto["generations"] == 3, pareto
    free = tmp / "free.toml"
    free.write_text(FRONT_FREE)
    done = tune(free, tmp / "free")
    assert done.returncode == 0, done.stderr
    unbound = json.loads((tmp / "free" / "pareto.json").read_text())
    assert [p["u"] for p in unbound["population"]] != [p["u"] for p in pareto["population"]]
    return job, got


def test_a_front_job_with_a_worker_killed_mid_generation_is_the_local_run(cluster, local_front, tmp_path: Path) -> None:
    job, want = local_front
    client = Client(cluster)
    client.wait_for_workers(2, timeout=60)
    markers = tmp_path / "markers"
    markers.mkdir()
    killer = tmp_path / "killer.py"
    killer.write_text(KILLER.replace("@MARKERS@", repr(str(markers))).replace("@REAL@", repr(QUADFORM)))
    out = tmp_path / "out"
    done = tune(job, out, "--evaluator", evaluator(cluster, "--quadform", f"{sys.executable} {killer}", "--task-threads", "1"))
    assert done.returncode == 0, done.stderr
    # The first generation after the initial population: its chunk 1 died with its worker and
    # ran again on the other one.
    (killed,) = markers.glob("killed-*")
    assert killed.name == "killed-4-1-of-2"
    reran = [m for m in markers.glob("ran-4-1-of-2-*")]
    assert len(reran) == 1 and reran[0].name.rsplit("-", 1)[1] != killed.read_text()
    # Every generation went to the cluster, each batch as all of its chunks once (as many as the
    # cluster had workers then: one while the killed worker was being replaced).
    chunks: dict[int, list[tuple[int, int]]] = {}
    for m in markers.glob("ran-*"):
        _, first, k, _, n, _ = m.name.split("-")
        chunks.setdefault(int(first), []).append((int(k), int(n)))
    assert sorted(chunks) == [0, 4, 8, 12], chunks
    for first, done_chunks in chunks.items():
        n = done_chunks[0][1]
        assert sorted(done_chunks) == [(k, n) for k in range(1, n + 1)], (first, done_chunks)
    assert front_outcome(out) == want
    assert list((out / "batches").iterdir()) == []
    client.wait_for_workers(2, timeout=60)


def test_a_front_job_over_sampled_plants_on_the_cluster_is_the_local_run(cluster, tmp_path: Path) -> None:
    # [uncertainty]: each task draws the job's plants again and scores each point's worst case
    # (on the heavier plant the energy bound holds nowhere, so every violation is positive and
    # the job ends infeasible: exit status 3, with everything written, on both sides).
    job = tmp_path / "job.toml"
    job.write_text(FRONT_JOB + """\
[uncertainty]
samples = 2
validation_samples = 1
[uncertainty.parameters]
"plant.m" = { relative = 0.1 }
""")
    done = tune(job, tmp_path / "local")
    assert done.returncode == 3, done.stderr
    assert "violates the job's constraints" in done.stderr, done.stderr
    assert len(json.loads(done.stdout)["robustness"]["training_samples"]) == 2, done.stdout
    want = front_outcome(tmp_path / "local")
    assert all(p["violation"] > 0 for p in json.loads(want["pareto.json"])["population"])
    done = tune(job, tmp_path / "cluster", "--evaluator", evaluator(cluster))
    assert done.returncode == 3, done.stderr
    assert front_outcome(tmp_path / "cluster") == want


def test_a_front_job_stopped_and_resumed_here_and_on_the_cluster_is_the_local_run(cluster, local_front, tmp_path: Path) -> None:
    job, want = local_front
    out = tmp_path / "out"
    counts = stop_on_cluster_then_here(job, out, cluster)
    # A time limit stops after the generation that passes it (1 µs: every generation does, so
    # the counts do not depend on how fast this machine evaluates one).
    assert counts == [8, 12], counts
    rest = tune(job, out, "--evaluator", evaluator(cluster), "--resume")
    assert rest.returncode == 0, rest.stderr
    assert json.loads(rest.stdout)["resumed_at"] == 12
    assert front_outcome(out) == want

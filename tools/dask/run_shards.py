#!/usr/bin/env python3
"""Run the shards of a quadform sensitivity plan on a Dask cluster, then analyse them (design §12).

Each shard k of N is one Dask task running

    QUADFORM sensitivity eval --plan PLAN --shard k/N --out OUT_DIR/shard-k.jsonl

on whichever worker the scheduler picks; when every shard has finished, the driver runs

    QUADFORM sensitivity analyze --plan PLAN --out REPORT_DIR --json OUT_DIR/shard-1.jsonl ...

on the client (REPORT_DIR gets report.json, report.md and the plot; the JSON is returned).
PLAN and OUT_DIR must be at the same path on every worker (a shared filesystem, or one
machine). A failed shard is retried (``--retries``); since a shard resumes from its own file, a
retry only evaluates the rows still missing.

QUADFORM is a command line, split like a shell would; default: ``$QUADFORM_BIN`` when set (the
release binary, as tests/run exports it), else
``cargo run --quiet --release --manifest-path <repo>/Cargo.toml -p quadform-tuner --bin quadform --``.
Without ``--scheduler`` a LocalCluster of ``--workers`` single-threaded worker processes on
127.0.0.1 is started for the run.

Example::

    quadform sensitivity plan job.toml --out plan.json
    python3 tools/dask/run_shards.py --plan plan.json --shards 16 --out-dir shards \\
        --scheduler tcp://scheduler:8786 --report-dir report
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import uuid
from pathlib import Path
from typing import Sequence


ROOT = Path(__file__).resolve().parents[2]


def default_quadform() -> list[str]:
    """``$QUADFORM_BIN`` if set, else ``cargo run`` of the release binary of this checkout."""
    binary = os.environ.get("QUADFORM_BIN")
    if binary:
        return [binary]
    return [
        "cargo", "run", "--quiet", "--release", "--manifest-path", str(ROOT / "Cargo.toml"),
        "-p", "quadform-tuner", "--bin", "quadform", "--",
    ]


def shard_path(out_dir: Path, k: int) -> Path:
    """The file of shard k (1-based) in out_dir."""
    return out_dir / f"shard-{k}.jsonl"


def eval_command(quadform: Sequence[str], plan: Path, k: int, n: int, out: Path) -> list[str]:
    """The command that evaluates shard k of n."""
    return [*quadform, "sensitivity", "eval", "--plan", str(plan), "--shard", f"{k}/{n}", "--out", str(out)]


def analyze_command(quadform: Sequence[str], plan: Path, shards: Sequence[Path], report_dir: Path) -> list[str]:
    """The command that merges the shard files, writes the report and prints it as JSON."""
    return [*quadform, "sensitivity", "analyze", "--plan", str(plan), "--out", str(report_dir), "--json", *map(str, shards)]


def run_command(cmd: list[str]) -> str:
    """Runs cmd here (on the client); returns its stdout, raises with its stderr when it fails."""
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    except subprocess.CalledProcessError as e:
        raise RuntimeError(failure(e)) from None


def failure(e: subprocess.CalledProcessError) -> str:
    """A one-paragraph message of a failed command, with its stderr."""
    return f"{shlex.join(e.cmd)} exited with {e.returncode}: {(e.stderr or '').strip()}"


def run_shards(
    plan: Path,
    shards: int,
    out_dir: Path,
    quadform: Sequence[str] | None = None,
    scheduler: str | None = None,
    workers: int = 2,
    retries: int = 2,
    report_dir: Path | None = None,
) -> tuple[list[Path], dict | list | None]:
    """Evaluates every shard on the cluster, then (with report_dir) analyses them. Returns the
    shard files in shard order and the analysis JSON (None without report_dir)."""
    from dask.distributed import Client, LocalCluster

    if shards < 1:
        raise ValueError(f"shards = {shards}: must be >= 1")
    quadform = list(quadform) if quadform is not None else default_quadform()
    plan = Path(plan).resolve()
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [shard_path(out_dir, k) for k in range(1, shards + 1)]

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        run = uuid.uuid4().hex[:12]  # task keys unique to this run on a long-lived scheduler
        # subprocess.run itself is the task (importable on every worker, nothing to ship);
        # check=True makes a failed shard raise on the worker, so Dask retries it.
        futures = [
            client.submit(
                subprocess.run,
                eval_command(quadform, plan, k, shards, path),
                capture_output=True,
                text=True,
                check=True,
                key=f"quadform-shard-{k}-of-{shards}-{run}",
                pure=False,
                retries=retries,
            )
            for k, path in zip(range(1, shards + 1), paths)
        ]
        try:
            client.gather(futures)
        except subprocess.CalledProcessError as e:
            raise RuntimeError(failure(e)) from None
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

    if report_dir is None:
        return paths, None
    return paths, json.loads(run_command(analyze_command(quadform, plan, paths, Path(report_dir))))


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--plan", required=True, type=Path, help="plan JSON (quadform sensitivity plan)")
    p.add_argument("--shards", required=True, type=int, help="number of shards N")
    p.add_argument("--out-dir", required=True, type=Path, help="directory of the shard-k.jsonl files")
    p.add_argument("--report-dir", type=Path, help="analyse into this directory after all shards finished")
    p.add_argument("--scheduler", help="Dask scheduler address; default: a LocalCluster on 127.0.0.1")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--retries", type=int, default=2, help="retries of a failed shard (default 2)")
    p.add_argument("--quadform", help="the quadform command line (default: $QUADFORM_BIN, else cargo run)")
    args = p.parse_args(argv)
    try:
        paths, _ = run_shards(
            args.plan,
            args.shards,
            args.out_dir,
            quadform=shlex.split(args.quadform) if args.quadform else None,
            scheduler=args.scheduler,
            workers=args.workers,
            retries=args.retries,
            report_dir=args.report_dir,
        )
    except (RuntimeError, ValueError, OSError) as e:
        print(f"run_shards: {e}", file=sys.stderr)
        return 1
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())

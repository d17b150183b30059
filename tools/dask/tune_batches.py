#!/usr/bin/env python3
"""Evaluate the batches of a quadform tuning run on a Dask cluster (design §11).

``quadform tune --evaluator COMMAND`` starts COMMAND once and keeps the search, its checkpoint
and its trace to itself; each batch of candidates (a swarm generation, a Nelder–Mead start
simplex, each later Nelder–Mead step, or a Pareto-front job's NSGA-II generation) comes as one
JSON line on standard input::

    {"batch": PATH, "first": N, "points": COUNT, "quadform": EXE, "cwd": DIR}

This runner splits the batch into chunks (one per worker thread of the cluster, at most one per
point), runs each chunk as one Dask task::

    QUADFORM tune --evaluate-batch PATH --chunk k/K --result PATH.chunk-k-of-K.jsonl

in DIR on whichever worker the scheduler picks, and answers one line on standard output,
``{"results": [FILE, ...]}`` in chunk order, or ``{"error": "why"}``. End of input ends it
(and the LocalCluster it started). The batch directory (in the run's --out) must be at the same
path on every worker: a shared filesystem, or one machine.

A chunk that exits non-zero is retried (``--retries``); a chunk whose worker dies is rerun on
another worker by the scheduler. A chunk's result file is written whole, so a rerun leaves one
file, and the driver checks that every point got exactly one cost of its job.

QUADFORM is the executable the driver names (its own), unless ``--quadform`` gives a command
line (split like a shell would). Without ``--scheduler`` a LocalCluster of ``--workers``
single-threaded worker processes on 127.0.0.1 is started.

Example::

    quadform tune --job job.toml --out run \\
        --evaluator "python3 tools/dask/tune_batches.py --scheduler tcp://scheduler:8786"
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
from typing import Sequence, TextIO


def chunk_path(batch: Path, k: int, n: int) -> Path:
    """The result file of chunk k (1-based) of n of a batch file."""
    return batch.with_name(f"{batch.stem}.chunk-{k}-of-{n}.jsonl")


def chunk_command(
    quadform: Sequence[str], batch: Path, k: int, n: int, result: Path, threads: int | None = None
) -> list[str]:
    """The command that evaluates chunk k of n of a batch (on `threads` threads, default all)."""
    cmd = [*quadform, "tune", "--evaluate-batch", str(batch), "--chunk", f"{k}/{n}", "--result", str(result)]
    return cmd if threads is None else [*cmd, "--threads", str(threads)]


def failure(e: subprocess.CalledProcessError) -> str:
    """A one-paragraph message of a failed command, with its stderr."""
    return f"{shlex.join(e.cmd)} exited with {e.returncode}: {(e.stderr or '').strip()}"


class Runner:
    """Evaluates batches on a Dask client."""

    def __init__(
        self,
        client,
        quadform: Sequence[str] | None = None,
        chunks: int | None = None,
        retries: int = 2,
        task_threads: int | None = None,
    ):
        if chunks is not None and chunks < 1:
            raise ValueError(f"chunks = {chunks}: must be >= 1")
        if task_threads is not None and task_threads < 1:
            raise ValueError(f"task_threads = {task_threads}: must be >= 1")
        if retries < 0:
            raise ValueError(f"retries = {retries}: must be >= 0")
        self.client = client
        self.quadform = list(quadform) if quadform is not None else None
        self.chunks = chunks
        self.retries = retries
        self.task_threads = task_threads
        self.run = uuid.uuid4().hex[:12]  # task keys unique to this runner on a shared scheduler

    def slots(self) -> int:
        """Worker threads of the cluster now (at least 1)."""
        return max(1, sum(self.client.nthreads().values()))

    def evaluate(self, request: dict) -> list[Path]:
        """Evaluates one batch; returns its chunks' result files in chunk order."""
        batch = Path(request["batch"])
        points = int(request["points"])
        if points < 1:
            raise ValueError(f"points = {points}: a batch holds at least one point")
        n = min(points, self.chunks or self.slots())
        quadform = self.quadform or [request["quadform"]]
        results = [chunk_path(batch, k, n) for k in range(1, n + 1)]
        # subprocess.run itself is the task (importable on every worker, nothing to ship);
        # check=True makes a failed chunk raise on the worker, so Dask retries it.
        futures = [
            self.client.submit(
                subprocess.run,
                chunk_command(quadform, batch, k, n, result, self.task_threads),
                capture_output=True,
                text=True,
                check=True,
                cwd=request["cwd"],
                key=f"quadform-tune-{request['first']}-chunk-{k}-of-{n}-{self.run}",
                pure=False,
                retries=self.retries,
            )
            for k, result in zip(range(1, n + 1), results)
        ]
        try:
            self.client.gather(futures)
        except subprocess.CalledProcessError as e:
            raise RuntimeError(failure(e)) from None
        return results

    def serve(self, requests: TextIO, answers: TextIO) -> None:
        """Answers every request line of `requests` on `answers` until end of input."""
        for line in requests:
            if not line.strip():
                continue
            try:
                answer = {"results": [str(p) for p in self.evaluate(json.loads(line))]}
            except Exception as e:  # every failure is the driver's to report
                answer = {"error": f"{type(e).__name__}: {e}"}
            answers.write(json.dumps(answer) + "\n")
            answers.flush()


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scheduler", help="Dask scheduler address; default: a LocalCluster on 127.0.0.1")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--chunks", type=int, help="tasks per batch (default: the cluster's worker threads)")
    p.add_argument("--retries", type=int, default=2, help="retries of a failed chunk (default 2)")
    p.add_argument("--quadform", help="the quadform command line the tasks run (default: the driver's)")
    p.add_argument("--task-threads", type=int, help="threads of each task's quadform (default: all cores)")
    args = p.parse_args(argv)
    from dask.distributed import Client, LocalCluster  # after the usage check: a slow import

    # Standard output carries the answers only, on a descriptor of its own that no child
    # process inherits; descriptor 1 (and whatever the cluster's processes print) goes to
    # standard error.
    sys.stdout.flush()
    answers = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    cluster = None
    try:
        if args.scheduler is None:
            if args.workers < 1:
                raise ValueError(f"--workers {args.workers}: must be >= 1")
            cluster = LocalCluster(
                n_workers=args.workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            client = Client(cluster)
        else:
            client = Client(args.scheduler)
        try:
            quadform = shlex.split(args.quadform) if args.quadform else None
            runner = Runner(
                client, quadform=quadform, chunks=args.chunks, retries=args.retries, task_threads=args.task_threads
            )
            runner.serve(sys.stdin, answers)
        finally:
            client.close()
    except (ValueError, OSError) as e:
        print(f"tune_batches: {e}", file=sys.stderr)
        return 1
    finally:
        if cluster is not None:
            cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())

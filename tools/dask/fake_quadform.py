#!/usr/bin/env python3
"""A stand-in for the `quadform sensitivity` commands, to test run_shards.py without the CLI.

It speaks the shard file format of quadform's sensitivity module (tuner/src/sensitivity/shard.rs)
for plans whose target is the Ishigami function (a = 7, b = 0.1):

    fake_quadform.py sensitivity eval --plan PLAN --shard k/N --out FILE
        appends {"row": i, "outputs": [y]} for the rows i with i mod N = k - 1 that FILE does not
        hold yet (after the header line {"job_hash", "shard", "shards", "rows"}), one flushed line
        per row; a truncated last line is dropped and its row evaluated again.
    fake_quadform.py sensitivity analyze --plan PLAN --out REPORT FILE...
        merges the files, refusing missing or repeated rows, and writes
        {"job_hash", "rows", "outputs": [[y] per row]} (a stand-in for the real analysis).

FAKE_QUADFORM_FAIL_ONCE=DIR makes the first eval of each shard stop after half its rows with
exit status 3 (marker files in DIR), to exercise retries and resume.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path


def ishigami(x1: float, x2: float, x3: float) -> float:
    s2 = math.sin(x2)
    return math.sin(x1) * (1.0 + 0.1 * x3**4) + 7.0 * s2 * s2


def read_shard(path: Path) -> tuple[dict | None, list[tuple[int, list[float]]], int]:
    """(header, rows, bytes of complete lines); a last line without newline is dropped."""
    if not path.exists():
        return None, [], 0
    data = path.read_bytes()
    complete = data[: data.rfind(b"\n") + 1]
    lines = complete.decode().splitlines()
    if not lines:
        return None, [], 0
    header = json.loads(lines[0])
    rows = []
    for line in lines[1:]:
        rec = json.loads(line)
        rows.append((rec["row"], rec["outputs"]))
    return header, rows, len(complete)


def evaluate(args: argparse.Namespace) -> int:
    plan = json.loads(Path(args.plan).read_text())
    k, n = (int(v) for v in args.shard.split("/"))
    out = Path(args.out)
    total = len(plan["rows"])
    header, rows, valid = read_shard(out)
    want = {"job_hash": plan["job_hash"], "shard": k, "shards": n, "rows": total}
    if header is None:
        out.write_text(json.dumps(want) + "\n")
    elif header != want:
        print(f"{out}: holds {header}, not {want}", file=sys.stderr)
        return 2
    else:
        with open(out, "r+b") as f:
            f.truncate(valid)
    done = {r for r, _ in rows}
    todo = [i for i in range(k - 1, total, n) if i not in done]
    fail_dir = os.environ.get("FAKE_QUADFORM_FAIL_ONCE")
    stop_after = None
    if fail_dir:
        marker = Path(fail_dir) / f"failed-{k}-of-{n}"
        if not marker.exists():
            marker.touch()
            stop_after = len(todo) // 2
    with open(out, "a") as f:
        for count, i in enumerate(todo):
            if stop_after is not None and count == stop_after:
                print(f"shard {k}/{n}: simulated failure after {count} rows", file=sys.stderr)
                return 3
            x = plan["rows"][i]
            f.write(json.dumps({"row": i, "outputs": [ishigami(*x)]}) + "\n")
            f.flush()
    return 0


def analyze(args: argparse.Namespace) -> int:
    plan = json.loads(Path(args.plan).read_text())
    total = len(plan["rows"])
    merged: list[list[float] | None] = [None] * total
    repeated = []
    for name in args.files:
        header, rows, _ = read_shard(Path(name))
        if header is None or header["job_hash"] != plan["job_hash"]:
            print(f"{name}: not a shard of this plan", file=sys.stderr)
            return 2
        for i, y in rows:
            if merged[i] is not None:
                repeated.append(i)
            merged[i] = y
    missing = [i for i, y in enumerate(merged) if y is None]
    if repeated or missing:
        print(f"missing rows {missing}, repeated rows {sorted(set(repeated))}", file=sys.stderr)
        return 2
    Path(args.out).write_text(json.dumps({"job_hash": plan["job_hash"], "rows": total, "outputs": merged}))
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="stand-in for quadform sensitivity eval/analyze")
    top = p.add_subparsers(dest="group", required=True)
    sens = top.add_parser("sensitivity").add_subparsers(dest="command", required=True)
    e = sens.add_parser("eval")
    e.add_argument("--plan", required=True)
    e.add_argument("--shard", required=True)
    e.add_argument("--out", required=True)
    a = sens.add_parser("analyze")
    a.add_argument("--plan", required=True)
    a.add_argument("--out", required=True)
    a.add_argument("files", nargs="+")
    args = p.parse_args(argv)
    return evaluate(args) if args.command == "eval" else analyze(args)


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""The link sweep of the README study: formation RMSE and minimum distance of the PID and the
fuzzy PID formation in the wind case, over the link delay (0 to 0.5 s, no loss) and the packet
loss (0 to 30 %, independent, no delay), each point the mean over seeds 1, 2 and 3 of a 30 s
run of `quadform simulate --json`.

Usage: tools/link_study.py [--out docs/study]   (environment: QUADFORM_BIN)
Writes sweep.csv and sweep.png into --out.
"""

import argparse
import csv
import json
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DELAYS = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
LOSSES = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3]
SEEDS = [1, 2, 3]
CONTROLLERS = ["pid", "fuzzy"]


def simulate(controller, delay, loss, seed):
    binary = os.environ.get("QUADFORM_BIN", str(ROOT / "target" / "release" / "quadform"))
    args = [binary, "simulate", "--json", "--set", "disturbance.kind=wind",
            "--set", f"controller={controller}", "--set", "duration=30",
            "--set", f"seed={seed}", "--set", f"formation.link.delay={delay}",
            "--set", f"formation.link.loss={loss}"]
    done = subprocess.run(args, capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def point(controller, delay, loss):
    reports = [simulate(controller, delay, loss, s) for s in SEEDS]
    rmse = [sum(r["aggregate"]["rmse"].values()) / 3 for r in reports]
    dmin = [r["formation"]["min_distance"] for r in reports]
    near = [r["formation"]["near_miss_time"] for r in reports]
    return {
        "controller": controller, "delay_s": delay, "loss": loss,
        "rmse_m": sum(rmse) / len(rmse), "min_distance_m": sum(dmin) / len(dmin),
        "lowest_min_distance_m": min(dmin), "near_miss_time_s": sum(near) / len(near),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "study"))
    out = Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for c in CONTROLLERS:
        rows += [dict(point(c, d, 0.0), sweep="delay") for d in DELAYS]
        rows += [dict(point(c, 0.0, p), sweep="loss") for p in LOSSES]
    fields = ["sweep", "controller", "delay_s", "loss", "rmse_m", "min_distance_m",
              "lowest_min_distance_m", "near_miss_time_s"]
    tmp = out / "sweep.csv.partial"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in fields})
    os.replace(tmp, out / "sweep.csv")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharey="row")
    for col, (sweep, key, label, scale) in enumerate(
            [("delay", "delay_s", "link delay (s)", 1), ("loss", "loss", "packet loss (%)", 100)]):
        for c, style in zip(CONTROLLERS, ["o-", "s-"]):
            pts = [r for r in rows if r["sweep"] == sweep and r["controller"] == c]
            x = [r[key] * scale for r in pts]
            name = "PID" if c == "pid" else "fuzzy PID"
            axes[0][col].plot(x, [r["rmse_m"] for r in pts], style, label=name)
            axes[1][col].plot(x, [r["min_distance_m"] for r in pts], style, label=name)
        axes[1][col].axhline(0.3, color="grey", lw=0.8, ls="--")
        axes[1][col].set_xlabel(label)
    axes[0][0].set_ylabel("formation RMSE (m)")
    axes[1][0].set_ylabel("minimum pair distance (m)")
    axes[0][0].legend()
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle("Wind case, 30 s, mean over seeds 1-3 (dashed: near-miss distance 0.3 m)")
    fig.tight_layout()
    tmp = out / "sweep.partial.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, out / "sweep.png")
    for r in rows:
        print(f"{r['sweep']:5} {r['controller']:5} d={r['delay_s']:.1f} loss={r['loss']:.2f} "
              f"rmse={r['rmse_m']:.4f} dmin={r['min_distance_m']:.4f} "
              f"lowest={r['lowest_min_distance_m']:.4f} near={r['near_miss_time_s']:.3f}")


if __name__ == "__main__":
    main()

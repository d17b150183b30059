#!/usr/bin/env python3
"""Simulate QuadFormation.fmu with fmpy and plot the formation.

    cargo run --release -p quadform-fmu --bin build-fmu      # writes target/fmu/*.fmu
    python examples/fmpy_formation.py [--fmu target/fmu/QuadFormation.fmu]
        [--controller fuzzy|pid] [--scenario nominal|noise|wind|wind-strong] [--seed 1]
        [--stop 60] [--out formation.png]

Plots the leader's and followers' altitude, the horizontal paths, the pair-distance errors
and the fuzzy gain scheduling of the z channel, and prints the final running MSE.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "QuadFormation.fmu"))
    p.add_argument("--controller", choices=["fuzzy", "pid"], default="fuzzy")
    p.add_argument("--scenario", choices=["nominal", "noise", "wind", "wind-strong"],
                   default="nominal")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--stop", type=float, default=60.0)
    p.add_argument("--out", default="formation.png")
    args = p.parse_args()

    md = read_model_description(args.fmu)
    n = next(int(v.start) for v in md.modelVariables if v.name == "formation.vehicles")
    uavs = [f"uav{i + 1}" for i in range(n)]
    pairs = [v.name for v in md.modelVariables if v.name.startswith("formation.pair")]
    outputs = ([f"{u}.{c}" for u in uavs for c in ("x", "y", "z")] + pairs
               + ["uav1.ref.z", "uav1.gain.z.kp", "uav1.gain.z.kd", "uav1.gain.z.ki",
                  "mse.x", "mse.y", "mse.z"])
    result = simulate_fmu(
        args.fmu,
        stop_time=args.stop,
        output_interval=0.01,
        start_values={"controller": args.controller, "disturbance.kind": args.scenario,
                      "seed": args.seed, "duration": args.stop},
        output=outputs,
    )
    t = result["time"]

    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    for u in uavs:
        ax[0, 0].plot(t, result[f"{u}.z"], label=u)
    ax[0, 0].plot(t, result["uav1.ref.z"], "k--", lw=0.8, label="leader target")
    ax[0, 0].set(xlabel="t [s]", ylabel="z [m]", title="Altitude")
    ax[0, 0].legend()
    for u in uavs:
        (line,) = ax[0, 1].plot(result[f"{u}.x"], result[f"{u}.y"], label=u)
        ax[0, 1].plot(result[f"{u}.x"][-1], result[f"{u}.y"][-1], "o", color=line.get_color())
    ax[0, 1].set(xlabel="x [m]", ylabel="y [m]", title="Horizontal paths (dot: end)",
                 aspect="equal")
    ax[0, 1].legend()
    for pname in pairs:
        ax[1, 0].plot(t, result[pname], label=pname.split(".")[1])
    ax[1, 0].set(xlabel="t [s]", ylabel="[m]", title="Pair distance errors")
    ax[1, 0].legend()
    for g in ("kp", "kd", "ki"):
        ax[1, 1].plot(t, result[f"uav1.gain.z.{g}"], label=g)
    ax[1, 1].set(xlabel="t [s]", title="UAV1 z-channel gains in effect")
    ax[1, 1].legend()
    fig.suptitle(f"QuadFormation: {args.controller}, {args.scenario}, seed {args.seed}")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")
    print("running MSE at t = {:.2f} s: x {:.6f}  y {:.6f}  z {:.6f} m^2".format(
        t[-1], result["mse.x"][-1], result["mse.y"][-1], result["mse.z"][-1]))


if __name__ == "__main__":
    main()

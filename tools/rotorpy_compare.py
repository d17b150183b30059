#!/usr/bin/env python3
"""Side-by-side speed of quadform and RotorPy on the same machine.

RotorPy (https://github.com/spencerfolk/rotorpy, `pip install rotorpy`) is a Python multirotor
simulator: its Multirotor integrates the 6-DOF rigid body with rotor dynamics and drag through
scipy's solve_ivp on every step, under its geometric SE(3) controller (Lee et al.). This script
runs it at 1 kHz (its recommended rate for that controller) on one vehicle taking a 1 m step in
x, y, z, and runs `quadform simulate` (three vehicles, the fuzzy PID, 1 ms physics step, the
paper study's 60 s so that process start-up is negligible), then prints both rates in vehicle-steps per second of wall time and their
ratio. The two do not solve the same equations (RotorPy has rotor lag and aerodynamic drag,
quadform the design's plant and a fuzzy cascade): the ratio says what a study costs in each
tool, not which model is better.

    python3 -m venv /tmp/rotorpy && /tmp/rotorpy/bin/pip install rotorpy   # measured with 3.0.0
    cargo build --release -p quadform-tuner --bin quadform
    /tmp/rotorpy/bin/python tools/rotorpy_compare.py [--seconds 10] [--repeats 3]
"""

import argparse
import os
import subprocess
import sys
import time

# One thread each: quadform simulate runs on one core, so RotorPy's numpy gets one too.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402


def rotorpy_rate(seconds: float, repeats: int) -> tuple[float, float]:
    """Best-of-`repeats` wall time of one RotorPy run and its vehicle-steps per second."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.wind.default_winds import NoWind

    rate = 1000
    best = float("inf")
    for _ in range(repeats):
        env = Environment(
            vehicle=Multirotor(quad_params),
            controller=SE3Control(quad_params),
            trajectory=HoverTraj(x0=np.array([1.0, 1.0, 1.0])),
            wind_profile=NoWind(),
            sim_rate=rate,
        )
        began = time.perf_counter()
        result = env.run(t_final=seconds, terminate=False, plot=False, animate_bool=False, verbose=False)
        best = min(best, time.perf_counter() - began)
        err = np.abs(result["state"]["x"][-1] - np.array([1.0, 1.0, 1.0])).max()
        if not err < 0.05:
            sys.exit(f"RotorPy did not settle on the step (final error {err:.3g} m)")
    return best, seconds * rate / best


def quadform_rate(binary: str, seconds: float, repeats: int) -> tuple[float, float]:
    """Best-of-`repeats` wall time of `quadform simulate` and its vehicle-steps per second."""
    dt = 0.001
    vehicles = 3
    best = float("inf")
    for _ in range(repeats):
        began = time.perf_counter()
        subprocess.run(
            [binary, "simulate", "--controller", "fuzzy", "--scenario", "nominal",
             "--duration", str(seconds), "--json"],
            check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - began)
    return best, seconds / dt * vehicles / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated time per RotorPy run, s")
    ap.add_argument("--repeats", type=int, default=3, help="runs per tool (the best counts)")
    ap.add_argument("--quadform", default=os.environ.get("QUADFORM_BIN", "target/release/quadform"))
    a = ap.parse_args()
    rp_wall, rp_rate = rotorpy_rate(a.seconds, a.repeats)
    qf_wall, qf_rate = quadform_rate(a.quadform, 60.0, a.repeats)
    print(f"RotorPy  SE3, 1 vehicle, 1 kHz, {a.seconds:g} s: {rp_wall:8.3f} s wall, {rp_rate:12.0f} vehicle-steps/s")
    print(f"quadform fuzzy PID, 3 vehicles, 1 kHz, 60 s: {qf_wall:8.3f} s wall, {qf_rate:12.0f} vehicle-steps/s")
    print(f"ratio (quadform / RotorPy): {qf_rate / rp_rate:.0f}x")


if __name__ == "__main__":
    main()

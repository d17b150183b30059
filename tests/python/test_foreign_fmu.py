"""`quadform tune` on a foreign Co-Simulation FMU: PiPlant (tests/fmu/pi_plant, C against the
FMI 2.0 headers), a PI controller on a first-order plant,

    dx/dt = -x/tau + (K/tau) u,   u = kp e + ki * integral(e),   e = r - x,

tuned over (kp, ki) for J = integral(e^2) + rho * integral(u^2) over 0..T on a unit step.

Oracles (none of them the project's code): fmpy validates the FMU and simulates it; scipy's
solve_ivp (DOP853, rtol 1e-12) integrates the same ODE; scipy.optimize.minimize (Nelder-Mead)
finds the optimum of the same cost. Two jobs:

- figures "integral_square" of e and u: the tuner integrates by the trapezoid rule over the
  communication points, so the oracle minimises the trapezoid rule over the same points of the
  exact trajectory;
- figures "final" of the FMU's own integral states ise and isu: the oracle minimises the exact
  integrals.

Budget: at most 600 evaluations (a swarm of 12 for 450, then Nelder-Mead to a simplex cost
spread of 1e-12; both jobs stopped near 510). Reached when written: |dkp| < 1.5e-5,
|dki| < 3.5e-5 and the cost within 1e-11 of the oracle's optimum (about 2e-11 relative);
asserted: 1e-4 on each gain and 1e-9 relative on the cost.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from helpers import quadform_cmd

ROOT = Path(__file__).resolve().parents[2]
TAU, K, R, T, H, RHO = 1.0, 2.0, 1.0, 10.0, 0.01, 0.1
BOUNDS = {"kp": (0.0, 10.0), "ki": (0.0, 5.0)}


@pytest.fixture(scope="module")
def pi_plant(tmp_path_factory):
    out = tmp_path_factory.mktemp("pi_plant") / "PiPlant.fmu"
    subprocess.run(["bash", str(ROOT / "tests/fmu/pi_plant/build.sh"), str(out)], check=True)
    return out


def trajectory(kp, ki, t):
    """e(t) and u(t) of the closed loop at the times t (scipy, state (x, integral of e))."""
    a = np.array([[-(1.0 + K * kp) / TAU, K * ki / TAU], [-1.0, 0.0]])
    b = np.array([K * kp * R / TAU, R])
    s = solve_ivp(lambda _, z: a @ z + b, (0.0, T), [0.0, 0.0], t_eval=t, method="DOP853",
                  rtol=1e-12, atol=1e-14)
    assert s.success
    e = R - s.y[0]
    return e, kp * e + ki * s.y[1]


def exact_cost(p):
    """The integrals themselves (quadrature states of the augmented ODE)."""
    kp, ki = p

    def f(_, z):
        x, xi, _, _ = z
        e = R - x
        u = kp * e + ki * xi
        return [(-x + K * u) / TAU, e, e * e, u * u]

    s = solve_ivp(f, (0.0, T), [0.0, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14)
    assert s.success
    return s.y[2, -1] + RHO * s.y[3, -1]


GRID = np.linspace(0.0, T, int(round(T / H)) + 1)


def trapezoid_cost(p):
    """The trapezoid rule over the communication points, as the tuner integrates."""
    e, u = trajectory(p[0], p[1], GRID)
    return np.trapezoid(e * e, GRID) + RHO * np.trapezoid(u * u, GRID)


def oracle(cost):
    m = minimize(cost, [3.0, 1.5], method="Nelder-Mead",
                 options={"xatol": 1e-10, "fatol": 1e-15, "maxiter": 10000})
    assert m.success, m
    for (lo, hi), x in zip(BOUNDS.values(), m.x):
        assert lo < x < hi, "the optimum is inside the search box"
    return m.x, m.fun


def job(fmu, figures):
    return f"""
backend = "fmu:{fmu}"
max_evals = 600
seed = 1

[solver]
nm_tolerance = 1e-12

[fmu]
stop_time = {T}
step = {H}

[fmu.params]
kp = [{BOUNDS['kp'][0]}, {BOUNDS['kp'][1]}]
ki = [{BOUNDS['ki'][0]}, {BOUNDS['ki'][1]}]

{figures}

[fmu.cases.step]
r = {R}
tau = {TAU}
K = {K}
"""


def tune(tmp_path, text):
    path = tmp_path / "job.toml"
    path.write_text(text)
    out = tmp_path / "out"
    done = subprocess.run(quadform_cmd() + ["tune", "--job", str(path), "--out", str(out),
                                            "--json"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report == json.loads((out / "report.json").read_text())
    assert report["kind"] == "fmu" and report["status"] == "finished"
    assert report["evaluations"] <= 600
    return report


def test_pi_plant_is_a_valid_fmi2_co_simulation_fmu(pi_plant):
    done = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate",
                           str(pi_plant)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "No problems found" in done.stdout
    import fmpy
    md = fmpy.read_model_description(str(pi_plant), validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation is not None


def test_pi_plant_integrates_the_ode(pi_plant):
    """fmpy's Co-Simulation run of the FMU against scipy's trajectory of the same ODE."""
    import fmpy
    kp, ki = 2.0, 1.2
    res = fmpy.simulate_fmu(str(pi_plant), stop_time=T, output_interval=0.05,
                            start_values={"kp": kp, "ki": ki}, output=["e", "u", "ise", "isu"])
    e, u = trajectory(kp, ki, res["time"])
    assert np.max(np.abs(res["e"] - e)) < 1e-10
    assert np.max(np.abs(res["u"] - u)) < 1e-10
    assert abs(res["ise"][-1] + RHO * res["isu"][-1] - exact_cost([kp, ki])) < 1e-10


def check(report, x, fun):
    best = report["best"]["params"]
    assert abs(best["kp"] - x[0]) < 1e-4, (best, x)
    assert abs(best["ki"] - x[1]) < 1e-4, (best, x)
    assert abs(report["best"]["cost"] - fun) <= 1e-9 * fun, (report["best"]["cost"], fun)
    assert report["at_bounds"] == []


def test_tuner_reaches_the_optimum_of_the_sampled_integrals(pi_plant, tmp_path):
    figures = """
[fmu.figures.ise]
variable = "e"
of = "integral_square"

[fmu.figures.effort]
variable = "u"
of = "integral_square"
weight = 0.1
"""
    report = tune(tmp_path, job(pi_plant, figures))
    x, fun = oracle(trapezoid_cost)
    check(report, x, fun)
    # The tuner's cost of its own point is the oracle's, to rounding.
    best = report["best"]["params"]
    assert abs(report["best"]["cost"] - trapezoid_cost([best["kp"], best["ki"]])) < 1e-10


def test_tuner_reaches_the_optimum_of_the_exact_integrals(pi_plant, tmp_path):
    figures = """
[fmu.figures.ise]
variable = "ise"
of = "final"

[fmu.figures.effort]
variable = "isu"
of = "final"
weight = 0.1
"""
    report = tune(tmp_path, job(pi_plant, figures))
    x, fun = oracle(exact_cost)
    check(report, x, fun)

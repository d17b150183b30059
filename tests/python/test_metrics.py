"""Step metrics (design §8) against python-control's step_info on the same samples.

The Rust side is `model/examples/step_info.rs`, which reads JSON cases {t, y, r} on stdin and
prints the StepInfo records; python-control is called exactly as design §8 prescribes:
step_info(y − y0, t − t0, yfinal = r − y0, SettlingTimeThreshold = 0.02,
RiseTimeLimits = (0.1, 0.9)).
"""

import json
import math
import subprocess
from pathlib import Path

import control
import numpy as np
import pytest

from helpers import rust_example

REPO = Path(__file__).resolve().parents[2]
DT = 1e-3
N_CASES = 7


def second_order(zeta, wn, duration):
    sys = control.tf([wn * wn], [1.0, 2.0 * zeta * wn, wn * wn])
    t = np.arange(round(duration / DT) + 1) * DT
    _, y = control.step_response(sys, T=t)
    return t, np.asarray(y, dtype=float)


def make_cases():
    rng = np.random.default_rng(7)
    cases = []
    for zeta, wn, y0, amp, t0, noise, duration in [
        (0.3, 4.0, 0.0, 1.0, 0.0, 0.0, 10.0),
        (0.7, 2.0, 0.0, 2.0, 0.0, 0.0, 10.0),
        (1.5, 3.0, 0.0, 1.0, 0.0, 0.0, 10.0),  # overdamped: no overshoot
        (0.2, 5.0, 1.5, -2.0, 20.0, 0.0, 8.0),  # negative step, late segment
        (0.4, 3.0, 0.0, 2.0, 0.0, 0.01, 10.0),  # noise: many band crossings
        (0.4, 3.0, -1.0, -1.0, 5.0, 0.03, 10.0),  # noise beyond the band: unsettled
        (0.05, 2.0, 0.0, 1.0, 0.0, 0.0, 6.0),  # barely damped: unsettled
    ]:
        t, unit = second_order(zeta, wn, duration)
        y = y0 + amp * unit + noise * rng.standard_normal(t.size)
        y[0] = y0
        cases.append({"t": (t + t0).tolist(), "y": y.tolist(), "r": y0 + amp})
    return cases


@pytest.fixture(scope="module")
def results():
    cases = make_cases()
    proc = subprocess.run(
        rust_example("step_info"),
        cwd=REPO,
        input=json.dumps(cases),
        capture_output=True,
        text=True,
        check=True,
    )
    infos = json.loads(proc.stdout)
    # One record per case, in order (zip below must not drop any).
    assert len(infos) == len(cases) == N_CASES
    return list(zip(cases, infos))


def test_cases_cover_settled_and_unsettled(results):
    settled = [info["settled"] for _, info in results]
    assert any(settled) and not all(settled)


@pytest.mark.parametrize("index", range(N_CASES))
def test_step_info_matches_python_control(results, index):
    """Oracle: python-control's step_info on the same samples."""
    case, ours = results[index]
    t = np.asarray(case["t"])
    y = np.asarray(case["y"])
    r = case["r"]
    y0 = y[0]
    ref = control.step_info(
        y - y0,
        t - t[0],
        yfinal=r - y0,
        SettlingTimeThreshold=0.02,
        RiseTimeLimits=(0.1, 0.9),
    )
    assert ours["rise_time"] == pytest.approx(ref["RiseTime"], abs=1e-9)
    assert ours["overshoot_pct"] == pytest.approx(ref["Overshoot"], rel=1e-12, abs=1e-12)
    length = t[-1] - t[0]
    if math.isnan(ref["SettlingTime"]):
        # python-control has no settling time when the last sample is outside the band.
        assert ours["settled"] is False
        assert ours["settling_time"] == pytest.approx(length, abs=1e-12)
    else:
        assert ours["settled"] is True
        assert ours["settling_time"] == pytest.approx(ref["SettlingTime"], abs=1e-9)
    window = t >= t[0] + 0.9 * length - 1e-9
    sse = np.mean(np.abs(r - y[window]))
    assert ours["steady_state_error"] == pytest.approx(sse, rel=1e-12)

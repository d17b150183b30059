"""examples/fmpy_formation.py runs: a broken example fails the suite.

The example is run as a user would, as a subprocess with this venv's python, on the FMU under
test, for 2 s. Oracles:
- fmpy's direct run of the same FMU with the same settings: the numbers the example prints must
  be that run's running MSE at the stop time (printed to 6 decimals);
- bounds from the definitions: the running MSE is the vehicle mean of (1/T)∫₀ᵀ e² dt
  (design §8.1); every vehicle starts at rest on the ground at its slot around the origin and
  is compared with its slot around the leader's target (1, 1, 2) (design §5), so
  e(0) = (1, 1, 2) m for every vehicle. No vehicle accelerates faster than its largest thrust
  allows, a = 4 k ω_max² / m (less g upwards; Table 2, design §2.4), so |e(t)| ≥ e0 − a t²/2
  and the MSE is at least e0² · 8 t*/(15 T), t* = √(2 e0 / a). Unless a vehicle overshoots by
  more than its initial error, it is at most e0²;
- the PNG the example writes, read back by matplotlib: the 12 × 8 in figure at 120 dpi the
  example sets, not a blank canvas.
"""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from matplotlib import image

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "fmpy_formation.py"
STOP = 2.0


def test_fmpy_formation_example_runs_and_prints_the_running_mse(formation, tmp_path):
    out = tmp_path / "formation.png"
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), "--fmu", formation, "--stop", str(STOP), "--controller",
         "fuzzy", "--scenario", "nominal", "--seed", "1", "--out", str(out)],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.strip().splitlines()
    assert lines[0] == f"wrote {out}", done.stdout
    m = re.fullmatch(r"running MSE at t = (\S+) s: x (\S+)  y (\S+)  z (\S+) m\^2", lines[1])
    assert m, lines[1]
    t_end, mse = float(m.group(1)), [float(v) for v in m.group(2, 3, 4)]
    assert t_end == pytest.approx(STOP, abs=0.005)

    # The same run, directly: the printed numbers are its MSE at the stop time (6 decimals).
    direct = simulate_fmu(formation, stop_time=STOP, output_interval=0.01,
                          start_values={"controller": "fuzzy", "disturbance.kind": "nominal",
                                        "seed": 1, "duration": STOP},
                          output=["mse.x", "mse.y", "mse.z"])
    assert len(direct) == round(STOP / 0.01) + 1
    for axis, printed in zip("xyz", mse):
        assert printed == pytest.approx(direct[f"mse.{axis}"][-1], abs=5e-7), axis
    # Bounds from the definitions (module docstring).
    m, k, w_max, g = 0.468, 2.980e-6, 1000.0, 9.81
    a_max = 4 * k * w_max ** 2 / m
    for printed, e0, a in zip(mse, (1.0, 1.0, 2.0), (a_max, a_max, a_max - g)):
        t_star = np.sqrt(2 * e0 / a)
        assert e0 * e0 * 8 * t_star / (15 * STOP) < printed <= e0 * e0, (printed, e0)

    # The figure: 12 x 8 inches at 120 dpi, four panels drawn (not a blank canvas).
    png = image.imread(str(out))
    assert png.shape[:2] == (960, 1440), png.shape
    assert np.std(png[..., :3]) > 0.05

"""quadform's given-data method `delta` against SALib's `delta` module on the same samples.

The samples and outputs are quadform's own: a Sobol plan of the Ishigami function (`quadform
sensitivity plan`), evaluated by `quadform sensitivity eval` (the JSONL shard holds every row's
output), and `quadform sensitivity analyze --method delta`, which analyses the plan's A and B rows
(2N independent points). SALib (pinned in requirements.txt, a test-only reference) then runs its
own estimators on exactly those X and Y. quadform implements the same estimator (Plischke,
Borgonovo & Smith 2013: equal-frequency classes in the ranks of x, Gaussian kernel densities with
Silverman's bandwidth on 100 output points, the trapezoidal rule, bias reduction by bootstrap),
so two kinds of agreement are checked:

- Exact, for what involves no random numbers: SALib's ``calc_delta(Y, Ygrid, X_i, m)`` (the
  plug-in delta-hat from all points) against quadform's ``delta_hat``, and SALib's
  ``sobol_first(Y, X_i, m)`` against quadform's given-data ``S1``. The arithmetic is the same up
  to the order of floating-point sums (scipy evaluates the kernels through a whitened
  Cholesky form), so they agree to rounding: |diff| < 1e-9.
- Statistical, for the bias-reduced delta: it averages over bootstrap resamples, and the two
  programs draw different resamples (ChaCha8 streams vs numpy's global generator). SALib 1.6's
  "raw" mode moreover computes its own delta-hat on one random resample rather than on the data,
  so its reported value, 2 d* - mean(d_b), carries about twice the resampling deviation of one
  bootstrap replicate: if sigma is the bootstrap standard deviation of delta-hat (quadform's
  half-width is 1.96 sigma at 95 %), the difference of the two reported deltas has a standard
  deviation of about 2 sigma. The test allows |delta_quadform - delta_SALib| <= 3 x quadform's
  95 % half-width (about 2.9 of those standard deviations: a chance failure below 1 % per index,
  and the seeds are fixed, so the outcome is deterministic), and requires the two half-widths to
  agree within a factor of 2 (both estimate the same sampling spread, each from 100 resamples,
  whose standard deviation is itself uncertain by about 7 %).

quadform is ``$QUADFORM_BIN`` (tests/run exports the release binary), else ``cargo run --release``.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from SALib.analyze import delta as salib_delta

from helpers import quadform_cmd

QUADFORM = quadform_cmd()
RESAMPLES = 100

SOBOL_JOB = f"""\
method = "sobol"
samples = 1024
seed = 21
bootstrap = {RESAMPLES}
[target]
function = "ishigami"
"""

# A design of delta's own over non-uniform factors: the given-data estimator takes any sample.
DELTA_JOB = f"""\
method = "delta"
samples = 3000
seed = 5
bootstrap = {RESAMPLES}
[target]
function = "ishigami"
[[factors]]
name = "x1"
distribution = "normal"
mean = 0.0
sd = 1.2
[[factors]]
name = "x2"
distribution = "triangular"
lo = -3.0
mode = 1.0
hi = 3.0
[[factors]]
name = "x3"
distribution = "discrete"
values = [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0]
"""


def quadform(*args: str) -> str:
    done = subprocess.run([*QUADFORM, *args], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"quadform {args} failed: {done.stderr}"
    return done.stdout


def given_data(tmp: Path, job_text: str) -> tuple[np.ndarray, np.ndarray, dict]:
    """Plans and evaluates the job, analyses it with delta; returns the sample X (the rows
    delta analysed), their outputs Y and quadform's delta report."""
    job = tmp / "job.toml"
    job.write_text(job_text)
    plan_path = tmp / "plan.json"
    quadform("sensitivity", "plan", str(job), "--out", str(plan_path))
    shard = tmp / "shard.jsonl"
    quadform("sensitivity", "eval", "--plan", str(plan_path), "--out", str(shard))
    report = json.loads(
        quadform("sensitivity", "analyze", "--method", "delta", "--plan", str(plan_path),
                 "--json", str(shard))
    )
    plan = json.loads(plan_path.read_text())
    rows = np.array(plan["rows"])
    outputs = {}
    for line in shard.read_text().splitlines()[1:]:
        rec = json.loads(line)
        outputs[rec["row"]] = rec["outputs"][0]
    y_all = np.array([outputs[i] for i in range(len(rows))])
    if plan["method"] == "sobol":
        # The A and B rows of every point: blocks of D + 2 rows, A first and B last.
        block = len(plan["factors"]) + 2
        sample = [i for j in range(plan["samples"]) for i in (j * block, j * block + block - 1)]
    else:
        sample = list(range(len(rows)))
    return rows[sample], y_all[sample], report


def salib_classes(n: int) -> np.ndarray:
    """SALib's class edges m for n points (as in delta.analyze)."""
    exp = 2.0 / (7.0 + np.tanh((1500.0 - n) / 500.0))
    classes = int(np.round(min(int(np.ceil(n**exp)), 48)))
    return np.linspace(0, n, classes + 1)


@pytest.mark.parametrize("job_text", [SOBOL_JOB, DELTA_JOB], ids=["sobol-design", "delta-design"])
def test_delta_matches_salib_on_the_same_samples(tmp_path: Path, job_text: str) -> None:
    x, y, ours = given_data(tmp_path, job_text)
    n, d = x.shape
    assert ours["method"] == "delta" and ours["samples"] == n
    m = salib_classes(n)
    assert ours["classes"] == len(m) - 1
    grid = np.linspace(np.min(y), np.max(y), 100)

    # Exact: the plug-in delta-hat and the class-mean S1 on all points.
    for i in range(d):
        assert abs(salib_delta.calc_delta(y, grid, x[:, i], m) - ours["delta_hat"][i]) < 1e-9
        assert abs(salib_delta.sobol_first(y, x[:, i], m) - ours["S1"][i]) < 1e-9

    # Statistical: the bias-reduced delta and its half-width, from SALib's estimator of the
    # "raw" mode (what delta.analyze reports as delta_raw; called directly, without the
    # balanced and step modes this comparison does not use).
    for i in range(d):
        np.random.seed(7 + i)
        want, want_conf, _ = salib_delta.bias_reduced_delta(
            y, grid, x[:, i], m, RESAMPLES, 0.95, n, "raw", None, ours["factors"][i],
            max(int(n * 0.005), 10),
        )
        got, conf = ours["delta"][i], ours["delta_conf"][i]
        assert abs(got - want) <= 3.0 * conf, (ours["factors"][i], got, conf, want, want_conf)
        assert 0.5 <= conf / want_conf <= 2.0, (ours["factors"][i], conf, want_conf)


def test_the_sobol_design_and_delta_agree_on_first_order(tmp_path: Path) -> None:
    # The given-data S1 of a Sobol design's A and B rows and the Saltelli S1 of the same plan
    # estimate the same index: within the sum of their half-widths. (Not to the closed form
    # 0.3139, 0.4424, 0 to better than the classes allow: averaging E[y | x2] over 12 classes
    # of x2 smooths 7 sin^2 x2, so the class-mean estimator is biased low, about 0.05 here.)
    _, _, ours = given_data(tmp_path, SOBOL_JOB)
    plan = tmp_path / "plan.json"
    shard = tmp_path / "shard.jsonl"
    sobol = json.loads(quadform("sensitivity", "analyze", "--plan", str(plan), "--json", str(shard)))
    for i, want in enumerate([0.3139, 0.4424, 0.0]):
        tol = ours["S1_conf"][i] + sobol["S1_conf"][i]
        assert abs(ours["S1"][i] - sobol["S1"][i]) <= tol
        assert abs(sobol["S1"][i] - want) <= 0.05

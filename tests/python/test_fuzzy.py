"""The Rust fuzzy system (design §3.1) against scikit-fuzzy.

The Rust side is `model/examples/fuzzy_eval.rs` (exact, closed-form centroid). The reference is
built here from the design document's formulas with scikit-fuzzy: input memberships with `fuzz.trapmf` at the
crisp point, Table 1 typed in again, min/min/max inference on a 60 001-point output universe
(step h = 1e-4), and `fuzz.defuzz(..., 'centroid')`.

Tolerance 1e-6, from the resolution of that universe: skfuzzy's centroid is exact for the linear
interpolant of the samples, which differs from the true aggregate only in cells holding a kink
off the grid. A kink with slope change Δ ≤ 2 costs at most Δh²/8 of area; an aggregate of five
clipped triangles has at most 28 kinks, so |ΔA| ≤ 7h² = 7e-8 and |ΔM| ≤ 3|ΔA| (|y| ≤ 3). With
width ≥ 1 some input term is ≥ ½ everywhere, so some rule fires at ≥ ½ and the area A ≥ ¾; the
centroid error is ≤ (|ΔM| + 2|ΔA|)/A ≈ 5e-7 < 1e-6. A second check runs scikit-fuzzy's own
`control` system on the paper configuration.
"""

import subprocess
from pathlib import Path

import numpy as np
import pytest
import skfuzzy as fuzz
from skfuzzy import control as ctrl

from helpers import rust_example

ROOT = Path(__file__).resolve().parents[2]
LABELS = ["NL", "NS", "Z", "PS", "PL"]
# Table 1: row = ė label, column = e label.
TABLE = [
    ["NL", "NL", "NS", "Z", "PS"],
    ["NL", "NS", "Z", "PS", "PL"],
    ["NS", "Z", "Z", "Z", "PS"],
    ["Z", "PS", "Z", "PS", "PL"],
    ["PS", "PL", "PS", "PL", "PL"],
]
Y = np.linspace(-3.0, 3.0, 60001)
OUT_MF = [fuzz.trimf(Y, [c - 1.0, c, c + 1.0]) for c in (-2.0, -1.0, 0.0, 1.0, 2.0)]
TOL = 1e-6


def rust_eval(points, args=()):
    """Runs the Rust example on `points` and returns an (n, 5) array e, de, kp, kd, alpha: one
    row per point, in order, echoing the point exactly (shortest round-trip floats)."""
    text = "e,de\n" + "".join(f"{e!r},{de!r}\n" for e, de in points)
    out = subprocess.run(
        [*rust_example("fuzzy_eval"), *args],
        input=text,
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=True,
        timeout=3600,
    ).stdout
    lines = out.strip().splitlines()
    assert lines[0] == "e,de,kp,kd,alpha"
    got = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert got.shape == (len(points), 5), (got.shape, len(points))
    assert np.array_equal(got[:, :2], np.array(points, dtype=float))
    return got


def input_shapes(centers, width, overlap, shift):
    """Design §3.1 shapes, written independently of the Rust code (|shift| ≤ 1: no repair)."""
    c = np.array(centers, dtype=float)
    g_min = np.diff(c).min()
    c[1:4] += shift * g_min / 2.0
    g = np.diff(c)
    top = (1.0 - overlap) / 2.0
    shapes = []
    for k in range(5):
        a, b = (-2.0, -2.0) if k == 0 else (c[k] - width * g[k - 1], c[k] - top * g[k - 1])
        cc, d = (2.0, 2.0) if k == 4 else (c[k] + top * g[k], c[k] + width * g[k])
        shapes.append([a, b, cc, d])
    return shapes


def output_shapes(centers):
    """Design §3.1 item 3, written independently: trimf [c_{k-1}, c_k, c_{k+1}] with the
    universe edges -3 and 3 as the outer feet."""
    v = [-3.0, *map(float, centers), 3.0]
    return [fuzz.trimf(Y, [v[k], v[k + 1], v[k + 2]]) for k in range(5)]


def reference(e, de, shapes, out_mf=OUT_MF):
    x = np.array([min(max(e, -2.0), 2.0)])
    v = np.array([min(max(de, -2.0), 2.0)])
    mu_e = [float(fuzz.trapmf(x, s)[0]) for s in shapes]
    mu_de = [float(fuzz.trapmf(v, s)[0]) for s in shapes]
    levels = np.zeros(5)
    for j in range(5):
        for i in range(5):
            k = LABELS.index(TABLE[j][i])
            levels[k] = max(levels[k], min(mu_de[j], mu_e[i]))
    agg = np.zeros_like(Y)
    for k in range(5):
        agg = np.fmax(agg, np.fmin(levels[k], out_mf[k]))
    return fuzz.defuzz(Y, agg, "centroid")


def grid_and_random(n_grid, n_random, seed):
    g = np.linspace(-2.1, 2.1, n_grid)
    pts = [(float(a), float(b)) for a in g for b in g]
    rng = np.random.default_rng(seed)
    pts += [tuple(map(float, p)) for p in rng.uniform(-2.3, 2.3, size=(n_random, 2))]
    return pts


def test_paper_system_matches_scikit_fuzzy():
    """Oracle: scikit-fuzzy (trapmf, fmin/fmax aggregation, defuzz centroid) on design §3.1."""
    pts = grid_and_random(15, 100, seed=1)  # 325 points, some outside [-2, 2] (clamped)
    assert len(pts) == 15 * 15 + 100
    got = rust_eval(pts)
    assert len(got) == len(pts)
    shapes = input_shapes([-2, -1, 0, 1, 2], 1.0, 1.0, 0.0)
    worst = 0.0
    for row in got:
        e, de, kp, kd, alpha = row
        assert kp == kd == alpha  # one shared table
        want = reference(e, de, shapes)
        worst = max(worst, abs(kp - want))
        assert abs(kp - want) < TOL, (e, de, kp, want)
    # The comparison really ran: skfuzzy's sampled centroid is never bit-identical everywhere.
    assert worst > 0.0


@pytest.mark.parametrize(
    "centers,width,overlap,shift",
    [
        ([-2, -1.3, -0.2, 0.9, 1.8], 1.0, 1.0, 0.7),
        ([-2, -1, 0, 1, 2], 1.6, 0.4, -1.0),
        ([-1.5, -0.5, 0.0, 0.5, 1.5], 2.5, 0.1, 0.3),
    ],
)
def test_width_overlap_shift_match_scikit_fuzzy(centers, width, overlap, shift):
    """Oracle: scikit-fuzzy, as above, on the design §3.1 shapes with width, overlap and shift."""
    pts = grid_and_random(7, 40, seed=2)
    assert len(pts) == 7 * 7 + 40
    args = ["--centers", ",".join(map(str, centers)), "--width", str(width), "--overlap", str(overlap)]
    args += ["--shift", str(shift)]
    got = rust_eval(pts, args)
    assert len(got) == len(pts)
    shapes = input_shapes(centers, width, overlap, shift)
    for e, de, kp, _, _ in got:
        want = reference(e, de, shapes)
        assert abs(kp - want) < TOL, (e, de, kp, want)


@pytest.mark.parametrize(
    "out_centers",
    [[-2.5, -1.2, 0.1, 0.7, 2.5], [-1.0, -0.5, 0.0, 0.5, 1.0], [-3.0, -2.0, -0.5, 1.0, 1.5]],
)
def test_moved_output_centers_match_scikit_fuzzy(out_centers):
    """Oracle: scikit-fuzzy, as above, with the output triangles built here from moved centers
    (every gap, the universe edges included, >= 0.5: slopes <= 2, so the 1e-6 tolerance
    argument above still holds)."""
    pts = grid_and_random(7, 40, seed=3)
    got = rust_eval(pts, ["--out-centers", ",".join(map(str, out_centers))])
    assert len(got) == len(pts)
    shapes = input_shapes([-2, -1, 0, 1, 2], 1.0, 1.0, 0.0)
    out_mf = output_shapes(out_centers)
    moved = 0
    for e, de, kp, _, _ in got:
        want = reference(e, de, shapes, out_mf)
        assert abs(kp - want) < TOL, (e, de, kp, want)
        moved += abs(want - reference(e, de, shapes)) > 1e-3
    # The moved centers do change the outputs (the comparison is not the paper's again).
    assert moved > len(pts) // 2


def test_paper_system_matches_skfuzzy_control():
    """scikit-fuzzy's own Mamdani engine (its interp_membership on a 0.001-step input universe is
    exact here: every vertex lies on the grid and the terms are linear in between)."""
    x = np.linspace(-2.0, 2.0, 4001)
    e = ctrl.Antecedent(x, "e")
    de = ctrl.Antecedent(x, "de")
    kp = ctrl.Consequent(Y, "kp", defuzzify_method="centroid")
    shapes = input_shapes([-2, -1, 0, 1, 2], 1.0, 1.0, 0.0)
    for var in (e, de):
        for label, s in zip(LABELS, shapes):
            var[label] = fuzz.trapmf(x, s)
    for label, mf in zip(LABELS, OUT_MF):
        kp[label] = mf
    rules = [ctrl.Rule(e[LABELS[i]] & de[LABELS[j]], kp[TABLE[j][i]]) for j in range(5) for i in range(5)]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
    pts = [(0.5, -1.5), (-0.5, 1.5), (1.25, 0.0), (1.5, 0.0), (-1.7, 0.3), (0.9, 1.9), (0.013, -0.77)]
    pts += [(-1.21, -1.99), (1.999, 0.2), (0.3, 0.4), (-0.6, -0.1), (1.1, -1.3)]
    got = rust_eval(pts)
    assert len(got) == len(pts) == 12
    for pe, pde, y, _, _ in got:
        sim.input["e"] = pe
        sim.input["de"] = pde
        sim.compute()
        assert abs(y - sim.output["kp"]) < TOL, (pe, pde, y, sim.output["kp"])

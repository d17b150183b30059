"""Golden outputs (a regression test): every case of tests/golden/golden.py reproduces its
committed files bit for bit. tests/golden/regenerate rewrites them when a change is meant to
alter results."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "golden"))
import golden  # noqa: E402


def test_every_case_has_committed_files():
    committed = {p.relative_to(golden.DATA).parts[0] for p in golden.DATA.rglob("*")
                 if p.is_file()}
    assert committed >= {"simulate", "paper", "headline", "tune", "sensitivity", "fmu"}


@pytest.mark.parametrize("case", list(golden.cases()))
def test_golden_case_is_unchanged(case):
    problems = golden.compare(case)
    assert not problems, "\n".join(problems)


def _number(cell):
    return float(cell.strip().replace("−", "-"))


def _headline_rows():
    """The rows of the README's headline table, keyed by (case, axis)."""
    text = (golden.ROOT / "README.md").read_text()
    start = text.index("## Results: the paper study")
    rows = {}
    for line in text[start:].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 8 and cells[1] in {"x", "y", "z"}:
            rows[(cells[0], cells[1])] = [_number(c) for c in cells[2:]]
        elif rows and not line.startswith("|"):
            break
    return rows


def test_readme_headline_table_quotes_the_regression_file():
    """The README's headline table (ours and the paper's RMSE, both improvements) equals the
    committed `quadform paper --seeds 5 --preset paper --json` output at the printed precision,
    so a regenerated regression file cannot leave the published numbers behind. A consistency
    check between two committed files, not an oracle."""
    report = json.loads((golden.DATA / "headline" / "paper-seeds5.json").read_text())
    rows = _headline_rows()
    assert len(rows) == 9, f"expected 3 cases × 3 axes in the README table, found {sorted(rows)}"
    for (case, axis), (fz, pid, imp, pfz, ppid, pimp) in rows.items():
        ours = report["runs"][case]
        paper = report["paper"][case]
        got = [ours["fuzzy"]["rmse"][axis], ours["pid"]["rmse"][axis],
               report["improvement_pct"][case]["rmse"][axis],
               paper["fuzzy"]["rmse"][axis], paper["pid"]["rmse"][axis]]
        got.append(100 * (got[4] - got[3]) / got[4])
        want = [fz, pid, imp, pfz, ppid, pimp]
        for name, w, g, digits in zip(
                ["RMSE fuzzy", "RMSE PID", "improvement", "paper fuzzy", "paper PID",
                 "paper improvement"], want, got, [4, 4, 1, 4, 4, 1]):
            assert round(g, digits) == w, f"README {case} {axis} {name}: {w}, report {g:.6f}"


def test_readme_headline_step_sentence_quotes_the_regression_file():
    """The README's nominal z-step sentence (rise, overshoot, settling) equals the committed
    regression file at the printed precision. A consistency check, not an oracle."""
    report = json.loads((golden.DATA / "headline" / "paper-seeds5.json").read_text())
    text = (golden.ROOT / "README.md").read_text()
    step = {c: report["runs"]["nominal"][c]["z_step"] for c in ("fuzzy", "pid")}
    sentence = (f"rise {step['fuzzy']['rise_time']:.2f} s (fuzzy) vs {step['pid']['rise_time']:.2f} s "
                f"(PID), overshoot {step['fuzzy']['overshoot_pct']:.1f} % vs\n"
                f"{step['pid']['overshoot_pct']:.1f} %, settling {step['fuzzy']['settling_time']:.1f} s "
                f"vs {step['pid']['settling_time']:.1f} s")
    assert sentence in text, f"README does not say: {sentence!r}"

"""Golden outputs (a regression test): every case of tests/golden/golden.py reproduces its
committed files bit for bit. tests/golden/regenerate rewrites them when a change is meant to
alter results."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "golden"))
import golden  # noqa: E402


def test_every_case_has_committed_files():
    committed = {p.relative_to(golden.DATA).parts[0] for p in golden.DATA.rglob("*")
                 if p.is_file()}
    assert committed >= {"simulate", "paper", "tune", "sensitivity", "fmu"}


@pytest.mark.parametrize("case", list(golden.cases()))
def test_golden_case_is_unchanged(case):
    problems = golden.compare(case)
    assert not problems, "\n".join(problems)

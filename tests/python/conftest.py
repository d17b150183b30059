"""Fixtures shared by the FMU tests (test_fmu.py, test_plant_reference.py, test_example.py).

The FMUs come from $QUADFORM_FMU_DIR if set (tests/run builds them once), otherwise from
`cargo run --release -p quadform-fmu --bin build-fmu -- --out <tmp>`.
"""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    env = os.environ.get("QUADFORM_FMU_DIR")
    if env:
        return Path(env)
    out = tmp_path_factory.mktemp("fmu")
    subprocess.run(
        ["cargo", "run", "--quiet", "--release", "-p", "quadform-fmu", "--bin", "build-fmu",
         "--", "--out", str(out)],
        cwd=ROOT, check=True)
    return out


@pytest.fixture(scope="session")
def formation(fmu_dir):
    path = fmu_dir / "QuadFormation.fmu"
    assert path.is_file(), f"{path} is missing"
    return str(path)


@pytest.fixture(scope="session")
def plant(fmu_dir):
    path = fmu_dir / "QuadPlant.fmu"
    assert path.is_file(), f"{path} is missing"
    return str(path)


"""The formation as an FMU Manipulation Toolbox container (fmucontainer, sequential mode) built
from the description build-fmu writes (QuadFormationSystem.json), run in fmpy at sim.dt.

Oracles: fmpy's validator for the container's form; for its trajectories QuadFormation.fmu (a
form-equivalence oracle: the closed loop built from the same Rust components). The sequential
container takes the FMUs in the description's order and, per FMU, sets its inputs, steps it and
reads its outputs: the schedule of composition.py's Gauss-Seidel master, under which the
controllers' and the wind's outputs after their step from t are what they apply over
[t, t + h]. So it must be bit-identical to QuadFormation.fmu: every vehicle's states at every
point, and its motor commands one point later (the container exposes at t_k+1 what the
controller applied over [t_k, t_k+1], QuadFormation at t_k). The parallel container is checked
against composition.py's Jacobi schedule. All of these can fail: a wrong wiring, start value or
order in the description changes the bits.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from composition import MOTORS, STATES, ScheduledFormation
from test_composition import formation_run

STOP = 3.0
VEHICLES = 3
MODELS = ("QuadPlant", "QuadController", "QuadWind")


def case_settings(kind, controller):
    """The scenario settings of a case (as test_composition.py's)."""
    settings = {"controller": controller, "disturbance.kind": kind}
    if kind == "wind":
        settings["disturbance.wind.gust.start"] = 1.0
    return settings


def scenario(formation, settings):
    """QuadFormation's plant settings, step and seed with `settings` over them: what every
    instance of the system is given (each the parameters its FMU has)."""
    md = read_model_description(formation)
    start = {v.name: v.start for v in md.modelVariables}
    plant = {k: (v if v in ("paper", "full") else float(v)) for k, v in start.items()
             if k.startswith("plant.") and v is not None and k != "plant.tau_m"}
    return {**plant, "sim.dt": float(start["sim.dt"]), "seed": int(start["seed"]), **settings}


def build_container(fmu_dir, workdir, settings, mode="sequential"):
    """fmucontainer on build-fmu's description, with `settings` added as start values of
    every instance whose FMU has them; `mode` "parallel" turns sequential scheduling off.
    Returns the container's path."""
    workdir.mkdir(parents=True, exist_ok=True)
    for m in MODELS:
        shutil.copy(fmu_dir / f"{m}.fmu", workdir)
    desc = json.loads((fmu_dir / "QuadFormationSystem.json").read_text())
    for instance in desc["fmu"]:
        md = read_model_description(str(workdir / desc["path"][instance]))
        names = {v.name for v in md.modelVariables if v.causality == "parameter"}
        desc["start"] += [[instance, k, str(v)] for k, v in settings.items() if k in names]
    desc["sequential"] = mode == "sequential"
    desc["name"] = f"system-{mode}.fmu"
    (workdir / "system.json").write_text(json.dumps(desc))
    tool = Path(sys.executable).parent / "fmucontainer"
    r = subprocess.run([str(tool), "-fmu-directory", str(workdir), "-container", "system.json"],
                       capture_output=True, text=True)
    path = workdir / desc["name"]
    assert r.returncode == 0 and path.is_file(), r.stdout + r.stderr
    return path


def container_run(path, stop, h):
    """The container stepped at `h`: per vehicle its exposed states and motor commands."""
    md = read_model_description(str(path))
    vars_ = {v.name: v for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="system")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=stop)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    groups = {"states": STATES, "motors": MOTORS}
    vrs = [{g: [vars_[f"uav{i + 1}.{n}"].valueReference for n in names]
            for g, names in groups.items()} for i in range(VEHICLES)]
    steps = int(round(stop / h))
    out = [{g: np.zeros((steps + 1, len(names))) for g, names in groups.items()}
           for _ in range(VEHICLES)]
    for k in range(steps + 1):
        for i in range(VEHICLES):
            for g in groups:
                out[i][g][k] = fmu.getReal(vrs[i][g])
        if k < steps:
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    fmu.terminate()
    fmu.freeInstance()
    return out


def first_difference(a, b):
    """The first row where `a` and `b` differ in a bit, or None."""
    same = (a.view(np.uint64) == b.view(np.uint64)).all(axis=1)
    return None if same.all() else int(np.argmin(same))


def test_container_validates(fmu_dir, formation, tmp_path):
    path = build_container(fmu_dir, tmp_path, case_settings("nominal", "pid"))
    assert validate_fmu(str(path)) == []


@pytest.mark.parametrize("kind", ["nominal", "noise", "wind"])
@pytest.mark.parametrize("controller", ["pid", "fuzzy"])
def test_sequential_container_is_bit_identical_to_quadformation(fmu_dir, formation, tmp_path,
                                                                 kind, controller):
    settings = scenario(formation, case_settings(kind, controller))
    h = settings["sim.dt"]
    reference, _, _ = formation_run(formation, case_settings(kind, controller), STOP, h)
    container = container_run(build_container(fmu_dir, tmp_path, settings), STOP, h)
    for i in range(VEHICLES):
        k = first_difference(container[i]["states"], reference[i]["states"])
        assert k is None, f"uav{i + 1} states: container and QuadFormation differ first at step {k}"
        k = first_difference(container[i]["motors"][1:], reference[i]["motors"][:-1])
        assert k is None, (f"uav{i + 1} motors: the container's at step {k + 1} differ from "
                           f"QuadFormation's at step {k}")
    # The run went somewhere: the leader climbed towards the step reference.
    assert container[0]["states"][-1][2] > 0.5


def test_parallel_container_is_the_jacobi_schedule(fmu_dir, formation, tmp_path):
    """The container's default (parallel) mode against the Jacobi schedule of
    ScheduledFormation: the same bits, so the Jacobi figures of test_jacobi.py are what the
    parallel container costs."""
    settings = scenario(formation, case_settings("wind", "fuzzy"))
    h = settings["sim.dt"]
    _, slots, _ = formation_run(formation, {}, 0.0, h)
    container = container_run(build_container(fmu_dir, tmp_path, settings, "parallel"), STOP, h)
    model = ScheduledFormation(fmu_dir, settings, slots).run(STOP, h, "jacobi")
    for i in range(VEHICLES):
        for g in ("states", "motors"):
            k = first_difference(container[i][g], model[i][g])
            assert k is None, f"uav{i + 1} {g}: first differ at step {k}"

"""The formation as an FMU Manipulation Toolbox container (fmucontainer, sequential mode) built
from the description build-fmu writes (QuadFormationSystem.json), run in fmpy at sim.dt.

Oracles: fmpy's validator for the container's form; for its trajectories, composition.py's
ScheduledFormation under the "sequential" schedule, a model of the container's scheduling as
its source states it (per FMU in order: set inputs, step, read outputs), must equal the
container bit for bit. That schedule is not the Gauss-Seidel master's of test_composition.py
(which reads every FMU at t before stepping any): a plant sees its controller's outputs after
the controller stepped to t + h, i.e. at a control instant the next update, computed from the
state at t, one step early. So the container cannot reproduce QuadFormation.fmu (a
form-equivalence oracle built from the same Rust components); the test measures the
difference, asserts where it first appears (the first control instant after t = 0, where the
early update first reaches a plant; with wind the first step, as a plant gets the wind after the
wind FMU's step), and prints it (README, "Composing FMUs"). All of these
can fail: a wrong wiring, start value or order in the description changes the bits.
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
def test_sequential_container_is_its_schedule_not_gauss_seidel(fmu_dir, formation, tmp_path,
                                                                kind, controller):
    settings = scenario(formation, case_settings(kind, controller))
    h = settings["sim.dt"]
    reference, slots, md = formation_run(formation, case_settings(kind, controller), STOP, h)
    period = float({v.name: v.start for v in md.modelVariables}["ctrl.period"])
    container = container_run(build_container(fmu_dir, tmp_path, settings), STOP, h)
    model = ScheduledFormation(fmu_dir, settings, slots).run(STOP, h, "sequential")
    worst = 0.0
    for i in range(VEHICLES):
        for g in ("states", "motors"):
            k = first_difference(container[i][g], model[i][g])
            assert k is None, (f"uav{i + 1} {g}: container and its schedule differ first at "
                               f"step {k}")
        pos_c, pos_r = container[i]["states"][:, :3], reference[i]["states"][:, :3]
        if i == 0:
            # The leader's path is QuadFormation's up to the first control instant after 0,
            # where the early update first moves it; with wind, from the first step on (the
            # plant gets the wind the wind FMU gives after its step, at t + h).
            first = 1 if kind == "wind" else round(period / h)
            assert first_difference(pos_c, pos_r) == first
        worst = max(worst, float(np.abs(pos_c - pos_r).max()))
    assert worst > 0.0
    print(f"\nsequential container vs QuadFormation, {controller} {kind}: "
          f"max |position difference| = {worst:.3e} m")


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

"""The formation composed of FMUs against the monolithic QuadFormation.fmu.

Three QuadPlant.fmu, three QuadController.fmu and a QuadWind.fmu under the plain Gauss-Seidel
master of composition.py (leader controller, follower controllers, wind, plants; communication
step sim.dt)
must give, at every communication point t_k, the very numbers QuadFormation.fmu gives for the
same scenario: every vehicle's 12 states, and the motor commands, setpoint and scheduled gains
of the update at t_k (which the controller FMU shows after its step from t_k), bit for bit, in
the nominal, noise and wind cases and with a delayed, lossy leader link, under both
controllers.

This is an equivalence test of two shapes of the same model, not an oracle of its physics
(test_plant_reference.py is that). It can fail: any difference in the controller's timing, the
sensor-noise, force and turbulence streams, the plant's step or the order of evaluation shows
as a differing bit.
"""

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from composition import GAINS, MOTORS, SETPOINT, STATES, ComposedFormation

STOP = 3.0
VEHICLES = 3


def formation_run(path, settings, stop, h):
    """QuadFormation.fmu stepped at `h`: per vehicle the same arrays as the composed run,
    and the slots (x, y at t = 0)."""
    md = read_model_description(path)
    vars_ = {v.name: v for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="formation")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=stop)
    for name, v in settings.items():
        var = vars_[name]
        if var.type == "String":
            fmu.setString([var.valueReference], [v])
        elif var.type == "Integer":
            fmu.setInteger([var.valueReference], [int(v)])
        else:
            fmu.setReal([var.valueReference], [float(v)])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    groups = {"states": STATES, "motors": MOTORS, "setpoint": SETPOINT, "gains": GAINS}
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
    slots = [(o["states"][0][0], o["states"][0][1]) for o in out]
    return out, slots, md


@pytest.mark.parametrize("kind", ["nominal", "noise", "wind", "noise+link"])
@pytest.mark.parametrize("controller", ["pid", "fuzzy"])
def test_composed_system_is_bit_identical_to_quadformation(fmu_dir, formation, kind, controller):
    settings = {"controller": controller, "disturbance.kind": kind.split("+")[0]}
    if kind == "noise+link":
        # A delayed, lossy, bursty leader link (each follower its own loss stream).
        settings.update({"formation.link.delay": 0.01, "formation.link.period": 0.004,
                         "formation.link.loss": 0.3, "formation.link.burst": 2.0})
    if kind == "wind":
        # The gust (default at 20 s) blows within the run, over the climb.
        settings["disturbance.wind.gust.start"] = 1.0
    md = read_model_description(formation)
    start = {v.name: v.start for v in md.modelVariables}
    h = float(start["sim.dt"])
    reference, slots, md = formation_run(formation, settings, STOP, h)
    # The plant settings the scenario has, for the plants (QuadPlant takes the same names).
    plant_settings = {k: (v if v in ("paper", "full") else float(v))
                      for k, v in start.items() if k.startswith("plant.") and v is not None
                      and k != "plant.tau_m"}
    scenario = {**plant_settings, "sim.dt": h, "seed": int(start["seed"]), **settings}
    composed = ComposedFormation(fmu_dir, scenario,
                                 slots).run(STOP, h)
    for i in range(VEHICLES):
        for g in ("states", "motors", "setpoint", "gains"):
            # The updates exist at the points a step starts from (all but the last).
            rows = slice(None) if g == "states" else slice(0, -1)
            a, b = composed[i][g][rows], reference[i][g][rows]
            same = (a.view(np.uint64) == b.view(np.uint64)).all(axis=1)
            if not same.all():
                k = int(np.argmin(same))
                pytest.fail(f"uav{i + 1} {g} first differ at t = {k * h} s (step {k}): "
                            f"composed {a[k].tolist()} vs QuadFormation {b[k].tolist()}")
    # The run went somewhere: the leader climbed towards the step reference.
    assert composed[0]["states"][-1][2] > 0.5

"""What a Jacobi master costs: the formation system (composition.py's wiring) under the Jacobi
schedule (every FMU gets the outputs read at the previous communication point, all step
together), against QuadFormation.fmu. A plant then steps from t with the motor commands and
wind its controller and QuadWind made for the step before: at each control instant one
communication step of the old command. A follower's controller gets the leader controller's
measured pose as it was after the leader's step to t, which holds the update of the instant
before: the leader's measurement one control period late, whatever the step.

The Jacobi schedule is composition.py's ScheduledFormation "jacobi", which test_container.py
shows is bit for bit FMU Manipulation Toolbox's parallel container. The reference is
QuadFormation.fmu stepped at sim.dt (a form-equivalence oracle: the closed loop built from the
same Rust components, which the Gauss-Seidel master reproduces bit for bit). The figure is the
largest distance between a vehicle's position in the two over the run. QuadWind accepts only
the communication step sim.dt (its process moves once per physics step from the leader's
altitude at the step's start; checked here) and QuadController only divisors of its period, so
the step is varied with sim.dt itself: h = sim.dt = 1, 2, 5 and 10 ms under a 10 ms controller
period, each against QuadFormation at the same sim.dt (the same closed loop on that grid),
and at the default 2 ms period h = sim.dt = 1 ms. What must hold, and can fail: the delay
costs something at every step (the difference is not zero); in the nominal case the cost grows
with the step, and the leader's (whose only delay is the command's one step) shrinks in
proportion to it. With wind each sim.dt draws its own turbulence, so there the figures are
reported, not compared across steps. The figures are printed (README, "Composing FMUs").
"""

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from composition import ScheduledFormation
from test_composition import formation_run
from test_container import case_settings, scenario

STOP = 3.0
VEHICLES = 3
STEPS = {0.002: [0.0005, 0.001], 0.01: [0.001, 0.002, 0.005, 0.01]}


@pytest.mark.parametrize("period", sorted(STEPS))
@pytest.mark.parametrize("kind", ["nominal", "wind"])
@pytest.mark.parametrize("controller", ["pid", "fuzzy"])
def test_jacobi_cost_is_nonzero_and_grows_with_the_step(fmu_dir, formation, period, kind,
                                                        controller):
    costs, leader = [], []
    for dt in STEPS[period]:
        case = {**case_settings(kind, controller), "ctrl.period": period, "sim.dt": dt}
        settings = scenario(formation, case)
        reference, slots, _ = formation_run(formation, case, STOP, dt)
        run = ScheduledFormation(fmu_dir, settings, slots).run(STOP, dt, "jacobi")
        each = [float(np.abs(run[i]["states"][:, :3] - reference[i]["states"][:, :3]).max())
                for i in range(VEHICLES)]
        costs.append(max(each))
        leader.append(each[0])
    print(f"\nJacobi vs QuadFormation, {controller} {kind}, ctrl.period {period} s: "
          + ", ".join(f"h = sim.dt = {dt * 1e3:g} ms: {c:.3e} m (leader {l:.3e} m)"
                      for dt, c, l in zip(STEPS[period], costs, leader)))
    assert all(c > 0.0 for c in leader)
    if kind == "nominal":
        assert all(a < b for a, b in zip(costs, costs[1:])), costs
        assert all(a < b for a, b in zip(leader, leader[1:])), leader


def test_the_wind_refuses_a_step_other_than_sim_dt(fmu_dir, formation):
    settings = scenario(formation, case_settings("nominal", "pid"))
    dt = settings["sim.dt"]
    _, slots, _ = formation_run(formation, {}, 0.0, dt)
    with pytest.raises(FMICallException, match="fmi2DoStep"):
        ScheduledFormation(fmu_dir, settings, slots).run(0.1, 2 * dt, "jacobi")

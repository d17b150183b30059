"""The formation as a system of FMUs: N x QuadPlant + N x QuadController + QuadWind under a plain
Gauss-Seidel co-simulation master over fmpy's low-level API (FMU2Slave).

At every communication point t the master takes the FMUs in dependency order and, for each,
sets its inputs from the outputs the earlier ones gave, steps it from t to t + h and reads its
outputs: the leader's controller (fed its plant's state at t), then the followers' controllers
(their plant's state and the leader controller's measured pose), then the shared wind (every
plant's altitude at t), then the plants (the motor commands and their wind). A controller's
and the wind's outputs after their step from t are what they apply over [t, t + h]
(QuadController's and QuadWind's timing: no direct feedthrough), so this order is what makes
the composed system the closed loop. It is also the schedule of FMU Manipulation Toolbox's
sequential container.

Usage as a library: `ComposedFormation(fmu_dir, settings, vehicles)`, `.run(stop, h)`.
"""

from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

STATES = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz",
          "roll_rate", "pitch_rate", "yaw_rate"]
MOTORS = ["motor.w1", "motor.w2", "motor.w3", "motor.w4"]
LEADER = ["x", "y", "z", "yaw"]
CHANNELS = ["x", "y", "z", "roll", "pitch", "yaw"]
GAINS = [f"gain.{c}.{g}" for c in CHANNELS for g in ("kp", "ki", "kd")]
SETPOINT = ["setpoint.x", "setpoint.y", "setpoint.z", "setpoint.yaw"]


def evaluation_order(n):
    """The instances in the order `ComposedFormation.run` evaluates them at a communication
    point: the leader's controller, the followers' controllers, the wind, the plants."""
    return ([f"controller{i + 1}" for i in range(n)] + ["wind"]
            + [f"plant{i + 1}" for i in range(n)])


def connections(n):
    """The wiring `ComposedFormation.run` applies, as (from instance, output, to instance,
    input) in the order it applies them: per vehicle i (leader first) the plant's state and
    contact into its controller, the leader controller's measured pose into a follower's
    leader inputs, the motor commands into the plant, then the plant's z into the wind and
    the wind at the vehicle into the plant."""
    out = []
    for i in range(n):
        c, p = f"controller{i + 1}", f"plant{i + 1}"
        out += [(p, s, c, s) for s in STATES + ["grounded"]]
        if i > 0:
            out += [("controller1", f"measured.{a}", c, f"leader.{a}") for a in LEADER]
        out += [(c, m, p, m) for m in MOTORS]
    for i in range(n):
        out.append((f"plant{i + 1}", "z", "wind", f"uav{i + 1}.z"))
    for i in range(n):
        out += [("wind", f"uav{i + 1}.wind.{a}", f"plant{i + 1}", f"wind.{a}") for a in "xyz"]
    return out


def instance_parameters(n, slots):
    """The per-instance parameters `ComposedFormation.run` sets beyond the scenario's, by
    instance name: each controller's and plant's vehicle number, and each plant's ground
    contact and resting start at its slot."""
    out = {f"controller{i + 1}": {"vehicle": i + 1} for i in range(n)}
    for i in range(n):
        out[f"plant{i + 1}"] = {"vehicle": i + 1, "plant.ground_contact": True,
                                "initial.x": slots[i][0], "initial.y": slots[i][1],
                                "initial.z": 0.0}
    return out


class Slave:
    """One FMU instance with its variables by name."""

    def __init__(self, path, unzipdir, name):
        self.name = name
        self.md = read_model_description(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def set_parameters(self, values):
        """Sets parameters by name: str, bool, int or float, by the variable's type."""
        for name, v in values.items():
            var = self.vars[name]
            if var.type == "String":
                self.fmu.setString([var.valueReference], [v])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.valueReference], [bool(v)])
            elif var.type == "Integer":
                self.fmu.setInteger([var.valueReference], [int(v)])
            else:
                self.fmu.setReal([var.valueReference], [float(v)])

    def start(self, parameters, stop):
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        self.set_parameters(parameters)
        self.fmu.enterInitializationMode()

    def terminate(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def scenario_parameters(md, settings):
    """The start values of `md`'s scenario parameters overridden by `settings` (by name),
    limited to the parameters `md` has."""
    names = {v.name for v in md.modelVariables if v.causality == "parameter"}
    return {k: v for k, v in settings.items() if k in names}


class ComposedFormation:
    """N QuadPlants and N QuadControllers from `fmu_dir`, every controller given the scenario
    `settings` (QuadController parameter names = scenario keys) and every plant the plant
    settings among them, with ground contact on and each plant starting at rest on the ground
    at its slot (`slots`: [(x, y)] per vehicle, leader first)."""

    def __init__(self, fmu_dir, settings, slots):
        fmu_dir = Path(fmu_dir)
        self.n = len(slots)
        ctrl_path = str(fmu_dir / "QuadController.fmu")
        plant_path = str(fmu_dir / "QuadPlant.fmu")
        ctrl_dir, plant_dir = extract(ctrl_path), extract(plant_path)
        self.controllers = [Slave(ctrl_path, ctrl_dir, f"controller{i + 1}")
                            for i in range(self.n)]
        self.plants = [Slave(plant_path, plant_dir, f"plant{i + 1}") for i in range(self.n)]
        wind_path = str(fmu_dir / "QuadWind.fmu")
        self.wind = Slave(wind_path, extract(wind_path), "wind")
        self.settings = settings
        self.slots = slots

    def run(self, stop, h):
        """Runs the system from 0 to `stop` at communication step `h`; returns per vehicle a
        dict of arrays: the 12 states at every communication point t_k, and the motor
        commands, setpoint and gains of the update at t_k (what the controller applies over
        [t_k, t_k+1]; the last row, at `stop`, stays 0: no step is taken from there)."""
        n = self.n
        own = instance_parameters(n, self.slots)
        for i, c in enumerate(self.controllers):
            c.start({**scenario_parameters(c.md, self.settings), **own[f"controller{i + 1}"]},
                    stop)
        for i, p in enumerate(self.plants):
            p.start({**scenario_parameters(p.md, self.settings), **own[f"plant{i + 1}"]}, stop)
        self.wind.start(scenario_parameters(self.wind.md, self.settings), stop)
        fmus = self.controllers + [self.wind] + self.plants
        for s in fmus:
            s.fmu.exitInitializationMode()
        c0 = self.controllers[0]
        vr_state_c, vr_state_p = c0.vr(STATES), self.plants[0].vr(STATES)
        vr_grounded_c, vr_grounded_p = c0.vr(["grounded"]), self.plants[0].vr(["grounded"])
        vr_leader = c0.vr([f"leader.{a}" for a in LEADER])
        vr_measured = c0.vr([f"measured.{a}" for a in LEADER])
        vr_motor_c, vr_motor_p = c0.vr(MOTORS), self.plants[0].vr(MOTORS)
        vr_setpoint, vr_gains = c0.vr(SETPOINT), c0.vr(GAINS)
        vr_z_w = self.wind.vr([f"uav{i + 1}.z" for i in range(n)])
        vr_wind_w = [self.wind.vr([f"uav{i + 1}.wind.{a}" for a in "xyz"]) for i in range(n)]
        vr_wind_p = self.plants[0].vr(["wind.x", "wind.y", "wind.z"])
        steps = int(round(stop / h))
        out = [{k: np.zeros((steps + 1, len(v))) for k, v in
                (("states", STATES), ("motors", MOTORS), ("setpoint", SETPOINT),
                 ("gains", GAINS))} for _ in range(n)]
        for k in range(steps + 1):
            t = k * h
            states = [p.fmu.getReal(vr_state_p) for p in self.plants]
            for i in range(n):
                out[i]["states"][k] = states[i]
            if k == steps:
                break
            leader_measured = None
            for i in range(n):
                c, p = self.controllers[i], self.plants[i]
                c.fmu.setReal(vr_state_c, states[i])
                c.fmu.setBoolean(vr_grounded_c, p.fmu.getBoolean(vr_grounded_p))
                if i > 0:
                    c.fmu.setReal(vr_leader, leader_measured)
                c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                if i == 0:
                    leader_measured = c.fmu.getReal(vr_measured)
                o = out[i]
                o["motors"][k] = c.fmu.getReal(vr_motor_c)
                o["setpoint"][k] = c.fmu.getReal(vr_setpoint)
                o["gains"][k] = c.fmu.getReal(vr_gains)
            self.wind.fmu.setReal(vr_z_w, [s[2] for s in states])
            self.wind.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            for i, p in enumerate(self.plants):
                p.fmu.setReal(vr_motor_p, list(out[i]["motors"][k]))
                p.fmu.setReal(vr_wind_p, self.wind.fmu.getReal(vr_wind_w[i]))
                p.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        for s in fmus:
            s.terminate()
        return out


class ScheduledFormation(ComposedFormation):
    """The same system under a Jacobi master, wired from `connections` alone. Each connection
    carries the last value its output was read at; the recorded trajectories are those values
    at every communication point (what a container exposes). Schedule "jacobi": set every
    FMU's inputs from the outputs read at t, step every FMU, read every output, so a plant
    steps from t with the commands and wind of the step before (the container's parallel mode,
    and an SSP master stepping all components at once).

    Initialisation is the container's: every connection starts at the start value of the
    input it feeds, and in `evaluation_order` each FMU gets its inputs, leaves initialisation
    mode and has its outputs read, so a controller leaves it with its state inputs' start
    values (a loop through the plants) and a follower's controller with the leader
    controller's measured pose."""

    def run(self, stop, h, schedule="jacobi"):
        n = self.n
        own = instance_parameters(n, self.slots)
        slaves = {s.name: s for s in self.controllers + [self.wind] + self.plants}
        for name, s in slaves.items():
            s.start({**scenario_parameters(s.md, self.settings), **own.get(name, {})}, stop)
        order = [slaves[name] for name in evaluation_order(n)]
        wires = connections(n)
        value = {}
        for a, out, b, inp in wires:
            start = slaves[b].vars[inp].start
            value.setdefault((a, out), start == "true" if slaves[b].vars[inp].type == "Boolean"
                             else float(start))
        reads = {s.name: [] for s in order}
        writes = {s.name: [] for s in order}
        for a, out, b, inp in wires:
            if (a, out) not in reads[a]:
                reads[a].append((a, out))
            writes[b].append(((a, out), slaves[b].vars[inp]))

        def read(s):
            for key in reads[s.name]:
                var = s.vars[key[1]]
                if var.type == "Boolean":
                    value[key] = s.fmu.getBoolean([var.valueReference])[0]
                else:
                    value[key] = s.fmu.getReal([var.valueReference])[0]

        def write(s):
            for key, var in writes[s.name]:
                if var.type == "Boolean":
                    s.fmu.setBoolean([var.valueReference], [value[key]])
                else:
                    s.fmu.setReal([var.valueReference], [value[key]])

        for s in order:
            write(s)
            s.fmu.exitInitializationMode()
            read(s)
        for s in order:
            write(s)
        for s in order:
            read(s)
        steps = int(round(stop / h))
        out = [{"states": np.zeros((steps + 1, len(STATES))),
                "motors": np.zeros((steps + 1, len(MOTORS)))} for _ in range(n)]
        for k in range(steps + 1):
            for i in range(n):
                out[i]["states"][k] = [value[(f"plant{i + 1}", s)] for s in STATES]
                out[i]["motors"][k] = [value[(f"controller{i + 1}", m)] for m in MOTORS]
            if k == steps:
                break
            t = k * h
            if schedule == "jacobi":
                for s in order:
                    write(s)
                for s in order:
                    s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                for s in order:
                    read(s)
            else:
                raise ValueError(f"unknown schedule {schedule!r}")
        for s in order:
            s.terminate()
        return out

"""QuadFormation.fmu and QuadPlant.fmu in fmpy: validation, simulation, start values,
Model Exchange with CVode against Co-Simulation, FMU state save/restore, bad parameters, and
a tuned QuadFormation.fmu written by `quadform tune --write-fmu`.

The FMUs come from $QUADFORM_FMU_DIR if set (tests/run builds them once), otherwise from
`cargo run --release -p quadform-fmu --bin build-fmu -- --out <tmp>` (fixtures in conftest.py).

Most of these are consistency checks of the project with itself (the reference CSV in extra/
is the project's own output, ME against CS, state save/restore). The independent check of the
plant's physics is test_plant_reference.py.
"""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.util import read_csv

from helpers import quadform_cmd

ROOT = Path(__file__).resolve().parents[2]


TUNE_JOB = """\
max_evals = 8
[training]
scenarios = ["nominal", "noise"]
seeds = [5]
duration = 1.5
[validation]
seeds = [6]
duration = 1.0
[solver]
particles = 4
pso_fraction = 0.8
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
"""


@pytest.fixture(scope="session")
def tuned(tmp_path_factory):
    """A small tuning job's result: (tuned FMU path, tuned.toml path, report JSON)."""
    d = tmp_path_factory.mktemp("tuned")
    (d / "job.toml").write_text(TUNE_JOB)
    fmu = d / "Tuned.fmu"
    done = subprocess.run([*quadform_cmd(), "tune", "--json", "--job", str(d / "job.toml"),
                           "--out", str(d / "out"), "--write-fmu", str(fmu)],
                          cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    return fmu, d / "out" / "tuned.toml", json.loads(done.stdout)


def fmpy_cli(*args):
    return subprocess.run([sys.executable, "-m", "fmpy.cli", *args], capture_output=True,
                          text=True, check=True)


@pytest.mark.parametrize("name", ["QuadFormation.fmu", "QuadPlant.fmu", "QuadController.fmu",
                                  "QuadWind.fmu"])
def test_fmpy_validate_finds_no_problems(fmu_dir, name):
    out = fmpy_cli("validate", str(fmu_dir / name))
    assert "No problems found." in out.stdout, out.stdout + out.stderr


@pytest.mark.parametrize("name, keys", [
    ("QuadFormation.fmu", ["ctrl.max_tilt", "disturbance.wind.direction_from"]),
    ("QuadController.fmu", ["ctrl.max_tilt"]),
    ("QuadWind.fmu", ["disturbance.wind.direction_from"]),
])
def test_angle_parameters_are_rad_with_a_degree_display_unit(fmu_dir, name, keys):
    """Oracle: FMI 2.0.4 section 2.2.2 (a display unit's value is factor * value + offset; one
    rad is 180/pi deg). The degree-named keys of the TOML tree are no FMU variables."""
    md = read_model_description(str(fmu_dir / name))
    by_name = {v.name: v for v in md.modelVariables}
    units = {u.name: u for u in md.unitDefinitions}
    assert "deg" not in units
    [deg] = [d for d in units["rad"].displayUnits if d.name == "deg"]
    assert deg.factor == pytest.approx(180 / math.pi, rel=1e-15)
    assert not any(v.name.endswith("_deg") for v in md.modelVariables)
    for key in keys:
        v = by_name[key]
        assert (v.causality, v.unit, v.displayUnit) == ("parameter", "rad", "deg"), key


def test_an_angle_set_in_its_display_unit_is_the_angle_in_rad(formation):
    """fmpy converts a start value given in deg through the declared display unit; a 2 deg tilt
    clamp (binding: the result differs from the default 35 deg) then runs exactly as the same
    angle given in rad (math.radians, the closed form deg * pi/180)."""
    outputs = ["uav2.x", "uav3.y"]

    def run(start_values):
        return simulate_fmu(formation, stop_time=2.0, output=outputs, start_values=start_values)
    in_deg = run({"ctrl.max_tilt": (2.0, "deg")})
    in_rad = run({"ctrl.max_tilt": math.radians(2.0)})
    default = run({})
    for name in outputs:
        assert np.array_equal(in_deg[name], in_rad[name]), name
    assert any(not np.array_equal(in_deg[n], default[n]) for n in outputs)


def reference(fmu_path, name):
    """The full reference result build-fmu writes beside the FMU (a test artefact: the FMU
    itself ships a few of its variables in extra/, FMI-LS-REF)."""
    text = (Path(fmu_path).parent / f"{name}_reference.csv").read_text()
    rows = list(csv.reader(text.splitlines()))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return header, data


def test_default_experiment_runs_and_matches_the_reference_result(formation):
    result = simulate_fmu(formation)
    md = read_model_description(formation)
    assert md.defaultExperiment.stopTime == "60.0"
    assert result["time"][-1] == pytest.approx(60.0)
    # The leader reaches the step target (1, 1, 2).
    assert result["uav1.z"][-1] == pytest.approx(2.0, abs=0.05)
    assert result["uav1.x"][-1] == pytest.approx(1.0, abs=0.05)
    # The reference result beside the FMU was computed through the Rust API: same numbers.
    header, data = reference(formation, "QuadFormation")
    times = data[:, 0]
    # The CSV has every 0.01 s (the default experiment's step); fmpy widens its output interval
    # (0.08 s over 60 s) and every one of its rows is compared with the CSV row at that time.
    assert len(data) == 6001
    interval = result["time"][1] - result["time"][0]
    assert len(result) == round(60.0 / interval) + 1 > 100, (len(result), interval)
    for name in ["uav1.z", "uav2.x", "uav3.y", "mse.z", "formation.pair12"]:
        col = data[:, header.index(name)]
        for t, v in zip(result["time"], result[name]):
            k = int(np.argmin(np.abs(times - t)))
            assert abs(times[k] - t) < 1e-9
            assert v == pytest.approx(col[k], rel=1e-12, abs=1e-12), (name, t)


def test_start_values_change_the_result(formation):
    outputs = ["uav1.z", "uav2.x"]
    fuzzy = simulate_fmu(formation, stop_time=5.0, output=outputs)
    pid = simulate_fmu(formation, stop_time=5.0, output=outputs,
                       start_values={"controller": "pid"})
    assert not np.array_equal(fuzzy["uav1.z"], pid["uav1.z"])

    def noisy(seed):
        return simulate_fmu(formation, stop_time=3.0, output=outputs,
                            start_values={"disturbance.kind": "noise", "seed": seed})
    a, b, a2 = noisy(1), noisy(2), noisy(1)
    assert not np.array_equal(a["uav2.x"], b["uav2.x"])
    assert np.array_equal(a["uav2.x"], a2["uav2.x"])


def test_plant_model_exchange_with_cvode_agrees_with_co_simulation(plant):
    starts = {"motor.w1": 640.0, "motor.w2": 630.0, "motor.w3": 638.0, "motor.w4": 632.0,
              "wind.x": 1.0}
    states = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz",
              "roll_rate", "pitch_rate", "yaw_rate"]
    cs = simulate_fmu(plant, stop_time=2.0, output_interval=0.01, start_values=starts,
                      output=states)
    me = simulate_fmu(plant, fmi_type="ModelExchange", solver="CVode", stop_time=2.0,
                      output_interval=0.01, relative_tolerance=1e-10, start_values=starts,
                      output=states)
    assert len(cs) == len(me) == 201
    for s in states:
        # RK4 at 1 ms (CS) against CVode at 1e-10: both converge to the same trajectory.
        scale = max(1.0, float(np.max(np.abs(cs[s]))))
        assert np.max(np.abs(cs[s] - me[s])) < 1e-6 * scale, s
    assert cs["z"][-1] > 1.1 and abs(cs["yaw"][-1]) > 0.01  # the manoeuvre moved it


def test_fmpy_state_save_and_restore(formation):
    md = read_model_description(formation)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    out = [vrs["uav1.z"], vrs["uav2.y"], vrs["mse.x"]]
    unzipdir = extract(formation)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="state")
    fmu.instantiate()
    fmu.setString([vrs["disturbance.kind"]], ["noise"])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t, h = 0.0, 0.01
    for _ in range(100):
        fmu.doStep(t, h)
        t += h
    state = fmu.getFMUstate()
    serialized = fmu.serializeFMUstate(state)
    first = []
    for k in range(100):
        fmu.doStep(1.0 + k * h, h)
        first.append(fmu.getReal(out))
    fmu.setFMUstate(state)
    again = []
    for k in range(100):
        fmu.doStep(1.0 + k * h, h)
        again.append(fmu.getReal(out))
    assert again == first
    restored = fmu.deSerializeFMUstate(serialized)
    fmu.setFMUstate(restored)
    third = []
    for k in range(100):
        fmu.doStep(1.0 + k * h, h)
        third.append(fmu.getReal(out))
    assert third == first
    fmu.freeFMUstate(state)
    fmu.freeFMUstate(restored)
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("start, message", [
    ({"plant.m": -1.0}, "plant.m = -1"),
    ({"fuzzy.z.kp_min": -5.0}, "fuzzy.z.kp_min"),
    ({"controller": "bangbang"}, "controller"),
])
def test_bad_parameter_gives_an_error_not_a_crash(formation, start, message, capfd):
    # fmpy's default logger prints the FMU's messages. (A custom Python logger is avoided on
    # purpose: fmpy keeps the last one in a process-global proxy, which dangles once the
    # failed simulation's objects are collected.)
    with pytest.raises(Exception) as e:
        simulate_fmu(formation, stop_time=1.0, start_values=start)
    assert "fmi2ExitInitializationMode" in str(e.value)
    out = capfd.readouterr().out
    assert message in out, out
    # The process is fine: the FMU still simulates afterwards.
    assert simulate_fmu(formation, stop_time=0.1)["time"][-1] == pytest.approx(0.1)


def test_plant_bad_parameter_error(plant):
    with pytest.raises(Exception):
        simulate_fmu(plant, stop_time=1.0, start_values={"sim.dt": -1.0})


def test_fmpy_command_line_simulate(formation, tmp_path):
    out = tmp_path / "out.csv"
    fmpy_cli("simulate", formation, "--stop-time", "2", "--output-interval", "0.01",
             "--start-values", "controller", "pid", "--output-variables", "uav1.z", "uav2.x",
             "--output-file", str(out))
    result = read_csv(str(out))
    assert result["time"][-1] == pytest.approx(2.0)
    assert len(result) == 201
    direct = simulate_fmu(formation, stop_time=2.0, output_interval=0.01,
                          start_values={"controller": "pid"}, output=["uav1.z"])
    assert np.allclose(result["uav1.z"], direct["uav1.z"], rtol=1e-12, atol=1e-12)


def test_tuned_fmu_validates_and_runs_the_tuned_scenario_without_start_values(tuned, formation,
                                                                               tmp_path):
    fmu, tuned_toml, report = tuned
    out = fmpy_cli("validate", str(fmu))
    assert "No problems found." in out.stdout, out.stdout + out.stderr
    md = read_model_description(str(fmu))
    starts = {v.name: v.start for v in md.modelVariables}
    assert {"fuzzy.z.kp_min", "fuzzy.z.kd_min"} <= set(report["best"]["params"])
    for key, value in report["best"]["params"].items():
        assert float(starts[key]) == value, key
    # fmpy is told nothing: the default experiment of the tuned FMU ...
    names = ["uav1.z", "uav2.x", "uav3.y", "mse.z", "uav1.gain.z.kp"]
    got = simulate_fmu(str(fmu), output=names)
    # ... equals `quadform simulate` of tuned.toml (a patch over paper) over the same 60 s ...
    csv_path = tmp_path / "tuned.csv"
    done = subprocess.run([*quadform_cmd(), "simulate", "--preset", "paper", "--config",
                           str(tuned_toml),
                           "--out", str(csv_path)], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    want = read_csv(str(csv_path))
    assert got["time"][-1] == pytest.approx(60.0)
    # fmpy widens the output interval (0.08 s over 60 s); the CSV has every 0.01 s.
    rows = np.rint(got["time"] / 0.01).astype(int)
    interval = got["time"][1] - got["time"][0]
    assert len(got) == round(60.0 / interval) + 1, (len(got), interval)
    assert np.allclose(want["time"][rows], got["time"], rtol=0, atol=1e-9)
    for name in names:
        assert np.allclose(got[name], want[name][rows], rtol=1e-12, atol=1e-12), name
    # ... and differs from the default FMU's (the committed preset's) behaviour.
    plain = simulate_fmu(formation, output=names)
    assert not np.array_equal(plain["uav1.gain.z.kp"], got["uav1.gain.z.kp"])

"""What composing the formation from FMUs costs, per simulated second of CPU time.

Runs, in one process and one fmpy loop each, at communication step sim.dt (1 ms):
- the seven FMUs (3 x QuadPlant, 3 x QuadController, QuadWind) under the Gauss-Seidel master
  of tests/python/composition.py;
- the same seven as an FMU Manipulation Toolbox container (sequential mode, the scheduling in
  C), built from build-fmu's QuadFormationSystem.json, reading its exposed states and motors;
- QuadFormation.fmu in the same loops, reading the same outputs: every vehicle's states,
  motors, setpoints and gains as the master records them, and the states and motors the
  container exposes.

Usage: python tools/composition_cost.py FMU_DIR [--seconds 3]
(FMU_DIR is build-fmu's output, e.g. target/fmu; needs fmpy and fmu-manipulation-toolbox,
which tests/run installs in .venv.)
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "python"))

from composition import ComposedFormation  # noqa: E402
from test_composition import formation_run  # noqa: E402
from test_container import build_container, case_settings, container_run, scenario  # noqa: E402


def cpu(f):
    """CPU seconds `f()` takes."""
    t0 = time.process_time()
    f()
    return time.process_time() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu_dir", type=Path)
    ap.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per run")
    args = ap.parse_args()
    formation = str(args.fmu_dir / "QuadFormation.fmu")
    stop = args.seconds
    for kind in ["nominal", "wind"]:
        case = case_settings(kind, "fuzzy")
        settings = scenario(formation, case)
        h = settings["sim.dt"]
        _, slots, _ = formation_run(formation, case, 0.0, h)
        mono = cpu(lambda: formation_run(formation, case, stop, h))
        composed = cpu(lambda: ComposedFormation(args.fmu_dir, settings, slots).run(stop, h))
        with tempfile.TemporaryDirectory() as tmp:
            path = build_container(args.fmu_dir, Path(tmp), settings)
            container = cpu(lambda: container_run(path, stop, h))
            # QuadFormation's outputs carry the container's names (uav<i>.<state>,
            # uav<i>.motor.w<k>), so the container's loop reads it the same way.
            mono_48 = cpu(lambda: container_run(formation, stop, h))
        print(f"fuzzy {kind}, h = {h * 1e3:g} ms, CPU s per simulated second: "
              f"Python master {composed / stop:.3f} vs QuadFormation.fmu {mono / stop:.3f} "
              f"(states, motors, setpoints, gains); container {container / stop:.3f} vs "
              f"QuadFormation.fmu {mono_48 / stop:.3f} (states and motors)")


if __name__ == "__main__":
    main()

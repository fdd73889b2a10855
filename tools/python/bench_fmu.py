"""Benchmark: the driver FMU under fmpy at a 10 ms communication step (issue 17: at least
1000x real time), fmpy's own overhead measured apart. Not a test: it prints medians.

    cargo build --release -p handwheel -p handwheel-fmu
    $(tools/python/venv.sh) tools/python/bench_fmu.py [--repeats 7] [--arm paper|anatomical]

Per repeat, 10 s of the default lane change (1000 steps), the vehicle the Appendix-B
bicycle of python/tests/test_fmu.py (in Python; its time is measured apart). Measured:
- doStep: the time of the fmi2DoStep calls through fmpy (ctypes);
- fmpy's overhead per call: the same calls' wrapper cost, from a call that does nothing
  (fmi2GetReal of no variable), times the calls made;
- the whole loop less the car's time: setReal of the 7 inputs, doStep, getReal of the
  wheel's angle and rate.
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[2]
INPUTS = ["vehicle_x", "vehicle_y", "vehicle_yaw", "vehicle_lateral_velocity",
          "vehicle_yaw_rate", "vehicle_speed", "steering_torque"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--arm", default="paper")
    ap.add_argument("--bin", default=str(ROOT / "target/release/handwheel"))
    ap.add_argument("--library", default=None)
    a = ap.parse_args()
    lib = a.library or str(Path(a.bin).with_name("libhandwheel_driver.so"))
    d = Path(tempfile.mkdtemp())
    subprocess.run([a.bin, "export-fmu", "--arm", a.arm, "--library", lib, "--out", d / "driver.fmu"],
                   check=True, capture_output=True)
    sys.path.insert(0, str(ROOT / "python/tests"))
    from test_fmu import Bicycle  # the test's independent vehicle
    n = 1000
    md = read_model_description(str(d / "driver.fmu"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(d / "driver.fmu"), unzipdir=str(d / "u"))
    vin = [vr[k] for k in INPUTS]
    vout = [vr["theta_sw"], vr["theta_sw_dot"]]
    results = []
    for _ in range(a.repeats):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="handwheel_driver",
                      instanceName="bench")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        t_step = t_car = 0.0
        car = Bicycle(10.0)
        s.setReal(vin, [0, 0, 0, 0, 0, 10.0, 0])
        theta, theta_dot = s.getReal(vout)
        t0 = time.perf_counter()
        for k in range(n):
            v, r, y, psi = car.s
            s.setReal(vin, [car.x, y, psi, v, r, 10.0, car.wheel_torque(theta, theta_dot)])
            a0 = time.perf_counter()
            s.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
            t_step += time.perf_counter() - a0
            theta_end, theta_dot = s.getReal(vout)
            c0 = time.perf_counter()
            car.step(0.01, 0.5 * (theta + theta_end))
            t_car += time.perf_counter() - c0
            theta = theta_end
        loop = time.perf_counter() - t0
        # fmpy's cost of one call that does no work in the FMU
        b0 = time.perf_counter()
        for _ in range(n):
            s.getReal([])
        empty = (time.perf_counter() - b0) / n
        s.terminate()
        s.freeInstance()
        results.append((t_step, loop - t_car, empty))
    step = statistics.median(r[0] for r in results)
    loop = statistics.median(r[1] for r in results)
    empty = statistics.median(r[2] for r in results)
    sim = n * 0.01
    print(f"driver FMU ({a.arm} arm), {n} steps of 10 ms under fmpy, medians of {a.repeats}:")
    print(f"  doStep calls:            {step * 1e3:8.2f} ms  -> {sim / step:7.0f}x real time")
    print(f"  fmpy's call overhead:    {empty * 1e6:8.2f} us per call "
          f"({3 * n * empty * 1e3:.2f} ms of the loop's {3 * n} calls)")
    print(f"  doStep less fmpy's cost: {(step - n * empty) * 1e3:8.2f} ms  -> {sim / (step - n * empty):7.0f}x")
    print(f"  whole loop less the car (set, step, get): {loop * 1e3:8.2f} ms  -> {sim / loop:7.0f}x real time")


if __name__ == "__main__":
    sys.exit(main())

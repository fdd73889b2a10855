"""Fig. 11 of Mehrabi, Sharif Razavian and McPhee (2014), from Python: the sinusoidal
steering task with the hand at five places on the rim, from high (30 deg from 12 o'clock)
to 3 o'clock (90 deg).

(a) the wheel angle over time: the same for every grip, since the MPC does not see the grip;
(b) each joint's peak torque against the grip.

    pip install ./python matplotlib
    python examples/grip_study.py --out grip_study.png [--arm anatomical] [--plant internal]
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # write a file; no display needed
import matplotlib.pyplot as plt  # noqa: E402

import handwheel  # noqa: E402

GRIPS_DEG = [30, 45, 60, 75, 90]


def study(grips=GRIPS_DEG, **params):
    """Each grip's run (for the wheel angle) and the sweep of peak torques over the grips."""
    runs = {g: handwheel.run(scenario="sine", grip_deg=g, **params) for g in grips}
    peaks = handwheel.sweep(vary={"grip_deg": list(grips)}, scenario="sine", **params)
    return runs, peaks


def plot(runs, peaks, path):
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 7), constrained_layout=True)
    for grip, r in runs.items():
        ts = r.timeseries
        a.plot(ts["t"], ts["theta_sw"] * 180 / 3.141592653589793, label=f"grip {grip} deg")
    a.set(xlabel="time (s)", ylabel="wheel angle (deg)", title="(a) steering-wheel angle")
    a.legend()
    # The summary names the arm's coordinates in the sweep columns' order (elbow,
    # shoulder_z, shoulder_y for the paper arm; elbow_flexion, elv_angle, shoulder_elv).
    joints = list(next(iter(runs.values())).summary["peak_tau_nm"])
    for column, joint in zip(["peak_tau_elbow_nm", "peak_tau_shoulder_z_nm", "peak_tau_shoulder_y_nm"],
                             joints):
        b.plot(peaks["grip_deg"], peaks[column], "o-", label=joint)
    b.set(xlabel="grip angle from 12 o'clock (deg)", ylabel="peak |torque| (N m)",
          title="(b) peak joint torques")
    b.legend()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="grip_study.png", help="the figure (PNG)")
    ap.add_argument("--arm", default=None, choices=["paper", "anatomical"])
    ap.add_argument("--plant", default=None, choices=["vehicle", "internal"])
    args = ap.parse_args()
    runs, peaks = study(arm=args.arm, plant=args.plant)
    plot(runs, peaks, args.out)
    print("grip_deg,peak_tau_elbow_nm,peak_tau_shoulder_z_nm,peak_tau_shoulder_y_nm")
    for i, g in enumerate(peaks["grip_deg"]):
        row = [g] + [peaks[c][i] for c in ["peak_tau_elbow_nm", "peak_tau_shoulder_z_nm", "peak_tau_shoulder_y_nm"]]
        print(",".join(repr(float(x)) for x in row))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()

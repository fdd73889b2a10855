#!/usr/bin/env python3
"""Check a `handwheel export-opensim` folder with OpenSim itself.

    python check_export.py DIR [--poses 12] [--json FILE]

Loads DIR/arm.osim in OpenSim and writes one JSON object (to FILE, or standard output) with the largest differences
between OpenSim and handwheel:

- muscle lengths and moment arms about each coordinate at `--poses` poses spread over the
  run (OpenSim: GeometryPath.getLength, computeMomentArm; handwheel: muscle_lengths.sto,
  moment_arms_COORD.sto);
- the orientation of humerus and forearm from OpenSim's joints against handwheel's
  closed-form frames (computed here from the joint angles, as model/kinematics.rs does);
- inverse dynamics: OpenSim's InverseDynamicsSolver at handwheel's exact q, qdot, qddot
  (motion.mot, speeds.sto, accelerations.sto) with the wheel's force from
  external_loads.xml, against joint_torques.sto, at every frame;
- OpenSim's InverseDynamicsTool on motion.mot + external_loads.xml (it differentiates the
  coordinates with splines), against joint_torques.sto, away from the run's ends.

Asserts nothing itself: the caller (tests/opensim_check.rs) holds the tolerances.
"""
import argparse
import json
import math
import os
import shutil
import sys
import tempfile

import numpy as np
import opensim as osim

COORDS = ["shoulder_z", "shoulder_y", "elbow"]


def read_storage(path):
    """Header dict, labels and the numeric table of an OpenSim .mot/.sto file."""
    with open(path) as f:
        header = {}
        for line in f:
            line = line.strip()
            if line == "endheader":
                break
            if "=" in line:
                k, v = line.split("=", 1)
                header[k] = v
        labels = f.readline().split()
        data = np.loadtxt(f, ndmin=2)
    return header, labels, data


def column(labels, data, name):
    return data[:, labels.index(name)]


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def handwheel_frames(q):
    """Humerus and forearm orientations of model/kinematics.rs."""
    b0 = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], dtype=float)
    humerus = rot_z(q[0]) @ rot_y(-q[1]) @ b0
    return humerus, humerus @ rot_y(-q[2])


def rotation_of(model, state, body):
    r = model.getBodySet().get(body).getTransformInGround(state).R()
    return np.array([[r.get(i, j) for j in range(3)] for i in range(3)])


def set_pose(model, state, q, u=None):
    coords = model.getCoordinateSet()
    for i, name in enumerate(COORDS):
        coords.get(name).setValue(state, float(q[i]), False)
        if u is not None:
            coords.get(name).setSpeedValue(state, float(u[i]))
    model.assemble(state)


def geometry_check(model, state, folder, rows):
    _, lab_len, lengths = read_storage(os.path.join(folder, "muscle_lengths.sto"))
    arms = {c: read_storage(os.path.join(folder, f"moment_arms_{c}.sto")) for c in COORDS}
    _, lab_q, motion = read_storage(os.path.join(folder, "motion.mot"))
    forces = model.getForceSet()
    names = lab_len[1:]
    err_len = err_arm = err_rot = 0.0
    worst = {}
    for row in rows:
        q = [math.radians(column(lab_q, motion, c)[row]) for c in COORDS]
        set_pose(model, state, q)
        model.realizePosition(state)
        h, f = handwheel_frames(q)
        err_rot = max(
            err_rot,
            np.abs(rotation_of(model, state, "humerus") - h).max(),
            np.abs(rotation_of(model, state, "forearm") - f).max(),
        )
        for name in names:
            act = osim.PathActuator.safeDownCast(forces.get(name))
            path = act.getGeometryPath()
            e = abs(path.getLength(state) - column(lab_len, lengths, name)[row])
            if e > err_len:
                err_len = e
                worst["length"] = {"muscle": name, "t": float(motion[row, 0])}
            for c in COORDS:
                _, lab_a, arm = arms[c]
                mine = path.computeMomentArm(state, model.getCoordinateSet().get(c))
                e = abs(mine - column(lab_a, arm, name)[row])
                if e > err_arm:
                    err_arm = e
                    worst["moment_arm"] = {"muscle": name, "coordinate": c, "t": float(motion[row, 0])}
    return {
        "poses": len(rows),
        "max_length_error_m": err_len,
        "max_moment_arm_error_m": err_arm,
        "max_rotation_error": err_rot,
        "worst": worst,
    }


def exact_inverse_dynamics(folder):
    """OpenSim's InverseDynamicsSolver at handwheel's exact kinematics, every frame."""
    model = osim.Model(os.path.join(folder, "arm.osim"))
    loads = osim.Storage(os.path.join(folder, "wheel_force.mot"))
    model.addForce(
        osim.ExternalForce(loads, "wheel_force_v", "wheel_force_p", "", "hand", "ground", "ground")
    )
    state = model.initSystem()
    _, lab_q, motion = read_storage(os.path.join(folder, "motion.mot"))
    _, _, speeds = read_storage(os.path.join(folder, "speeds.sto"))
    _, _, accel = read_storage(os.path.join(folder, "accelerations.sto"))
    _, lab_t, torques = read_storage(os.path.join(folder, "joint_torques.sto"))
    solver = osim.InverseDynamicsSolver(model)
    err = 0.0
    peak = np.abs(torques[:, 1:]).max()
    for row in range(motion.shape[0]):
        state.setTime(float(motion[row, 0]))
        q = [math.radians(v) for v in motion[row, 1:4]]
        set_pose(model, state, q, speeds[row, 1:4])
        model.realizeVelocity(state)
        udot = osim.Vector(3, 0.0)
        for i in range(3):
            udot.set(i, float(accel[row, 1 + i]))
        tau = solver.solve(state, udot)
        for i, c in enumerate(COORDS):
            err = max(err, abs(tau.get(i) - column(lab_t, torques, f"{c}_moment")[row]))
    return {"frames": int(motion.shape[0]), "max_error_nm": err, "peak_torque_nm": float(peak)}


def run_inverse_dynamics_tool(folder):
    """OpenSim's InverseDynamicsTool run in `folder` from the setup file the export wrote
    there; its result is `folder/opensim_id/inverse_dynamics.sto`."""
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        osim.InverseDynamicsTool("inverse_dynamics_setup.xml").run()
    finally:
        os.chdir(cwd)


def tool_inverse_dynamics(folder, skip_s=0.2):
    """OpenSim's InverseDynamicsTool from the setup file the export wrote."""
    work = tempfile.mkdtemp(prefix="handwheel-id-")
    for f in os.listdir(folder):
        shutil.copy(os.path.join(folder, f), work)
    run_inverse_dynamics_tool(work)
    _, lab_id, result = read_storage(os.path.join(work, "opensim_id", "inverse_dynamics.sto"))
    _, lab_t, torques = read_storage(os.path.join(folder, "joint_torques.sto"))
    t_end = torques[-1, 0]
    diffs, err = [], 0.0
    for row in range(torques.shape[0]):
        t = torques[row, 0]
        if t < skip_s or t > t_end - skip_s:
            continue
        k = int(np.argmin(np.abs(result[:, 0] - t)))
        for c in COORDS:
            d = column(lab_id, result, f"{c}_moment")[k] - column(lab_t, torques, f"{c}_moment")[row]
            diffs.append(d)
            err = max(err, abs(d))
    shutil.rmtree(work, ignore_errors=True)
    return {
        "frames": len(diffs) // 3,
        "skip_s": skip_s,
        "max_error_nm": err,
        "rms_error_nm": float(np.sqrt(np.mean(np.square(diffs)))),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("folder")
    ap.add_argument("--poses", type=int, default=12)
    ap.add_argument("--json", help="write the result here instead of standard output")
    args = ap.parse_args()
    osim.Logger.setLevelString("error")
    model = osim.Model(os.path.join(args.folder, "arm.osim"))
    state = model.initSystem()
    _, _, motion = read_storage(os.path.join(args.folder, "motion.mot"))
    n = motion.shape[0]
    rows = sorted({int(round(i * (n - 1) / (args.poses - 1))) for i in range(args.poses)})
    out = {
        "opensim_version": osim.GetVersion(),
        "model": {
            "bodies": model.getBodySet().getSize(),
            "coordinates": [model.getCoordinateSet().get(i).getName() for i in range(model.getNumCoordinates())],
            "actuators": model.getActuators().getSize(),
        },
        "geometry": geometry_check(model, state, args.folder, rows),
        "inverse_dynamics_exact": exact_inverse_dynamics(args.folder),
        "inverse_dynamics_tool": tool_inverse_dynamics(args.folder),
    }
    text = json.dumps(out, indent=1)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()

"""Issue 14's figures, per contour and seed (paper preset, full PSD): the real tool centre's end
error, the online estimate's RMS error, the fused and online contours' RMS against the
probe-reachable truth (psdtrace's metric, C++ probe_reachable, over the traced span).

    .venv/bin/python tools/fusion_goals.py sinusoid,step90,ramps,bumps,stairs,mixed 1,2,3 [PRESET] [depart]

PRESET is "paper" (default) or "typical". "depart": the plant departs from the model the host
knows: a dynamic gap and joint Coulomb friction of 0.005 N m on pan and tilt, and the host's
description (the preset's nominal robot) has a link 2 mm longer than the plant's.
The four extra contours are the tests' (tests/python/contour_shapes.py). One JSON line per run.
"""

import json
import pathlib
import sys
import tempfile

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "python"))
import contour_shapes  # noqa: E402

from psdtrace import calibration_procedure, config, metrics, recovery, simulate  # noqa: E402


def main() -> int:
    shapes = sys.argv[1].split(",") if len(sys.argv) > 1 else ["sinusoid", "step90"]
    seeds = [int(s) for s in sys.argv[2].split(",")] if len(sys.argv) > 2 else [1]
    preset = sys.argv[3] if len(sys.argv) > 3 else "paper"
    depart = len(sys.argv) > 4 and sys.argv[4] == "depart"
    robot = {"preset": preset}
    robot_file = None
    if depart:
        nominal = config.from_dict({"robot": {"preset": preset}}).plant
        joint = {"dynamic_gap": True, "joint_coulomb_friction": 0.005}
        robot.update({"arm": {"link_length": nominal.arm.link_length - 0.002}, "pan": dict(joint), "tilt": dict(joint)})
    base = config.from_dict({"robot": robot})
    calibration, _ = calibration_procedure.board(base.plant, cycles=200)
    folder = tempfile.mkdtemp()
    if depart:  # the host's description: the preset's nominal robot (link 2 mm longer than the plant's)
        from psdtrace import robot_description
        robot_file = f"{folder}/robot.toml"
        nominal_cfg = config.from_dict({"robot": {"preset": preset}})
        pathlib.Path(robot_file).write_text(robot_description.to_toml(robot_description.robot_from_simulation(nominal_cfg)))
    for shape in shapes:
        for seed in seeds:
            if shape in ("sinusoid", "step90"):
                contour = {"builtin": shape}
            else:
                contour = {"file": contour_shapes.write(f"{folder}/{shape}.csv", contour_shapes.SHAPES[shape]())}
            cfg = config.from_dict({"run": {"seed": seed}, "robot": robot, "contour": contour})
            run = simulate.simulate(cfg, calibration=calibration, robot=robot_file)
            tip = np.asarray(run["truth"]["tool_centre"])
            estimate = np.asarray(run["estimate"]["tool_centre"])
            traced = np.asarray(run["truth"]["contact_point"])[np.asarray(run["truth"]["in_contact"]).astype(bool)]
            row = {"shape": shape, "seed": seed, "preset": preset, "depart": depart, "end": run.attrs["end_reason"],
                   "end_error_mm": 1e3 * abs(tip[-1, 0] - run.attrs["end_y"]),
                   "online_rms_mm": 1e3 * float(np.sqrt(np.mean(np.sum((estimate - tip) ** 2, axis=1))))}
            for method in ("fused", "online"):
                path = recovery.recover(run, method, calibration=calibration)
                values = metrics.contour_metrics(path.contour, np.asarray(run["contour"]["points"]), traced=traced,
                                                 probe_radius=float(run.attrs["tool_radius"]))
                row[f"{method}_contour_rms_mm"] = 1e3 * values["rms"]
            print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

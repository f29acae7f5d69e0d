"""Issue 13's calibration goals over seeds: the arm-carried procedure (default options) against a
device whose camera and gaps differ from what the host knows (the camera 5 cm farther, its axis
off by (12, -6) mm, stronger barrel distortion; pan/tilt gaps 0.1 / 0.024 rad), in process.

    .venv/bin/python tools/arm_calibration_goals.py [SEEDS]     # default 1,2,3

Prints, per preset and seed, the map's RMS error against the device's camera over the
calibrated field (goal: paper <= 0.3 mm, typical <= 0.05 mm), the worst gap-width error (goal
<= 10 %) and the held-out RMS the report gives.
"""

from __future__ import annotations

import sys

from psdtrace import arm_procedure, config


def device(preset: str, seed: int) -> dict:
    return {"run": {"psd_mode": "fast", "seed": seed},
            "robot": {"preset": preset, "pan": {"deadband_plus": 0.05, "deadband_minus": -0.05},
                      "tilt": {"deadband_plus": 0.012, "deadband_minus": -0.012}},
            "camera": {"camera_distance": 0.55, "optical_axis_y": 0.012, "optical_axis_z": -0.006, "distortion_k1": -0.08}}


def main(argv) -> int:
    seeds = [int(s) for s in (argv[0] if argv else "1,2,3").split(",")]
    for preset in ("paper", "typical"):
        host = config.from_dict({"run": {"psd_mode": "fast"}, "robot": {"preset": preset}})
        for seed in seeds:
            device_cfg = config.from_dict(device(preset, seed))
            calibration, _, run = arm_procedure.simulate(device_cfg, nominal=arm_procedure.nominal_from_config(host))
            error = arm_procedure.map_error_against(device_cfg.plant.camera, calibration, run.plan.box)
            truth = {name: d.deadband_plus - d.deadband_minus
                     for name, d in zip(("pan", "tilt"), (device_cfg.plant.pan, device_cfg.plant.tilt))}
            gap = max(abs(calibration.gaps[name] - truth[name]) / truth[name] for name in truth)
            print(f"{preset} seed {seed}: map RMS {1e3 * error['rms']:.3f} mm, worst gap error {100 * gap:.2f} %, "
                  f"held-out RMS {1e3 * calibration.report['holdout_rms_residual']:.3f} mm", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

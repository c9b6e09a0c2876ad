"""Report (not a test): the iMoro robot on bezier_spin under each fault of steerpath.faults.

    .venv/bin/python benchmarks/faults_report.py

One line per fault: end reached, traversal time, commanded bound ratios, pose-measured ratios,
largest |ye| and |theta_e| once past 20 % of the path, final position error, re-orientation
time and the number of nan cells in the log (the error columns during a pose drop-out).
"""

from __future__ import annotations

import math

import numpy as np

from steerpath import Bezier, Faults, Gains, Path, Robot, SmoothstepHeading, simulate

ROBOT = Robot([[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]], 0.105, 0.05, 0.4)
PATH = Path([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
HEADING = SmoothstepHeading(0.0, 2 * math.pi, PATH.length)
CASES = {
    "none": Faults(),
    "noise 5 mm, 0.01 rad": Faults(position_noise=0.005, heading_noise=0.01, seed=1),
    "lag 50 ms": Faults(actuator_lag=0.05),
    "noise + lag": Faults(position_noise=0.005, heading_noise=0.01, actuator_lag=0.05, seed=2),
    "dt jitter 5-20 ms": Faults(dt_min=0.005, dt_max=0.02, seed=3),
    "jump 0.5 m at 30 s": Faults(pose_jumps=((30.0, 0.5, 0.0, 0.0),)),
    "jump 1 rad at 30 s": Faults(pose_jumps=((30.0, 0.0, 0.0, 1.0),)),
    "no pose 20-22 s": Faults(invalid_poses=((20.0, 22.0),)),
}


def main() -> None:
    print("| fault | end | T [s] | drive | steer | measured drive | measured steer | max ye [mm] "
          "| max theta_e [rad] | final error [mm] | re-orienting [s] | nan cells |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, faults in CASES.items():
        res = simulate(ROBOT, PATH, HEADING, Gains(2.0, 0.6, 2.0, 0.05), faults=faults, t_max=400.0)
        s = res.summary()
        late = res.column("s") > 0.2 * PATH.length
        ye = np.nanmax(np.abs(res.column("ye")[late]), initial=0.0)
        th = np.nanmax(np.abs(res.column("theta_e")[late]), initial=0.0)
        print(f"| {name} | {s['reached_end']} | {s['traversal_time']:.2f} | {s['max_drive_ratio']:.4f} | "
              f"{s['max_steer_ratio']:.4f} | {s['measured_max_drive_ratio']:.3f} | {s['measured_max_steer_ratio']:.3f} | "
              f"{1000 * ye:.1f} | {th:.4f} | {1000 * s['final_position_error']:.2f} | "
              f"{s['reorientation_time']:.2f} | {int(np.isnan(res.data).sum())} |")


if __name__ == "__main__":
    main()

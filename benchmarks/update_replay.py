"""Benchmark (not a test): update() alone, hot, against update() interleaved with the plant.

Records the poses of one closed loop (4 wheels, cubic Bezier, smoothstep heading), then
replays them into fresh followers: once back to back, once with a KinematicPlant.step between
the calls (its result unused). Prints the median per-call cost of each, in microseconds,
without acceleration bounds and with them (0.05 m/s^2, 0.5 rad/s^2, as
benchmarks/acceleration.py's cost section; its replans are a few percent of the calls, so
the median is that of a period without one).

    .venv/bin/python benchmarks/update_replay.py

The difference is what the rest of a loop costs update() (caches and branch predictors),
not work update() does: the replayed calls compute exactly the same commands.
"""

from __future__ import annotations

import math
import statistics
import time

from steerpath import Bezier, Gains, KinematicPlant, Path, PathFollower, PlantState, Pose2d, Robot
from steerpath import SmoothstepHeading

IMORO = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]


def main() -> None:
    for label, accel in (("without acceleration bounds", False), ("with acceleration bounds", True)):
        print(label)
        replay(Robot(IMORO, 0.105, 0.05, 0.4, max_drive_accel=0.05 if accel else None,
                     max_steer_accel=0.5 if accel else None))


def replay(robot: Robot) -> None:
    """Print the medians of update() on the replayed poses of one closed loop of ``robot``."""
    path = Path([Bezier([[0, 0], [1, 0], [1, 2], [2, 2]])])
    heading = SmoothstepHeading(0.0, 2 * math.pi, path.length)

    def follower() -> PathFollower:
        return PathFollower(robot, path, heading, Gains(3.0, 0.6, 3.0, 0.05))

    f, plant, pose, state, poses = follower(), KinematicPlant(robot), Pose2d(-0.1, -0.15, 0.2), None, []
    while not f.finished:
        poses.append(pose)
        cmd = f.update(pose, 0.01)
        state = state or PlantState(pose, cmd.angles, (0.0,) * robot.n_wheels)
        state = plant.step(state, cmd, 0.01)
        pose = state.pose
    clock = time.perf_counter_ns
    spare = PlantState(poses[0], cmd.angles, (0.0,) * robot.n_wheels)
    for label, between in (("back to back", False), ("a plant step between calls", True)):
        best = math.inf
        for _ in range(5):
            f, times = follower(), []
            for p in poses:
                t0 = clock()
                c = f.update(p, 0.01)
                times.append((clock() - t0) / 1000.0)
                if between:
                    plant.step(spare, c, 0.01)
            best = min(best, statistics.median(times))
        print(f"update(), {len(poses)} replayed poses, {label}: median {best:.2f} us (best of 5)")


if __name__ == "__main__":
    main()

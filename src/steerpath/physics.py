"""A physics plant: the robot as a MuJoCo model (the ``sim`` extra: ``pip install
'steerpath[sim]'``, mujoco-core), driven by the same commands as the kinematic plant.

The model is generated from the :class:`~steerpath.robot.Robot`: a chassis (mass and inertia
settable) that slides in x, y, z and turns about z (it cannot tip, so a two-wheeled robot
stands too), and per wheel a steering hinge about z at the wheel's position and a drive
hinge about the wheel's axle, with a sphere of the wheel radius touching the ground (condim
3: sliding friction only, so a wheel can steer in place). Gravity presses the wheels on the
floor; the wheels push the robot through their contact friction.

Actuators (every physics step of ``timestep`` seconds):

- steering: a velocity servo on the hinge, its target rate the command's rate plus
  STEER_GAIN times the error to the command's angle at that instant (angle + rate * tau),
  clipped at the robot's steering-rate limit;
- drive: a velocity servo on the axle at the commanded ground speed / wheel radius, clipped
  at the drive-speed limit: a step at the period's start, or with acceleration bounds a
  linear ramp over the period from the last command (a first-order hold);
- with acceleration bounds, each servo's target moves at most its bound per second.

The robot so does its commands later than the kinematic plant, by :meth:`MujocoPlant.lag`;
a scenario run tells the controller (:class:`steerpath.filters.LatencyCompensation`).

What :func:`steerpath.sim.simulate` needs is :meth:`MujocoPlant.step`; the joints' own rates,
measured every physics step, are summed up by :meth:`MujocoPlant.summary` (summary.json),
with each wheel's slip: the velocity of its centre over the ground against the commanded
wheel velocity (speed along the wheel's heading).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass

import numpy as np

from .constraints import ConstraintSet
from .geometry import Pose2d
from .plant import PlantState
from .robot import Robot

#: how to install what the physics plant needs
INSTALL_HINT = "pip install 'steerpath[sim]'"
#: [1/s] the steering servo's gain on the angle error (its target rate: rate + gain * error)
STEER_GAIN = 100.0


class PhysicsUnavailable(ImportError):
    """mujoco is not installed: the physics plant needs the ``sim`` extra."""


def require_mujoco():
    """Import mujoco and return it, or raise :class:`PhysicsUnavailable`."""
    try:
        return importlib.import_module("mujoco")
    except ImportError:
        raise PhysicsUnavailable(f"[plant] type = \"mujoco\" needs MuJoCo, which is not installed "
                                 f"({INSTALL_HINT})") from None


@dataclass(frozen=True)
class PhysicsParameters:
    """The physical robot beyond its :class:`~steerpath.robot.Robot`.

    mass: chassis mass [kg].  inertia: chassis yaw inertia [kg m^2] (None: a uniform box over
    the wheels' extent).  wheel_mass: each wheel's mass [kg].  friction: wheel-ground sliding
    friction coefficient.  timestep: the physics step [s].  drive_armature: the drive joints'
    rotor inertia [kg m^2] (keeps the solver from fighting the wheels).  steer_armature: the
    steering joints' [kg m^2].  drive_gain, steer_gain: the velocity servos' gains
    [N m s/rad].
    """

    mass: float = 20.0
    inertia: float | None = None
    wheel_mass: float = 0.5
    friction: float = 1.0
    timestep: float = 0.001
    drive_armature: float = 0.5
    steer_armature: float = 0.05
    drive_gain: float = 200.0
    steer_gain: float = 20.0


def robot_mjcf(robot: Robot, params: PhysicsParameters = PhysicsParameters()) -> str:
    """The MJCF text of ``robot`` with the physical ``params`` (see the module docstring); Q,
    the body frame's origin, at the axle height."""
    r = robot.wheel_radius
    xs = [w[0] for w in robot.wheels]
    ys = [w[1] for w in robot.wheels]
    a = max(max(xs) - min(xs), 2 * r)
    b = max(max(ys) - min(ys), 2 * r)
    m = params.mass
    izz = params.inertia if params.inertia is not None else m * (a * a + b * b) / 12.0
    ixx, iyy = m * (b * b + (2 * r) ** 2) / 12.0, m * (a * a + (2 * r) ** 2) / 12.0
    wm = params.wheel_mass
    wi = 0.4 * wm * r * r
    constraints = ConstraintSet(robot.constraints, robot.n_wheels)
    wheels, actuators = [], []
    for i, ((x, y), vmax, wmax) in enumerate(zip(robot.wheels, constraints.limits("drive"),
                                                 constraints.limits("steer"))):
        wheels.append(f"""
      <body name="steer_{i + 1}" pos="{x!r} {y!r} 0">
        <joint name="steer_{i + 1}" type="hinge" axis="0 0 1" armature="{params.steer_armature!r}"/>
        <inertial pos="0 0 0" mass="{0.2 * wm!r}" diaginertia="{wi!r} {wi!r} {wi!r}"/>
        <body name="wheel_{i + 1}">
          <joint name="drive_{i + 1}" type="hinge" axis="0 1 0" armature="{params.drive_armature!r}"/>
          <geom name="wheel_{i + 1}" type="sphere" size="{r!r}" mass="{wm!r}" contype="2" conaffinity="1"
                condim="3" friction="{params.friction!r} 0 0" solref="{2 * params.timestep!r} 1"/>
        </body>
      </body>""")
        actuators.append(f'    <velocity name="steer_{i + 1}" joint="steer_{i + 1}" kv="{params.steer_gain!r}" '
                         f'ctrlrange="{-wmax!r} {wmax!r}"/>')
        actuators.append(f'    <velocity name="drive_{i + 1}" joint="drive_{i + 1}" kv="{params.drive_gain!r}" '
                         f'ctrlrange="{-vmax / r!r} {vmax / r!r}"/>')
    return f"""<mujoco model="steerpath">
  <option timestep="{params.timestep!r}" gravity="0 0 -9.81" integrator="implicitfast" cone="elliptic"/>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" contype="1" conaffinity="2" condim="3"
          friction="{params.friction!r} 0 0" solref="{2 * params.timestep!r} 1"/>
    <body name="chassis" pos="0 0 {r!r}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{m!r}" diaginertia="{ixx!r} {iyy!r} {izz!r}"/>{"".join(wheels)}
    </body>
  </worldbody>
  <actuator>
{chr(10).join(actuators)}
  </actuator>
</mujoco>
"""


class MujocoPlant:
    """The robot in MuJoCo (see the module docstring), a :class:`~steerpath.plant.Plant`.

    robot: the wheel layout and limits (its constraint set clips the servos).  params: the
    physical parameters (:class:`PhysicsParameters`; None: the defaults).  settle: seconds of
    physics before the first period, the wheels held, so the robot rests on the floor.

    ``trace`` holds, per period, the command's mode and the largest steering and drive joint
    ratios of its physics steps; ``last`` the state :meth:`step` returned last.
    """

    def __init__(self, robot: Robot, params: PhysicsParameters | None = None, settle: float = 0.2):
        mj = require_mujoco()
        params = params if params is not None else PhysicsParameters()
        self.mj = mj
        self.robot = robot
        self.params = params
        self.model = mj.MjModel.from_xml_string(robot_mjcf(robot, params))
        self.data = mj.MjData(self.model)
        self.settle = float(settle)
        n = robot.n_wheels
        self.n = n
        jid = lambda name: mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        self._steer_q = np.array([self.model.jnt_qposadr[jid(f"steer_{i + 1}")] for i in range(n)])
        self._steer_v = np.array([self.model.jnt_dofadr[jid(f"steer_{i + 1}")] for i in range(n)])
        self._drive_v = np.array([self.model.jnt_dofadr[jid(f"drive_{i + 1}")] for i in range(n)])
        self._pose_q = [self.model.jnt_qposadr[jid(name)] for name in ("x", "y", "yaw")]
        self._wheel_body = [mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_BODY, f"wheel_{i + 1}") for i in range(n)]
        limits = ConstraintSet(robot.constraints, n)
        self._vmax = np.array(limits.limits("drive"))
        self._wmax = np.array(limits.limits("steer"))
        self._drive_accel = np.array(limits.limits("drive", 2)) if robot.max_drive_accel is not None else None
        self._steer_accel = np.array(limits.limits("steer", 2)) if robot.max_steer_accel is not None else None
        self._joints = self._views()  # live: MuJoCo keeps the state's buffers
        self._started = False
        self.stats = {"joint_steer_accel": 0.0, "joint_drive_accel": 0.0, "slip_max": 0.0, "slip_sq": 0.0,
                      "periods": 0}
        self._last_rates = np.zeros(n)
        self._last_speeds = np.zeros(n)
        self.trace: list[tuple[str, float, float]] = []
        self.last: PlantState | None = None

    # -- set-up ----------------------------------------------------------------------
    def _start(self, state: PlantState) -> None:
        mj, d = self.mj, self.data
        d.qpos[self._steer_q] = state.wheel_angles
        d.ctrl[:] = 0.0
        mj.mj_forward(self.model, d)
        h = self.model.opt.timestep
        for _ in range(int(round(self.settle / h))):
            mj.mj_step(self.model, d)
        d.qpos[self._pose_q] = state.pose
        d.qpos[self._steer_q] = state.wheel_angles
        d.qvel[:] = 0.0
        mj.mj_forward(self.model, d)
        self._started = True

    def _move(self, pose: Pose2d) -> None:
        """Put the chassis at ``pose``, its velocities kept: a pose the caller changed since
        the last period (a pose-jump fault: the robot pushed)."""
        self.data.qpos[self._pose_q] = tuple(pose)
        self.mj.mj_forward(self.model, self.data)

    # -- one period ------------------------------------------------------------------
    def step(self, state: PlantState, command, dt: float) -> PlantState:
        """The state ``dt`` [s] after ``state`` under ``command`` (held over the period); the
        first call places the robot at ``state`` (its pose, its wheels' angles) on the floor,
        a later one whose pose differs from the last state returned moves the chassis there."""
        if not self._started:
            self._start(state)
        elif self.last is not None and state.pose != self.last.pose:
            self._move(state.pose)
        mj, m, d = self.mj, self.model, self.data
        steps = max(1, int(round(dt / self.params.timestep)))
        h = dt / steps
        m.opt.timestep = h  # the period in whole steps of about params.timestep
        angles = np.asarray(command.angles, dtype=float)
        rates = np.asarray(command.steer_rates, dtype=float)
        r = self.robot.wheel_radius
        drive_target = np.clip(np.asarray(command.speeds, dtype=float), -self._vmax, self._vmax) / r
        st = self.stats
        q_steer, v_steer, v_drive = self._joints
        q0 = q_steer.copy()
        ctrl_steer, ctrl_drive = d.ctrl[0::2], d.ctrl[1::2]  # views: written in place
        if self._drive_accel is None:
            ctrl_drive[:] = drive_target
        else:
            ramp_from = ctrl_drive.copy()
        peak_steer = np.zeros(self.n)
        peak_drive = np.zeros(self.n)
        lo, hi, gain = -self._wmax, self._wmax, STEER_GAIN
        for k in range(steps):
            tau = (k + 1) * h
            want = np.minimum(np.maximum(rates + gain * (angles + rates * tau - q_steer), lo), hi)
            if self._steer_accel is not None:
                room = self._steer_accel * h
                want = np.minimum(np.maximum(want, ctrl_steer - room), ctrl_steer + room)
            ctrl_steer[:] = want
            if self._drive_accel is not None:
                room = self._drive_accel * h / r
                ramp = ramp_from + (drive_target - ramp_from) * ((k + 1) / steps)
                ctrl_drive[:] = np.minimum(np.maximum(ramp, ctrl_drive - room), ctrl_drive + room)
            mj.mj_step(m, d)
            np.maximum(peak_steer, np.abs(v_steer), out=peak_steer)
            np.maximum(peak_drive, np.abs(v_drive), out=peak_drive)
        self.trace.append((str(command.mode), float(np.max(peak_steer / self._wmax)),
                           float(np.max(peak_drive * r / self._vmax))))
        # per period: the joints' mean rates, their changes, each wheel's slip
        steer_rates = (q_steer - q0) / dt
        speeds = v_drive * r
        for key, value, last, bound in (("joint_steer_accel", steer_rates, self._last_rates, self.robot.max_steer_accel),
                                        ("joint_drive_accel", speeds, self._last_speeds, self.robot.max_drive_accel)):
            if bound is not None:
                st[key] = max(st[key], float(np.max(np.abs(value - last))) / dt / bound)
        self._last_rates, self._last_speeds = steer_rates, speeds.copy()
        slip = self.slip(command, dt)
        st["slip_max"] = max(st["slip_max"], float(np.max(slip)))
        st["slip_sq"] += float(np.mean(slip ** 2))
        st["periods"] += 1
        x, y, theta = (float(d.qpos[i]) for i in self._pose_q)
        self.last = PlantState(Pose2d(x, y, theta), tuple(float(a) for a in q_steer),
                               tuple(float(v) for v in speeds), tuple(float(w) for w in steer_rates))
        return self.last

    def lag(self, dt: float) -> float:
        """How much later [s] than the kinematic plant this plant does a command of period
        ``dt`` [s]: with drive-acceleration bounds half the period (its drives ramp over the
        period where the kinematic plant steps at its start), else 0. The drive servos' own
        lag is left out: with the default parameters 1.8 ms measured behind a ramp of 4 m/s^2
        (tests/test_physics.py), 7 mm at 4 m/s."""
        return 0.5 * dt if self._drive_accel is not None else 0.0

    def steering_delay(self, dt: float) -> float:
        """How much later [s] this plant's drives do a command of period ``dt`` [s] than its
        steering: their :meth:`lag` (the steering servos follow their set-points at once);
        the delay that puts each wheel's direction with its speed
        (:class:`steerpath.filters.SteeringDelay`)."""
        return self.lag(dt)

    def _views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The steering joints' positions and velocities and the drive joints' velocities, as
        live views into the simulation's state (the generated model lays each set out evenly
        spaced)."""
        d = self.data

        def view(array, index):
            step = int(index[1] - index[0]) if len(index) > 1 else 1
            if step <= 0 or not np.array_equal(index, index[0] + step * np.arange(len(index))):
                raise RuntimeError("physics: the model's wheel joints are not evenly spaced")  # a bug
            return array[index[0]:index[-1] + 1:step]
        return view(d.qpos, self._steer_q), view(d.qvel, self._steer_v), view(d.qvel, self._drive_v)

    def wheel_velocities(self) -> np.ndarray:
        """Each wheel centre's velocity over the ground (world frame, x and y) [m/s], (n, 2)."""
        out = np.empty((self.n, 2))
        res = np.zeros(6)
        for i, body in enumerate(self._wheel_body):
            self.mj.mj_objectVelocity(self.model, self.data, self.mj.mjtObj.mjOBJ_BODY, body, res, 0)
            out[i] = res[3:5]
        return out

    def slip(self, command, dt: float) -> np.ndarray:
        """Per wheel, |centre velocity - commanded wheel velocity| [m/s] at the end of a
        period ``dt`` [s] of ``command``: its speed along the wheel's commanded heading then
        (theta + angle + rate dt)."""
        theta = float(self.data.qpos[self._pose_q[2]])
        heading = theta + np.asarray(command.angles) + np.asarray(command.steer_rates) * dt
        want = np.asarray(command.speeds)[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
        return np.hypot(*(self.wheel_velocities() - want).T)

    def summary(self) -> dict:
        """summary.json's physics figures: the largest joint rates over their bounds
        (``joint_max_drive_ratio``: |drive joint velocity| x radius / max_drive_speed,
        ``joint_max_steer_ratio``: |steering joint velocity| / max_steer_rate, every physics
        step), with acceleration bounds the joints' per-period rate changes over them, and
        the wheels' slip [m/s] (largest, and root mean square over the periods)."""
        st = self.stats
        out = {"plant": "mujoco", "joint_max_drive_ratio": max((p[2] for p in self.trace), default=0.0),
               "joint_max_steer_ratio": max((p[1] for p in self.trace), default=0.0)}
        if self.robot.max_drive_accel is not None:
            out["joint_max_drive_accel_ratio"] = st["joint_drive_accel"]
        if self.robot.max_steer_accel is not None:
            out["joint_max_steer_accel_ratio"] = st["joint_steer_accel"]
        out["max_slip_speed"] = st["slip_max"]
        out["rms_slip_speed"] = math.sqrt(st["slip_sq"] / st["periods"]) if st["periods"] else 0.0
        return out


class JointOdometry:
    """Wheel odometry: the pose integrated from the wheels' measured joints (the forward
    kinematics of their steering angles and drive speeds, least squares), for
    :func:`steerpath.sim.simulate`'s ``pose_filter`` so the controller sees it instead of the
    true pose, and drift shows. ``robot``: its wheel layout; ``plant``: a :class:`MujocoPlant`
    (its ``last`` state is read). The first pose is the true start."""

    def __init__(self, robot: Robot, plant: MujocoPlant):
        from .kinematics import ForwardKinematics

        self.fk = ForwardKinematics(robot.wheels)
        self.plant = plant
        self.pose: Pose2d | None = None
        self.drift = 0.0

    def update(self, measured: Pose2d, command, dt: float) -> Pose2d:
        """The odometry pose now, ``dt`` [s] after the last (``measured``: the true pose, used
        only at the start and to record the drift; ``command``: the last one, unused: the
        joints tell what the wheels did)."""
        state = self.plant.last
        if self.pose is None or state is None:
            self.pose = Pose2d(*measured)
            return self.pose
        # the period's mean wheel velocities: the angle at mid-period, the speed at its end
        angles = np.asarray(state.wheel_angles) - 0.5 * np.asarray(state.wheel_rates) * dt
        speeds = np.asarray(state.wheel_speeds)
        twist = self.fk.twist_from_velocities([(s * math.cos(a), s * math.sin(a)) for a, s in zip(angles, speeds)])
        self.pose = self.pose.exp(twist, dt)
        self.drift = max(self.drift, math.hypot(self.pose.x - measured.x, self.pose.y - measured.y))
        return self.pose

    def summary(self) -> dict:
        """summary.json: ``feedback`` and the largest ``odometry_drift`` [m] from the true pose."""
        return {"feedback": "odometry", "odometry_drift": self.drift}


__all__ = ["INSTALL_HINT", "JointOdometry", "MujocoPlant", "PhysicsParameters", "PhysicsUnavailable", "require_mujoco", "robot_mjcf"]

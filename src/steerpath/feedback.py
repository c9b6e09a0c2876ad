"""The feedback law: error signals and the per-metre control terms (pure functions).

At the virtual target s the errors are taken in the path's Serret-Frenet frame, and every
control law is a gain times the base speed v (docs/controller.md, "Control laws"): the
target's progress s_dot = ks v, the yaw rate omega = kb v, the velocity direction psi_v =
psi_t + sigma(ye). The derivatives the wheel rates need (kv = psi_v_dot / v and
kb' = kb_dot / v) are per metre too, so none of these terms depends on v.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .commands import Gains, TrackingErrors
from .geometry import TWO_PI, Pose2d, _new
from .heading import HeadingSample
from .paths import PathFrame


class ControlTerms(NamedTuple):
    """The speed-independent terms of the control law at one state (docs/controller.md, "Control laws").

    progress: ks = s_dot / v.  yaw: kb = omega_b / v [rad/m].
    velocity_turn: kv = psi_v_dot / v [rad/m].  yaw_change: kb' = kb_dot / v [rad/m^2].
    velocity_direction: psi_v [rad].  approach_angle: sigma [rad].
    errors: the :class:`TrackingErrors` at that state.
    """

    progress: float
    yaw: float
    velocity_turn: float
    yaw_change: float
    velocity_direction: float
    approach_angle: float
    errors: TrackingErrors


def control_terms(pose: Pose2d, frame: PathFrame, heading: HeadingSample, gains: Gains) -> ControlTerms:
    """Errors and the per-metre control terms at ``pose`` (world frame) against the target
    ``frame``, with the desired ``heading`` sample there and the control ``gains``."""
    k1, k2, k3, eps = gains.along_track, gains.approach_sine, gains.heading, gains.boundary_layer
    fx, fy, psi_t, cc, _ = frame
    theta_d, rate, acceleration = heading
    c, sn = math.cos(psi_t), math.sin(psi_t)
    dx, dy = pose[0] - fx, pose[1] - fy
    xe = c * dx + sn * dy
    ye = -sn * dx + c * dy
    th_e = (theta_d - pose[2] + math.pi) % TWO_PI - math.pi  # wrap_angle, inline
    a = (ye if ye > 0.0 else -ye) + eps
    kye = k2 * ye
    u = kye / a
    # sqrt((1 - k2^2) ye^2 + 2 eps |ye| + eps^2) = sqrt(a^2 - (k2 ye)^2), a - |k2 ye| >= eps
    r = math.sqrt((a - kye) * (a + kye))
    sin_sig, cos_sig = -u, r / a
    sigma = -math.asin(u)
    dsig = -k2 * eps / (a * r)
    ks = k1 * xe + cos_sig
    kb = k3 * th_e + rate * ks
    kx = ks * (cc * ye - 1.0) + cos_sig
    ky = -ks * cc * xe + sin_sig
    kth = -k3 * th_e
    kv = cc * ks + dsig * ky
    kbp = k3 * kth + acceleration * ks * ks + rate * (k1 * kx - dsig * ky * sin_sig)
    errors = _new(TrackingErrors, (xe, ye, th_e, -sigma))
    return _new(ControlTerms, (ks, kb, kv, kbp, psi_t + sigma, sigma, errors))


__all__ = ["ControlTerms", "control_terms"]

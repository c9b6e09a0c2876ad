"""The follower's two per-wheel passes, written out for a given number of wheels.

Every period :class:`~steerpath.follower.PathFollower` runs two passes over the wheels in
plain scalar math. As a Python loop, each wheel costs its iteration, tuple unpacking and
list appends, about as much as its arithmetic. So each pass is generated once per wheel
count n, with every wheel's values in local variables and the results built as list and
tuple displays: only the arithmetic is left (4 wheels: update() 9.3 -> 8.0 us, measured hot).

The templates below are the one definition of each pass; :func:`wheel_pass` and
:func:`setpoint_pass` document them. tests/test_kernels.py checks both against
:func:`~steerpath.follower.wheel_rates` and a direct computation, for 1 to 8 wheels.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Callable

#: below this |w_i|^2 a wheel is treated as exactly singular (ICR on its axis)
SINGULAR_D = 1e-24
#: a wheel rolling slower than this fraction of v (|w_i| < SLOW_WHEEL) is not stopped for
SLOW_WHEEL = 0.3

_WHEEL = """
    wx = ca - kb * ly{i}
    wy = sa + kb * lx{i}
    d = wx * wx + wy * wy
    q{i} = sqrt(d)
    g{i} = 1.0
    if d > singular:
        r{i} = (wx * (gx + kbp * lx{i}) + wy * (gy + kbp * ly{i})) / d
        a{i} = p{i} + ((atan2(wy, wx) - p{i} + pi) % two_pi - pi)
        lag = a{i} - p{i}
        if reversal:
            if lag > half_pi:
                a{i} -= pi
                g{i} = -1.0
                lag = a{i} - p{i}
            elif lag < -half_pi:
                a{i} += pi
                g{i} = -1.0
                lag = a{i} - p{i}
        if (lag > limit or -lag > limit) and (q{i} >= slow or lag > half_pi or -lag > half_pi):
            jumped = True
        if r{i} > peak_steer:
            peak_steer = r{i}
        elif -r{i} > peak_steer:
            peak_steer = -r{i}
    else:
        r{i} = lag = 0.0
        a{i} = p{i}
    if q{i} > peak_drive:
        peak_drive = q{i}
    m{i} = grow * q{i} - half * lq{i} - half2 * bq{i}
    n{i} = grow * r{i} - half * lr{i} - half2 * br{i}
    if m{i} < 0.0:  # the drive changes sign within the period: the wheel passes the ICR
        if not reversal:
            m{i} = 0.0
        elif -m{i} > peak_mean_drive:
            peak_mean_drive = -m{i}
    elif m{i} > peak_mean_drive:
        peak_mean_drive = m{i}
    if n{i} > peak_mean_steer:
        peak_mean_steer = n{i}
    elif -n{i} > peak_mean_steer:
        peak_mean_steer = -n{i}
    if lag * n{i} > 0.0:
        gap = lag if lag > 0.0 else -lag
        if gap <= near:
            c = (step - gap) / ((n{i} if n{i} > 0.0 else -n{i}) * dt)
            if c < v_catch:
                v_catch = c
"""

_WHEEL_PASS = """
def wheel_pass(wheels, ca, sa, kb, gx, gy, kbp, prev, last_drive, last_steer, half,
               before_drive, before_steer, half2, limit, slow, reversal, step, near, dt, limits,
               sqrt=math.sqrt, atan2=math.atan2, pi=math.pi, two_pi=2.0 * math.pi,
               half_pi=0.5 * math.pi, singular=SINGULAR_D):
    {lxy} = wheels
    {p}, = prev
    {lq}, = last_drive
    {lr}, = last_steer
    {bq}, = before_drive
    {br}, = before_steer
    peak_drive = peak_steer = peak_mean_drive = peak_mean_steer = 0.0
    v_catch = math.inf
    jumped = False
    grow = 1.0 + half + half2
{body}
    base, drive_limit, steer_limit = limits
    v = v_mean = base
    if peak_drive > 0.0 and drive_limit < v * peak_drive:
        v = drive_limit / peak_drive
    if peak_steer > 0.0 and steer_limit < v * peak_steer:
        v = steer_limit / peak_steer
    if peak_mean_drive > 0.0 and drive_limit < v_mean * peak_mean_drive:
        v_mean = drive_limit / peak_mean_drive
    if peak_mean_steer > 0.0 and steer_limit < v_mean * peak_mean_steer:
        v_mean = steer_limit / peak_mean_steer
    return ([{q}], [{r}], [{a}], [{g}], [{m}], [{n}], v, v_mean,
            0.0 if v_catch < 0.0 else v_catch, jumped)
"""

_SETPOINT = """
    w{i} = (a{i} - p{i}) * inv_dt + v * n{i}
    if w{i} > cap:
        w{i} = cap
    elif w{i} < low:
        w{i} = low
"""

_SETPOINT_PASS = """
def setpoint_pass(signs, mean_drive, angles, prev, mean_steer, v, cap, dt):
    {g}, = signs
    {m}, = mean_drive
    {a}, = angles
    {p}, = prev
    {n}, = mean_steer
    inv_dt = 1.0 / dt
    low = -cap
{body}
    return ({p},), ({speeds},), ({w},), [{ends}]
"""


def _names(prefix: str, n: int) -> str:
    return ", ".join(f"{prefix}{i}" for i in range(n))


@lru_cache(maxsize=None)
def _compile(n: int) -> tuple[Callable, Callable]:
    names = {key: _names(key, n) for key in ("p", "lq", "lr", "bq", "br", "q", "r", "a", "g", "m", "n", "w")}
    first = _WHEEL_PASS.format(lxy=", ".join(f"(lx{i}, ly{i})" for i in range(n)) + ",",
                               body="".join(_WHEEL.format(i=i) for i in range(n)), **names)
    second = _SETPOINT_PASS.format(body="".join(_SETPOINT.format(i=i) for i in range(n)),
                                   speeds=", ".join(f"g{i} * v * m{i}" for i in range(n)),
                                   ends=", ".join(f"p{i} + w{i} * dt" for i in range(n)), **names)
    scope = {"math": math, "SINGULAR_D": SINGULAR_D, "SLOW_WHEEL": SLOW_WHEEL}
    exec(compile(first + second, f"<steerpath.kernels, {n} wheels>", "exec"), scope)
    return scope["wheel_pass"], scope["setpoint_pass"]


def wheel_pass(n: int) -> Callable:
    """The per-wheel pass for ``n`` wheels: a function of

    ``(wheels, ca, sa, kb, gx, gy, kbp, prev, last_drive, last_steer, half, before_drive,
    before_steer, half2, limit, slow, reversal, step, near, dt, limits)``: the wheels' positions l_i = (x, y)
    [m] (body frame); the velocity direction in the body frame (cos, sin); kb [rad/m];
    g = (kv - kb) v_hat [rad/m]; kb' [rad/m^2]; the steering set-points at the start of the
    period [rad]; last period's drive speeds and steering rates per unit v and ``half``, the
    fraction of their change to extrapolate by; those of the period before it and ``half2``,
    likewise (the mean of a quadratic through the three states; 0: linear in the last two);
    the angle ``limit`` [rad] beyond which a wheel must stop to steer, unless it rolls at
    under ``slow`` times v and needs less than a quarter turn (SLOW_WHEEL while tracking, 0
    at a junction);
    wheel reversal on or off; one steering step and the catch-up window [rad]; the period [s];
    the uniform bounds' limits (base speed [m/s], drive speed [m/s], steering rate [rad/s]).

    It returns, per wheel, the drive speed |w_i| and steering rate N_i / D_i per unit v
    (MATH.md 8; 0 at the ICR), the desired angle nearest the set-point (modulo pi with
    reversal), the drive sign (-1 reversed), the extrapolated mean drive speed (signed along
    the wheel's drive direction now: < 0 only with reversal, where the wheel passes the ICR
    within the period; else clipped at 0) and steering rate per unit v, f + half (f - f_last)
    + half2 (f - f_before) for either rate f; then the largest v [m/s] the uniform bounds
    admit at the start state's rates and at the mean rates (inf where nothing bounds it),
    the catch-up speed [m/s]
    (the largest v at which every set-point lagging by at most ``near`` catches up within the
    period) and whether a wheel jumped (must stop to steer).
    """
    return _compile(n)[0]


def setpoint_pass(n: int) -> Callable:
    """The set-point pass for ``n`` wheels: a function of

    ``(signs, mean_drive, angles, prev, mean_steer, v, cap, dt)``: the drive signs, the mean
    drive speeds per unit v, the desired angles [rad] at the end of the period, the
    set-points at its start [rad], the mean steering rates per unit v, the speed v [m/s],
    max_steer_rate [rad/s] and the period [s].

    It returns the set-points at the start, the signed drive speeds [m/s] and the steering
    rates [rad/s] (tuples): each set-point moves at v times its mean rate towards its desired
    angle, at most ``cap``; and the list of where the set-points end the period [rad].
    """
    return _compile(n)[1]

"""The speed policy for velocity bounds: the look-ahead corrector of a zero-order hold.

At a state the first-order constraints admit v* (every actuator rate is linear in v), but v
is held over a period while the state moves, so the realised rates would pass a bound by
O(dt). :class:`LookAhead` bounds the rates *averaged over the coming period* instead: the
mean of the quadratic through the rates per unit v at the last period starts (and now), or
through the last one, now and the state the period ends in (probed), and lets lagging
steering set-points catch up. docs/controller.md ("Discretisation") explains every rule;
their thresholds are the fields of :class:`SpeedConfig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

from .constraints import ConstraintSet, UnitRates
from .errors import InvalidParameter, check_number
from .geometry import _new
from .wheels import Ahead, WheelPass, WheelRates, held_wheels, signed_drive, wheel_pass, without_held


@dataclass(frozen=True)
class SpeedConfig:
    """The thresholds of the look-ahead (docs/controller.md, "Discretisation").

    fast_change: where the extrapolated mean lowers v by more than this fraction, the end
        state of the period is probed and bounded too.
    rescale: where the period then runs more than this fraction slower than the speed its
        mean was taken at, the mean drive speeds are taken again over the shorter distance.
    fast_rise: where v would rise by more than this fraction in a period, the end state is
        probed too, and v grows by at most ``rise`` times the last period's distance, or to a
        period of ``rise_floor`` robot sizes (max |l_i|), whichever is more.
    disagree: after a probed period the next one probes again while the extrapolation would
        differ from the interpolated means by more than this many steering steps.
    catch_up: a steering set-point lagging its desired angle by up to this many steering
        steps (max_steer_rate * dt) is caught up by slowing down; beyond, it is steered out
        while driving.
    refine: where a probed period's means admit less than this fraction of the speed they
        were taken at (the rates grow several-fold within the period: a hook at the path's
        end, a tight bend entered fast), the speed is searched again between the two, each
        candidate bounded by its own probe and means, in ``refine_steps`` geometric halvings.
    """

    fast_change: float = 0.05
    rescale: float = 0.005
    fast_rise: float = 0.1
    rise: float = 2.0
    rise_floor: float = 1e-3
    disagree: float = 0.01
    catch_up: float = 1.5
    refine: float = 0.5
    refine_steps: int = 6

    def __post_init__(self) -> None:
        for name in ("fast_change", "rescale", "fast_rise", "rise", "rise_floor", "disagree", "catch_up", "refine"):
            object.__setattr__(self, name, check_number(getattr(self, name), name, "> 0"))
        if not isinstance(self.refine_steps, int) or isinstance(self.refine_steps, bool) or not 0 <= self.refine_steps <= 60:
            raise InvalidParameter("refine_steps", "an integer in [0, 60]", self.refine_steps)


def mean_weights(h: float, xa: float, xb: float | None) -> tuple[float, float]:
    """The weights (wa, wb) of the mean over [0, h] of the quadratic through the rates f now
    (at 0), fa at the distance ``xa`` and fb at ``xb`` [m] (either side, distinct, nonzero):
    f + wa (f - fa) + wb (f - fb). ``xb`` None: of the line through the first two (wb = 0)."""
    if xb is None:
        return -0.5 * h / xa, 0.0
    t = h * h / 3.0
    return (0.5 * xb * h - t) / (xa * (xa - xb)), (0.5 * xa * h - t) / (xb * (xb - xa))


#: one period's record: drive and steering rates per unit v, distance [m], period [s] and signs
Period = tuple[list, list, float, float, list]
#: the inputs of :func:`~steerpath.wheels.wheel_pass` before its ``ahead`` (the state now)
Geometry = tuple


class LookAhead:
    """The look-ahead corrector over the follower's constraint set ``constraints``.

    ``steer_caps``: each wheel's steering-rate limit [rad/s] (inf: none); ``reversal``: wheel
    reversal on; ``size``: the robot's size max |l_i| [m]; ``probe(pose, terms, v, dt)``: the
    wheel rates per unit v one period at speed v ahead; ``config``: the thresholds;
    ``angle_limits``: the wheels' steering-angle limits (None: none). It keeps
    the last two periods' rates (:meth:`record`, :meth:`reset`)."""

    def __init__(self, constraints: ConstraintSet, steer_caps: Sequence[float], reversal: bool,
                 size: float, probe: Callable[..., WheelRates], config: SpeedConfig | None = None,
                 angle_limits: Sequence[tuple[float, float]] | None = None):
        self.constraints = constraints
        self.config = config or SpeedConfig()
        self.steer_caps = tuple(steer_caps)
        self.steer_cap = min(self.steer_caps)
        self.reversal = reversal
        self.rise_floor = self.config.rise_floor * size  # [m]
        self.probe = probe
        self.angle_limits = angle_limits
        self.probes = 0  # periods whose end state was probed (a count for tests and studies)
        self.held = None  # per wheel, whether it is held this period (steerpath.wheels.held_wheels)
        self.designed = None  # per wheel, whether the path passes it next to its ICR (wheel_pass)
        cfg = self.config  # the thresholds as factors, for the period that keeps its guess
        self._rise, self._keep, self._slack = 1.0 + cfg.fast_rise, 1.0 - cfg.fast_change, 1.0 - cfg.rescale
        self.reset()

    def reset(self) -> None:
        """Forget the periods before (after a stop, a manoeuvre or a restart)."""
        self.last: Period | None = None
        self.before: Period | None = None
        self._third = None  # the period before the last in the last one's signs (see _behind)
        self.recheck = False  # probe the end state again: the extrapolation disagreed with it

    def record(self, drive: list, steer: list, distance: float, dt: float, signs: list) -> None:
        """Keep a tracked period's start-state rates per unit v (``drive``, ``steer``), its
        ``distance`` [m], period ``dt`` [s] and drive ``signs`` (a period without motion ends
        the record: the next one starts afresh)."""
        before = self.before = self.last
        self.last = (drive, steer, distance, dt, signs) if distance > 0.0 else None
        self._third = None  # the period before the last as _behind gives it, taken once here
        if self.last is not None and before is not None:
            before_drive, before_steer, d2, _, before_signs = before
            if before_signs != signs:
                before_drive = signed_drive(before_drive, before_signs, signs)
            self._third = (before_drive, before_steer, -(distance + d2))

    def guess(self, dt: float) -> Ahead | None:
        """The ``ahead`` of :func:`~steerpath.wheels.wheel_pass` for the guess that a period
        of ``dt`` [s] runs as far as the last one (the mean of the quadratic through the last
        two period starts and now; linear after a stop); None when there is no last period or
        the end state is due to be probed again."""
        if self.last is None or self.recheck:
            return None
        last_drive, last_steer, distance, last_dt, _ = self.last
        before = self._third
        wa, wb = mean_weights(distance * dt / last_dt, -distance, before and before[2])
        third = before or self.last
        return last_drive, last_steer, third[0], third[1], wa, wb

    def speed(self, m: WheelPass, yaw: float = 0.0) -> float:
        """The largest v [m/s] the first-order constraints admit at the mean rates of the
        wheel pass ``m`` (and the yaw rate per unit v ``yaw`` [rad/m])."""
        return self.constraints.speed_from_peaks(m.mean_drive, m.mean_steer, m.peak_mean_drive,
                                                 m.peak_mean_steer, yaw)

    def period(self, pose, terms, geometry: Geometry, wheels: WheelPass, guessed: bool,
               steps: Sequence[float] | None, v: float, dt: float, cap: float,
               look_ahead: bool = True) -> tuple[UnitRates, float]:
        """The period's mean rates per unit v and its speed [m/s].

        ``pose``, ``terms``: the state now and its control terms; ``geometry``: the inputs of
        its wheel pass ``wheels``, which took the means of :meth:`guess` when ``guessed``;
        ``steps``: each wheel's steering step [rad] for the catch-up (None: no catch-up);
        ``v``: the speed the state's own bounds admit [m/s]; ``dt``: the period [s]; ``cap``:
        the speed that lands the target on the next stop [m/s] (the period is then that much
        shorter, and its drive means are taken over it). ``look_ahead`` off: the rates now are
        the period's.

        The guess's mean is kept when the speed it admits is within ``rescale`` of the guess,
        no probe is due and no wheel's drive sign changed since the last period. Otherwise
        :meth:`_corrected`."""
        if guessed and wheels.signs == self.last[4]:
            rescale = self.config.rescale
            distance = self.last[2]
            v_mean = self.constraints.speed_from_peaks(wheels.mean_drive, wheels.mean_steer, wheels.peak_mean_drive,
                                                       wheels.peak_mean_steer)  # (self.speed, inline)
            v_out = v_mean if v_mean < v else v
            gap = v_out * dt - distance
            if (v * dt <= self._rise * distance and v_mean >= self._keep * v
                    and v_out >= self._slack * v and -rescale * distance <= gap <= rescale * distance):
                if wheels.catch_up < v_out:
                    v_out = wheels.catch_up
                mean_drive = wheels.mean_drive
                if cap < self._slack * v_out:
                    # landing shortens the period: its mean drive speeds are taken again over
                    # the distance it travels (as the rescale below), kept where still admissible
                    last_drive, last_steer, distance, before = self._behind(wheels.signs)
                    landing = self.means(geometry, last_drive, last_steer, mean_weights(
                        cap * dt, -distance, before and before[2]), before, None, dt)
                    if cap * landing.peak_mean_drive <= self.constraints.drive_limit:
                        mean_drive = landing.mean_drive
                return _new(UnitRates, (mean_drive, wheels.mean_steer, terms.yaw)), v_out
        return self._corrected(pose, terms, geometry, wheels, steps, v, dt, cap, look_ahead)

    def means(self, geometry: Geometry, other_drive, other_steer, weights, third, steps, dt) -> WheelPass:
        """The wheel pass of the state now (its inputs ``geometry``) with the mean over the
        period ``dt`` [s] towards another state (``other_drive``, ``other_steer``) and
        optionally a ``third`` ((drive, steer, ...)), with the mean ``weights``; the catch-up
        with the steering ``steps`` [rad] (None: none)."""
        third_drive, third_steer = (other_drive, other_steer) if third is None else third[:2]
        wp = wheel_pass(*geometry, (other_drive, other_steer, third_drive, third_steer, *weights),
                        steps, self.config.catch_up, dt, self.angle_limits, self.designed)
        return wp if self.held is None else held_wheels(wp, self.held, None)

    def _corrected(self, pose, terms, geometry: Geometry, wheels: WheelPass, steps, v: float, dt: float,
                   cap: float, look_ahead: bool) -> tuple[UnitRates, float]:
        """The period bounded again: its mean over a period at ``v``, extrapolated from the
        last two periods or interpolated towards the probed end state (in the first period
        after a stop, where the extrapolation lowers v by more than ``fast_change``, and
        where v would rise by more than ``fast_rise``, then by at most ``rise`` times the
        last period), the end state bounded too; after a probed period the next one probes
        again (a correction of the means only) while the two disagree by more than
        ``disagree`` steering steps, unless that lowers v by more than ``fast_change`` below
        the extrapolation (a probe into the steering spike of a wheel near the ICR); and
        where the period then runs more than ``rescale`` slower, the drive means are taken
        again over the distance it travels."""
        cfg = self.config
        drive, steer, signs = wheels.drive, wheels.steer, wheels.signs
        last = self.last
        probed = last is None
        if look_ahead and last is not None:
            last_drive, last_steer, distance, before = self._behind(signs)
        corrector = None  # the extrapolated means, when the end state is probed to correct them
        for _ in range(2):
            if not look_ahead:
                other_drive, other_steer, xa, third = drive, steer, math.inf, None  # no extrapolation
            elif probed:
                self.probes += 1
                other = self.probe(pose, terms, v, dt)
                other_drive, other_steer, xa = other.drive, other.steer, v * dt     # ahead
                if self.reversal:  # (the tracking pass kept no directions: taken again)
                    other_drive = _signed_probe(wheel_pass(*geometry[:7]).directions, other)
                third = None if last is None else (last_drive, last_steer, -distance)
            else:
                other_drive, other_steer, xa, third = last_drive, last_steer, -distance, before
            mean = self.means(geometry, other_drive, other_steer, mean_weights(v * dt, xa, third and third[2]),
                              third, steps, dt)
            v_mean = self.speed(mean)
            if probed or not look_ahead:
                break
            if v * dt > (1.0 + cfg.fast_rise) * distance:  # v rises fast: probe a period at most
                v = min(v, max(cfg.rise * distance, self.rise_floor) / dt)  # rise times the last one
            elif v_mean >= (1.0 - cfg.fast_change) * v:
                if not self.recheck:
                    break
                # the extrapolation disagreed with the probed end state last period: correct it
                corrector = (mean, v_mean, other_drive, other_steer, xa, third)
            probed = True
        if corrector is not None and v_mean < (1.0 - cfg.fast_change) * corrector[1]:
            # the end state is too far off for a correction (a rate spike: a wheel passing near
            # the ICR; its mean over a period at v would stall v): the extrapolation stands
            mean, v_mean, other_drive, other_steer, xa, third = corrector
            probed = self.recheck = False
        v_out = v_mean if v_mean < v else v
        if probed and look_ahead:
            if corrector is None:  # (a correction is of the means only)
                v_out = min(v_out, self._end_speed(other))
                if v_out < cfg.refine * v:
                    v_out, mean, other_drive, other_steer, xa = self._refined(
                        pose, terms, geometry, steps, v_out, v, dt, third,
                        (mean, other_drive, other_steer, xa))
            self.recheck = self._disagrees(geometry, wheels, mean, v, dt)
        if cap < v_out:
            v_out = cap
        mean_drive = mean.mean_drive
        if v_out < (1.0 - cfg.rescale) * v:
            # the drive speeds of the period actually travelled; the quadratic's mean over the
            # shorter distance need not lie between those at the start and the mean at v (a
            # sharp bend, pose noise), so it is bounded again
            shorter = self.means(geometry, other_drive, other_steer,
                                 mean_weights(v_out * dt, xa, third and third[2]), third, None, dt)
            mean_drive = shorter.mean_drive
            if self.constraints.drive_limit < v_out * shorter.peak_mean_drive:
                v_out = self.constraints.drive_limit / shorter.peak_mean_drive
            if self.constraints.others:
                v_out = min(v_out, self.constraints.speed_from_peaks(
                    shorter.mean_drive, mean.mean_steer, shorter.peak_mean_drive, mean.peak_mean_steer))
        v_catch = mean.catch_up
        return _new(UnitRates, (mean_drive, mean.mean_steer, terms.yaw)), v_catch if v_catch < v_out else v_out

    def _end_speed(self, other: WheelRates) -> float:
        """The largest v [m/s] the first-order constraints admit at a probed end state's rates
        per unit v ``other``."""
        steer = other.steer if self.held is None else without_held(other.steer, self.held)
        return self.constraints.speed_from_peaks(other.drive, steer, max(other.drive), max(map(abs, steer)))

    def _refined(self, pose, terms, geometry: Geometry, steps, lo: float, hi: float, dt: float,
                 third, found: tuple) -> tuple:
        """The fastest speed in [``lo``, ``hi``] [m/s] found in ``refine_steps`` geometric
        halvings whose period admits it: its own end state probed, the means of the quadratic
        through it (and ``third``, the last period) admitting it. ``lo``, with the means
        ``found`` (mean, drive, steer, distance of the other state), when no faster one is
        admitted. Returns the speed and its means as ``found``."""
        best = (lo, *found)
        directions = wheel_pass(*geometry[:7]).directions if self.reversal else None
        for _ in range(self.config.refine_steps):
            u = math.sqrt(lo * hi)
            if not lo < u < hi:
                break
            self.probes += 1
            other = self.probe(pose, terms, u, dt)
            other_drive = other.drive if directions is None else _signed_probe(directions, other)
            mean = self.means(geometry, other_drive, other.steer, mean_weights(u * dt, u * dt, third and third[2]),
                              third, steps, dt)
            if self.speed(mean) >= u:
                lo, best = u, (u, mean, other_drive, other.steer, u * dt)
            else:
                hi = u
        return best

    def _disagrees(self, geometry: Geometry, wheels: WheelPass, mean: WheelPass, v: float, dt: float) -> bool:
        """In a period whose mean rates were interpolated towards the probed end state:
        whether the extrapolation from the last period (and the state now, ``wheels``, from
        its ``geometry``; ``v`` [m/s], ``dt`` [s]) would differ from them by more than
        ``disagree`` steering steps (so the next period probes again). True after a stop (no
        last period)."""
        if self.last is None:
            return True
        other_drive, other_steer, distance, before = self._behind(wheels.signs)
        ext = self.means(geometry, other_drive, other_steer,
                         mean_weights(v * dt, -distance, before and before[2]), before, None, dt)
        step = self.steer_cap * dt  # [rad]
        peak = mean.peak_mean_drive
        # a relative mismatch of the drive speeds turns the tracks by about as many rad, a
        # steering rate mismatch turns the wheels by v dt times it over the period
        dd = max(abs(a - b) for a, b in zip(ext.mean_drive, mean.mean_drive)) / peak if peak > 0.0 else 0.0
        ds = v * dt * max(abs(a - b) for a, b in zip(ext.mean_steer, mean.mean_steer))
        limit = self.config.disagree * step
        return dd > limit or ds > limit

    def _behind(self, signs: list[float] | None):
        """The last period's drive speeds and steering rates per unit v (drive speeds in the
        sign convention of ``signs``, the drive signs now; None: the last period's), its
        distance [m], and (drive, steer, -distance to it [m]) of the period before it (None
        if there was none since the last stop)."""
        last_drive, last_steer, distance, _, last_signs = self.last
        before = self._third  # (in the last period's signs: negated twice is as negated once)
        if signs is not None and last_signs != signs:
            last_drive = signed_drive(last_drive, last_signs, signs)
            if before is not None:
                before = (signed_drive(before[0], last_signs, signs), before[1], before[2])
        return last_drive, last_steer, distance, before


def _signed_probe(directions: Sequence[tuple[float, float]], other: WheelRates) -> list[float]:
    """The probed drive speeds per unit v ``other.drive``, negated for a wheel whose w_i
    points against the one now (``directions``): it passes the ICR within the period,
    reversing, as :func:`~steerpath.wheels.signed_drive`."""
    return [-d if wx * ux + wy * uy < 0.0 else d
            for (wx, wy), (ux, uy), d in zip(directions, other.directions, other.drive)]


__all__ = ["LookAhead", "SpeedConfig", "mean_weights"]

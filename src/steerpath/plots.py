"""Figures of a finished run (cf. the paper's Figs. 5-8), drawn with matplotlib's Agg backend.

matplotlib (the ``plot`` extra: ``pip install 'steerpath[plot]'``) is imported only inside
these functions, so ``import steerpath`` and the controller need only numpy; without it they
raise :class:`FiguresUnavailable`.
Every ``plot_*`` function draws on ``ax`` when given (so figures can be composed) or on a
new 8 x 5 in figure otherwise, and returns the axes it drew on (``ax.figure`` is the
figure). :func:`write_figures` writes the standard PNGs of ``steerpath run``.

World frame: x forward/east, y left/north [m] (REP-103); times [s] are the log's ``t``.
A log row at time t holds the command in force from t to t + dt, so commands are drawn
as steps.
"""

from __future__ import annotations

import importlib
import math
import pathlib
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .analysis import contact_points
from .commands import Mode

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .sim import SimulationResult

#: the PNG files written by :func:`write_figures`, in order; a robot with acceleration
#: bounds adds ACCEL_FIGURE
FIGURE_NAMES = ("footprint.png", "steer_rates.png", "drive_speeds.png", "speed.png", "errors.png")
ACCEL_FIGURE = "accelerations.png"

#: figure size [in] and resolution [dpi] of new figures (100 dpi and a fast PNG compression:
#: the five figures of a 1 s path rendered in 0.77 of the time they took at 120 dpi, level 6)
FIGSIZE = (8.0, 5.0)
DPI = 100
#: zlib level of the PNGs (1: fastest; the files are larger, the pixels the same)
PNG_COMPRESSION = 1
#: most tick intervals per axis (matplotlib's default, "auto", puts up to 9 on a tall axis;
#: every tick is a text to lay out and draw, the larger share of a figure's cost)
TICK_BINS = 5
#: matplotlib settings the standard figures are built and saved under: titles at the top of
#: their axes (``axes.titley`` = 1, where matplotlib would place them anyway, the x tick labels
#: being below: this spares its search for the room above each axis), and text unhinted
#: (FreeType's autohinter is a tenth of the drawing; at 100 dpi the glyphs look alike)
FIGURE_RC = {"axes.titley": 1.0, "text.hinting": "none"}

#: lines with more samples than this are decimated (keeping each bucket's min and max)
MAX_POINTS = 5000

#: modes shaded on the time plots: (mode, colour, legend label)
_STOP_MODES = ((Mode.REORIENT, "tab:orange", "re-orienting (stopped)"),
               (Mode.SPOT_TURN, "tab:purple", "spot turn"),
               (Mode.STOPPED, "tab:red", "stopped on request"),
               (Mode.FAULT, "0.5", "fault: no usable pose, wheels held"))


#: how to get the figures when matplotlib is missing
INSTALL_HINT = "pip install 'steerpath[plot]'"


class FiguresUnavailable(ImportError):
    """matplotlib is not installed: the figures need the ``plot`` extra."""


def require_matplotlib() -> None:
    """Import matplotlib, or raise :class:`FiguresUnavailable` saying how to install it."""
    try:
        importlib.import_module("matplotlib")
    except ImportError:
        raise FiguresUnavailable(f"the figures need matplotlib, which is not installed ({INSTALL_HINT})") from None


# --------------------------------------------------------------------------- helpers

def new_figure(nrows: int = 1, sharex: bool = True, layout: str | None = "constrained"
               ) -> tuple["Figure", list["Axes"]]:
    """A new Agg-backed figure (FIGSIZE, DPI) with ``nrows`` axes stacked vertically;
    ``sharex``: whether they share their x axis (default True); ``layout``: matplotlib's
    layout engine (default ``"constrained"``), or None for none (then :func:`fit_layout`
    places the axes once everything is drawn)."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout=layout)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(MaxNLocator(nbins=TICK_BINS, steps=[1, 2, 2.5, 5, 10]))
    return fig, list(axes)


def fit_layout(fig: "Figure") -> None:
    """Place the vertically stacked axes of ``fig`` (a figure without a layout engine, e.g.
    from ``new_figure(layout=None)``) from the sizes of the texts around them: titles, axis
    labels, tick labels, legends outside the right edge and right-hand secondary axes. The
    texts are measured with the figure's renderer, which is much cheaper than constrained
    layout's extra drawing pass; the result is alike (every text inside the figure, the
    axes as large as the rest allows)."""
    from matplotlib import rcParams
    from matplotlib.font_manager import FontProperties

    axes = fig.axes
    if not axes:
        return
    renderer = fig.canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    pt = fig.dpi / 72.0                                   # pixels per point
    edge = 4.0 * pt                                       # free border inside the figure

    def extent(text) -> tuple[float, float]:
        if not text.get_visible() or not text.get_text():
            return 0.0, 0.0
        box = text.get_window_extent(renderer)
        return box.width, box.height

    def tick_space(axis_name: str) -> float:
        # tick length + pad, in pixels
        return (rcParams[f"{axis_name}tick.major.size"] + rcParams[f"{axis_name}tick.major.pad"]) * pt

    def label_size(text: str, name: str) -> tuple[float, float]:
        prop = FontProperties(size=rcParams[f"{name}tick.labelsize"])
        w, h, _ = renderer.get_text_width_height_descent(text, prop, ismath=text.count("$") >= 2)
        return w, h

    def ytick_width(ax) -> float:
        if not ax.yaxis.get_tick_params(which="major").get("labelleft", True):
            return 0.0
        lo, hi = sorted(ax.get_ylim())
        locs = [v for v in ax.yaxis.get_majorticklocs() if lo - 1e-9 * (hi - lo) <= v <= hi + 1e-9 * (hi - lo)]
        labels = ax.yaxis.get_major_formatter().format_ticks(locs) if locs else []
        return max((label_size(t, "y")[0] for t in labels if t), default=0.0) + tick_space("y")

    labelpad = rcParams["axes.labelpad"] * pt
    line = label_size("0123456789", "x")[1]
    # vertical: title above each axes, x tick labels and x label below it
    above, below = [], []
    for ax in axes:
        th = extent(ax.title)[1]
        above.append(th + rcParams["axes.titlepad"] * pt if th else 0.0)
        low = line + tick_space("x") if ax.xaxis.get_tick_params(which="major").get("labelbottom", True) else 0.0
        xh = extent(ax.xaxis.label)[1]
        below.append(low + (xh + labelpad if xh else 0.0))
    gap = 6.0 * pt
    free = height - 2 * edge - sum(above) - sum(below) - gap * (len(axes) - 1)
    h = max(free / len(axes), 0.2 * height / len(axes))
    y = height - edge
    boxes = []
    for ax, a, b in zip(axes, above, below):
        y -= a + h
        boxes.append((y, h))
        y -= b + gap
    for ax, (y0, hh) in zip(axes, boxes):  # the heights first: they set the y ticks
        x0, _, w, _ = ax.get_position().bounds
        ax.set_position([x0, y0 / height, w, hh / height])
    # horizontal: y labels and tick labels on the left; legends, secondary axes on the right
    def horizontal() -> tuple[float, float]:
        left = max(extent(ax.yaxis.label)[0] + labelpad + ytick_width(ax) for ax in axes) + edge
        right = width - edge
        for ax in axes:
            need = right
            for child in getattr(ax, "child_axes", []):
                extra = ytick_width(child) + (extent(child.yaxis.label)[0] + labelpad
                                              if child.yaxis.label.get_text() else 0.0)
                need = min(need, width - edge - extra)
            legend = ax.get_legend()
            if legend is not None:
                frame = ax.get_window_extent(renderer)
                anchor = (legend.get_bbox_to_anchor().x0 - frame.x0) / max(frame.width, 1.0)
                lw = legend.get_window_extent(renderer).width
                if anchor >= 1.0:  # the legend starts anchor - 1 axes widths right of the axes
                    need = min(need, (width - edge - lw + (anchor - 1.0) * left) / anchor)
            right = min(right, need)
        return left, max(right, left + 0.3 * width)

    def place(left: float, right: float) -> None:
        for ax, (y0, hh) in zip(axes, boxes):
            ax.set_position([left / width, y0 / height, (right - left) / width, hh / height])

    place(*horizontal())
    fixed = [ax for ax in axes if ax.get_aspect() != "auto"]
    for _ in range(2 if fixed else 0):  # an equal aspect moves the limits, hence the tick labels
        for ax in fixed:
            ax.apply_aspect()
        place(*horizontal())


def _name(result: "SimulationResult") -> str:
    r"""The run's name for a title: a ``$`` is shown as it is (matplotlib would start a
    formula at a pair of them), control characters escaped (``\n``, ``\x1b``)."""
    from .console import one_line

    return one_line(result.name).replace("$", r"\$")


def _axes(ax: "Axes | None") -> "Axes":
    return new_figure()[1][0] if ax is None else ax


def decimate_indices(y: np.ndarray, max_points: int = MAX_POINTS) -> np.ndarray:
    """Sorted row indices that keep a line of ``len(y)`` samples to about ``max_points``:
    all rows when short enough, else each bucket's minimum and maximum (spikes survive)
    plus the first and last rows."""
    y = np.asarray(y, dtype=float)
    n = len(y)
    if n <= max_points:
        return np.arange(n)
    b = int(math.ceil(2 * n / max_points))
    m = n // b * b
    blocks = y[:m].reshape(-1, b)
    base = np.arange(0, m, b)
    with np.errstate(invalid="ignore"):
        lo = base + np.nanargmin(np.where(np.isnan(blocks), np.inf, blocks), axis=1)
        hi = base + np.nanargmax(np.where(np.isnan(blocks), -np.inf, blocks), axis=1)
    return np.unique(np.concatenate([lo, hi, np.arange(m, n), [0, n - 1]]))


def _stride(n: int, max_points: int = MAX_POINTS) -> np.ndarray:
    """Evenly strided indices (first and last included) for smooth 2-D traces."""
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.r_[np.arange(0, n, int(math.ceil(n / max_points))), n - 1])


def _step_line(ax: "Axes", t: np.ndarray, y: np.ndarray, dt: float, **kw) -> None:
    """Piecewise-constant commands: row k holds from t_k to t_k + dt (the last row too)."""
    idx = decimate_indices(y)
    ax.plot(np.r_[t[idx], t[-1] + dt], np.r_[y[idx], y[-1]], drawstyle="steps-post", **kw)


def mode_intervals(result: "SimulationResult", mode: str) -> list[tuple[float, float]]:
    """(start, end) times [s] of each run of consecutive rows of ``result`` (a
    :class:`~steerpath.sim.SimulationResult`) in ``mode`` (a :class:`~steerpath.follower.Mode`
    string); a row at t covers [t, t + dt)."""
    t = result.column("t")
    flags = np.fromiter((m == mode for m in result.modes), dtype=bool, count=len(result.modes))
    if not flags.any():
        return []
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b] + result.dt)) for a, b in zip(starts, ends)]


def shade_stops(result: "SimulationResult", ax: "Axes") -> None:
    """Shade, on the time axes ``ax``, the periods of ``result`` (a
    :class:`~steerpath.sim.SimulationResult`) where the robot is stopped re-orienting,
    spot-turning, stopped on request or holding on a fault, each with its legend label."""
    for mode, colour, label in _STOP_MODES:
        spans = mode_intervals(result, mode)
        if spans:
            ax.broken_barh([(a, b - a) for a, b in spans], (0.0, 1.0),
                           transform=ax.get_xaxis_transform(), facecolor=colour,
                           alpha=0.18, edgecolor="none", label=label, zorder=0)


def _bound_lines(ax: "Axes", bound: float, label: str) -> None:
    ax.axhline(bound, color="0.3", ls="--", lw=1.0, label=label)
    ax.axhline(-bound, color="0.3", ls="--", lw=1.0)


def _legend(ax: "Axes", **kw) -> None:
    # outside the axes: never hides data, and avoids the slow loc="best" search
    kw.setdefault("loc", "upper left")
    kw.setdefault("bbox_to_anchor", (1.01, 1.0))
    ax.legend(fontsize="small", borderaxespad=0.0, **kw)


def _wheel_series(result: "SimulationResult", ax: "Axes", name: str) -> None:
    t = result.column("t")
    values = result.wheel_columns(name)
    for i in range(values.shape[1]):
        _step_line(ax, t, values[:, i], result.dt, color=f"C{i % 10}", lw=1.2, label=f"wheel {i + 1}")
    if len(t):
        ax.set_xlim(float(t[0]), float(t[-1]) + result.dt)


def outline_times(duration: float, lo: int = 10, hi: int = 20) -> np.ndarray:
    """Times [s] at which to draw the robot's outline: 0, multiples of a round step
    (1, 2 or 5 x 10^k s) chosen so that about ``lo``..``hi`` outlines appear over a run of
    ``duration`` [s], and the end."""
    if duration <= 0.0:
        return np.array([0.0])
    step = None
    for k in range(-3, 7):
        for m in (1.0, 2.0, 5.0):
            cand = m * 10.0 ** k
            if duration / cand <= hi:
                step = cand
                break
        if step is not None:
            break
    step = step if step is not None else duration / lo
    times = np.arange(0.0, duration, step)
    if duration - times[-1] < 0.3 * step and len(times) > 1:
        times = times[:-1]  # do not draw two outlines on top of each other at the end
    return np.r_[times, duration]


def _rows_at(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    return np.clip(np.searchsorted(t, times - 1e-9), 0, len(t) - 1)


def _path_samples(path, n: int = 600) -> np.ndarray:
    """P(s) at n evenly spaced s plus every segment start and the end, shape (m, 2)."""
    s = np.linspace(0.0, path.length, n)
    starts = [path.segment_start(i) for i in range(len(path.segments))]
    s = np.unique(np.r_[s, starts, path.length])
    return path.position(s)


# --------------------------------------------------------------------------- figures

def plot_footprint(result: "SimulationResult", ax: "Axes | None" = None) -> "Axes":
    """The desired path, the wheel traces, the robot's outline at round times (darker is
    later, black at the end), the start offset and any junctions; equal aspect, world frame.

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``ax``: the matplotlib axes to draw on (default: a new figure).
    """
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    ax = _axes(ax)
    robot, path = result.robot, result.path
    t = result.column("t")
    x, y, th = result.column("x"), result.column("y"), result.column("theta")

    p = _path_samples(path)
    ax.plot(p[:, 0], p[:, 1], color="k", lw=2.2, alpha=0.35, label="desired path", zorder=1)

    r = contact_points(robot, x, y, th)
    idx = _stride(len(t))
    for i in range(robot.n_wheels):
        ax.plot(r[idx, i, 0], r[idx, i, 1], color=f"C{i % 10}", lw=0.9, label=f"wheel {i + 1}", zorder=2)
    ax.plot(x[idx], y[idx], color="k", lw=0.8, ls=":", label="reference point Q", zorder=2)

    # outlines, darkening with time; a tick from Q towards the body's +x shows the heading
    hull = np.asarray(robot.outline(), dtype=float)
    closed = np.vstack([hull, hull[:1]]) if len(hull) > 2 else hull
    reach = max(float(np.max(np.abs(np.asarray(robot.wheels)[:, 0]))), 0.25 * robot.max_wheel_distance)
    times = outline_times(float(t[-1]) if len(t) else 0.0)
    rows = _rows_at(t, times)
    segs, heads, shades = [], [], []
    for j, k in enumerate(rows):
        c, s = math.cos(th[k]), math.sin(th[k])
        rot = np.array([[c, -s], [s, c]])
        segs.append(closed @ rot.T + [x[k], y[k]])
        heads.append([[x[k], y[k]], [x[k] + reach * c, y[k] + reach * s]])
        shades.append(0.75 - 0.75 * j / max(len(rows) - 1, 1))
    grey = [(g, g, g) for g in shades]
    ax.add_collection(LineCollection(segs, colors=grey, linewidths=1.1, zorder=3))
    _number_wheels(ax, result, int(rows[-1]), reach)
    ax.add_collection(LineCollection(heads, colors=grey, linewidths=1.1, zorder=3))
    step = times[1] - times[0] if len(times) > 2 else float(times[-1])
    outline_handle = Line2D([], [], color="0.4", lw=1.1,
                            label=f"robot every {step:g} s, darker later" if len(times) > 2 else "robot")

    # start offset: where the robot starts vs. where the path starts
    f0 = path.frame(0.0)
    ax.plot([f0.x, x[0]], [f0.y, y[0]], color="tab:red", lw=1.0, ls="--", zorder=4)
    ax.plot(f0.x, f0.y, "o", ms=6, mfc="white", mec="k", zorder=5, label="path start")
    ax.plot(x[0], y[0], "o", ms=6, color="tab:red", zorder=5,
            label=f"robot start ({math.hypot(x[0] - f0.x, y[0] - f0.y):.2f} m off)")
    ax.annotate("", xy=(x[0] + reach * math.cos(th[0]), y[0] + reach * math.sin(th[0])), xytext=(x[0], y[0]),
                arrowprops=dict(arrowstyle="-|>", color="tab:red", lw=1.4), zorder=5)
    end = path.frame(path.length)
    ax.plot(end.x, end.y, "s", ms=6, mfc="white", mec="k", zorder=5, label="path end")

    corners = [j.s for j in path.junctions if abs(j.turn) > 1e-9]
    joints = [j.s for j in path.junctions if abs(j.turn) <= 1e-9]
    for where, face, label in ((corners, "gold", "junction: corner"),
                               (joints, "white", "junction: tangential")):
        if where:
            pj = path.position(np.array(where))
            ax.plot(pj[:, 0], pj[:, 1], "D", ms=6, mfc=face, mec="k", zorder=5, label=label)

    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{_name(result)}: footprint")
    ax.grid(True, alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    handles.insert(robot.n_wheels + 2, outline_handle)
    _legend(ax, handles=handles)
    return ax


def _number_wheels(ax: "Axes", result: "SimulationResult", k: int, reach: float) -> None:
    """At row ``k`` (the final pose): each wheel as a short bar along its steering angle,
    labelled with its number (the log's and the legend's wheel i)."""
    robot = result.robot
    x, y, th = (float(result.column(c)[k]) for c in ("x", "y", "theta"))
    phi = result.wheel_columns("phi")[k]
    centres = contact_points(robot, np.array([x]), np.array([y]), np.array([th]))[0]
    half = 0.12 * reach
    for i, ((cx, cy), angle) in enumerate(zip(centres, phi)):
        a = th + float(angle)
        ax.plot([cx - half * math.cos(a), cx + half * math.cos(a)], [cy - half * math.sin(a), cy + half * math.sin(a)],
                color=f"C{i % 10}", lw=3.0, solid_capstyle="butt", zorder=6)
        ax.annotate(str(i + 1), (cx, cy), xytext=(4, 4), textcoords="offset points", fontsize="small",
                    color=f"C{i % 10}", fontweight="bold", zorder=7)


def plot_errors(result: "SimulationResult", axes: "Sequence[Axes] | None" = None) -> list["Axes"]:
    """The tracking errors over time: along-track xe and cross-track ye [mm] (top, middle)
    and the heading error theta_e [mrad] (bottom), with the arrival tolerances as bands
    (sim.position_tolerance on xe and ye, sim.heading_tolerance on theta_e) and the
    cross-track boundary layer epsilon; stops shaded. Rows without a pose (faults) are gaps.

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``axes``: three
    matplotlib axes to draw on (default: a new figure).
    """
    axes = list(axes) if axes is not None else new_figure(3)[1]
    t = result.column("t")
    tol_p, tol_h = result.position_tolerance, result.heading_tolerance
    for ax, column, scale, unit, tol, label in (
            (axes[0], "xe", 1e3, "mm", tol_p, "along-track xe"),
            (axes[1], "ye", 1e3, "mm", tol_p, "cross-track ye"),
            (axes[2], "theta_e", 1e3, "mrad", tol_h, "heading θe")):
        shade_stops(result, ax)
        ax.axhspan(-tol * scale, tol * scale, color="tab:green", alpha=0.12, lw=0,
                   label=f"arrival tolerance ±{tol * scale:g} {unit}")
        values = result.column(column) * scale
        idx = decimate_indices(np.nan_to_num(values))
        ax.plot(t[idx], values[idx], color="C0", lw=1.1, label=label)
        ax.set_ylabel(f"{label.split()[-1]} [{unit}]")
        ax.grid(True, alpha=0.3)
    if result.gains is not None:
        eps = result.gains.boundary_layer
        _bound_lines(axes[1], eps * 1e3, f"boundary layer ε = ±{eps * 1e3:g} mm")
    for ax in axes:
        _legend(ax)
    if len(t):
        axes[0].set_xlim(float(t[0]), float(t[-1]) + result.dt)
    axes[0].set_title(f"{_name(result)}: tracking errors")
    axes[-1].set_xlabel("t [s]")
    return axes


def plot_steer_angles(result: "SimulationResult", ax: "Axes | None" = None) -> "Axes":
    """Each wheel's commanded steering angle phi_i [rad] (body frame, unwrapped) vs time.

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``ax``: the matplotlib axes to draw on (default: a new figure).
    """
    ax = _axes(ax)
    shade_stops(result, ax)
    _wheel_series(result, ax, "phi")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("steering angle [rad]")
    ax.set_title(f"{_name(result)}: steering angles")
    ax.grid(True, alpha=0.3)
    _legend(ax)
    return ax


def plot_steer_rates(result: "SimulationResult", ax: "Axes | None" = None) -> "Axes":
    """Each wheel's commanded steering rate [rad/s] vs time, with the +-max_steer_rate bound.

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``ax``: the matplotlib axes to draw on (default: a new figure).
    """
    ax = _axes(ax)
    shade_stops(result, ax)
    _wheel_series(result, ax, "steer_rate")
    _bound_lines(ax, result.robot.max_steer_rate, f"bound ±{result.robot.max_steer_rate:g} rad/s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("steering rate [rad/s]")
    ax.set_title(f"{_name(result)}: steering rates")
    ax.grid(True, alpha=0.3)
    _legend(ax)
    return ax


def plot_drive_speeds(result: "SimulationResult", ax: "Axes | None" = None) -> "Axes":
    """Each wheel's signed ground speed [m/s] vs time, with the +-max_drive_speed bound; the
    right axis reads the drive motor's angular speed speed / wheel_radius [rad/s].

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``ax``: the matplotlib axes to draw on (default: a new figure).
    """
    own = ax is None
    ax = _axes(ax)
    robot = result.robot
    shade_stops(result, ax)
    _wheel_series(result, ax, "speed")
    _bound_lines(ax, robot.max_drive_speed, f"bound ±{robot.max_drive_speed:g} m/s")
    # both bounds drawn; the view shows the negative half only if a wheel drives backwards
    bound = robot.max_drive_speed
    speeds = result.wheel_columns("speed")
    lo = float(np.nanmin(speeds)) if speeds.size else 0.0
    hi = float(np.nanmax(speeds)) if speeds.size else 0.0
    top = max(hi, bound) + 0.1 * bound
    bottom = -top if lo < -1e-9 * bound else -0.05 * bound
    ax.set_ylim(bottom, top)
    radius = robot.wheel_radius
    sec = ax.secondary_yaxis("right", functions=(lambda v: v / radius, lambda w: w * radius))
    sec.set_ylabel(f"drive motor speed [rad/s], r = {radius:g} m")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wheel speed [m/s]")
    ax.set_title(f"{_name(result)}: drive speeds")
    ax.grid(True, alpha=0.3)
    if own:  # a figure legend clears the right-hand axis' label under constrained layout
        handles, labels = ax.get_legend_handles_labels()
        ax.figure.legend(handles, labels, loc="outside right upper", fontsize="small")
    else:
        _legend(ax, bbox_to_anchor=(1.14, 1.0))
    return ax


def _mark_junctions(result: "SimulationResult", ax: "Axes") -> None:
    """Dotted vertical lines where the target reaches a junction of the path: a corner
    stops there, and a tangential joint's landing (the speed set for the next segment's
    first period) can show as a one-period step."""
    t, s = result.column("t"), result.column("s")
    label = "junction reached"
    for j in result.path.junctions:
        reached = np.flatnonzero(s >= j.s - 1e-12)
        if len(reached):
            ax.axvline(float(t[reached[0]]), color="tab:brown", ls=":", lw=1.0, label=label)
            label = None


def plot_speed(result: "SimulationResult", ax: "Axes | None" = None,
               reference: tuple[Sequence[float], Sequence[float]] | None = None,
               reference_axis: str = "s", reference_label: str = "reference v*") -> "Axes":
    """The commanded base speed v [m/s] vs time, stops shaded, the junctions marked.

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``ax``: the matplotlib axes to draw on (default: a new figure).
    ``reference`` is an optional profile to overlay, ``(x, v)`` with x either the path
    parameter s [m] (``reference_axis="s"``: drawn at the time the run's virtual target
    passed each s, i.e. v*(s(t))) or time t [s] (``reference_axis="t"``).
    ``reference_label``: its legend entry.
    """
    ax = _axes(ax)
    t, v = result.column("t"), result.column("v")
    shade_stops(result, ax)
    _step_line(ax, t, v, result.dt, color="C0", lw=1.4, label="base speed v")
    _mark_junctions(result, ax)
    if reference is not None:
        rx = np.asarray(reference[0], dtype=float)
        rv = np.asarray(reference[1], dtype=float)
        if rx.shape != rv.shape or rx.ndim != 1 or len(rx) < 1:
            raise ValueError("reference: expected (x, v), two 1-D arrays of equal length")
        if reference_axis == "s":
            order = np.argsort(rx)
            rt, rvt = t, np.interp(result.column("s"), rx[order], rv[order])
        elif reference_axis == "t":
            rt, rvt = rx, rv
        else:
            raise ValueError(f"reference_axis: expected 's' or 't', found {reference_axis!r}")
        idx = decimate_indices(rvt)
        ax.plot(rt[idx], rvt[idx], color="C3", lw=1.2, ls="--", label=reference_label)
    if len(t):
        ax.set_xlim(float(t[0]), float(t[-1]) + result.dt)
    lo = min(0.0, float(np.nanmin(v))) if len(v) else 0.0
    hi = float(np.nanmax(v)) if len(v) else 1.0
    pad = 0.08 * max(hi - lo, 1e-6)
    ax.set_ylim(lo - (pad if lo < 0 else 0.0), hi + pad)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("base speed v [m/s]")
    ax.set_title(f"{_name(result)}: base speed")
    ax.grid(True, alpha=0.3)
    _legend(ax)
    return ax


def plot_speed_profile(result: "SimulationResult", ax: "Axes | None" = None) -> "Axes":
    """The commanded base speed over the virtual target's s [m], against the zero-error
    speed bound v*(s) of :mod:`steerpath.lower_bound` (the fastest admissible profile) and,
    for a robot with acceleration bounds, the zero-error rest-to-rest optimum under all of
    them (T*_acc).

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``ax``: the matplotlib axes to draw on (default: a new figure).
    """
    ax = _axes(ax)
    lb = result.lower_bound
    idx = decimate_indices(lb.speed)
    ax.plot(lb.s[idx], lb.speed[idx], color="C3", lw=1.2, ls="--",
            label=f"bound v*(s), T* = {lb.time:.2f} s")
    if result.robot.has_acceleration_bounds:  # the acceleration-bounded optimum beside it
        la = result.lower_bound_accel
        idx = decimate_indices(la.speed)
        ax.plot(la.s[idx], la.speed[idx], color="C2", lw=1.2, ls="-.",
                label=f"optimum with accelerations, T*_acc = {la.time:.2f} s")
    s, v = result.column("s"), result.column("v")
    idx = decimate_indices(v)
    ax.plot(s[idx], v[idx], color="C0", lw=1.0,
            label=f"commanded v, T = {result.traversal_time:.2f} s")
    ax.set_xlim(0.0, result.path.length)
    ax.set_ylim(0.0, 1.08 * max(float(np.max(lb.speed)), float(np.max(v)) if len(v) else 0.0, 1e-9))
    ax.set_xlabel("path parameter s [m]")
    ax.set_ylabel("base speed [m/s]")
    ax.set_title(f"{_name(result)}: speed along the path")
    ax.grid(True, alpha=0.3)
    _legend(ax)
    return ax


def plot_accelerations(result: "SimulationResult", axes: "Sequence[Axes] | None" = None) -> list["Axes"]:
    """Each wheel's commanded drive acceleration [m/s^2] (top) and steering acceleration
    [rad/s^2] (bottom) vs time, the change of its command from the row before per second
    (:func:`steerpath.analysis.command_accelerations`), with the robot's bounds.

    ``result``: the finished :class:`~steerpath.sim.SimulationResult`; ``axes``: two
    matplotlib axes to draw on (default: a new figure). A long run kept every ``stride``-th
    row in memory: the steps are then those between kept rows (the summary's ratios come
    from every row).
    """
    from .analysis import command_accelerations

    axes = list(axes) if axes is not None else new_figure(2)[1]
    robot = result.robot
    t = result.column("t")
    drive, steer = command_accelerations(result)
    for ax, values, bound, label, unit in ((axes[0], drive, robot.max_drive_accel, "drive", "m/s²"),
                                           (axes[1], steer, robot.max_steer_accel, "steering", "rad/s²")):
        shade_stops(result, ax)
        for i in range(values.shape[1]):
            idx = decimate_indices(values[:, i])
            ax.plot(t[idx], values[idx, i], color=f"C{i % 10}", lw=1.0, label=f"wheel {i + 1}")
        if bound is not None:
            ax.axhline(bound, color="0.3", ls="--", lw=1.0, label=f"bound {bound:g} {unit}")
        ax.set_ylabel(f"|{label} accel.| [{unit}]")
        ax.grid(True, alpha=0.3)
        _legend(ax)
    axes[0].set_title(f"{result.name}: commanded accelerations"
                      + (f" (every {result.stride}th row)" if result.stride > 1 else ""))
    axes[1].set_xlabel("t [s]")
    return axes


def plot_comparison(comparison) -> "Figure":
    """``steerpath compare``'s figure of ``comparison`` (a :class:`~steerpath.compare.Comparison`): every
    method's commanded base speed v [m/s] over time (top), and the path with each method's
    trace of Q (bottom, world frame, equal aspect)."""
    fig, (top, bottom) = new_figure(2, sharex=False, layout=None)
    fig.set_size_inches(FIGSIZE[0], 1.6 * FIGSIZE[1])
    path = comparison.scenario.path
    p = _path_samples(path)
    bottom.plot(p[:, 0], p[:, 1], color="k", lw=3.0, alpha=0.25, label="desired path")
    for k, run in enumerate(comparison.runs):
        r, row = run.result, run.row
        label = (f"{run.name}: T = {row['traversal_time']:.2f} s, steer {row['max_steer_ratio']:.2f} / "
                 f"{row['measured_max_steer_ratio']:.2f}" + ("" if row["reached_end"] else " (not arrived)"))
        t, v = r.column("t"), r.column("v")
        _step_line(top, t, v, r.dt, color=f"C{k}", lw=1.2, label=label)
        idx = _stride(len(t))
        x, y = r.column("x"), r.column("y")
        bottom.plot(x[idx], y[idx], color=f"C{k}", lw=1.0, label=run.name)
    top.axvline(comparison.lower_bound_time, color="0.3", ls="--", lw=1.0,
                label=f"T* = {comparison.lower_bound_time:.2f} s")
    top.set_xlabel("t [s]")
    top.set_ylabel("base speed v [m/s]")
    top.set_title(f"{comparison.scenario.name}: methods compared (steer ratio: commanded / measured)")
    top.grid(True, alpha=0.3)
    _legend(top)
    bottom.set_aspect("equal", adjustable="datalim")
    bottom.set_xlabel("x [m]")
    bottom.set_ylabel("y [m]")
    bottom.set_title("paths of the reference point Q")
    bottom.grid(True, alpha=0.3)
    _legend(bottom)
    fit_layout(fig)
    return fig


# --------------------------------------------------------------------------- files

#: per file: its panels top to bottom, whether they share the x axis, and a title over them
#: all (None: each panel keeps its own title and x label)
_BUILDERS = {"footprint.png": ((plot_footprint,), True, None),
             "steer_rates.png": ((plot_steer_angles, plot_steer_rates), True, "{}: steering angles and rates"),
             "drive_speeds.png": ((plot_drive_speeds,), True, None),
             "speed.png": ((plot_speed, plot_speed_profile), False, None),
             "errors.png": ((plot_errors,), True, None),
             ACCEL_FIGURE: ((plot_accelerations,), True, None)}
#: panels a builder draws on (plot_accelerations draws two, plot_errors three)
_PANELS = {plot_accelerations: 2, plot_errors: 3}


def figure_names(result: "SimulationResult") -> list[str]:
    """The figures :func:`write_figures` draws for ``result`` by default: FIGURE_NAMES, and
    ACCEL_FIGURE when the robot has acceleration bounds."""
    return list(FIGURE_NAMES) + ([ACCEL_FIGURE] if result.robot.has_acceleration_bounds else [])


def _figure(result: "SimulationResult", name: str) -> "Figure":
    """The figure ``name`` (a key of _BUILDERS) of ``result``, built under FIGURE_RC."""
    require_matplotlib()
    from matplotlib import rc_context

    panels, sharex, title = _BUILDERS[name]
    counts = [_PANELS.get(plot, 1) for plot in panels]
    with rc_context(FIGURE_RC):
        fig, axes = new_figure(sum(counts), sharex=sharex, layout=None)
        k = 0
        for plot, count in zip(panels, counts):
            plot(result, axes[k] if count == 1 else axes[k:k + count])
            k += count
        if title is not None:  # one title above the panels, the shared x label below them
            axes[0].set_xlabel("")
            axes[0].set_title(title.format(_name(result)))
            for ax in axes[1:]:
                ax.set_title("")
    _drop_repeated_legends(axes)
    fit_layout(fig)
    return fig


def _drop_repeated_legends(axes: Sequence["Axes"]) -> None:
    """Remove a panel's legend when another panel's legend shows every one of its entries
    (steer_rates.png: the wheels above, the wheels and the bound below): fewer texts to lay out."""
    legends = [ax.get_legend() for ax in axes]
    labels = [{t.get_text() for t in leg.get_texts()} if leg else set() for leg in legends]
    for i, leg in enumerate(legends):
        if leg and any(j != i and labels[i] < labels[j] for j in range(len(axes))):
            leg.remove()


def _names(names: Sequence[str] | None, result: "SimulationResult") -> list[str]:
    every = figure_names(result)
    if names is None:
        return every
    unknown = [n for n in names if n not in every]
    if unknown:
        raise ValueError(f"names: expected some of {', '.join(every)}, found {unknown[0]!r}")
    return [n for n in every if n in names]


def make_figures(result: "SimulationResult", names: Sequence[str] | None = None) -> dict[str, "Figure"]:
    """The standard figures of ``result`` (a :class:`~steerpath.sim.SimulationResult`),
    keyed by their file names (:data:`FIGURE_NAMES`), or only those in ``names``.
    ``steer_rates.png`` has two panels: steering angles above, steering rates below."""
    return {name: _figure(result, name) for name in _names(names, result)}


def save_png(fig: "Figure", target) -> pathlib.Path:
    """Write ``fig`` as a PNG to ``target`` atomically (temp file in the same folder, then
    os.replace), so a reader never sees a half-written file; drawn under FIGURE_RC."""
    require_matplotlib()
    from matplotlib import rc_context

    from .record import atomic_open

    target = pathlib.Path(target)
    with atomic_open(target, "wb") as fh, rc_context(FIGURE_RC):
        fig.savefig(fh, format="png", dpi=DPI, pil_kwargs={"compress_level": PNG_COMPRESSION})
    return target


def write_figures(result: "SimulationResult", out_dir, names: Sequence[str] | None = None
                  ) -> list[pathlib.Path]:
    """Write footprint.png, steer_rates.png, drive_speeds.png, speed.png and errors.png of ``result`` (a
    :class:`~steerpath.sim.SimulationResult`; accelerations.png too when its robot has
    acceleration bounds) into ``out_dir`` (created if needed), or only those in ``names``;
    returns their paths in that order. Each figure is drawn, saved and
    released in turn."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in _names(names, result):
        paths.append(save_png(_figure(result, name), out / name))
    return paths


__all__ = ["FIGURE_NAMES", "FIGURE_RC", "FiguresUnavailable", "INSTALL_HINT", "require_matplotlib", "decimate_indices", "fit_layout", "make_figures", "mode_intervals", "new_figure",
           "outline_times", "plot_comparison", "plot_drive_speeds", "plot_errors", "plot_footprint", "plot_speed", "plot_speed_profile", "plot_steer_angles",
           "plot_steer_rates", "save_png", "shade_stops", "write_figures"]

"""Figures: files written atomically, lazy matplotlib import, and plotted data checked
against independent computations from the log."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from steerpath import (Bezier, ConstantHeading, Gains, Line, Path, Pose2d, Robot, SimulationResult,
                       SmoothstepHeading, simulate)
from steerpath import plots
from steerpath.sim import log_columns

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
WHEELS = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot(WHEELS, 0.105, 0.5, 2.0)


@pytest.fixture(scope="module")
def curve_run(robot) -> SimulationResult:
    """~2.6 s on a Bezier from an offset start (260 rows, no decimation)."""
    path = Path([Bezier([[0, 0], [0.3, 0], [0.3, 0.5], [0.6, 0.5]])])
    return simulate(robot, path, SmoothstepHeading(0.0, 1.0, path.length), Gains(3.0, 0.6, 3.0, 0.05),
                    Pose2d(-0.05, -0.05, 0.1), name="curve")


@pytest.fixture(scope="module")
def corner_run(robot) -> SimulationResult:
    """Two lines meeting at a right angle: the robot stops there to re-orient its wheels."""
    path = Path([Line([0, 0], [0.4, 0]), Line([0.4, 0], [0.4, 0.4])])
    return simulate(robot, path, ConstantHeading(0.0), Gains(3.0, 0.6, 3.0, 0.05), name="corner")


def _by_label(ax, label):
    lines = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(lines) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return lines[0]


def _synthetic(robot: Robot, rows: int, dt: float = 0.01) -> SimulationResult:
    """A hand-built log: Q on a circle, wheels with sinusoidal commands, a stop block."""
    path = Path([Line([0, 0], [1, 0])])
    t = np.arange(rows) * dt
    cols = log_columns(robot.n_wheels)
    data = np.zeros((rows, len(cols)))
    data[:, 0] = t
    data[:, 1] = np.cos(0.01 * t)
    data[:, 2] = np.sin(0.01 * t)
    data[:, 3] = 0.02 * t
    data[:, 4] = np.linspace(0.0, 1.0, rows)
    data[:, 5] = 0.3 + 0.1 * np.sin(t)
    n = robot.n_wheels
    for i in range(n):
        data[:, 11 + i] = np.sin(0.05 * t + i)
        data[:, 11 + n + i] = 0.4 * np.sin(0.3 * t + i)
        data[:, 11 + 2 * n + i] = 1.5 * np.cos(0.7 * t + i)
    modes = ["track"] * rows
    modes[rows // 3: rows // 3 + 50] = ["reorient"] * 50
    modes[-1] = "done"
    return SimulationResult(robot, path, ConstantHeading(0.0), dt, data, modes, True, name="synthetic")


# ----------------------------------------------------------------- files

def test_write_figures_files(curve_run, tmp_path):
    from matplotlib.image import imread

    out = tmp_path / "nested" / "figs"  # created on demand
    paths = plots.write_figures(curve_run, out)
    assert [p.name for p in paths] == ["footprint.png", "steer_rates.png", "drive_speeds.png", "speed.png", "errors.png"]
    assert sorted(os.listdir(out)) == sorted(p.name for p in paths)  # no temp files left
    for p in paths:
        assert p.parent == out
        assert p.read_bytes()[:8] == PNG_MAGIC
        img = imread(p)
        assert img.shape[:2] == (5 * 100, 8 * 100)  # 8 x 5 in at 100 dpi
        assert img[..., :3].std() > 0.05  # something was drawn


def test_result_plot_method_and_overwrite(curve_run, tmp_path):
    (tmp_path / "speed.png").write_bytes(b"stale")
    paths = curve_run.plot(tmp_path)
    assert len(paths) == len(plots.FIGURE_NAMES) == 5
    assert (tmp_path / "speed.png").read_bytes()[:8] == PNG_MAGIC
    assert len(os.listdir(tmp_path)) == 5


def test_save_png_failure_leaves_target_and_no_temp(tmp_path):
    target = tmp_path / "speed.png"
    target.write_bytes(b"old")

    class Broken:
        def savefig(self, fh, **kw):
            fh.write(b"\x89PNG partial")
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        plots.save_png(Broken(), target)
    assert target.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["speed.png"]


def test_lazy_matplotlib_import():
    code = ("import sys, steerpath, steerpath.plots, steerpath.sim\n"
            "assert not [m for m in sys.modules if m.split('.')[0] == 'matplotlib'], 'imported'\n"
            "import math, tempfile\n"
            "from steerpath import Robot, Path, Line, ConstantHeading, simulate\n"
            "r = Robot([[0.2, 0.1], [-0.2, 0.1], [-0.2, -0.1], [0.2, -0.1]], 0.1, 0.5, 2.0)\n"
            "res = simulate(r, Path([Line([0, 0], [0.2, 0])]), ConstantHeading(0.0))\n"
            "steerpath.plots.write_figures(res, tempfile.mkdtemp())\n"
            "assert 'matplotlib' in sys.modules\n"
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot used'\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


# ----------------------------------------------------------------- helpers

def test_decimate_indices_keeps_extremes():
    rng = np.random.default_rng(1)
    y = np.cumsum(rng.normal(size=12_345))
    y[7777] = 1e3   # a one-sample spike must survive
    y[222] = -1e3
    idx = plots.decimate_indices(y, 1000)
    assert np.all(np.diff(idx) > 0)
    assert idx[0] == 0 and idx[-1] == len(y) - 1
    assert len(idx) <= 1000 + 2 * math.ceil(2 * len(y) / 1000)
    assert 7777 in idx and 222 in idx
    # every bucket's extremes are kept: the decimated envelope equals a brute-force one
    b = math.ceil(2 * len(y) / 1000)
    for start in range(0, len(y) - len(y) % b, b):
        block = y[start:start + b]
        kept = y[idx[(idx >= start) & (idx < start + b)]]
        assert kept.max() == block.max() and kept.min() == block.min()
    assert np.array_equal(plots.decimate_indices(y[:500], 1000), np.arange(500))


def test_outline_times():
    for duration in (0.37, 2.6, 9.99, 10.0, 33.0, 106.7, 250.0, 1234.5):
        times = plots.outline_times(duration)
        assert times[0] == 0.0 and times[-1] == pytest.approx(duration)
        assert 8 <= len(times) <= 22, (duration, len(times))
        step = times[1] - times[0]
        mantissa = step / 10 ** math.floor(math.log10(step) + 1e-12)
        assert min(abs(mantissa - m) for m in (1, 2, 5)) < 1e-9, step
        assert np.all(np.diff(times) > 0.29 * step)  # no two outlines nearly coincide
    assert list(plots.outline_times(0.0)) == [0.0]


def test_mode_intervals(robot):
    res = _synthetic(robot, 400)
    res.modes[10:13] = ["spot_turn"] * 3
    res.modes[20] = "spot_turn"
    got = plots.mode_intervals(res, "spot_turn")
    # brute force: walk the rows
    want, start = [], None
    for k, m in enumerate(res.modes + ["end"]):
        if m == "spot_turn" and start is None:
            start = k
        elif m != "spot_turn" and start is not None:
            want.append((start * res.dt, k * res.dt))
            start = None
    assert np.allclose(got, want) and len(got) == 2
    assert np.allclose(plots.mode_intervals(res, "reorient"), [(400 // 3 * 0.01, (400 // 3 + 50) * 0.01)])
    assert plots.mode_intervals(res, "fault") == []


# ----------------------------------------------------------------- plotted data

def test_footprint_content(curve_run):
    from matplotlib.collections import LineCollection

    ax = plots.plot_footprint(curve_run)
    assert ax.get_title() == "curve: footprint"
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    assert ax.get_aspect() == 1.0
    x, y, th = curve_run.column("x"), curve_run.column("y"), curve_run.column("theta")
    for i, (lx, ly) in enumerate(WHEELS):  # wheel traces, by rotation written out here
        line = _by_label(ax, f"wheel {i + 1}")
        assert np.allclose(line.get_xdata(), x + np.cos(th) * lx - np.sin(th) * ly)
        assert np.allclose(line.get_ydata(), y + np.sin(th) * lx + np.cos(th) * ly)
    path_line = _by_label(ax, "desired path")
    p = np.c_[path_line.get_xdata(), path_line.get_ydata()]
    assert np.allclose(p[0], [0, 0]) and np.allclose(p[-1], [0.6, 0.5])
    assert len(p) >= 200
    start = _by_label(ax, "robot start (0.07 m off)")  # hypot(0.05, 0.05)
    assert np.allclose([start.get_xdata()[0], start.get_ydata()[0]], [-0.05, -0.05])
    # outlines: one closed rectangle per outline time, first at the start pose, last at the end
    outlines = [c for c in ax.collections if isinstance(c, LineCollection)][0].get_segments()
    assert len(outlines) == len(plots.outline_times(curve_run.traversal_time))
    for poly, k in ((outlines[0], 0), (outlines[-1], -1)):
        corners = {(round(a, 9), round(b, 9)) for a, b in poly}
        c, s = math.cos(th[k]), math.sin(th[k])
        want = {(round(x[k] + c * lx - s * ly, 9), round(y[k] + s * lx + c * ly, 9)) for lx, ly in WHEELS}
        assert corners == want
        assert np.allclose(poly[0], poly[-1])
    assert not [ln for ln in ax.get_lines() if ln.get_label().startswith("junction")]


def test_footprint_marks_corner(corner_run):
    assert any(m == "reorient" for m in corner_run.modes)
    ax = plots.plot_footprint(corner_run)
    j = _by_label(ax, "junction: corner")
    assert np.allclose([j.get_xdata()[0], j.get_ydata()[0]], [0.4, 0.0])


def test_steer_rates_content(curve_run):
    ax = plots.plot_steer_rates(curve_run)
    assert ax.get_title() == "curve: steering rates"
    assert ax.get_xlabel() == "t [s]" and ax.get_ylabel() == "steering rate [rad/s]"
    t, rates = curve_run.column("t"), curve_run.wheel_columns("steer_rate")
    for i in range(4):
        line = _by_label(ax, f"wheel {i + 1}")
        assert line.get_drawstyle() == "steps-post"
        # each command holds for one period, the last row too
        assert np.allclose(line.get_xdata(), np.r_[t, t[-1] + curve_run.dt])
        assert np.allclose(line.get_ydata()[:-1], rates[:, i])
    bounds = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if not ln.get_label().startswith("wheel"))
    assert bounds == pytest.approx([-2.0, 2.0])


def test_drive_speeds_and_angles_content(corner_run):
    ax = plots.plot_drive_speeds(corner_run)
    assert ax.get_ylabel() == "wheel speed [m/s]"
    speeds = corner_run.wheel_columns("speed")
    for i in range(4):
        assert np.allclose(_by_label(ax, f"wheel {i + 1}").get_ydata()[:-1], speeds[:, i])
    lo, hi = ax.get_ylim()
    assert hi >= 0.5 and lo <= min(0.0, speeds.min())
    # the shaded stop covers exactly the re-orientation rows
    (span,) = plots.mode_intervals(corner_run, "reorient")
    stopped = np.array([m == "reorient" for m in corner_run.modes])
    t = corner_run.column("t")
    assert span == pytest.approx((t[stopped][0], t[stopped][-1] + corner_run.dt))
    assert np.allclose(speeds[stopped], 0.0)
    ax2 = plots.plot_steer_angles(corner_run)
    assert np.allclose(_by_label(ax2, "wheel 3").get_ydata()[:-1], corner_run.wheel_columns("phi")[:, 2])


def test_speed_reference_overlay(curve_run):
    L = curve_run.path.length
    ax = plots.plot_speed(curve_run, reference=([L, 0.0], [0.3, 0.1]), reference_label="v*")
    assert ax.get_ylabel() == "base speed v [m/s]"
    assert np.allclose(_by_label(ax, "base speed v").get_ydata()[:-1], curve_run.column("v"))
    ref = _by_label(ax, "v*")
    s_of_t = curve_run.column("s")
    assert np.allclose(ref.get_xdata(), curve_run.column("t"))
    assert np.allclose(ref.get_ydata(), 0.1 + 0.2 * s_of_t / L)  # v*(s(t)), linear reference
    ax = plots.plot_speed(curve_run, reference=([0.0, 1.0], [0.2, 0.2]), reference_axis="t")
    assert np.allclose(_by_label(ax, "reference v*").get_xdata(), [0.0, 1.0])
    with pytest.raises(ValueError, match="reference_axis"):
        plots.plot_speed(curve_run, reference=([0.0], [1.0]), reference_axis="x")
    with pytest.raises(ValueError, match="reference"):
        plots.plot_speed(curve_run, reference=([0.0, 1.0], [1.0]))


def test_compose_on_user_axes(curve_run):
    fig, axes = plots.new_figure(4)
    funcs = (plots.plot_footprint, plots.plot_steer_rates, plots.plot_drive_speeds, plots.plot_speed)
    for f, ax in zip(funcs, axes):
        assert f(curve_run, ax) is ax
    assert all(ax.figure is fig for ax in axes)
    assert [ax.get_title() for ax in axes] == ["curve: footprint", "curve: steering rates",
                                               "curve: drive speeds", "curve: base speed"]


def test_large_run_decimated(robot, tmp_path):
    """Long runs are thinned to MAX_POINTS per line, keeping every section's extremes (the
    rendering time belongs in a benchmark, not here)."""
    res = _synthetic(robot, 10_000)
    figs = plots.make_figures(res)
    for name, fig in figs.items():
        plots.save_png(fig, tmp_path / name)
    ax = figs["steer_rates.png"].axes[1]
    for i in range(4):
        line = _by_label(ax, f"wheel {i + 1}")
        assert len(line.get_xdata()) <= plots.MAX_POINTS + 10
        # the decimated line still spans the data's full range
        assert line.get_ydata().max() == pytest.approx(res.wheel_columns("steer_rate")[:, i].max())
        assert line.get_ydata().min() == pytest.approx(res.wheel_columns("steer_rate")[:, i].min())
    assert sorted(os.listdir(tmp_path)) == sorted(plots.FIGURE_NAMES)


# ----------------------------------------------------------------- layout

@pytest.mark.parametrize("which", ["curve", "corner", "synthetic"])
def test_standard_figures_fit_their_texts(which, curve_run, corner_run, robot):
    """fit_layout: everything drawn (matplotlib's own tight boxes: tick labels, labels,
    titles, legends, secondary axes) lies inside the figure, no axes overlaps another or a
    legend, and the axes take most of the figure."""
    res = {"curve": curve_run, "corner": corner_run, "synthetic": _synthetic(robot, 3000)}[which]
    for name, fig in plots.make_figures(res).items():
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        frame = fig.bbox
        for ax in fig.axes:
            box = ax.get_tightbbox(renderer)
            assert frame.x0 - 1 <= box.x0 and box.x1 <= frame.x1 + 1, (name, box, frame)
            assert frame.y0 - 1 <= box.y0 and box.y1 <= frame.y1 + 1, (name, box, frame)
        boxes = [ax.get_window_extent(renderer) for ax in fig.axes]
        legends = [ax.get_legend().get_window_extent(renderer) for ax in fig.axes if ax.get_legend()]
        for i, a in enumerate(boxes):
            for b in boxes[i + 1:] + legends:
                assert not a.overlaps(b), name
        area = sum(b.width * b.height for b in boxes) / (frame.width * frame.height)
        assert area > 0.4, (name, area)


def test_figure_subsets(curve_run, tmp_path):
    figs = plots.make_figures(curve_run, ["speed.png", "footprint.png"])
    assert list(figs) == ["footprint.png", "speed.png"]  # in FIGURE_NAMES order
    paths = plots.write_figures(curve_run, tmp_path, ["drive_speeds.png"])
    assert [p.name for p in paths] == ["drive_speeds.png"] and os.listdir(tmp_path) == ["drive_speeds.png"]
    with pytest.raises(ValueError, match="names"):
        plots.make_figures(curve_run, ["speeds.png"])


def test_errors_content(curve_run):
    """errors.png: xe, ye [mm] and theta_e [mrad] as logged, the tolerance bands at the run's
    tolerances, the boundary layer at +-epsilon."""
    axes = plots.plot_errors(curve_run)
    for ax, column, label in zip(axes, ("xe", "ye", "theta_e"), ("along-track xe", "cross-track ye", "heading θe")):
        line = _by_label(ax, label)
        np.testing.assert_allclose(line.get_ydata(), 1e3 * curve_run.column(column), rtol=0, atol=1e-12)
        band = [p for p in ax.patches if p.get_label().startswith("arrival tolerance")]
        assert len(band) == 1
        tol = curve_run.position_tolerance if column != "theta_e" else curve_run.heading_tolerance
        box = band[0].get_path().vertices @ band[0].get_patch_transform().get_matrix()[:2, :2].T \
            + band[0].get_patch_transform().get_matrix()[:2, 2]
        assert box[:, 1].min() == pytest.approx(-1e3 * tol) and box[:, 1].max() == pytest.approx(1e3 * tol)
    eps = _by_label(axes[1], "boundary layer ε = ±50 mm")
    assert list(eps.get_ydata()) == [50.0, 50.0]


def test_footprint_outline_and_numbered_wheels(robot, tmp_path):
    """A [robot] footprint is drawn instead of the wheel hull; every wheel is numbered at
    its contact point in the final pose, its bar along its final steering angle."""
    from matplotlib.collections import LineCollection

    shape = ((0.45, 0.25), (-0.45, 0.25), (-0.45, -0.25), (0.45, -0.25), (0.55, 0.0))
    body = Robot(WHEELS, 0.105, 0.5, 2.0, footprint=shape)
    path = Path([Line([0, 0], [0.3, 0.1])])
    run = simulate(body, path, ConstantHeading(0.4), name="shaped")
    ax = plots.plot_footprint(run)
    outlines = [c for c in ax.collections if isinstance(c, LineCollection)][0].get_segments()
    x, y, th = (run.column(c)[-1] for c in ("x", "y", "theta"))
    c, s = math.cos(th), math.sin(th)
    expected = np.array([[x + c * px - s * py, y + s * px + c * py] for px, py in shape + shape[:1]])
    np.testing.assert_allclose(outlines[-1], expected, atol=1e-12)
    labels = {t.get_text(): t.xy for t in ax.texts if t.get_text().isdigit()}
    assert sorted(labels) == ["1", "2", "3", "4"]
    for i, (wx, wy) in enumerate(WHEELS):
        assert labels[str(i + 1)] == pytest.approx((x + c * wx - s * wy, y + s * wx + c * wy), abs=1e-12)
    assert Robot(WHEELS, 0.105, 0.5, 2.0).outline() != list(shape)  # default: the hull
    with pytest.raises(ValueError, match="footprint: expected at least 3 points"):
        Robot(WHEELS, 0.105, 0.5, 2.0, footprint=[(0, 0), (1, 1)])


def test_speed_marks_the_junctions(corner_run):
    ax = plots.plot_speed(corner_run)
    marks = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    s = corner_run.column("s")
    first = float(corner_run.column("t")[np.flatnonzero(s >= 0.4 - 1e-12)[0]])
    assert len(marks) == 1 and list(marks[0].get_xdata()) == [first, first]

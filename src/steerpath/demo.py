"""The built-in demo: a reconstruction of the paper's iMoro experiment (Table I, Fig. 5).

iMoro has four steered wheels at the corners of its 655 mm x 335 mm body, wheels of
210 mm diameter, a drive bound of 50 mm/s and a steering bound of 0.4 rad/s. The
paper does not give its Bézier control points or heading polynomial; this demo uses a
cubic Bézier S-curve of about 3.87 m, a smoothstep heading from 0 to 2 pi (a full turn
of the body while it follows the path) and a deliberate start error of
(-0.10 m, -0.15 m, 0.2 rad). The same scenario is in ``examples/imoro_demo.toml``.
"""

from __future__ import annotations

from .scenario import Scenario, parse_scenario

IMORO_DEMO_TOML = """\
# The paper's iMoro experiment (Table I; the path and heading reconstruct Fig. 5).
name = "imoro-demo"

[robot]
# steering axes at the corners of the 655 mm x 335 mm body
wheels = [[0.3275, 0.1675], [-0.3275, 0.1675], [-0.3275, -0.1675], [0.3275, -0.1675]]
wheel_radius = 0.105      # m (210 mm wheels)
max_drive_speed = 0.05    # m/s
max_steer_rate = 0.4      # rad/s

[[path]]
type = "bezier"
points = [[0.0, 0.0], [1.2, -0.4], [1.8, 2.4], [3.0, 2.0]]

[heading]
type = "smoothstep"       # one full turn of the body over the path
from = 0.0
to = 6.283185307179586

[start]
pose = [-0.10, -0.15, 0.2]  # a deliberate initial error

[controller]
# tuned so that the along-track, cross-track and heading errors decay well within
# the path (errors shrink like exp(-k d) per metre d travelled): the default k1 = 1
# leaves 1.6 mm of the start error at the end, these leave about 0.02 mm
k1 = 2.0
k2 = 0.6
k3 = 2.0
epsilon = 0.05
"""


def imoro_demo() -> Scenario:
    """The iMoro demo scenario, validated like a scenario file."""
    return parse_scenario(IMORO_DEMO_TOML, "<imoro demo>", default_name="imoro-demo")


__all__ = ["IMORO_DEMO_TOML", "imoro_demo"]

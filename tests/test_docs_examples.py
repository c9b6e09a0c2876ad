"""The documentation's first examples run as written: docs/api.md's paths-and-headings block
and docs/scenario.md's annotated scenario (both once failed: an arc's angle written as
1.57 or 1.5708 left the next segment's start 0.4 mm / 3.7 um off, beyond the 1e-9 m a
path's continuity allows)."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from steerpath.scenario import parse_scenario

DOCS = Path(__file__).resolve().parent.parent / "docs"


def _blocks(name: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", (DOCS / name).read_text(encoding="utf-8"), re.S)


def test_the_first_api_example_runs_as_written():
    namespace: dict = {}
    exec(compile(_blocks("api.md", "python")[0], "docs/api.md", "exec"), namespace)
    path = namespace["path"]
    # its three segments joined end to start, as the text builds them
    for a, b in zip(path.segments, path.segments[1:]):
        assert np.allclose(a.end, b.start, atol=1e-9, rtol=0.0)
    assert path.length > 2.0


def test_the_annotated_scenario_loads_and_runs():
    sc = parse_scenario(_blocks("scenario.md", "toml")[0], "docs/scenario.md")
    assert len(sc.path.segments) >= 4
    res = dataclasses.replace(sc, t_max=1.0).run()  # (its first second: it runs)
    assert len(res.data) == round(1.0 / sc.dt) + 1

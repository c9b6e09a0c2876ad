"""What the benchmark scripts share when make bench (benchmarks/run.py) writes RESULTS.md."""

from __future__ import annotations


def intro(doc: str) -> str:
    """A script's module docstring ``doc`` as its RESULTS.md introduction: the first
    paragraph on one line, up to where it says what make bench does with it."""
    return doc.split("\n\n")[0].replace("\n", " ").split(" make bench appends")[0]

"""Measurement (not a test): a further random sample of the property-test cases.

Draws CASES cases from the strategies of tests/test_properties.py with a fresh hypothesis
SEED (the tests themselves always run the same derandomised cases), simulates each, checks
it as the tests do (``check_run``: commanded bounds, finite log, end reached, no faster than
T* when started on the path) and measures the bound ratios from the poses alone. Prints the
largest ratio, how many cases exceed 1.002 and 1.01, and the failures; ``--worst FILE``
writes the five largest cases and every failing one as JSON, ready for ``KNOWN_CASES``.

    .venv/bin/python benchmarks/property_sample.py --seed 777 --cases 1500   # about 2 min
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, seed, settings

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import test_properties as tp  # noqa: E402  (the strategies and checks of the tests)

from steerpath.analysis import measured_bound_ratios  # noqa: E402


def sample(seed_value: int, cases: int) -> tuple[list, list]:
    """(ratio, case) of every case drawn, largest first, and (message, case) of the failures."""
    ratios, failures = [], []

    @seed(seed_value)
    @settings(max_examples=cases, deadline=None, database=None, derandomize=False,
              suppress_health_check=list(HealthCheck), phases=[Phase.generate])
    @given(tp.cases())
    def run(case):
        res, t_star = tp.simulate_case(case)
        try:
            tp.check_run(res, t_star)
        except AssertionError as err:
            failures.append((str(err)[:300], case))
        m = measured_bound_ratios(res)
        ratios.append((max(m["drive"], m["steer"]), case))

    run()
    ratios.sort(key=lambda r: -r[0])
    return ratios, failures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=777, help="hypothesis seed (default 777)")
    parser.add_argument("--cases", type=int, default=1500, help="cases to draw (default 1500)")
    parser.add_argument("--worst", help="write the five largest and the failing cases to this JSON file")
    args = parser.parse_args()
    ratios, failures = sample(args.seed, args.cases)
    print(f"seed {args.seed}: {len(ratios)} cases; largest pose-measured bound ratio "
          f"{ratios[0][0]:.5f}; > 1.002: {sum(r > 1.002 for r, _ in ratios)}; "
          f"> 1.01: {sum(r > 1.01 for r, _ in ratios)}; check_run failures: {len(failures)}")
    for message, _ in failures[:5]:
        print("  failure:", message.splitlines()[0])
    if args.worst:
        Path(args.worst).write_text(json.dumps({"largest": ratios[:5], "failures": failures}, indent=1))


if __name__ == "__main__":
    main()

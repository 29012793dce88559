"""Read two result files and run the paired test on the evaluation episodes they share.

    python examples/paired_test.py results/runs/A.json results/runs/B.json

Every run evaluates the same seeds (``100000 + i``), so episode ``i`` of A and of B start from the same
state: the exact McNemar test on the pairs where only one of them succeeded is the fair comparison,
and the minimum detectable difference says how small a gap these episodes could have shown.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from h2r_eval.report import paired_comparison
from h2r_eval.stats import detectable


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    args = ap.parse_args()

    a, b = (json.loads(p.read_text()) for p in (args.a, args.b))
    names = a["config"]["encoder"], b["config"]["encoder"]
    print(f"{names[1]} - {names[0]}, paired on shared (training seed, evaluation seed) episodes:")
    for task, result in paired_comparison(a, b).items():
        if result is None:
            print(f"  {task}: no shared episodes")
            continue
        mde = detectable(result)
        print(f"  {task}: {100 * result.difference:+.1f} points over {result.n} pairs, {result.test} p {result.p_value:.3g} "
              f"({result.a_only} only {names[0]}, {result.b_only} only {names[1]}); "
              f"MDE {'n/a' if mde is None else f'{100 * mde:.1f} points'}")


if __name__ == "__main__":
    main()

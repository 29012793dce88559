"""Score encoders from Python: the RunRequest API that `h2r-eval run` uses, one result file per encoder.

    python examples/score_encoder.py [--encoders random-vit-tiny,oracle-state] [--preset smoke] [--results results]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from h2r_eval.pipeline import RunRequest, run
from h2r_eval.presets import get_preset
from h2r_eval.report import markdown_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--encoders", default="random-vit-tiny,oracle-state", help="names or card files, comma-separated")
    ap.add_argument("--suite", default="cortexbench")
    ap.add_argument("--tasks", default="ButtonPress", help="comma-separated task names")
    ap.add_argument("--preset", default="smoke")
    ap.add_argument("--results", type=Path, default=Path("results"))
    args = ap.parse_args()

    records = []
    for encoder in args.encoders.split(","):
        request = RunRequest(encoder=encoder, suite=args.suite, policy="bc", preset=get_preset(args.preset),
                             tasks=args.tasks.split(","), results_dir=args.results, progress=False)
        record = run(request)  # resumes: cells already in the result file are not run again
        print(f"{request.encoder_name}: {record.path}")
        records.append(record.data)
    print(markdown_table(records))


if __name__ == "__main__":
    main()

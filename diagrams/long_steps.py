#!/usr/bin/env python3
"""Longest steps with and without toe-off: six steps per length (0.30 m upwards in
0.05 m increments), flat-footed with CDS and heel-to-toe with toe-off.

    python diagrams/long_steps.py --out out/long_steps [--jobs 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dcm_drake.experiments.long_steps import sweep, write


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, help="folder for long_steps.json and long_steps.png")
    p.add_argument("--jobs", type=int, default=2, help="parallel walks")
    p.add_argument("--lengths", type=float, nargs="*", help="step lengths [m] (default 0.30, 0.35, ..., 1.00)")
    args = p.parse_args(argv)
    result = sweep(args.lengths, jobs=args.jobs)
    flat, toe = result["flat_foot_max_step_m"], result["toe_off_max_step_m"]
    print(f"longest step flat-footed (cds): {flat:.2f} m; with toe-off (ht): {toe:.2f} m "
          f"({100 * (toe / flat - 1):+.0f} %)")
    if args.out:
        write(result, args.out)
        print(f"wrote {args.out / 'long_steps.json'} and {args.out / 'long_steps.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

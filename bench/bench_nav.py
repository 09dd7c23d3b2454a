"""Scripted approach and dock over seeded episodes (issue 3's figures). Prints JSON.

    python bench/bench_nav.py --episodes 100 --seed 1000
"""

from __future__ import annotations

import argparse
import json

from hybrid_nav.runner.evaluate import evaluate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--tasks", nargs="+", default=["approach", "dock"])
    args = ap.parse_args()
    out = {task: evaluate(task, "scripted", args.episodes, args.seed, progress=False)
           for task in args.tasks}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

"""The per-seed figures this folder's README quotes, read from the committed run logs.

Run from this folder: ``python per_seed.py > per_seed.txt`` (the repository root on
``PYTHONPATH``, or the project installed). Each seed's first crossing of its task's threshold
and the evaluation from which it held it (``reports.stats``), its evaluations as
``wall-clock s: return``, and its return at its last evaluation within the fewest env steps
any run of its task reached.
"""
import math

import numpy as np

from reports import stats
from reports.runs import load_runs

THRESHOLDS = {"cartpole_swingup": 800.0, "finger_turn_hard": 700.0}
FOLDERS = ["call1-s42a/runs", "call2-s43a/runs", "call2-s42b/runs"]


def _fmt(s):
  return "-" if math.isnan(s) else f"{s:.1f} s"


def main():
  runs = load_runs(FOLDERS)
  common = {task: min(int(r.evals("actor_steps")[0][-1]) for r in runs if r.task == task)
            for task in THRESHOLDS}
  for r in runs:
    x, y = r.evals("wall_clock_s")
    steps, _ = r.evals("actor_steps")
    thr = THRESHOLDS[r.task]
    at = int(np.flatnonzero(steps <= common[r.task])[-1])
    print(f"{r.task} {r.variant} seed {r.seed}: to {thr:g} at "
          f"{_fmt(stats.first_crossing(x, y, thr))}, held from "
          f"{_fmt(stats.held_from(x, y, thr))}; at {int(steps[at])} env steps {y[at]:.0f}")
    print("  " + " ".join(f"{t:.0f}:{v:.0f}" for t, v in zip(x, y)))


if __name__ == "__main__":
  main()

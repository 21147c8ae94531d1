"""The per-seed figures this folder's README quotes, read from the committed run logs.

Run from this folder: ``python per_seed.py > per_seed.txt`` (the repository root on
``PYTHONPATH``, or the project installed). Each seed's first crossing of its task's threshold
and the evaluation from which it held it (``reports.stats``), its evaluations as
``wall-clock s: return``, and cheetah_run's D3PG returns at 3.6 M env steps (uniform here,
prioritized in session 39's H100 folder).
"""
import math

import numpy as np

from reports import stats
from reports.runs import load_runs

THRESHOLDS = {"cartpole_swingup": 800.0, "finger_turn_hard": 700.0, "walker_walk": 900.0,
              "cheetah_run": 600.0, "acrobot_swingup": 150.0}
FOLDERS = ["call1-s41a/runs", "call2-s39f/runs", "call3-s41b/runs", "call5-s39b/runs",
           "call6-s39b-seed1/runs", "../2026-12-23-h200-s41/call1-s39c/runs",
           "../2026-12-23-h200-s40/call1-s40a/runs"]
D3PG_AT_3_6M = ["call2-s39f/runs", "../2026-12-22-h100-s39/call4-s36c/runs"]


def main():
  for r in load_runs(FOLDERS):
    x, y = r.evals("wall_clock_s")
    thr = THRESHOLDS[r.task]
    first, held = stats.first_crossing(x, y, thr), stats.held_from(x, y, thr)
    print(f"{r.task} {r.variant} seed {r.seed}: to {thr:g} at "
          f"{'-' if math.isnan(first) else f'{first:.1f} s'}, held from "
          f"{'-' if math.isnan(held) else f'{held:.1f} s'}")
    print("  " + " ".join(f"{t:.0f}:{v:.0f}" for t, v in zip(x, y)))
  print("cheetah_run D3PG at 3 600 384 env steps:")
  for r in load_runs(D3PG_AT_3_6M):
    if r.variant.startswith("d3pg") and not r.variant.endswith("n1"):
      steps, y = r.evals("actor_steps")
      print(f"  {r.variant} seed {r.seed}: {float(y[np.flatnonzero(steps == 3600384)[0]]):.0f}")


if __name__ == "__main__":
  main()

"""Each seed's actor saturation (`train/actor_saturation`, the fraction of action components
past |a| = 0.99, mean over the second half of its logged lines) beside its last evaluation,
per variant of this folder's runs. From this folder (session 47):

    python saturation.py > saturation.log
"""
import collections
import pathlib

import numpy as np

from reports.runs import load_runs

by_variant = collections.defaultdict(list)
for run in load_runs([pathlib.Path(__file__).parent / "runs"]):
  sat = [m["train/actor_saturation"] for m in run.metrics
         if m.get("train/actor_saturation") is not None]
  by_variant[run.variant].append((run.seed, np.mean(sat[len(sat) // 2:]), run.evals()[1][-1]))
for variant, seeds in sorted(by_variant.items()):
  cells = "  ".join(f"{s}: {sat:.2f} / {ret:.0f}" for s, sat, ret in sorted(seeds))
  print(f"{variant:28s} seed: saturation / last return   {cells}")

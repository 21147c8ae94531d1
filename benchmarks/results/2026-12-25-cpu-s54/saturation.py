"""Each seed's actor saturation (`train/actor_saturation`, the fraction of action components
past |a| = 0.99, mean over the second half of its logged lines) beside its last evaluation,
per variant: this folder's runs (the penalty with a margin of 3) and session 47's
(`../2026-12-24-cpu-s47/runs`: none, and the penalty without a margin), the same seeds.
From the repository root (session 54):

    python benchmarks/results/2026-12-25-cpu-s54/saturation.py > benchmarks/results/2026-12-25-cpu-s54/saturation.log
"""
import collections
import pathlib

import numpy as np

from reports.runs import load_runs

HERE = pathlib.Path(__file__).parent
by_variant = collections.defaultdict(list)
for run in load_runs([HERE / "runs", HERE.parent / "2026-12-24-cpu-s47" / "runs"]):
  sat = [m["train/actor_saturation"] for m in run.metrics
         if m.get("train/actor_saturation") is not None]
  by_variant[run.variant].append((run.seed, np.mean(sat[len(sat) // 2:]), run.evals()[1][-1]))
for variant, seeds in sorted(by_variant.items()):
  cells = "  ".join(f"{s}: {sat:.2f} / {ret:.0f}" for s, sat, ret in sorted(seeds))
  print(f"{variant:28s} seed: saturation / last return   {cells}")

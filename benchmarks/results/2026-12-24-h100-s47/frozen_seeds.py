"""GPU seeds whose actor gradient norm fell below 1e-3 after their first 300 k env steps
(`train/actor_grad_norm`; a tanh actor at its bound gets none), per task, over every GPU run
under benchmarks/results/ whose metrics log the norm. From the repository root (session 47):

    python benchmarks/results/2026-12-24-h100-s47/frozen_seeds.py > benchmarks/results/2026-12-24-h100-s47/frozen_seeds.log
"""
import collections
import pathlib

from reports.runs import load_run

RESULTS = pathlib.Path(__file__).parent.parent
by_task = collections.defaultdict(list)
for folder in sorted(p for p in RESULTS.iterdir() if p.is_dir() and "-cpu" not in p.name):
  # One by one: a folder may hold no runs, or a seed rerun beside its first try.
  for run in map(load_run, sorted(m.parent for m in folder.rglob("metrics.jsonl"))):
    norms = [m["train/actor_grad_norm"] for m in run.metrics
             if m.get("train/actor_grad_norm") is not None and m["actor_steps"] >= 300_000]
    if norms:
      by_task[run.task].append((min(norms), f"{folder.name}/{run.path.relative_to(folder)}"))
for task, seeds in sorted(by_task.items()):
  frozen = [f"{where} (min {norm:.4f})" for norm, where in sorted(seeds) if norm < 1e-3]
  print(f"{task}: {len(seeds)} seeds log the norm, {len(frozen)} below 1e-3"
        + "".join(f"\n  {f}" for f in frozen))

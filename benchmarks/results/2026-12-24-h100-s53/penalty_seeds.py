"""Every GPU cartpole_swingup seed of D4PG at batch 4 096 and Adam 1e-3 under
benchmarks/results/, with and without the actor's pre-activation penalty: how many froze
(`train/actor_grad_norm` below 1e-3 after 300 k env steps, as s47's frozen_seeds.py), how many
ever reached 800, and how many ended under 400 (their last evaluation). From the repository
root (session 53):

    python benchmarks/results/2026-12-24-h100-s53/penalty_seeds.py > benchmarks/results/2026-12-24-h100-s53/penalty_seeds.log
"""
import collections
import pathlib

from reports.runs import load_run

RESULTS = pathlib.Path(__file__).parent.parent
rows = collections.defaultdict(list)
for folder in sorted(p for p in RESULTS.iterdir() if p.is_dir() and "-cpu" not in p.name):
  for run in map(load_run, sorted(m.parent for m in folder.rglob("metrics.jsonl"))):
    algo = run.config.get("algo_config", {})
    if (run.task, run.config.get("algo")) != ("cartpole_swingup", "d4pg") or not run.metrics \
        or (algo.get("actor_lr"), algo.get("batch_size")) != (1e-3, 4096):
      continue
    evals = [m["eval_return_mean"] for m in run.metrics if "eval_return_mean" in m]
    norms = [m["train/actor_grad_norm"] for m in run.metrics
             if m.get("train/actor_grad_norm") is not None and m["actor_steps"] >= 300_000]
    penalty = algo.get("actor_preactivation_penalty", 0.0)
    rows[penalty > 0].append((f"{folder.name}/{run.path.relative_to(folder)}", evals, norms))
for penalty, seeds in sorted(rows.items()):
  frozen = [where for where, _, norms in seeds if norms and min(norms) < 1e-3]
  reached = sum(bool(evals) and max(evals) >= 800 for _, evals, _ in seeds)
  low = [f"{where} ({evals[-1]:.1f})" for where, evals, _ in seeds if evals and evals[-1] < 400]
  print(f"penalty {'1e-2' if penalty else 'off'}: {len(seeds)} seeds, {reached} reached 800, "
        f"{len(frozen)} froze, {len(low)} ended under 400"
        + "".join(f"\n  froze: {w}" for w in frozen) + "".join(f"\n  under 400: {w}" for w in low))

"""Session 46's check of session 45's estimate (``../2026-12-24-cpu-s45/``) against the one-seed
loop rates that were already measured: bench_learner's loop split ran one seed alone on a GPU
in sessions 4 (H100) and 27 (H200), at K = 1 024 envs, batch 4 096 and replay ratio 32, the
shape of ``d4pg_b4096_lr1e-3``'s loop, with no evaluation. cartpole_swingup only: no other
task's loop was split at that shape. Committed results only; no GPU ran this session.

    python benchmarks/results/2026-12-24-cpu-s46/one_seed_loops.py > benchmarks/results/2026-12-24-cpu-s46/one_seed_loops.log
"""
import json
import pathlib

from reports import stats
from reports.runs import group_by, load_runs, mean_curve, mean_rate

RESULTS = pathlib.Path(__file__).parent.parent
TASK, VARIANT, THRESHOLD = "cartpole_swingup", "d4pg_b4096_lr1e-3", 800.0
SHAPE = {"num_envs": 1024, "batch": 4096, "replay_ratio": 32.0}
LOOPS = ("2026-12-13-h100-s4/loop.json", "2026-12-20-h200-s27/loop.json")
THREE_SEEDS = "2026-12-22-h100-s39/call3-s38c/runs"  # 3 seeds in one program, with its anchor
ESTIMATE = 184_651  # ../2026-12-24-cpu-s45/estimate.log, env steps/s of one seed alone


def _runs(variant):
  runs = [r for r in load_runs([RESULTS / THREE_SEEDS]) if r.task == TASK]
  return group_by([r for r in runs if r.variant == variant], "task", "variant")[(TASK, variant)]


ours, anchor = _runs(VARIANT), _runs("brax_ppo")
per_seed = sum(mean_rate(r) for r in ours) / len(ours)
t = stats.first_crossing(*mean_curve(ours, "wall_clock_s"), THRESHOLD)
t_anchor = stats.first_crossing(*mean_curve(anchor, "wall_clock_s"), THRESHOLD)
print(f"{TASK}, {VARIANT}, 3 seeds in one program ({THREE_SEEDS}, {ours[0].hardware}): "
      f"{per_seed:,.0f} env steps/s per seed, {THRESHOLD:g} at {t:.1f} s; Brax PPO there "
      f"{t_anchor:.1f} s")
for source in LOOPS:
  record = json.loads((RESULTS / source).read_text())
  row = next(r for r in record["rows"] if r["part"] == "loop" and r["task"] == TASK
             and all(r[k] == v for k, v in SHAPE.items()))
  rate, at = row["env_steps_per_s"], t * per_seed / row["env_steps_per_s"]
  print(f"one seed alone, {source} ({record['device']}, code {record['git_commit'][:7]}): "
        f"{rate:,} env steps/s = {rate / per_seed:.2f}x per seed (session 45's estimate "
        f"{ESTIMATE / rate:.2f}x it); at the same updates {THRESHOLD:g} at ~{at:.1f} s = "
        f"{at / t_anchor:.2f}x Brax PPO's")

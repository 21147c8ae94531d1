"""Session 45's estimate of D4PG's per-seed speed with one seed per program, from committed
GPU results only (no GPU ran this session): a one-seed iteration taken as 8 learner steps
(replay ratio 32 at K = 1 024, batch 4 096) at s44's one-seed learner rate, plus one sim step
of 1 024 envs at bench_sim's rate. An estimate to be measured by campaign.sh s45c / s45d.

    python benchmarks/results/2026-12-24-cpu-s45/estimate.py > benchmarks/results/2026-12-24-cpu-s45/estimate.log
"""
import json
import pathlib

from reports import stats
from reports.runs import group_by, load_runs, mean_curve, mean_rate

RESULTS = pathlib.Path(__file__).parent.parent
K, BATCH, REPLAY_RATIO = 1024, 4096, 32
UPDATES_PER_ITERATION = K * REPLAY_RATIO // BATCH  # 8

S44A = RESULTS / "2026-12-23-h200-s44/call3-s44a/breakdown_r1000000.json"
learner = next(r for r in json.loads(S44A.read_text())["rows"]
               if r["part"] == "learner" and r["batch"] == BATCH and r["prioritized"])
updates_per_s = learner["updates_per_s"]
sims = {}
for f in ("2026-12-14-h100-s6/sim_mjx.json", "2026-12-20-h200-s27/sim_mjx.json"):
  for row in json.loads((RESULTS / f).read_text())["rows"]:
    if row["batch"] == K:
      sims[row["task"]] = (row["env_steps_per_s"], f)
cases = {  # task -> (its 3-seed runs, threshold)
    "cartpole_swingup": ("2026-12-22-h100-s39/call3-s38c/runs", 800.0),
    "walker_walk": ("2026-12-23-h200-s44/call1-s43b/runs", 900.0),
    "cheetah_run": ("2026-12-23-h200-s44/call2-s43c/runs", 600.0)}
print(f"one-seed learner, batch {BATCH}, prioritized (s44, H200): {updates_per_s} updates/s")
for task, (folder, threshold) in cases.items():
  runs = group_by([r for r in load_runs([RESULTS / folder]) if r.variant == "d4pg_b4096_lr1e-3"],
                  "task", "variant")[(task, "d4pg_b4096_lr1e-3")]
  per_seed = sum(mean_rate(r) for r in runs) / len(runs)
  sim, source = sims[task]
  iteration_s = UPDATES_PER_ITERATION / updates_per_s + K / sim
  alone = K / iteration_s
  t = stats.first_crossing(*mean_curve(runs, "wall_clock_s"), threshold)
  print(f"{task}: 3 seeds in one program {per_seed:,.0f} env steps/s per seed ({folder}); "
        f"sim at {K} envs {sim:,.0f}/s ({source}); one seed alone, estimated {alone:,.0f}/s = "
        f"{alone / per_seed:.2f}x; to {threshold:g}: {t:.1f} s -> ~{t * per_seed / alone:.1f} s")

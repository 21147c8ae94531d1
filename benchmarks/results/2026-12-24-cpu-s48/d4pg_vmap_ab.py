# Session 48's measurement (see README.md here): one D4PG iteration as the harness runs it
# (vmapped over a seed axis of one seed) against the same iteration unvmapped, both compiled in
# one process and run alternately on a full replay table (bench_learner's), and the optimized
# HLO's op counts of each. From the repo root:
#   python benchmarks/results/2026-12-24-cpu-s48/d4pg_vmap_ab.py TASK NUM_ENVS BATCH REPLAY [RUNS [PART [SEEDS]]]
# PART: train_iteration (default), _act or _learn (the learner's halves, bench_learner's split);
# SEEDS: the vmapped program's seeds (default 1; its time is per seed, against one plain seed).
import collections, re, statistics, sys, time
import jax
from benchmarks.bench_learner import _env, _filled_agent
from tasks.env import SEED_AXIS

task, num_envs, batch, replay = sys.argv[1], *map(int, sys.argv[2:5])
runs = int(sys.argv[5]) if len(sys.argv) > 5 else 10
part = sys.argv[6] if len(sys.argv) > 6 else "train_iteration"
seeds = int(sys.argv[7]) if len(sys.argv) > 7 else 1
algo, cfg, plain_state = _filled_agent(_env(task, "mjx"), num_envs=num_envs, batch_size=batch,
                                       replay_size=replay)
fn = getattr(algo, part)
seeds_state = jax.tree.map(lambda x: jax.numpy.stack([x] * seeds), plain_state)
seeds_state = seeds_state.replace(key=jax.random.split(plain_state.key, seeds))
vname = f"vmapped ({seeds} seed{'s' if seeds > 1 else ''})"
programs = {
    "plain": (jax.jit(fn, donate_argnums=0), plain_state),
    vname: (jax.jit(jax.vmap(fn, axis_name=SEED_AXIS),
                                 donate_argnums=0), seeds_state),
}
OPS = ("scatter", "gather", "dynamic-update-slice", "dynamic-slice", "sort", "while",
       "conditional", "fusion", "copy", "transpose")
for name, (fn, s) in programs.items():
  t = time.time()
  c = fn.lower(s).compile()
  hlo = c.as_text()
  counts = collections.Counter(m for m in re.findall(r"= \S+ ([a-z-]+)\(", hlo))
  print(f"{name}: compiled in {time.time() - t:.1f} s; HLO ops "
        + ", ".join(f"{op} {counts.get(op, 0)}" for op in OPS), flush=True)
  programs[name] = (c, jax.block_until_ready(c(s)[0]))
times = {name: [] for name in programs}
for _ in range(runs):
  for name, (c, s) in programs.items():
    t = time.time()
    s = jax.block_until_ready(c(s)[0])  # the state advances, as in training
    times[name].append(time.time() - t)
    programs[name] = (c, s)
steps = algo.steps_per_iteration
for name, ts in times.items():
  n = 1 if name == "plain" else seeds
  print(f"{task} {part} K={num_envs} batch={batch} replay={replay} {name}: median "
        f"{statistics.median(ts) * 1e3:.1f} ms, best {min(ts) * 1e3:.1f} ms ({runs} runs): "
        f"{n * steps / statistics.median(ts):,.0f} env steps/s", flush=True)
ratio = statistics.median(times[vname]) / seeds / statistics.median(times["plain"])
print(f"vmapped per seed / plain median time: {ratio:.3f}x", flush=True)

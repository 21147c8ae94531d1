# Session 17's measurement (see README.md here): each part of a PPO iteration and the env alone,
# unvmapped and vmapped over a seed axis of one seed, timed alternately. From the repo root:
#   python benchmarks/results/2026-12-18-cpu-s17/ppo_parts_vmap.py TASK RUNS
import dataclasses, statistics, sys, time
import jax
from algorithms.common import normalization
from algorithms.ppo.ppo import PPOConfig, build
from tasks.env import SEED_AXIS, make_env
from tasks.registry import get_task
spec = get_task(sys.argv[1])
cfg = dataclasses.replace(PPOConfig(), num_envs=128, unroll_length=20, batch_size=64,
                          num_minibatches=8, num_updates_per_batch=4)
algo = build(make_env(spec, "mjx"), cfg)
s = jax.jit(algo.init)(jax.random.PRNGKey(0))
ss = jax.tree.map(lambda x: x[None], s)
rollout = lambda st: algo._rollout(st, st.key)[1]
_, r, _ = jax.jit(lambda st: algo._rollout(st, st.key))(s)
stats = normalization.update(s.obs_stats, r.obs)
b, _ = jax.jit(lambda st, r: algo._make_batch(st.params.value, stats, r))(s, r)
epochs = lambda st, b: jax.lax.scan(lambda c, k: algo._epoch(c, b, k), (st.params, st.opt_state), jax.random.split(st.key, cfg.num_updates_per_batch))[0]
env = algo.env
def envonly(st):
  def step(e, k):
    e, res = env.step(e, jax.random.uniform(k, (cfg.num_envs, spec.action_size), minval=-1, maxval=1))
    return e, res.reward
  return jax.lax.scan(step, st.env_state, jax.random.split(st.key, cfg.rollout_length))[1].sum()
B = lambda x: jax.tree.map(lambda y: y[None], x)
progs = {
 "env plain": (jax.jit(envonly), (s,)),
 "env vmapped": (jax.jit(jax.vmap(envonly, axis_name=SEED_AXIS)), (ss,)),
 "rollout plain": (jax.jit(rollout), (s,)),
 "rollout vmapped": (jax.jit(jax.vmap(rollout, axis_name=SEED_AXIS)), (ss,)),
 "epochs plain": (jax.jit(epochs), (s, b)),
 "epochs vmapped": (jax.jit(jax.vmap(epochs, axis_name=SEED_AXIS)), (ss, B(b))),
}
comp = {}
for n, (f, a) in progs.items():
  c = f.lower(*a).compile(); jax.block_until_ready(c(*a)); comp[n] = (c, a)
T = {n: [] for n in comp}
for _ in range(int(sys.argv[2])):
  for n, (c, a) in comp.items():
    t = time.time(); jax.block_until_ready(c(*a)); T[n].append(time.time() - t)
for n, ts in T.items():
  print(f"{spec.name} {n}: median {statistics.median(ts)*1e3:.0f} ms best {min(ts)*1e3:.0f}", flush=True)

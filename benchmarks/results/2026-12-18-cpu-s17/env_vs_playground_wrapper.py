# Session 17's measurement (see README.md here): env steps/s of our BatchedEnv against
# Playground's wrap_for_brax_training (what Brax PPO steps), random actions, resets included,
# both compiled in one process and timed alternately. Run from the repo root:
#   python benchmarks/results/2026-12-18-cpu-s17/env_vs_playground_wrapper.py TASK [K T RUNS]
import statistics, sys, time
import jax
from mujoco_playground import dm_control_suite, wrapper
from tasks.env import make_env
from tasks.registry import get_task

task = sys.argv[1]
K, T, RUNS = (int(x) for x in (sys.argv[2:5] or (128, 400, 6)))
spec = get_task(task)
ours = make_env(spec, "mjx")
playground = wrapper.wrap_for_brax_training(
    dm_control_suite.load(spec.source_name, config_overrides={"impl": "jax"}),
    episode_length=spec.episode_length, action_repeat=1)


def actions(key):
  return jax.random.uniform(key, (K, spec.action_size), minval=-1, maxval=1)


def run_ours(key):
  def step(s, k):
    s, r = ours.step(s, actions(k))
    return s, r.reward
  return jax.lax.scan(step, ours.reset(key, K), jax.random.split(key, T))[1].sum()


def run_playground(key):
  def step(s, k):
    s = playground.step(s, actions(k))
    return s, s.reward
  s = playground.reset(jax.random.split(key, K))
  return jax.lax.scan(step, s, jax.random.split(key, T))[1].sum()


programs = {}
for name, f in [("ours", run_ours), ("playground", run_playground)]:
  t = time.time()
  programs[name] = jax.jit(f).lower(jax.random.PRNGKey(0)).compile()
  programs[name](jax.random.PRNGKey(1)).block_until_ready()
  print(f"{name}: compiled and warmed in {time.time() - t:.1f} s", flush=True)
times = {name: [] for name in programs}
for i in range(RUNS):
  for name, c in programs.items():
    t = time.time()
    c(jax.random.PRNGKey(2 + i)).block_until_ready()
    times[name].append(time.time() - t)
for name, ts in times.items():
  print(f"{task} {name}: median {K * T / statistics.median(ts):,.0f} steps/s, "
        f"best {K * T / min(ts):,.0f} ({RUNS} runs, K={K}, T={T})", flush=True)

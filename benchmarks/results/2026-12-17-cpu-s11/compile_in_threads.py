# Session 11's throwaway measurement (see README.md here); run from the repo root:
#   python benchmarks/results/2026-12-17-cpu-s11/compile_in_threads.py seq|par
import time, jax, jax.numpy as jnp, dataclasses, concurrent.futures as cf, sys
from tasks.registry import get_task
from tasks.env import make_env, SEED_AXIS
from algorithms.ppo.ppo import PPOConfig, build
from harness.evaluation import evaluate
spec = get_task("cartpole_swingup")
env = make_env(spec, "mjx")
cfg = dataclasses.replace(PPOConfig(), num_envs=128, unroll_length=20, batch_size=64, num_minibatches=8, num_updates_per_batch=4)
algo = build(env, cfg)
keys = jnp.stack([jax.random.PRNGKey(0)])
st = jax.jit(jax.vmap(algo.init))(keys)
step = jax.jit(jax.vmap(algo.train_iteration, axis_name=SEED_AXIS), donate_argnums=0).lower(st)
eval_fn = jax.jit(jax.vmap(lambda p, k: evaluate(env, algo.policy, p, k, 128), axis_name=SEED_AXIS))
e = eval_fn.lower(jax.vmap(algo.policy_params)(st), keys)
t = time.time()
if sys.argv[1] == "par":
  with cf.ThreadPoolExecutor(2) as ex:
    a, b = ex.submit(step.compile), ex.submit(e.compile); a.result(); b.result()
else:
  step.compile(); e.compile()
print(sys.argv[1], time.time() - t, flush=True)

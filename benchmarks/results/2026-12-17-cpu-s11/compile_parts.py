# Session 11's throwaway measurement (see README.md here); run from the repo root:
#   python benchmarks/results/2026-12-17-cpu-s11/compile_parts.py
import time, jax, jax.numpy as jnp, dataclasses
from tasks.registry import get_task
from tasks.env import make_env, SEED_AXIS
from algorithms.ppo.ppo import PPOConfig, build
from harness.evaluation import evaluate
spec = get_task("cartpole_swingup")
env = make_env(spec, "mjx")
cfg = dataclasses.replace(PPOConfig(), num_envs=128, unroll_length=20, batch_size=64, num_minibatches=8, num_updates_per_batch=4)
algo = build(env, cfg)
keys = jnp.stack([jax.random.PRNGKey(0)])
t = time.time(); init = jax.jit(jax.vmap(algo.init)); st = init(keys); jax.block_until_ready(st); print("init", time.time() - t, flush=True)
t = time.time(); step = jax.jit(jax.vmap(algo.train_iteration, axis_name=SEED_AXIS), donate_argnums=0).lower(st); print("trace step", time.time() - t, flush=True)
t = time.time(); c = step.compile(); print("compile step", time.time() - t, flush=True)
eval_fn = jax.jit(jax.vmap(lambda p, k: evaluate(env, algo.policy, p, k, 128), axis_name=SEED_AXIS))
t = time.time(); e = eval_fn.lower(jax.vmap(algo.policy_params)(st), keys); print("trace eval", time.time() - t, flush=True)
t = time.time(); e.compile(); print("compile eval", time.time() - t, flush=True)
import tasks.env as te
te.BatchedEnv._reset_done = lambda self, s, d: s
eval_fn = jax.jit(jax.vmap(lambda p, k: evaluate(env, algo.policy, p, k, 128), axis_name=SEED_AXIS))
t = time.time(); e = eval_fn.lower(jax.vmap(algo.policy_params)(st), keys); print("trace eval no reset", time.time() - t, flush=True)
t = time.time(); e.compile(); print("compile eval no reset", time.time() - t, flush=True)

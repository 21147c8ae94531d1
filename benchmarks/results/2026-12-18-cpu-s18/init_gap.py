"""Untrained PPO policies on walker_walk: whose parameters, whose evaluation.

Session 17 found our untrained deterministic policy scoring 20-24 where Brax's scored 33-35
(``../2026-12-18-cpu-s17``). This crosses the two: policy parameters initialised by Brax's
``make_ppo_networks`` or by ours (same sizes, copied layer by layer in depth order), each
evaluated by Brax's ``Evaluator`` over Playground's training wrapper and by our
``harness.evaluation.evaluate``, on the same init seeds; and Brax's parameters once more under
Brax's own default evaluation, the stochastic policy (``deterministic_eval=False``).

  python benchmarks/results/2026-12-18-cpu-s18/init_gap.py [TASK] [SEEDS] [EPISODES]
"""

import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.common import normalization
from algorithms.ppo.networks import PolicyNetwork, TanhNormal
from harness.evaluation import evaluate
from tasks import get_task
from tasks.env import make_env

task = sys.argv[1] if len(sys.argv) > 1 else "walker_walk"
seeds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
episodes = int(sys.argv[3]) if len(sys.argv) > 3 else 32
layers = (32, 32, 32, 32)  # Playground's DM Control PPO policy

from brax.training import acting
from brax.training.acme import running_statistics, specs
from brax.training.agents.ppo import networks as brax_ppo
from mujoco_playground import dm_control_suite, wrapper

spec = get_task(task)
env = make_env(spec, "mjx")
obs_size, action_size = spec.observation_size, spec.action_size
brax_nets = brax_ppo.make_ppo_networks(obs_size, action_size, policy_hidden_layer_sizes=layers)
ours_net, dist = PolicyNetwork(action_size, layers), TanhNormal()


def leaves(params):  # kernels and biases in depth order (layer names sort by depth, < 10)
  return jax.tree.leaves(params)


def brax_init(key):
  return brax_nets.policy_network.init(key)


def ours_init(key):
  return ours_net.init(key, jnp.zeros((1, obs_size)))


def as_ours(brax_params):
  return jax.tree.unflatten(jax.tree.structure(ours_init(jax.random.PRNGKey(0))),
                            leaves(brax_params))


def as_brax(ours_params):
  return jax.tree.unflatten(jax.tree.structure(brax_init(jax.random.PRNGKey(0))),
                            leaves(ours_params))


stats = normalization.init(obs_size)


def ours_policy(params, obs):
  return dist.mode(ours_net.apply(params, normalization.normalize(stats, obs)))


ours_eval = jax.jit(lambda p, k: evaluate(env, ours_policy, p, k, episodes).returns.mean())

brax_eval_env = wrapper.wrap_for_brax_training(
    dm_control_suite.load(spec.source_name, config_overrides={"impl": "jax"}),
    episode_length=spec.episode_length, action_repeat=1)
make_policy = brax_ppo.make_inference_fn(brax_nets)
normalizer = running_statistics.init_state(specs.Array((obs_size,), jnp.dtype("float32")))
evaluators = {deterministic: acting.Evaluator(
    brax_eval_env, lambda p, d=deterministic: make_policy(p, deterministic=d),
    num_eval_envs=episodes, episode_length=spec.episode_length, action_repeat=1,
    key=jax.random.PRNGKey(123)) for deterministic in (True, False)}


def brax_eval(params, deterministic=True):
  metrics = evaluators[deterministic].run_evaluation((normalizer, params), {})
  return float(metrics["eval/episode_reward"])


rows = {("brax init", "brax eval, stochastic (Brax's default)"): [],
        ("brax init", "brax eval"): [], ("brax init", "our eval"): [],
        ("our init", "brax eval"): [], ("our init", "our eval"): []}
for seed in range(seeds):
  t = time.perf_counter()
  key = jax.random.PRNGKey(seed)
  b, o = brax_init(key), ours_init(key)
  assert [x.shape for x in leaves(b)] == [x.shape for x in leaves(o)]
  rows[("brax init", "brax eval, stochastic (Brax's default)")].append(brax_eval(b, False))
  rows[("brax init", "brax eval")].append(brax_eval(b))
  rows[("brax init", "our eval")].append(float(ours_eval(as_ours(b), jax.random.PRNGKey(123))))
  rows[("our init", "brax eval")].append(brax_eval(as_brax(o)))
  rows[("our init", "our eval")].append(float(ours_eval(o, jax.random.PRNGKey(123))))
  print(f"seed {seed}: " + ", ".join(f"{a}/{e} {v[-1]:.1f}" for (a, e), v in rows.items())
        + f" ({time.perf_counter() - t:.0f} s)", flush=True)
for (a, e), v in rows.items():
  print(f"{a:9s} | {e:38s} | mean {np.mean(v):6.1f} | " + " ".join(f"{x:.1f}" for x in v))

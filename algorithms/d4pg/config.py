"""Configuration of the DDPG family (DDPG, D3PG, D4PG): one config, one learner."""

from __future__ import annotations

import dataclasses
from typing import Literal

from algorithms.d4pg.heads import HEADS, MOG_INITS, MOG_PRIORITIES, MixtureOfGaussiansHead
from algorithms.d4pg.replay import MIN_PRIORITY


COMPUTE_DTYPES = ("float32", "bfloat16")
"""The networks' compute dtypes (``D4PGConfig.compute_dtype``)."""


@dataclasses.dataclass(frozen=True)
class D4PGConfig:
  """Every switch the paper's ablations turn. Defaults are the paper's D4PG (Section 4).

  Per-task values (learning rate and batch of the paper's simple / hard groups, support,
  atoms, discount) are filled in by ``algorithms.d4pg.variants.defaults`` from the task spec.
  """

  critic: Literal["categorical", "mixture_of_gaussians", "scalar"] = "categorical"
  """Critic head: categorical (D4PG), mixture_of_gaussians (paper appendix) or scalar (D3PG/DDPG)."""
  num_atoms: int = 51
  """Categorical atoms; the paper uses 51, and 101 on humanoid-scale tasks."""
  v_min: float = -150.0
  """Lower end of the categorical support (per task: reward range x horizon)."""
  v_max: float = 150.0
  """Upper end of the categorical support."""
  num_components: int = MixtureOfGaussiansHead.num_components
  """Gaussians in the mixture critic."""
  mog_init: Literal["zero", "support"] = "zero"
  """Where the mixture's components start: 'zero' (means near 0, sigma ~0.7) or 'support'
  (evenly over [v_min, v_max], each as wide as its 1/M slice, as the categorical head starts
  near-uniform over its support; no better on cartpole_swingup, benchmarks/results/
  2026-12-18-cpu-s22)."""
  mog_samples: int = MixtureOfGaussiansHead.num_samples
  """Target samples per transition in the mixture's sample-based cross-entropy."""
  mog_min_scale: float = MixtureOfGaussiansHead.min_scale
  """Floor on each mixture component's standard deviation (heads.MixtureOfGaussiansHead
  says why there is one); it also bounds the loss's gradient in a mean, ~1 / sigma^2."""
  mog_priority: Literal["mean_td", "kl"] = "mean_td"
  """The mixture's replay priority: 'mean_td', |TD error| of E[Z], or 'kl', the sample
  estimate of KL(target || online), the distributional TD error (heads.py says why the
  paper's loss-as-priority cannot carry over)."""
  n_step: int = 5
  """N of the N-step return; the paper compares 1 and 5."""
  discount: float = 0.99
  """gamma; the bootstrap is discounted by gamma^N."""
  prioritized: bool = True
  """Prioritized replay; off means uniform sampling (alpha = 0) through the same code."""
  priority_exponent: float = 0.6
  """alpha in P(i) = p_i^alpha / sum p^alpha (Schaul et al. 2016)."""
  priority_floor: float = MIN_PRIORITY
  """The least priority: p_i = max(priority_i, floor). It keeps an item the critic already
  fits sampleable and bounds its importance weight when drawn. A priority that is 0 for a
  fitted item needs a larger one: the mixture's ``kl`` learned twice as much with 0.01
  (benchmarks/results/2026-12-19-cpu-s24/). Schaul et al. 2016 add an epsilon instead."""
  importance_exponent: float = 1.0
  """beta in w_i = (R P(i))^-beta; the paper's (R p_i)^-1 is beta = 1. With
  ``importance_anneal_steps`` > 0, the starting value beta_0."""
  importance_anneal_steps: int = 0
  """Learner steps over which beta rises linearly from ``importance_exponent`` to 1 (Schaul et
  al. 2016 anneal from 0.4 or 0.5 over the whole run); 0 keeps beta constant."""
  num_envs: int = 1024
  """K parallel actors (batched envs) writing one replay table."""
  unroll_length: int = 1
  """Env steps each actor takes per training iteration. With the run's ``restart`` "ahead",
  each iteration ends with the env's ``refill`` (one ``lax.cond``, a wait for the device on a
  GPU), so at 1 that is one per step, as restart "cond" has anyway
  (``benchmarks/bench_sim.py --refill-every``)."""
  replay_ratio: float = 32.0
  """Samples per inserted transition: batch x updates / (K x unroll). Acme's D4PG runs at 32."""
  min_replay_size: int = 10_000
  """Transitions in the table before learning starts."""
  replay_size: int = 1_000_000
  """R, the replay table's capacity in transitions."""
  batch_size: int = 256
  """Minibatch size: 256 (simple tasks) or 512 (hard tasks), the paper's values."""
  actor_lr: float = 1e-4
  """Adam learning rate of the actor: 1e-4, or 5e-5 on hard tasks (paper)."""
  critic_lr: float = 1e-4
  """Adam learning rate of the critic (same groups)."""
  sigma: float = 0.3
  """Exploration noise scale epsilon: a = pi(x) + sigma N(0, 1) (paper)."""
  noise: Literal["gaussian", "ou"] = "gaussian"
  """Exploration process; 'ou' is Ornstein-Uhlenbeck noise as in the original DDPG."""
  ou_theta: float = 0.15
  """Mean reversion of the OU process (Lillicrap et al. 2016)."""
  max_grad_norm: float | None = 40.0
  """Clip each network's gradient to this global norm before Adam; None: no clipping. Not in
  the paper; Acme's D4PG clips both networks at 40 by default (``clipping=True``)."""
  actor_preactivation_penalty: float = 0.0
  """lambda of lambda E[u^2] added to the actor's loss, u its tanh head's pre-activations
  (pi = tanh(u)). A saturated actor gets no gradient from the critic (tanh'(u) ~ 0): at Adam
  1e-3 3 of 27 GPU cartpole_swingup seeds froze so, none of 11 with lambda = 1e-2 (sessions
  47-53). The penalty's gradient, 2 lambda u, grows where the critic's vanishes and pulls u
  back. 0: the paper's loss."""
  actor_preactivation_margin: float = 0.0
  """m in lambda E[max(|u| - m, 0)^2]: pre-activations within +-m cost nothing, so the actor
  may sit near its bounds (|pi| up to tanh(m): 0.995 at m = 3, where tanh' is still 1 % of its
  value at 0) but not run past them. At m = 0 (the default) the penalty is lambda E[u^2]. Ours:
  on acrobot_swingup, whose learning seeds act at |a| > 0.99 in half their action components,
  m = 0 held that fraction at 0.05-0.07 and took 1.8x the time to 150 (one H100, session 54).
  On the CPU m = 3 freed cartpole_swingup's frozen seeds at Adam 1e-3 as m = 0 did, and cost
  less at 3e-4 (benchmarks/results/2026-12-25-cpu-s54/)."""
  t_target: int = 100
  """Learner steps between copies of the online networks into the target networks."""
  target_polyak: float = 0.0
  """If > 0, Polyak averaging tau per learner step replaces the periodic copy."""
  t_actors: int = 1
  """Learner steps between refreshes of the actors' parameters (1 = always fresh)."""
  actor_layers: tuple[int, ...] = (300, 200)
  """Actor MLP sizes (Acme's D4PG defaults)."""
  critic_layers: tuple[int, ...] = (400, 300)
  """Critic MLP sizes (Acme's D4PG defaults)."""
  layer_norm: bool = True
  """Layer-normalise the first layer (Acme's LayerNormMLP)."""
  terrain_layers: tuple[int, ...] = ()
  """Sizes of the stack the terrain entries of the observation (the task's ``terrain_size``
  last ones) go through before they join the proprioception, in actor and critic (the
  paper's parkour networks; networks.TERRAIN_LAYERS on tasks with terrain). Ignored on
  tasks without terrain; empty: no stack."""
  compute_dtype: Literal["float32", "bfloat16"] = "float32"
  """Dtype the networks' layers compute in. Parameters, gradients, Adam and everything after
  the networks (the critic head's softmax, projection and losses, priorities) stay float32.
  bfloat16 halves the bytes each layer moves and runs matrix products at twice TF32's rate
  on the tensor cores; not in the paper (FastTD3 trains its distributional critic under bf16
  autocast by default). On an H100 it ran the learner at batch 4 096 at 1.04x float32's
  updates/s (benchmarks/results/2026-12-24-h100-s46/), so float32 stays the default."""

  def __post_init__(self):
    _check(self.critic in HEADS, f"critic must be one of {', '.join(HEADS)}, got '{self.critic}'")
    _check(self.num_atoms >= 2, f"num_atoms must be >= 2, got {self.num_atoms}")
    _check(self.v_min < self.v_max, f"v_min ({self.v_min}) must be < v_max ({self.v_max})")
    _check(self.num_components >= 1, f"num_components must be >= 1, got {self.num_components}")
    _check(self.mog_samples >= 1, f"mog_samples must be >= 1, got {self.mog_samples}")
    _check(self.mog_min_scale > 0, f"mog_min_scale must be > 0, got {self.mog_min_scale}")
    _check(self.mog_init in MOG_INITS,
           f"mog_init must be one of {', '.join(MOG_INITS)}, got '{self.mog_init}'")
    _check(self.mog_priority in MOG_PRIORITIES,
           f"mog_priority must be one of {', '.join(MOG_PRIORITIES)}, got '{self.mog_priority}'")
    _check(self.n_step >= 1, f"n_step must be >= 1, got {self.n_step}")
    _check(0.0 <= self.discount <= 1.0, f"discount must be in [0, 1], got {self.discount}")
    _check(self.priority_exponent >= 0, "priority_exponent must be >= 0")
    _check(self.priority_floor > 0, f"priority_floor must be > 0, got {self.priority_floor}")
    _check(self.importance_exponent >= 0, "importance_exponent must be >= 0")
    _check(self.importance_anneal_steps >= 0,
           f"importance_anneal_steps must be >= 0, got {self.importance_anneal_steps}")
    _check(self.importance_anneal_steps == 0 or self.importance_exponent <= 1,
           f"importance_exponent ({self.importance_exponent}) must be <= 1 when "
           "importance_anneal_steps > 0: annealing raises beta to 1")
    _check(self.num_envs >= 1, f"num_envs must be >= 1, got {self.num_envs}")
    _check(self.unroll_length >= 1, f"unroll_length must be >= 1, got {self.unroll_length}")
    _check(self.replay_ratio > 0, f"replay_ratio must be > 0, got {self.replay_ratio}")
    _check(self.batch_size >= 1, f"batch_size must be >= 1, got {self.batch_size}")
    _check(self.batch_size <= self.replay_size,
           f"batch_size ({self.batch_size}) must be <= replay_size ({self.replay_size})")
    rows = self.replay_size // self.num_envs
    _check(rows > max(self.n_step, self.unroll_length),
           f"replay_size ({self.replay_size}) must hold more than max(n_step, unroll_length) "
           f"steps of each of the {self.num_envs} envs")
    _check(self.min_replay_size <= self.replay_size,
           f"min_replay_size ({self.min_replay_size}) must be <= replay_size ({self.replay_size})")
    _check(self.actor_lr > 0 and self.critic_lr > 0, "learning rates must be > 0")
    _check(self.sigma >= 0, f"sigma must be >= 0, got {self.sigma}")
    _check(self.max_grad_norm is None or self.max_grad_norm > 0,
           f"max_grad_norm must be > 0 or None, got {self.max_grad_norm}")
    _check(self.actor_preactivation_penalty >= 0, "actor_preactivation_penalty must be >= 0, "
           f"got {self.actor_preactivation_penalty}")
    _check(self.actor_preactivation_margin >= 0, "actor_preactivation_margin must be >= 0, "
           f"got {self.actor_preactivation_margin}")
    _check(self.t_target >= 1 and self.t_actors >= 1, "t_target and t_actors must be >= 1")
    _check(0.0 <= self.target_polyak <= 1.0, "target_polyak must be in [0, 1]")
    _check(self.compute_dtype in COMPUTE_DTYPES, f"compute_dtype must be one of "
           f"{', '.join(COMPUTE_DTYPES)}, got '{self.compute_dtype}'")
    for name in ("actor_layers", "critic_layers", "terrain_layers"):
      sizes = getattr(self, name)
      _check(all(s >= 1 for s in sizes) and (sizes or name == "terrain_layers"),
             f"{name} must be a tuple of positive widths, got {sizes}")

  @property
  def updates_per_iteration(self) -> int:
    """Learner steps per iteration that realise ``replay_ratio`` (at least one)."""
    inserted = self.num_envs * self.unroll_length
    return max(1, round(self.replay_ratio * inserted / self.batch_size))

  @property
  def effective_replay_ratio(self) -> float:
    """The ratio actually run, after rounding the number of updates."""
    return self.updates_per_iteration * self.batch_size / (self.num_envs * self.unroll_length)


def _check(ok: bool, message: str) -> None:
  if not ok:
    raise ValueError(message)

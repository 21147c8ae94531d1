"""benchmarks.anchor_brax with JAX's cache-miss explanations on: each recompile of a jitted
function logs which inputs' types or shardings differ from its closest earlier call.
Arguments are anchor_brax's."""
import sys

import jax

jax.config.update("jax_explain_cache_misses", True)
from benchmarks import anchor_brax  # noqa: E402

anchor_brax.main(sys.argv[1:])

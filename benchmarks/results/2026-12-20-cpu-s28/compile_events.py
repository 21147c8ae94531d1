"""benchmarks.anchor_brax with every tracing, lowering and XLA-compile event printed to stderr:
seconds since start, event, function, duration. Arguments are anchor_brax's."""
import sys
import time

import jax

from benchmarks import anchor_brax

EVENTS = {"/jax/core/compile/jaxpr_trace_duration",  # top-level jits only (jax._src.dispatch)
          "/jax/core/compile/jaxpr_to_mlir_module_duration",
          "/jax/core/compile/backend_compile_duration"}
t0 = time.perf_counter()


def listen(event, duration, **kw):
  if event in EVENTS:
    print(f"{time.perf_counter() - t0:7.1f} {event.split('/')[-1]:32s} "
          f"{kw.get('fun_name')!s:40s} {duration:.2f}", file=sys.stderr, flush=True)


jax.monitoring.register_event_duration_secs_listener(listen)
anchor_brax.main(sys.argv[1:])

import jax, sys, time
from benchmarks import anchor_brax
t0=time.perf_counter()
def listen(event, d, **kw):
  if event in anchor_brax._COMPILE_EVENTS:
    print(f"{time.perf_counter()-t0:7.1f} {event.split('/')[-1]:32s} {kw.get('fun_name')!s:40s} {d:.2f}", file=sys.stderr, flush=True)
jax.monitoring.register_event_duration_secs_listener(listen)
anchor_brax.main(sys.argv[1:])

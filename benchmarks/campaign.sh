#!/usr/bin/env bash
# One slot of the GPU campaign (issue 7), sized for a 10-minute device call:
#   bash benchmarks/campaign.sh PART OUT
# or one run that no part holds, logged and packed as a part's:
#   bash benchmarks/campaign.sh train OUT ALGO TASK MINUTES LIMIT_S [NAME [OVERRIDES...]]
#   bash benchmarks/campaign.sh anchor OUT ALGO TASK MINUTES LIMIT_S
# Each command has its own time limit, so a slow one costs only its own results. Logs and
# results are written to /tmp/campaign/CALL; after every command, and every 15 s in between,
# they are packed, with the runs' logs (config, meta, metrics; no checkpoints), into
# OUT/results.tgz: one file comes back whatever the call's limit cuts off, up to the last 15 s.
# As a part ends on a GPU, JAX's compilation cache goes into OUT/xla-CARD.tgz (its newest
# programs, within 15 MiB: benchmarks/xla_cache.py); kept here in .device/xla/ (the newest
# per card) and carried by a later call, it spares that call the compiles an earlier one did.
set -u
part=$1
OUT_DIR=$2
tmp=${CAMPAIGN_TMP:-/tmp}  # where logs and runs are written before they are packed
# Folders of this call alone: a warm machine keeps /tmp between calls, and a part run again
# found its runs there and stopped at once ("already holds a run", session 32's second call),
# while every pack also carried back all earlier calls' files.
call=$part-$(date -u +%Y%m%dT%H%M%S)-$$
out=$tmp/campaign/$call
mkdir -p "$out/runs" "$OUT_DIR"
runs=$tmp/runs/$call
pack() {  # written aside and renamed: a pack cut off mid-write never replaces a whole one
  (cd $runs 2>/dev/null && find . -name '*.json' -o -name '*.jsonl' | tar cf - -T - | tar xf - -C "$out/runs")
  tar czf "$OUT_DIR/.results.$BASHPID.tgz" -C "$out" . && mv -f "$OUT_DIR/.results.$BASHPID.tgz" "$OUT_DIR/results.tgz"
}
(while sleep 15; do pack; done) 2>/dev/null &
packer=$!
trap "kill $packer 2>/dev/null" EXIT
export PYTHONUNBUFFERED=1
# The device image lacks some of the project's pure-Python dependencies (tyro and what it
# needs: session 27's first PPO and anchor runs died on the import).
# `benchmarks/device_extra.sh` downloads their wheels into .device/extra on this side; a
# machine's first call carries that folder, and they go in beside install.sh's wheels (only
# there: elsewhere the site folder does not exist).
site=${DEVICE_SITE:-/root/site}
if [ -d "$site" ] && compgen -G ".device/extra/*.whl" > /dev/null && ! python3 -c "import tyro" 2>/dev/null; then
  python3 -m pip install -q --no-index --no-deps --no-compile --target "$site" .device/extra/*.whl
fi
# ... and the wheels that only warp and rendering need (device_extra.sh moves them out of the
# first call, which the tree and the other wheels fill): the call that brings warp's parts.
if [ -d "$site" ] && [ ! -d "$site/mujoco_warp" ] && compgen -G ".device/wheels-warp/*.whl" >/dev/null
then
  python3 -m pip install -q --no-index --no-deps --no-compile --target "$site" \
    .device/wheels-warp/*.whl
fi
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader > "$out/card.txt" 2>&1
date -u +%FT%TZ > "$out/date.txt"
# JAX's compilation cache, for the harness's runs and the anchors (not warp's: harness.train's
# _use_compile_cache), carried between machines by benchmarks/xla_cache.py: seeded from the
# archives that a call carries in .device/xla/, packed into OUT/xla-CARD.tgz as the part ends.
# A machine starts bare each session, and ~60 % of session 58's calls went to compiles.
cache=${XLA_CACHE:-$HOME/.cache/d4pg-bench/xla}  # RunConfig.compile_cache's (test_campaign)
card=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1 | tr 'A-Z ' 'a-z-' \
  | tr -cd 'a-z0-9-')
carried=${XLA_CARRIED:-.device/xla}
if compgen -G "$carried/*.tgz" > /dev/null; then
  python3 -m benchmarks.xla_cache seed "$cache" "$carried"/*.tgz >> "$out/xla_cache.log" 2>&1
fi
pack_cache() {  # only where there is a card: a CPU's programs serve no device call
  [ -n "$card" ] && python3 -m benchmarks.xla_cache pack "$cache" "$OUT_DIR/xla-$card.tgz" \
    >> "$out/xla_cache.log" 2>&1
  pack
}
trap "kill $packer 2>/dev/null; pack_cache" EXIT

# Same wall-clock budget for every run of a comparison; 3 seeds in one program (SEEDS=1 for
# per-seed speed, SEED=S for its seed; BACKEND=warp for warp). EVAL_EVERY=N for fewer
# evaluations: PPO evaluates after every iteration that passes a multiple of N, and on
# walker_walk each evaluation costs 6.5 s (session 28). EVAL_BATCH=N evaluates N policies in
# one call (--eval-batch; the same lines, written later): an evaluation is latency-bound on a
# card (s51: ~2.7 s on finger_turn_hard, ~6.5 s on walker_walk on an H200).
train() {  # train ALGO TASK MINUTES LIMIT_S [NAME [OVERRIDES...]]
  local name=${5:-$1}
  timeout "$4" python -m harness.cli train --algo "$1" --task "$2" --backend "${BACKEND:-mjx}" \
    --seeds "${SEEDS:-3}" --minutes "$3" --env-steps 2000000000 --eval-every "${EVAL_EVERY:-200000}" \
    ${EVAL_BATCH:+--eval-batch "$EVAL_BATCH"} \
    --out $runs --benchmark suite --no-checkpoint-replay --checkpoint-every 2000000000 --progress plain --name "$name" \
    --compile-cache "$cache" \
    ${SEED:+--seed "$SEED"} "${@:6}" > "$out/${name}_$2${SEED:+_seed$SEED}.log" 2>&1
  pack
}
# The variant d4pg_b4096_lr3e-4 of sweeps/suite.toml, as overrides (also for D3PG and ablations).
B4096=(--batch-size 4096 --actor-lr 3e-4 --critic-lr 3e-4)
# ... and its sibling d4pg_b4096_lr1e-3 (session 38), and that at batch 8 192 (s41a).
B4096_LR1E3=(--batch-size 4096 --actor-lr 1e-3 --critic-lr 1e-3)
B8192_LR1E3=(--batch-size 8192 --actor-lr 1e-3 --critic-lr 1e-3)
PEN_M3=(--actor-preactivation-penalty 1e-2 --actor-preactivation-margin 3)
# Seeds of d4pg_b4096_lr1e-3 one per program (sweeps/suite.toml's d4pg_b4096_lr1e-3_1seed),
# one minute each, every 300 k steps. The first seed's limit holds a machine's first compile
# (105 s on finger_turn_hard, 132 s on cheetah_run, s49-s50), the others' their own; each
# evaluation takes ~3 s more of 1 000 sequential steps (s50a: 200 s cut a first seed at 33 s).
alone_seeds() {  # alone_seeds TASK FIRST_LIMIT_S LIMIT_S SEED...
  local task=$1 first=$2 limit=$3; shift 3
  for seed in "$@"; do
    EVAL_EVERY=300000 SEEDS=1 SEED=$seed train d4pg "$task" 1.0 "$first" \
      d4pg_b4096_lr1e-3_1seed "${B4096_LR1E3[@]}"
    first=$limit
  done
}
# SEED=S for another seed than 0, BACKEND=warp, NUM_EVALS=N for a finer evaluation grid than
# the 20 over Brax's step budget that --minutes gives (evaluation is outside the clock); SAC's
# only: PPO's epoch under Playground's config is 9.8 M env steps at least (eval_interval).
anchor() {  # anchor ALGO TASK MINUTES LIMIT_S
  (if [ "${BACKEND:-mjx}" != warp ]; then export JAX_COMPILATION_CACHE_DIR=$cache; fi
   timeout "$4" python -m benchmarks.anchor_brax --algo "$1" --task "$2" --backend "${BACKEND:-mjx}" \
     --minutes "$3" --seed "${SEED:-0}" --out $runs --benchmark suite \
     ${NUM_EVALS:+--num-evals "$NUM_EVALS"} \
     > "$out/brax_$1_$2_seed${SEED:-0}.log" 2>&1)
  pack
}
sim() {  # sim BACKEND LIMIT_S TASKS... (SIZES="..." for other batch sizes)
  local backend=$1 limit=$2; shift 2
  timeout "$limit" python -m benchmarks.bench_sim --tasks "$@" --backends "$backend" \
    --batch-sizes ${SIZES:-1024 4096 8192} --steps 100 --out "$out/sim_$backend.json" \
    2> "$out/sim_$backend.log"
  pack
}

# The learner's candidates for fewer kernels (bench_learner.CANDIDATES) at batch 512, each
# traced.
candidates() {  # candidates [LIMIT_S]
  timeout "${1:-270}" python -m benchmarks.bench_learner --batch-sizes 512 --candidates --skip-loop \
    --updates 200 --trace --out "$out/learner.json" 2> "$out/learner.log"
  pack
}
# Issue 3's table: the loop at K = 4096 and 1024, batch 4096, timed and traced by scope; the
# learner at batch 256 / 512, prioritized and uniform (Brax SAC's rate beside it: anchor sac).
loop_split() {  # loop_split LIMIT_S [MORE BENCH_LEARNER FLAGS...]
  local limit=$1; shift
  timeout "$limit" python -m benchmarks.bench_learner --batch-sizes --loop-batch-sizes 4096 \
    --num-envs 4096 1024 --iterations 3 --trace "$@" --out "$out/loop.json" 2> "$out/loop.log"
  pack
}
# bench_learner at the shape of d4pg_b4096_lr1e-3's loop (learner rows at batch 4 096; the
# loop at K = 1 024, batch 4 096), with FLAGS, to $out/NAME_TASK.json.
at_loop_shape() {  # at_loop_shape TASK LIMIT_S NAME FLAGS...
  timeout "$2" python -m benchmarks.bench_learner --task "$1" --batch-sizes 4096 \
    --loop-batch-sizes 4096 --num-envs 1024 --updates 200 --iterations 3 "${@:4}" \
    --out "$out/$3_$1.json" 2> "$out/$3_$1.log"
  pack
}
learner_rows() {  # learner_rows LIMIT_S
  timeout "$1" python -m benchmarks.bench_learner --batch-sizes 256 512 --skip-loop \
    --updates 200 --out "$out/learner.json" 2> "$out/learner.log"
  pack
}
loop_traces() {  # the loop split with the graph_while candidate beside it
  loop_split 260 --loop-candidates graph_while
}
# The env's two ways of restarting done envs on this card: a cond at every step (the
# default; a wait for the device each time) against starts drawn ahead and a where (refilled
# once per scan, and at every step as D4PG's unroll_length 1 does). 1 000 steps: session 32's
# 100 took 30 ms on cartpole_swingup, too short to tell them apart; walker_walk first, as its
# set-up and compiles did not fit the limit after cartpole_swingup's.
sim_restarts() {  # sim_restarts LIMIT_S
  timeout "$1" python -m benchmarks.bench_sim --tasks walker_walk cartpole_swingup --backends mjx \
    --batch-sizes 2048 --steps 1000 --restarts cond ahead --refill-every 0 1 \
    --out "$out/sim_restarts.json" 2> "$out/sim_restarts.log"
  pack
}
# PPO's minibatch step, ours beside Brax's in one process (bench_ppo_step).
ppo_step() {  # ppo_step LIMIT_S [TASK]
  timeout "$1" python -m benchmarks.bench_ppo_step --task "${2:-walker_walk}" \
    --batch-sizes 1024 256 --repeats 100 --out "$out/ppo_step.json" 2> "$out/ppo_step.log"
  pack
}
# PPO's rollout, ours (restart cond and ahead) beside Brax's in one process (bench_ppo_rollout).
ppo_rollout() {  # ppo_rollout LIMIT_S TASK
  timeout "$1" python -m benchmarks.bench_ppo_rollout --task "$2" --repeats 10 \
    --out "$out/ppo_rollout_$2.json" 2> "$out/ppo_rollout_$2.log"
  pack
}

case $part in
  # Session 56's hand-made train command, run straight under $OUT, lost its run folders: a
  # call brings back only what the pack's tarball holds.
  train|anchor) [ $# -ge 6 ] || { echo "usage: campaign.sh $part OUT ALGO TASK MINUTES" \
                   "LIMIT_S$([ "$part" = train ] && echo ' [NAME [OVERRIDES...]]')" >&2; exit 2; }
                "$part" "${@:3}" ;;
  1) train d4pg cartpole_swingup 1.5 200
     train ppo cartpole_swingup 1.5 190
     anchor ppo cartpole_swingup 1.5 190 ;;
  # Parts 1 to 3 are session 2's; their learner command is the one of its results.
  2) anchor sac cartpole_swingup 1.5 190
     sim mjx 120 cartpole_swingup walker_walk cheetah_run
     sim warp 150 cartpole_swingup walker_walk cheetah_run
     timeout 120 python -m benchmarks.bench_learner --batch-sizes --num-envs 4096 \
       --iterations 3 --out "$out/learner_k4096.json" 2> "$out/learner_k4096.log" ;;
  1s) train d4pg cartpole_swingup 1.0 150  # part 1 for a short slot: one minute each
      anchor ppo cartpole_swingup 1.0 140
      train ppo cartpole_swingup 1.0 130 ;;
  2b) anchor sac cartpole_swingup 1.5 180  # part 2 without warp, for a short slot
     sim mjx 110 cartpole_swingup walker_walk cheetah_run
     timeout 100 python -m benchmarks.bench_learner --batch-sizes --num-envs 4096 \
       --iterations 3 --out "$out/learner_k4096.json" 2> "$out/learner_k4096.log" ;;
  3) train d4pg walker_walk 1.5 200
     train ppo walker_walk 1.5 190
     anchor ppo walker_walk 1.5 190 ;;
  s3) timeout 150 python -m benchmarks.bench_learner --batch-sizes 256 4096 --breakdown \
        --num-envs 4096 --updates 200 --iterations 3 --out "$out/learner.json" \
        2> "$out/learner.log"  # session 3's one slot
      pack
      train d4pg cartpole_swingup 1.5 170 d4pg_b4096_lr3e-4 --batch-size 4096 --actor-lr 3e-4 \
        --critic-lr 3e-4
      anchor sac cartpole_swingup 1.5 180 ;;
  # Next slots. s4 (mjx only, so it fits a first call): the loop's time split at K = 4096
  # and 1024, batch 4096 and 256; the mjx sim ceiling; and does D4PG at batch 4096 still
  # diverge with gradient clipping (session 3's run did, without it).
  s4) timeout 200 python -m benchmarks.bench_learner --batch-sizes --loop-batch-sizes 4096 256 \
        --num-envs 4096 1024 --iterations 3 --out "$out/loop.json" 2> "$out/loop.log"
      pack
      sim mjx 170 cartpole_swingup walker_walk cheetah_run humanoid_run
      train d4pg cartpole_swingup 1.5 170 d4pg_b4096_lr3e-4 --batch-size 4096 --actor-lr 3e-4 \
        --critic-lr 3e-4 ;;
  # s5 (right after s4, carrying warp's other parts): the warp sim ceiling, and Brax PPO and
  # one-seed PPO on the same card as s4's D4PG.
  s5) sim warp 200 cartpole_swingup walker_walk cheetah_run humanoid_run
      anchor ppo cartpole_swingup 1.5 160
      SEEDS=1 train ppo cartpole_swingup 1.5 160 ppo_1seed ;;
  # s6: the harder task (issue 4).
  s6) train d4pg walker_walk 1.5 190 d4pg_b4096_lr3e-4 --batch-size 4096 --actor-lr 3e-4 \
        --critic-lr 3e-4
      anchor ppo walker_walk 1.5 180
      anchor sac walker_walk 1.5 180 ;;
  # Session 4 ran s4, s5 and s6 (up to Brax PPO on walker_walk, whose 180 s were all
  # start-up and compilation). Next: s7 (mjx only, a first call) issue 4's harder task, Brax
  # PPO and ours on walker_walk, with room to compile; s8 (carrying warp's other parts) the
  # rest of the sim ceiling and Brax SAC on walker_walk; s9 the learner at batch 256 / 512
  # against Brax SAC's updates/s, and the loop split, timed and traced (--trace).
  # Session 5 got one short call: s9s. Next: s7, s8, then s9 again (its traces now compile
  # without CUDA graphs, and the learner is traced too), then s10-s14.
  s7) anchor ppo walker_walk 1.5 320
      train ppo walker_walk 1.5 230 ;;
  s7s) anchor ppo walker_walk 1.0 260  # s7 for a short slot: one minute each
       train ppo walker_walk 1.0 180 ;;
  s8) sim warp 130 cheetah_run humanoid_run
      sim mjx 150 cartpole_swingup walker_walk cheetah_run humanoid_run
      anchor sac walker_walk 1.5 260 ;;
  # s9's loop is at batch 4096 only: s4's two batch-256 cells (512 and 128 updates of 256 per
  # iteration) did not finish in what was left of its 200 s. Brax SAC's rate on this card is
  # session 5's (s9s).
  s9) candidates
      loop_traces ;;
  # s9 for a short slot: one loop cell (K = 4096), and Brax SAC only long enough for its rate.
  s9s) timeout 220 python -m benchmarks.bench_learner --batch-sizes 256 512 \
        --loop-batch-sizes 4096 --num-envs 4096 --updates 200 --iterations 3 \
        --trace --out "$out/learner.json" 2> "$out/learner.log"
      pack
      anchor sac cartpole_swingup 0.75 170 ;;
  # Session 6's plan, for the device time that failed starts left: s15 (carrying warp's other
  # parts) the sim ceiling of s8 and the learner part of s9; s16 the loop part of s9 and
  # Brax SAC on walker_walk (s8's).
  s15) sim warp 130 cheetah_run humanoid_run
       sim mjx 150 cartpole_swingup walker_walk cheetah_run humanoid_run
       candidates ;;
  s16) loop_traces
       anchor sac walker_walk 1.5 260 ;;
  # s17: what of s15 fits a call of 400 s without warp: the learner's candidates, and the mjx
  # sim ceiling.
  s17) candidates
       sim mjx 150 cartpole_swingup walker_walk cheetah_run humanoid_run ;;
  # Session 6 ran s17 and the warp sims of s15 (cheetah_run, humanoid_run). Next: s7 (or s7s),
  # then s18 (mjx, a first call: the mjx sims s17 had no time for, and the candidates again,
  # now with the learner before session 6's cuts), s19 (warp carried: walker_walk's warp row
  # again with the printfs off, and s16's loop), then s10-s14.
  s18) sim mjx 180 cheetah_run humanoid_run
       candidates ;;
  s19) sim warp 120 walker_walk
       loop_traces ;;
  # Session 7 got no machine (twelve failed starts). s20, s21: s18 for what failed starts
  # leave (about 350 s, 300 s). Next: s18 (or s20 / s21), s19 at once after it, s7 (or s7s),
  # then s10-s14.
  s20) sim mjx 140 cheetah_run humanoid_run
       candidates 190 ;;
  s21) candidates 160
       sim mjx 130 cheetah_run humanoid_run ;;
  # Session 8: twelve failed starts again. s22: the candidates alone, for the last 500 s
  # (LIMIT=S for less).
  s22) candidates "${LIMIT:-240}" ;;
  # Session 9: no machine (every start failed). Next: s23 (the candidates first: graph_while
  # is new; then the mjx sims s18 had), s19 at once after it, s24, s7 (or s7s), s10-s14.
  s23) candidates 300
       sim mjx 170 cheetah_run humanoid_run ;;
  # Issue 4 on cartpole_swingup with the spread over seeds: Brax PPO, one process per seed,
  # and our PPO, 3 seeds in one program, 45 s of training each (Brax PPO reached 800 at 16 s).
  s24) for seed in 0 1 2; do SEED=$seed anchor ppo cartpole_swingup 0.75 110; done
       train ppo cartpole_swingup 0.75 130 ;;
  # The rest of issue 7's grid, all at the batch-4096 settings that reached 900 on walker_walk
  # (s6), so each comparison differs in one thing. s10: D4PG on three more tasks; s11 and s12:
  # the paper's ablations on walker_walk (stable) and cartpole_swingup (D4PG falls back
  # there); s13: humanoid_run (101 atoms); s14: PPO on s10's tasks.
  s10) train d4pg cheetah_run 1.5 190 d4pg_b4096_lr3e-4 "${B4096[@]}"
       train d4pg finger_turn_hard 1.5 180 d4pg_b4096_lr3e-4 "${B4096[@]}"
       train d4pg acrobot_swingup 1.5 180 d4pg_b4096_lr3e-4 "${B4096[@]}" ;;
  s11|s12) task=$([ "$part" = s11 ] && echo walker_walk || echo cartpole_swingup)
       train d3pg "$task" 1.5 180 d3pg_b4096_lr3e-4 "${B4096[@]}"
       train d4pg "$task" 1.5 180 d4pg_b4096_lr3e-4_n1 "${B4096[@]}" --n-step 1
       train d4pg "$task" 1.5 180 d4pg_b4096_lr3e-4_uniform "${B4096[@]}" --no-prioritized ;;
  s13) train d4pg humanoid_run 1.5 300 d4pg_b4096_lr3e-4 "${B4096[@]}"
       train ppo humanoid_run 1.5 250 ;;
  # s14 ran in session 42 (an H200) as written before: evaluated at every iteration, its
  # compile 88 s, it was cut at 50 s of training; finger_turn_hard's PPO had run in s40e. Now
  # cheetah_run alone, one minute, evaluated as s40e's.
  s14) EVAL_EVERY=4915200 train ppo cheetah_run 1.0 240 ;;
  # Session 25: a renewed budget, 1 620 s after one failed start, in three calls on one warm
  # machine, for what issues 2, 3 and 4 still need. The tree (9 MB) with the wheels and warp's
  # first part is over a call's 64 MiB, so warp's parts travel as ad / aa+ab / ac, and warp
  # works from the third call on. s25a (the wheels): the mjx sims s23 had second; the loop at
  # K = 4096 and 1024, timed and traced by scope (s19's, without the candidate); the learner at
  # batch 256 / 512, prioritized and uniform. s25b: s24. s25c: walker_walk's warp row, and
  # Brax SAC's updates/s on the same card as s25a's learner.
  s25a) sim mjx 150 cheetah_run humanoid_run
        loop_split 200
        learner_rows 110 ;;
  s25c) sim warp 100 walker_walk
        anchor sac cartpole_swingup 0.75 150 ;;
  # s25d: what of s25a-s25c fits one call of ~580 s (the budget failed starts left: ~880 s):
  # issue 3's table in one call (the learner, Brax SAC, the loop split) and the mjx sims.
  s25d) sim mjx 120 cheetah_run humanoid_run
        loop_split 190
        learner_rows 100
        anchor sac cartpole_swingup 0.75 130 ;;
  # Session 27 ran s25a, s24 (tyro missing: no run), s25c and, once the wheels were in, s24,
  # Brax SAC on cartpole_swingup and s7s on one H200 (results/2026-12-20-h200-s27/). Left:
  # humanoid_run's mjx row (s25a's limit ended in cheetah_run's), the per-seed speed of our
  # PPO against Brax's on that card (s24 ran 3 seeds in one program against Brax's one), and
  # walker_walk past Brax's 800 at 19.7M steps with Brax's other two seeds (our 3 seeds had
  # 59-91 at 8.8M steps, Brax's seed 0 201 at 9.8M). Then the learner's candidates and s10-s14.
  # Our PPO now computes GAE in every minibatch (gae_per_minibatch, Brax's way: the cause of
  # the walker gap on the CPU, results/2026-12-20-cpu-s27/), so s24's cartpole_swingup half is
  # rerun for ours (s28d), beside Brax SAC on walker_walk.
  s28a) sim mjx 280 humanoid_run
        SEEDS=1 train ppo cartpole_swingup 0.5 110 ppo_1seed
        SEEDS=1 train ppo walker_walk 0.5 140 ppo_1seed ;;
  s28b) train ppo walker_walk 2.5 290
        SEED=1 anchor ppo walker_walk 1.5 240 ;;
  s28c) SEED=2 anchor ppo walker_walk 1.5 240
        candidates 280 ;;
  s28d) train ppo cartpole_swingup 0.75 130
        anchor sac walker_walk 1.5 260 ;;
  # Session 28 ran s28a-s28c on one H200 (results/2026-12-20-h200-s28/). Left: humanoid_run
  # at 8 192 envs on mjx (set-up and compile take ~100 s a size); our PPO and Brax PPO with one
  # seed each in one call (the speed ratios so far cross machines); walker_walk to 19.7 M steps,
  # where Brax's seed 0 had 801 (ours was cut at 12.8 M, half its time in evaluation; Brax's
  # seeds 1 and 2 in their second epoch). Brax stops at its first evaluation past 1.2 minutes
  # of training: on walker_walk that is 19.7 M steps, two epochs of 43-80 s (s27 / s28). Ours
  # stops after the iteration that passes 2.1 minutes: at s28's 153 k env steps/s per seed,
  # the 20th, 19.7 M steps, evaluated there with EVAL_EVERY (5 iterations).
  s29a) SIZES=8192 sim mjx 170 humanoid_run
        SEEDS=1 train ppo cartpole_swingup 0.5 110 ppo_1seed
        anchor ppo cartpole_swingup 0.5 120
        SEEDS=1 train ppo walker_walk 0.5 150 ppo_1seed ;;
  s29b) EVAL_EVERY=4915200 train ppo walker_walk 2.1 285
        SEED=1 anchor ppo walker_walk 1.2 295 ;;
  s29c) SEED=2 anchor ppo walker_walk 1.2 300
        train ppo cartpole_swingup 0.75 130
        SEEDS=1 train ppo walker_walk 0.5 150 ppo_1seed ;;
  # s29h: s29a's first command alone, for a call of under 400 s (session 29 had 389 s left).
  s29h) SIZES=8192 sim mjx 170 humanoid_run ;;
  # s29d: what s28d had left (Brax SAC on walker_walk), with s14's third run.
  s29d) anchor sac walker_walk 1.5 260
        train ppo acrobot_swingup 1.5 180 ;;
  # Session 30: s29a with PPO's minibatch step, ours against Brax's in one process
  # (bench_ppo_step: the CPU's compiled step has 30 % more fusions than Brax's), in place of
  # its walker_walk run, which moves to s29c.
  s30a) ppo_step 120
        SIZES=8192 sim mjx 170 humanoid_run
        SEEDS=1 train ppo cartpole_swingup 0.5 110 ppo_1seed
        anchor ppo cartpole_swingup 0.5 120 ;;
  # s30b: s30a without humanoid_run (s29h has it alone), for a call of ~400 s: issue 4's
  # speed pair and the step beside Brax's.
  s30b) ppo_step 100
        SEEDS=1 train ppo cartpole_swingup 0.5 110 ppo_1seed
        anchor ppo cartpole_swingup 0.5 120 ;;
  # Session 31: s30b's speed pair, with our PPO also on restart "ahead" (no cond in the env's
  # step: tasks/env.py) and the two restarts' sim ceilings first; humanoid stays in s29h.
  s31a) sim_restarts 130
        SEEDS=1 train ppo cartpole_swingup 0.5 110 ppo_1seed
        SEEDS=1 train ppo cartpole_swingup 0.5 110 ppo_1seed_ahead --restart ahead
        anchor ppo cartpole_swingup 0.5 120 ;;
  # Session 32: our PPO with one seed on walker_walk (per-seed env steps/s, beside s29b's
  # Brax seed 1 on the same card type), for a call of ~200 s.
  s32a) EVAL_EVERY=4915200 SEEDS=1 train ppo walker_walk 0.5 150 ppo_1seed ;;
  # s32b: the walker_walk speed pair in one call (s32's crossed two machines), with Brax's
  # seed 2 for the return at 19.7 M. s32c: ours to 19.7 M (3 seeds compiled in 121 s, and the
  # 20 iterations take ~142 s of training), then the two restarts' ceilings at 1 000 steps.
  s32b) EVAL_EVERY=4915200 SEEDS=1 train ppo walker_walk 0.5 150 ppo_1seed
        SEED=2 anchor ppo walker_walk 1.2 305 ;;
  s32c) EVAL_EVERY=4915200 train ppo walker_walk 2.1 370
        sim_restarts 200 ;;
  # s32d: humanoid_run on warp, the suite's backend for it (3.4x mjx's sim rate on H100s, and
  # 2-3 s of compile against 63 s): D4PG at batch 4096 and Brax PPO, never yet trained on
  # warp on a GPU. Warp needs all four of its parts on the machine: part.aa carried by an
  # earlier call, part.ab to part.ad by this one or an earlier one.
  s32d) BACKEND=warp train d4pg humanoid_run 1.5 260 d4pg_b4096_lr3e-4 "${B4096[@]}"
        BACKEND=warp anchor ppo humanoid_run 1.5 300 ;;
  # Session 34 (1 800 s, three calls on one warm machine): issue 7's comparison at equal
  # wall-clock on one card for the two tasks with thresholds that lacked it, walker_walk (900)
  # and cheetah_run (600), then the paper's ablations on walker_walk. One minute each: D4PG
  # compiles in ~100 s and an evaluation of 10 walker episodes takes ~7 s (session 4), so
  # evaluating every 400 k steps (~8.5 s of training) keeps evaluation under half the
  # training time. Our PPO on walker_walk and Brax PPO there are session 32's (H100); the sim
  # ceilings of both tasks on H100s are sessions 6 and 32's.
  s34a|s34b) task=$([ "$part" = s34a ] && echo walker_walk || echo cheetah_run)
        EVAL_EVERY=400000 train d4pg "$task" 1.0 250 d4pg_b4096_lr3e-4 "${B4096[@]}"
        anchor sac "$task" 1.0 230 ;;
  s34c) anchor ppo cheetah_run 1.0 200
        EVAL_EVERY=400000 train d3pg walker_walk 1.0 200 d3pg_b4096_lr3e-4 "${B4096[@]}"
        EVAL_EVERY=400000 train d4pg walker_walk 1.0 180 d4pg_b4096_lr3e-4_n1 "${B4096[@]}" --n-step 1 ;;
  # s34e: s34a's D4PG on walker_walk went non-finite at 3.17 M steps, ~60 s into its minute
  # (seed unknown): the same run for 1.5 minutes, now writing the window's metrics per
  # iteration (divergence.json, obs_abs_max among them), then Brax PPO on cheetah_run (s34c).
  # s34f: after session 36's sampling fix, its first run alone: the check that the run passes
  # 4 M steps (where s34 and s36 stopped) with its updates/s (436 on an H200 in s36) kept;
  # then the learner's breakdown, whose sample_count_search is the sampler before the fix.
  s34e|s34f) EVAL_EVERY=1000000 train d4pg walker_walk 1.5 240 d4pg_b4096_lr3e-4 "${B4096[@]}"
        if [ "$part" = s34f ]; then
          timeout 150 python -m benchmarks.bench_learner --batch-sizes 256 4096 --breakdown \
            --skip-loop --updates 200 --out "$out/breakdown.json" 2> "$out/breakdown.log"
        else
          anchor ppo cheetah_run 1.0 200
        fi ;;
  # s35a: D4PG in Brax SAC's shape (128 envs, batch 512: 8 updates of 512 per 128 env steps,
  # SAC's replay ratio and update count per env step), s34's step size, on s34's two tasks:
  # does D4PG reach SAC's sample efficiency when it updates as often? s35w: walker_walk alone,
  # for a slot of ~300 s.
  s35a|s35w) tasks=$([ "$part" = s35a ] && echo walker_walk cheetah_run || echo walker_walk)
        for task in $tasks; do
          EVAL_EVERY=200000 train d4pg "$task" 1.0 250 d4pg_k128_b512_lr3e-4 --num-envs 128 \
            --batch-size 512 --actor-lr 3e-4 --critic-lr 3e-4
        done ;;
  # s34d: the third ablation, for what the budget leaves after s34c (~200 s).
  s34d) EVAL_EVERY=400000 train d4pg walker_walk 1.0 180 d4pg_b4096_lr3e-4_uniform "${B4096[@]}" \
          --no-prioritized ;;
  # s36a: s35w's D4PG in SAC's shape and Brax SAC on walker_walk in one call, for the
  # same-card pair session 36 lacked (its D4PG ran on an H100, SAC in session 34 on an H200).
  s36a) EVAL_EVERY=200000 train d4pg walker_walk 1.0 250 d4pg_k128_b512_lr3e-4 --num-envs 128 \
          --batch-size 512 --actor-lr 3e-4 --critic-lr 3e-4
        anchor sac walker_walk 1.0 230 ;;
  # s36b, s36c: the paper's ablations on a second task, cheetah_run, on s34c's 400 k grid, each
  # with its base run on the same card. The limits give D3PG's longer compile (89 s in s34c)
  # its whole minute.
  s36b) EVAL_EVERY=400000 train d4pg cheetah_run 1.0 250 d4pg_b4096_lr3e-4 "${B4096[@]}"
        EVAL_EVERY=400000 train d4pg cheetah_run 1.0 210 d4pg_b4096_lr3e-4_uniform "${B4096[@]}" \
          --no-prioritized ;;
  s36c) EVAL_EVERY=400000 train d3pg cheetah_run 1.0 230 d3pg_b4096_lr3e-4 "${B4096[@]}"
        EVAL_EVERY=400000 train d4pg cheetah_run 1.0 210 d4pg_b4096_lr3e-4_n1 "${B4096[@]}" \
          --n-step 1 ;;
  # s37a: where D4PG's time to 900 on walker_walk goes. At batch 4096 it is ~12.5 k updates
  # (1.6 M env steps at K = 1 024, replay ratio 32), at ~2.4 ms each on an H200 (s34, s36):
  # the loop is learner-bound, so fewer updates to 900 is the lever. Two ways, each one change
  # to s34a's run (1.60 M env steps to 900 on this 400 k grid): Adam 1e-3 (fewer updates at a
  # larger step), and replay ratio 64 (each env step replayed twice as often: fewer env steps
  # to 900 at half the env steps/s). Env steps to 900 compare across cards; seconds only with
  # s34f's run on the same warm machine. ~480 s.
  s37a) EVAL_EVERY=400000 train d4pg walker_walk 1.0 240 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}"
        EVAL_EVERY=400000 train d4pg walker_walk 1.0 240 d4pg_b4096_lr3e-4_rr64 "${B4096[@]}" \
          --replay-ratio 64 ;;
  # s38a-s38c: session 38's Adam 1e-3 at batch 4096 (sweeps/suite.toml's d4pg_b4096_lr1e-3;
  # 900 on walker_walk at 0.47x Brax SAC's time on one H100) beside the anchor it has to beat,
  # in one call each. A machine's first compile took 117-145 s there (54-79 s warm), so the
  # limits allow for it. s38a: cheetah_run against Brax SAC (1.5x SAC's time at 3e-4, s34).
  s38a) EVAL_EVERY=400000 train d4pg cheetah_run 1.0 250 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}"
        anchor sac cheetah_run 1.0 230 ;;
  # s38b: walker_walk's ratio to SAC, settled: s38's grids left it between 0.24x and 0.92x.
  # D4PG evaluated every 100 k steps for half a minute (it was at 960 by 17.6 s), and Brax
  # SAC's seed 1 (seed 0 reached 900 at 37.6 s).
  s38b) EVAL_EVERY=100000 train d4pg walker_walk 0.5 250 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}"
        SEED=1 anchor sac walker_walk 0.75 230 ;;
  # s38c: cartpole_swingup against Brax PPO, where D4PG at 3e-4 took 3x its time (s4).
  s38c) EVAL_EVERY=400000 train d4pg cartpole_swingup 1.0 250 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}"
        anchor ppo cartpole_swingup 1.0 200 ;;
  # s39a, s39b: Brax SAC on a grid fine enough to compare with D4PG's crossings (session 39,
  # H100: D4PG at Adam 1e-3 reached 600 on cheetah_run at 32.8 s and 900 on walker_walk at
  # 20.3 s; SAC's 20-evaluation grids put its crossings only within 0.53-1.06 M and 0.27-0.53 M
  # env steps). 80 evaluations make them 4x finer. s39a: cheetah_run, whose SAC run died in
  # its compile at s38a's 230 s on a fresh machine, so alone and with room (~420 s).
  s39a) NUM_EVALS=80 anchor sac cheetah_run 1.0 420 ;;
  # s39b: walker_walk's two SAC seeds on that grid (~460 s).
  s39b) NUM_EVALS=80 anchor sac walker_walk 0.75 230
        SEED=1 NUM_EVALS=80 anchor sac walker_walk 0.75 230 ;;
  # s39c: cartpole_swingup at a lower replay ratio. At Adam 1e-3 D4PG reached 800 at 27.8 s,
  # 1.16x Brax PPO's 24.0 s (s38c, H100), in 2.0 M env steps at 72 k/s, learner-bound (8
  # updates of 4 096 per iteration of 1 024 env steps). Replay ratio 8 (2 updates) and 16 (4)
  # run ~4x and ~2x the env steps/s; if they need less than that many more env steps, they
  # reach 800 sooner. Grids of ~4-6 s at those rates. As a fresh machine's first call (its
  # first compile took 162 s, s39), the first limit allows for it (~530 s).
  s39c) EVAL_EVERY=1000000 train d4pg cartpole_swingup 1.0 320 d4pg_b4096_lr1e-3_rr8 \
          "${B4096_LR1E3[@]}" --replay-ratio 8
        EVAL_EVERY=800000 train d4pg cartpole_swingup 1.0 210 d4pg_b4096_lr1e-3_rr16 \
          "${B4096_LR1E3[@]}" --replay-ratio 16 ;;
  # s39d: the paper's canonical DDPG (suite variant ddpg: one actor, N = 1, uniform replay, a
  # scalar critic, one update of 256 per env step), which issue 7's grid names and no GPU has
  # run: one minute each on walker_walk and cartpole_swingup, beside D4PG's runs of s38-s39.
  # At ~2 k env steps/s it sees ~0.1 M steps a minute, so it is evaluated every 20 k (~440 s).
  s39d) EVAL_EVERY=20000 train ddpg walker_walk 1.0 230
        EVAL_EVERY=20000 train ddpg cartpole_swingup 1.0 210 ;;
  # s39e, s39f: D3PG's ablations (N = 1, uniform replay), which issue 7 asks on two tasks
  # beside D4PG's (s36 on walker_walk, s38-s39 on cheetah_run), at d3pg_b4096_lr3e-4's
  # settings; its base runs are s36's and s39's (~440 s each).
  s39e|s39f) task=$([ "$part" = s39e ] && echo walker_walk || echo cheetah_run)
        EVAL_EVERY=400000 train d3pg "$task" 1.0 230 d3pg_b4096_lr3e-4_n1 "${B4096[@]}" --n-step 1
        EVAL_EVERY=400000 train d3pg "$task" 1.0 210 d3pg_b4096_lr3e-4_uniform "${B4096[@]}" \
          --no-prioritized ;;
  # s40a, s40b: finger_turn_hard and acrobot_swingup, two of issue 7's tasks that no GPU has
  # run, at d4pg_b4096_lr1e-3 (the setting that reached walker_walk's, cheetah_run's and
  # cartpole_swingup's thresholds soonest, s38-s39) against Brax PPO, a minute each. s40a is a
  # fresh machine's first call: D4PG's first compile there took 162 s (s39), so its first
  # limit allows for it. Episodes are 1 000 steps: an evaluation every 300 k (~10 a run).
  s40a) EVAL_EVERY=300000 train d4pg finger_turn_hard 1.0 300 d4pg_b4096_lr1e-3 \
          "${B4096_LR1E3[@]}"
        EVAL_EVERY=300000 train d4pg acrobot_swingup 1.0 260 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}" ;;
  s40b) anchor ppo finger_turn_hard 1.0 220
        anchor ppo acrobot_swingup 1.0 220 ;;
  # s40c: walker_walk's SAC seed 0 on an 80-evaluation grid, for a session's last ~300 s: on
  # an H200 beside s40's D4PG and SAC seed 1 (s38b there: 0.26-0.47x, one SAC seed), on an
  # H100 the first half of s39b.
  s40c) NUM_EVALS=80 anchor sac walker_walk 0.75 270 ;;
  # s40d, s40e: the rest of s40a/s40b's comparison on finger_turn_hard and acrobot_swingup:
  # Brax SAC (one minute; its compile took 33-39 s on a warm H200, s40), and our PPO, 3 seeds,
  # evaluated every ~4.9 M env steps as on walker_walk (s29b): each evaluation of 1 000-step
  # episodes costs seconds, and PPO runs ~0.3-0.8 M env steps/s there.
  s40d) anchor sac finger_turn_hard 1.0 230
        anchor sac acrobot_swingup 1.0 230 ;;
  s40e) EVAL_EVERY=4915200 train ppo finger_turn_hard 1.0 220
        EVAL_EVERY=4915200 train ppo acrobot_swingup 1.0 220 ;;
  # s41a: cartpole_swingup and finger_turn_hard at batch 8 192 (Adam 1e-3, replay ratio 32:
  # 4 updates per iteration, not 8). At replay ratio 8, 16 and 32 D4PG needed the same ~16 k
  # updates of 4 096 to reach 800 on cartpole_swingup (s41, H200; s39, H100), so its time there
  # is its updates/s; an update of 4 096 took 3.1x one of 256 for 16x the samples (s3), so one
  # of 8 192 should cost well under 2x: if it needs fewer than twice the env steps per
  # threshold, it gets there sooner. Evaluated every ~4-6 s at ~100 k env steps/s (~520 s).
  s41a) EVAL_EVERY=500000 train d4pg cartpole_swingup 1.0 260 d4pg_b8192_lr1e-3 "${B8192_LR1E3[@]}"
        EVAL_EVERY=300000 train d4pg finger_turn_hard 1.0 260 d4pg_b8192_lr1e-3 \
          "${B8192_LR1E3[@]}" ;;
  # s41b: our PPO on acrobot_swingup, which s40e's call cut in its compile (s41), as above.
  s41b) EVAL_EVERY=4915200 train ppo acrobot_swingup 1.0 220 ;;
  # s42a, s42b: the replay table's size. Batch 8 192 did not cut the ~16 k updates D4PG needs
  # to reach 800 on cartpole_swingup, and on both tasks its seeds swing by hundreds between
  # evaluations and fall back from the threshold (s42, H200). On the CPU a table that forgot
  # nothing halved that swing (s26). At K = 1 024 a table of 1e6 holds one episode per env and
  # is overwritten every ~14 s on cartpole_swingup: 4e6 keeps the whole minute. The base
  # (d4pg_b4096_lr1e-3 at 1e6) runs in the same call, so the pair shares a machine. s42a
  # first: a fresh machine's first D4PG compile (up to ~160 s) is inside its first limit.
  s42a) EVAL_EVERY=250000 train d4pg cartpole_swingup 1.0 320 d4pg_b4096_lr1e-3 \
          "${B4096_LR1E3[@]}"
        EVAL_EVERY=250000 train d4pg cartpole_swingup 1.0 230 d4pg_b4096_lr1e-3_r4m \
          "${B4096_LR1E3[@]}" --replay-size 4000000 ;;
  s42b) EVAL_EVERY=300000 train d4pg finger_turn_hard 1.0 260 d4pg_b4096_lr1e-3 \
          "${B4096_LR1E3[@]}"
        EVAL_EVERY=300000 train d4pg finger_turn_hard 1.0 260 d4pg_b4096_lr1e-3_r4m \
          "${B4096_LR1E3[@]}" --replay-size 4000000 ;;
  # s42c: Polyak-averaged targets (tau 0.005 per update, Brax SAC's), not a copy every 100
  # updates, on the same two tasks: on the CPU they damped the swing and learned slower (s26,
  # Adam 3e-4); at 1e-3 and 8 updates per iteration a hard copy moves the critic's target far.
  # Its base runs are s42a's and s42b's: run it on the machine that ran them.
  s42c) EVAL_EVERY=250000 train d4pg cartpole_swingup 1.0 230 d4pg_b4096_lr1e-3_polyak \
          "${B4096_LR1E3[@]}" --target-polyak 0.005
        EVAL_EVERY=300000 train d4pg finger_turn_hard 1.0 260 d4pg_b4096_lr1e-3_polyak \
          "${B4096_LR1E3[@]}" --target-polyak 0.005 ;;
  # s43a: s42c's cartpole_swingup half alone, for a call that has room for it after s42a's
  # pair (session 43's short lease), on the machine that ran s42a.
  s43a) EVAL_EVERY=250000 train d4pg cartpole_swingup 1.0 230 d4pg_b4096_lr1e-3_polyak \
          "${B4096_LR1E3[@]}" --target-polyak 0.005 ;;
  # s43b-s43d: the 4e6 table on the other three tasks, each beside its 1e6 base on the same
  # machine. On cartpole_swingup it cut D4PG's late fall from 83 to 12 and on finger_turn_hard
  # brought 700 from 60 s to 45 s, held (s43, H100): is it the suite's setting at K = 1 024?
  # s43b first on a fresh machine (its first limit allows for the first compile).
  s43b) EVAL_EVERY=400000 train d4pg walker_walk 1.0 290 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}"
        EVAL_EVERY=400000 train d4pg walker_walk 1.0 240 d4pg_b4096_lr1e-3_r4m \
          "${B4096_LR1E3[@]}" --replay-size 4000000 ;;
  s43c) EVAL_EVERY=400000 train d4pg cheetah_run 1.0 250 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}"
        EVAL_EVERY=400000 train d4pg cheetah_run 1.0 250 d4pg_b4096_lr1e-3_r4m \
          "${B4096_LR1E3[@]}" --replay-size 4000000 ;;
  s43d) EVAL_EVERY=300000 train d4pg acrobot_swingup 1.0 260 d4pg_b4096_lr1e-3 \
          "${B4096_LR1E3[@]}"
        EVAL_EVERY=300000 train d4pg acrobot_swingup 1.0 260 d4pg_b4096_lr1e-3_r4m \
          "${B4096_LR1E3[@]}" --replay-size 4000000 ;;
  # s43e: Brax PPO and SAC on finger_turn_hard on an H100, beside s43's D4PG there (the only
  # anchors of the task ran on H200s, s40-s41).
  s43e) anchor ppo finger_turn_hard 1.0 220
        anchor sac finger_turn_hard 1.0 260 ;;
  # s43f: seeds 3-5 of s42a's pair, so that each cartpole_swingup cell has six: one of s43's
  # three 4e6 seeds sat under 250 for 54 s, the table's or chance. Not a machine's first call.
  s43f) EVAL_EVERY=250000 SEED=3 train d4pg cartpole_swingup 1.0 230 d4pg_b4096_lr1e-3 \
          "${B4096_LR1E3[@]}"
        EVAL_EVERY=250000 SEED=3 train d4pg cartpole_swingup 1.0 230 d4pg_b4096_lr1e-3_r4m \
          "${B4096_LR1E3[@]}" --replay-size 4000000 ;;
  # s44a: the prioritized draw in three levels (session 44) on a GPU: bench_learner's breakdown
  # times 2, 3 and 4 levels beside the learner's updates/s, prioritized and uniform, at the
  # paper's batch and the suite's, on the 1e6 table and on s43's 4e6.
  s44a) for size in 1000000 4000000; do
          timeout 170 python -m benchmarks.bench_learner --batch-sizes 256 4096 --breakdown \
            --skip-loop --updates 200 --replay-size "$size" --out "$out/breakdown_r$size.json" \
            2> "$out/breakdown_r$size.log"
        done ;;
  # s42d, s42e: issue 7's PPO rate target, one seed each in one call as s32b, on
  # acrobot_swingup and cheetah_run: s42's 3-seed runs shared their card (651 k and 372 k env
  # steps/s per seed against Brax PPO's 777 k and 736 k on other H200s). Our PPO compiled in
  # 33 s and 88 s there with 3 seeds (s42), Brax PPO in 16 s on acrobot_swingup (s40).
  s42d) EVAL_EVERY=4915200 SEEDS=1 train ppo acrobot_swingup 0.5 150 ppo_1seed
        anchor ppo acrobot_swingup 0.5 150 ;;
  s42e) EVAL_EVERY=4915200 SEEDS=1 train ppo cheetah_run 0.5 200 ppo_1seed
        anchor ppo cheetah_run 0.5 200 ;;
  # s45a, s45b: cheetah_run's comparison on one machine (its D4PG at Adam 1e-3 and its anchors
  # had only run on different H200s: 0.63x Brax PPO and 0.77x SAC across machines, s44). s45a
  # on a fresh machine (its first limit allows for the first compile), then s39a (SAC on the
  # 80-evaluation grid) and s45b (our PPO, one seed, for the rate target beside s45a's Brax PPO).
  s45a) EVAL_EVERY=400000 train d4pg cheetah_run 1.0 270 d4pg_b4096_lr1e-3 "${B4096_LR1E3[@]}"
        anchor ppo cheetah_run 1.0 200 ;;
  s45b) EVAL_EVERY=4915200 SEEDS=1 train ppo cheetah_run 0.5 200 ppo_1seed ;;
  # s45c, s45d: D4PG with the card to itself, as the anchors have it. Every D4PG time to a
  # threshold so far is of 3 seeds vmapped in one program against an anchor's one seed alone:
  # on s44's H200 those 3 seeds ran 596 updates/s each in the loop (1 788 together), while one
  # seed's learner alone ran 1 520 (bench_learner, same machine). One seed per program, two
  # seeds one after the other; s45c with Brax PPO in the call, s45d on s45a's machine (its
  # anchor). The grids keep ~3-5 s of training between evaluations at one seed's rate.
  s45c) EVAL_EVERY=500000 SEEDS=1 SEED=0 train d4pg cartpole_swingup 1.0 190 \
          d4pg_b4096_lr1e-3_1seed "${B4096_LR1E3[@]}"
        EVAL_EVERY=500000 SEEDS=1 SEED=1 train d4pg cartpole_swingup 1.0 170 \
          d4pg_b4096_lr1e-3_1seed "${B4096_LR1E3[@]}"
        anchor ppo cartpole_swingup 1.0 200 ;;
  s45d) EVAL_EVERY=800000 SEEDS=1 SEED=0 train d4pg cheetah_run 1.0 250 d4pg_b4096_lr1e-3_1seed \
          "${B4096_LR1E3[@]}"
        EVAL_EVERY=800000 SEEDS=1 SEED=1 train d4pg cheetah_run 1.0 230 d4pg_b4096_lr1e-3_1seed \
          "${B4096_LR1E3[@]}" ;;
  # s45e: s45c's first run alone, for a call on the last ~340 s of a budget.
  s45e) EVAL_EVERY=500000 SEEDS=1 SEED=0 train d4pg cartpole_swingup 1.0 200 \
          d4pg_b4096_lr1e-3_1seed "${B4096_LR1E3[@]}" ;;
  # s47a: s45c without its second seed (one seed per program and Brax PPO on one machine), for
  # a first call on ~450 s of budget.
  s47a) EVAL_EVERY=500000 SEEDS=1 SEED=0 train d4pg cartpole_swingup 1.0 190 \
          d4pg_b4096_lr1e-3_1seed "${B4096_LR1E3[@]}"
        anchor ppo cartpole_swingup 1.0 200 ;;
  # s47b, s47c: the actor's pre-activation penalty (session 47) at Adam 1e-3, batch 4 096: at
  # that step size 2 of 26 GPU cartpole_swingup seeds froze with a saturated actor (s43, s47),
  # and on the CPU lambda = 1e-2 let all twelve seeds learn (results/2026-12-24-cpu-s47/).
  # s47b: cartpole_swingup's six seeds (0-2, then 3-5) beside Brax PPO, on s39's and s43f's
  # 250 k grid; s47c: cheetah_run and walker_walk, whose seeds never froze, for its cost.
  s47b) EVAL_EVERY=250000 train d4pg cartpole_swingup 1.0 230 d4pg_b4096_lr1e-3_pen1e-2 \
          "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        EVAL_EVERY=250000 SEED=3 train d4pg cartpole_swingup 1.0 170 d4pg_b4096_lr1e-3_pen1e-2 \
          "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        anchor ppo cartpole_swingup 1.0 180 ;;
  s47c) EVAL_EVERY=400000 train d4pg cheetah_run 1.0 260 d4pg_b4096_lr1e-3_pen1e-2 \
          "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        EVAL_EVERY=400000 train d4pg walker_walk 1.0 230 d4pg_b4096_lr1e-3_pen1e-2 \
          "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2 ;;
  # s48a: a program of one seed now runs the iteration itself, not a vmap of one (session 48;
  # the learner took 1.6-1.9x as long under the vmap on a CPU). Seed 1 without the penalty is
  # s45c's second run again (101.8 k env steps/s, 800 at 27.6 s beside Brax PPO's 31.2 s);
  # seed 0, which froze there, with the pre-activation penalty; Brax PPO on the same card.
  s48a) EVAL_EVERY=500000 SEEDS=1 SEED=1 train d4pg cartpole_swingup 1.0 170 \
          d4pg_b4096_lr1e-3_1seed "${B4096_LR1E3[@]}"
        EVAL_EVERY=500000 SEEDS=1 SEED=0 train d4pg cartpole_swingup 1.0 170 \
          d4pg_b4096_lr1e-3_pen1e-2_1seed "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        anchor ppo cartpole_swingup 1.0 180 ;;
  # s48b, s48c: after s48a (one H200: seed 1 at 0.50x Brax PPO's time, the penalty's seed 0 at
  # 0.25x, results/2026-12-24-h200-s48/). s48b: the penalty's seeds 1 and 2, one per program,
  # for three seeds of it beside a Brax PPO of the same machine; s48c: cheetah_run one seed per
  # program beside Brax PPO on one machine (s45d's seeds had no anchor in the call).
  s48b) EVAL_EVERY=500000 SEEDS=1 SEED=1 train d4pg cartpole_swingup 1.0 170 \
          d4pg_b4096_lr1e-3_pen1e-2_1seed "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        EVAL_EVERY=500000 SEEDS=1 SEED=2 train d4pg cartpole_swingup 1.0 170 \
          d4pg_b4096_lr1e-3_pen1e-2_1seed "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        anchor ppo cartpole_swingup 1.0 180 ;;
  s48c) EVAL_EVERY=800000 SEEDS=1 SEED=0 train d4pg cheetah_run 1.0 250 d4pg_b4096_lr1e-3_1seed \
          "${B4096_LR1E3[@]}"
        anchor ppo cheetah_run 1.0 200 ;;
  # s49a: cheetah_run's seeds 1 and 2 one per program, beside s48c's seed 0 on the same card
  # (the anchor is s48c's Brax PPO), towards three seeds of the one-seed protocol.
  s49a) EVAL_EVERY=800000 SEEDS=1 SEED=1 train d4pg cheetah_run 1.0 240 d4pg_b4096_lr1e-3_1seed \
          "${B4096_LR1E3[@]}"
        EVAL_EVERY=800000 SEEDS=1 SEED=2 train d4pg cheetah_run 1.0 240 d4pg_b4096_lr1e-3_1seed \
          "${B4096_LR1E3[@]}" ;;
  # s49b: the penalty's cartpole_swingup seeds 0 and 3 one per program, on s48b's card (its
  # anchor is s48b's Brax PPO): with s48b's seeds 1 and 2, four seeds on one machine.
  s49b) for seed in 0 3; do
          EVAL_EVERY=500000 SEEDS=1 SEED=$seed train d4pg cartpole_swingup 1.0 170 \
            d4pg_b4096_lr1e-3_pen1e-2_1seed "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        done ;;
  # s49c: s43e's Brax PPO half alone, for a call on the last ~380 s of a budget.
  s49c) anchor ppo finger_turn_hard 1.0 220 ;;
  # s49d: Brax PPO on cheetah_run on an H100, beside s48c's and s49a's D4PG seeds: at s48c's
  # 200 s limit it was killed before its first training epoch came back (45 s of first
  # evaluation, then Brax's compile; s36's H100 run was cut at 9.8 M steps), so 330 s here.
  s49d) anchor ppo cheetah_run 1.0 330 ;;
  # s49e, s49f: the one-seed protocol (sweeps/suite.toml's d4pg_b4096_lr1e-3_1seed) on
  # finger_turn_hard (Brax PPO on H100s: 48.6 s, s49c; 50.9 s, s50a) and walker_walk (Brax SAC
  # on H100s: 37.6 s and 36.4 s, s38 and s39). s49e: seeds 2 and 3, beside s50a's 0 and 1 (both
  # cut by their limits; two seeds of finger_turn_hard at honest limits fill a call); s49f:
  # seeds 0-2, a machine's first compile in the first.
  s49e) alone_seeds finger_turn_hard 250 190 2 3 ;;
  s49f) alone_seeds walker_walk 230 170 0 1 2 ;;
  # s50a: the one-seed protocol on finger_turn_hard beside Brax PPO on one machine (s49c's
  # anchor ran on another H100), two seeds, for a ~600 s call. Run in session 50 at these
  # limits, which cut seed 0 at 33 s of training (105 s of first compile) and seed 1 at 54 s.
  # s51a: walker_walk seeds 0-1 of s49f, for the last ~450 s of session 51's budget (cut at
  # 39.6 s and 45.7 s of training: a 90 s first compile, ~6.5 s per evaluation).
  s51a) alone_seeds walker_walk 220 160 0 1 ;;
  # s51b: what --eval-batch saves on a card: bench_eval's one policy, 5 in one call and the
  # vmap of one, on the two tasks whose evaluations cost most (s51: ~2.7 s and ~6.5 s).
  s51b) timeout 240 python -m benchmarks.bench_eval --tasks finger_turn_hard walker_walk \
          --batch 5 --repeats 5 --out "$out/bench_eval.json" > "$out/bench_eval.log" 2>&1 ;;
  # s51c: walker_walk's one-seed seeds 2 and 3 (s51a ran 0 and 1 on an H200), five
  # evaluations per call: ~20 s of evaluation in a run where s51a's took 75-80 s.
  s51c) EVAL_BATCH=5 alone_seeds walker_walk 190 130 2 3 ;;
  # Session 52 ran s51c on the last 272 s of its budget, on an H100: seed 2 its minute, seed 3
  # cut by the call ~40 s after its compile. s52a: seed 3 alone, a machine's first compile in it.
  s52a) EVAL_BATCH=5 alone_seeds walker_walk 190 190 3 ;;
  # s53a: the actor's penalty, 3 seeds per program (sweeps/suite.toml's
  # d4pg_b4096_lr1e-3_pen1e-2), on the two tasks it has not run: finger_turn_hard, whose seeds
  # swing between evaluations (late fall 62 per evaluation at 1e6, s43), and acrobot_swingup;
  # s40a's grid and limits (a machine's first compile in the first), five evaluations per call
  # as the suite now runs them.
  s53a) EVAL_EVERY=300000 EVAL_BATCH=5 train d4pg finger_turn_hard 1.0 300 \
          d4pg_b4096_lr1e-3_pen1e-2 "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2
        EVAL_EVERY=300000 EVAL_BATCH=5 train d4pg acrobot_swingup 1.0 260 \
          d4pg_b4096_lr1e-3_pen1e-2 "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2 ;;
  # s53b: Brax PPO's seeds 1 and 2 on cartpole_swingup, beside the penalty's one-seed seed 4 on
  # the same machine: each one-seed ratio so far set D4PG's seeds against Brax PPO's seed 0.
  # Not a machine's first call (each limit holds its own compile only).
  s53b) for seed in 1 2; do SEED=$seed anchor ppo cartpole_swingup 1.0 180; done
        EVAL_EVERY=500000 EVAL_BATCH=5 SEEDS=1 SEED=4 train d4pg cartpole_swingup 1.0 170 \
          d4pg_b4096_lr1e-3_pen1e-2_1seed "${B4096_LR1E3[@]}" --actor-preactivation-penalty 1e-2 ;;
  # s54a: the penalty with a margin (lambda E[max(|u| - 3, 0)^2]: free within tanh(3) = 0.995
  # of the bounds), 3 seeds per program, on acrobot_swingup, where the plain penalty held the
  # actor off the bounds that its seeds act at and took 1.8x the time to 150 (s54, one H100),
  # and on cartpole_swingup, whose frozen seeds it is for (s47b's grid; s53: 0 of 6 froze
  # with the plain penalty). A machine's first call: acrobot_swingup's limit is s40a's.
  s54a) EVAL_EVERY=300000 EVAL_BATCH=5 train d4pg acrobot_swingup 1.0 260 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}"
        EVAL_EVERY=250000 EVAL_BATCH=5 train d4pg cartpole_swingup 1.0 230 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}" ;;
  # s54b: the same margin where the plain penalty helped or cost nothing: finger_turn_hard
  # (every seed to 700 and held with it, s54) and cheetah_run (the same env steps to 600, s53),
  # at s53a's and s47c's grids and limits. Not a machine's first call.
  s54b) EVAL_EVERY=300000 EVAL_BATCH=5 train d4pg finger_turn_hard 1.0 300 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}"
        EVAL_EVERY=400000 EVAL_BATCH=5 train d4pg cheetah_run 1.0 260 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}" ;;
  # s55a: acrobot_swingup's target on one card. Brax PPO has run that task only on an H200
  # (63.3 s to 150, s40), the margin on an H100 (18.7 s, s55): both on one machine here, the
  # margin's 3 seeds first (a machine's first compile in it, as s54a).
  s55a) EVAL_EVERY=300000 EVAL_BATCH=5 train d4pg acrobot_swingup 1.0 260 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}"
        anchor ppo acrobot_swingup 1.0 220 ;;
  # s55b: what s54b's call cut. cheetah_run's margin at five evaluations per call: s54b's one
  # call of five took 189 s (s47c's single evaluations 1.4 s each), each step of the episode
  # computing a fresh start (200 physics steps) under the unnamed vmap over snapshots; fixed in
  # session 55, so this is the fix on a GPU too. Then cartpole_swingup's seeds 3-5 with the
  # margin (s54a's 0-2 all reached 800 and none froze, but they fell back between evaluations
  # more than the plain penalty's six seeds did).
  s55b) EVAL_EVERY=400000 EVAL_BATCH=5 train d4pg cheetah_run 1.0 260 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}"
        EVAL_EVERY=250000 EVAL_BATCH=5 SEED=3 train d4pg cartpole_swingup 1.0 200 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}" ;;
  # s56a: finger_turn_hard's Brax PPO target with the margin, one seed per program as the
  # anchors run. Three seeds sharing a card took 34.1 s to 700 with the margin (s55) and two
  # seeds alone 24.3 s without it (s50): the two levers together, seeds 0 and 1.
  s56a) for seed in 0 1; do
          EVAL_EVERY=300000 EVAL_BATCH=5 SEEDS=1 SEED=$seed train d4pg finger_turn_hard 1.0 \
            "$([ $seed = 0 ] && echo 200 || echo 160)" d4pg_b4096_lr1e-3_pen1e-2_m3_1seed \
            "${B4096_LR1E3[@]}" "${PEN_M3[@]}"
        done ;;
  # s56b: Brax PPO's finger_turn_hard on the machine of s56a, for a ratio on one card.
  s56b) anchor ppo finger_turn_hard 1.0 210 ;;
  # s57a: s55b's cheetah_run half, which no call has run (its cartpole_swingup half ran in
  # session 56, results/2026-12-25-h200-s56/): the margin's minute at five evaluations per call,
  # the session-55 fix of the evaluation over snapshots on a GPU. Its limit holds a machine's
  # first compile (132 s on cheetah_run, s49).
  s57a) EVAL_EVERY=400000 EVAL_BATCH=5 train d4pg cheetah_run 1.0 260 \
          d4pg_b4096_lr1e-3_pen1e-2_m3 "${B4096_LR1E3[@]}" "${PEN_M3[@]}" ;;
  # s58a: acrobot_swingup's PPO rate pair again in the other order (Brax PPO first), then
  # PPO's minibatch step on that task, ours beside Brax's: s42d's 0.98x (one call, session 57)
  # is 2 %, inside the step's own 0.98-1.02x on walker_walk (s32).
  s58a) anchor ppo acrobot_swingup 0.5 150
        EVAL_EVERY=4915200 SEEDS=1 train ppo acrobot_swingup 0.5 150 ppo_1seed
        ppo_step 110 acrobot_swingup ;;
  # s59a, s59b: cheetah_run's PPO rate pair, in two calls on one machine, for the pair that
  # s42e's and s45a's 200 s could not hold. Brax PPO on cheetah_run was still in its first
  # epoch at 186 s (s48c on an H100, s45a and s42e on an H200; its evaluation compiled ~50 s
  # before that epoch, and again after it until session 58's fix, results/2026-12-25-cpu-s58)
  # and had three epochs, 45.5 s of training, by 309 s (s49d); test_campaign holds every
  # later part to that floor. s59a: Brax PPO for two epochs (its rate from the second), then
  # PPO's minibatch step on that task; s59b: our PPO (its compile took 167 s on s58's H200).
  s59a) anchor ppo cheetah_run 0.5 360
        ppo_step 110 cheetah_run ;;
  s59b) EVAL_EVERY=4915200 SEEDS=1 train ppo cheetah_run 0.5 260 ppo_1seed ;;
  # s59c, s59d: cheetah_run's one-seed D4PG (22.0 s to 600, s49, one H100) beside a full
  # minute of Brax PPO on the same machine (its 45.5 s came from another H100, s50), two calls.
  s59c) anchor ppo cheetah_run 1.0 440 ;;
  s59d) alone_seeds cheetah_run 260 190 0 1 ;;
  # s60a-s60c: where our PPO's iteration loses to Brax PPO's on cheetah_run (0.89-0.92x its
  # env steps/s on s59's H100, the minibatch step within 2-4 %) and acrobot_swingup (0.96x).
  # Brax restarts each env from its first start; ours draws a fresh one every episode, and
  # cheetah_run's settles for 200 physics steps (results/2026-12-25-cpu-s59). s60a: the
  # rollouts side by side, ours with each restart; s60b, s60c: our one-seed PPO with restart
  # "first" (Brax's) and "ahead" end to end, on the machine that runs s59a (Brax PPO) and s59b
  # (restart "cond").
  s60a) ppo_rollout 300 cheetah_run
        ppo_rollout 240 acrobot_swingup ;;
  s60b) EVAL_EVERY=4915200 SEEDS=1 train ppo cheetah_run 0.5 260 ppo_1seed_first --restart first ;;
  s60c) EVAL_EVERY=4915200 SEEDS=1 train ppo cheetah_run 0.5 260 ppo_1seed_ahead --restart ahead ;;
  # s61a, s61b: cheetah_run's one-card ratio with other seeds on both sides (s59's Brax PPO
  # seed 0 crossed 600 at 43.1 s and fell to 0.3 by 57.5 s; D4PG's seeds 0-1 took 18.0 s).
  s61a) SEED=1 anchor ppo cheetah_run 1.0 440 ;;
  s61b) alone_seeds cheetah_run 260 190 2 3 ;;
  s50a) alone_seeds finger_turn_hard 200 160 0 1
        anchor ppo finger_turn_hard 1.0 210 ;;
  # s50b: one seed's evaluation under a vmap of one against harness.devices.per_seed, which
  # the harness now evaluates through (on a CPU 1.15-1.20x on cartpole_swingup and
  # finger_turn_hard, 0.96-1.00x on the others, results/2026-12-24-cpu-s50/); on an H100
  # finger_turn_hard's evaluations took ~3 s each (s50a). Eight compiles of ~15-25 s.
  s50b) timeout 300 python -m benchmarks.bench_eval --tasks cartpole_swingup finger_turn_hard \
          cheetah_run walker_walk --out "$out/bench_eval.json" > "$out/bench_eval.log" 2>&1 ;;
  # s46a: what vmapped seeds cost one another, without training: bench_learner's learner rows
  # (batch 4 096, prioritized and uniform) and loop split (K = 1 024, batch 4 096) at 1 and 3
  # seeds in one program, on one machine, for the two tasks of s45c and s45d.
  s46a) at_loop_shape cartpole_swingup 150 seeds --seeds 1 3
        at_loop_shape cheetah_run 200 seeds --seeds 1 3 ;;
  # s46b: the networks' layers in bfloat16 (compute_dtype, session 46): the learner (float32
  # prioritized and uniform, then bf16) and the loop with bf16 beside it, at the loop's shape,
  # on both tasks; then s45c's first run in bf16, for its learning and its time to 800.
  s46b) at_loop_shape cartpole_swingup 130 bf16 --candidates bf16 --loop-candidates bf16
        at_loop_shape cheetah_run 170 bf16 --candidates bf16 --loop-candidates bf16
        EVAL_EVERY=500000 SEEDS=1 SEED=0 train d4pg cartpole_swingup 1.0 190 \
          d4pg_b4096_lr1e-3_bf16_1seed "${B4096_LR1E3[@]}" --compute-dtype bfloat16 ;;
  # The parts are this script's own case labels, so the list cannot fall behind them.
  *) echo "unknown part '$part' (valid: $(grep -oE '^  [[:alnum:]_|]+\)' "$0" | tr -d ' )' |
       tr '|' '\n' | paste -sd, - | sed 's/,/, /g'))"; exit 2 ;;
esac
pack
ls -R "$out" | head -40

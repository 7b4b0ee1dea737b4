#!/usr/bin/env bash
# GPU-host measurements, as named phases run in the order given, each in its own time box:
#   bash scripts/gpu_session.sh tests bench_flat profile bench_rough train_rough
# (after the bundle is installed; results under $OUT or ./gpu_out). Phases:
#   tests        tests/test_gpu.py (also compiles the flat and actuator-net kernels: a warm-up); TESTS_K: pytest -k
#   bench_flat   benchmarks/throughput.py, A1 flat, 1024/4096/8192 envs (+ rows at 4096 with
#                sync_free_reset, with algo/update=cuda_graph, and with both;
#                BENCH_VARIANTS='a=1;b=2 c=3' picks other rows, '' the defaults)
#   profile      benchmarks/profile_iteration.py, A1 flat, 4096 envs
#   bench_rough  benchmarks/throughput.py, A1 rough, 4096 envs (+ a row per BENCH_ROUGH_VARIANTS entry,
#                ';'-separated like BENCH_VARIANTS, default sync_free_reset=true)
#   bench_rough_single  the same with the terrain as one heightfield instead of 8 m pieces
#   train_rough  A1 rough 4096 envs up to ROUGH_ITERS (1500), resuming /tmp/runs/a1_rough, else
#                $ROUGH_CKPT (a checkpoint carried from an earlier session); brings back the last
#                checkpoint, its metrics and the curriculum pictures
#   train_flat   A1 flat 4096 envs, FLAT_ITERS (300)
#   robots_flat, robots_rough  ROBOTS (all but A1) side by side, ROBOT_ITERS (300) each, in one box
#                (ROBOTS_S); per-robot tables into session.log, metrics + logs as one tar.gz; a run cut by
#                an earlier call's box resumes; ROBOTS_CKPT_DIR: resume <robot>_<terrain>.pt carried from an
#                earlier session; ROBOTS_BRING_CKPT=1 brings each robot's newest checkpoint back;
#                ROBOTS_EXTRA: more Hydra overrides for every robot's run
#   bench_update  benchmarks/update_vs_rsl_rl.py (needs rsl_rl's wheels in .whl/, carried)
#   bench_robots  throughput.py for every robot (flat), and ANYmal C with PD: the actuator net's cost
#   evaluate_rough  leggedrl.evaluate on the A1 rough run (traversability + tracking), tables into the log
#                (EVAL_CKPT: another checkpoint, e.g. one carried from this machine)
#   ablation, parallelism  the paper's two studies as small Hydra sweeps on A1 flat (ABL_ITERS, PAR_ITERS)
#   throughput_memory  benchmarks/throughput_memory.py on A1 rough at 1024/4096/16384 envs + its plot
#   pack         everything under $OUT but session.log and the kernel cache into pack.tar.gz
#   save_warp_cache  the compiled CUDA kernels as $OUT/cuda_kernels.tar.xz, for .warp-cache/ next time
# TRAIN_EXTRA: more Hydra overrides for train_rough (e.g. algo/update=cuda_graph);
# ROUGH_GRAPHED_UPDATE=auto adds algo/update=cuda_graph if the tests phase saw its GPU test pass.
# NUM_ENVS (4096), BENCH_ENVS, TM_ENVS: sizes, small for a dry run on a CPU.
# Time boxes: <PHASE>_S seconds, cut to what is left of SESSION_S (560) (e.g. TRAIN_ROUGH_S=500). A training run stopped by its box gets
# SIGTERM, finishes its iteration and writes a checkpoint (leggedrl/stop_signal.py).
# The device tool brings back at most 8 files: session.log (benchmark tables included), train_rough.log,
# metrics_rough.jsonl, model_rough.pt, the two curriculum pictures and cuda_kernels.tar.xz.
set -uo pipefail
OUT=${OUT:-gpu_out}; mkdir -p "$OUT"
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 WANDB_MODE=disabled
runs=${RUNS:-/tmp/runs}; log="$OUT/session.log"; mkdir -p $runs  # RUNS: where the runs go (tests)
# MJWarp's CUDA kernels take minutes to compile on a fresh host. A session can bring them back
# (phase save_warp_cache) and a later one carry them in .warp-cache/ (ignored; name it in `carry`).
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-cache}; mkdir -p "$WARP_CACHE_PATH"
cached_modules() { find "$WARP_CACHE_PATH" -name "*.meta" | wc -l; }  # one .meta per compiled module
# Once per host: a second session run beside the first must not rewrite modules the first is loading.
if [ -f .warp-cache/cuda_kernels.tar.xz ] && [ ! -f "$WARP_CACHE_PATH/.restored" ]; then
  tar -C "$WARP_CACHE_PATH" -xJf .warp-cache/cuda_kernels.tar.xz && touch "$WARP_CACHE_PATH/.restored"
  echo "warp cache: $(cached_modules) modules restored from .warp-cache/" | tee -a "$log"
fi
# SESSION_S: the whole call's budget; no phase's box reaches past it (minus a margin to copy files back).
deadline=$((SECONDS + ${SESSION_S:-560}))
box() { local s=$1 left=$((deadline - SECONDS - 15)); shift; [ "$left" -lt "$s" ] && s=$left
        [ "$s" -lt 10 ] && { echo "(skipped: no time left)"; return 0; }; timeout -k 10 "$s" "$@"; }
# bench_rows BOX_S STEPS ITERATIONS VARIANT...: one throughput.py row at NUM_ENVS per variant (a string of
# Hydra overrides), each in its own box
bench_rows() {
  local s=$1 steps=$2 iterations=$3 variant; shift 3
  for variant in "$@"; do
    echo "${NUM_ENVS:-4096} envs with: $variant" | tee -a "$log"
    box "$s" python benchmarks/throughput.py --num-envs ${NUM_ENVS:-4096} --steps "$steps" --iterations "$iterations" \
      $variant 2>&1 | grep -v Warn | tail -1 | tee -a "$log"
  done
}
# newest_checkpoint RUN_DIR: its checkpoint of the highest iteration (model_10 after model_9: not zero-padded),
# empty if it has none yet
newest_checkpoint() { ls "$1"/model_*.pt 2>/dev/null | sort -V | tail -1; }
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee -a "$log"

for phase in "$@"; do
  echo "=== $phase $(date +%T)" | tee -a "$log"; t0=$SECONDS
  case $phase in
  tests)  # -rA names every passed test: train_rough's ROUGH_GRAPHED_UPDATE=auto reads it
    box ${TESTS_S:-180} python -m pytest -q -rA tests/test_gpu.py ${TESTS_K:+-k "$TESTS_K"} > /tmp/tests_gpu.log 2>&1
    grep -e PASSED -e FAILED -e ERROR -e SKIPPED -e "passed\|failed\|skipped" /tmp/tests_gpu.log | tee -a "$log" ;;
  bench_flat)
    box ${BENCH_FLAT_S:-200} python benchmarks/throughput.py --num-envs ${BENCH_ENVS:-1024 4096 8192} --steps 100 --iterations 3 \
      robot=a1 terrain=flat 2>&1 | grep -v Warn | tee -a "$log"
    variants=("sync_free_reset=true" "algo/update=cuda_graph"
              "algo/update=cuda_graph sync_free_reset=true")
    [ -n "${BENCH_VARIANTS:-}" ] && IFS=';' read -ra variants <<< "$BENCH_VARIANTS"  # ';'-separated
    bench_rows ${BENCH_GRAPH_S:-60} 100 3 "${variants[@]/#/robot=a1 terrain=flat }" ;;
  profile)
    box ${PROFILE_S:-90} python benchmarks/profile_iteration.py --num-envs ${NUM_ENVS:-4096} robot=a1 terrain=flat 2>&1 \
      | grep -v -e Warn -e USDT >> "$log" ;;
  bench_rough)
    box ${BENCH_ROUGH_S:-150} python benchmarks/throughput.py --num-envs ${NUM_ENVS:-4096} --steps 60 --iterations 2 \
      robot=a1 terrain=rough 2>&1 | grep -v Warn | tee -a "$log"
    IFS=';' read -ra variants <<< "${BENCH_ROUGH_VARIANTS-sync_free_reset=true}"  # ';'-separated, as BENCH_VARIANTS
    bench_rows ${BENCH_GRAPH_S:-60} 60 2 "${variants[@]/#/robot=a1 terrain=rough }" ;;
  bench_rough_single)  # the same terrain as one heightfield (MJWarp's precision problem: see terrain.py)
    box ${BENCH_ROUGH_SINGLE_S:-80} python benchmarks/throughput.py --num-envs ${NUM_ENVS:-4096} --steps 60 --iterations 2 \
      robot=a1 terrain=rough terrain.hfield_chunk_m=1000 2>&1 | grep -v Warn | tail -3 | tee -a "$log" ;;
  train_rough)
    resume=null
    if [ -n "$(newest_checkpoint $runs/a1_rough)" ]; then resume=$runs/a1_rough
    elif [ -n "${ROUGH_CKPT:-}" ]; then resume=$ROUGH_CKPT; fi
    extra=${TRAIN_EXTRA:-}  # auto: the CUDA-graph update only where its GPU test passed in this call
    if [ "${ROUGH_GRAPHED_UPDATE:-}" = auto ] && grep -q "PASSED.*test_graph_captured_ppo_update" /tmp/tests_gpu.log 2>/dev/null; then
      extra="$extra algo/update=cuda_graph"; fi
    echo "resume=$resume extra=$extra" | tee -a "$log"
    box ${TRAIN_ROUGH_S:-300} python -m leggedrl.train robot=a1 terrain=rough num_envs=${NUM_ENVS:-4096} \
      max_iterations=${ROUGH_ITERS:-1500} save_interval=100 curriculum_image_interval=100 logger=none \
      $extra resume=$resume hydra.run.dir=$runs/a1_rough >> "$OUT/train_rough.log" 2>&1
    tail -5 "$OUT/train_rough.log" | tee -a "$log"
    cp $runs/a1_rough/metrics.jsonl "$OUT/metrics_rough.jsonl" 2>/dev/null
    last=$(newest_checkpoint $runs/a1_rough); [ -n "$last" ] && cp "$last" "$OUT/model_rough.pt"
    cp $(ls $runs/a1_rough/curriculum/robots_*.png 2>/dev/null | tail -1) "$OUT/" 2>/dev/null
    cp $(ls $runs/a1_rough/curriculum/levels_*.png 2>/dev/null | tail -1) "$OUT/" 2>/dev/null ;;
  train_flat)
    box ${TRAIN_FLAT_S:-240} python -m leggedrl.train robot=a1 terrain=flat num_envs=${NUM_ENVS:-4096} max_iterations=${FLAT_ITERS:-300} \
      save_interval=100 logger=none hydra.run.dir=$runs/a1_flat > "$OUT/train_flat.log" 2>&1
    tail -5 "$OUT/train_flat.log" | tee -a "$log" ;;
  robots_flat|robots_rough)  # several robots at once: each process is CPU-bound and leaves the GPU
    # mostly idle (profile of 2026-12-13), so running them side by side finishes the set sooner; their
    # wall-clock figures are then shared-GPU figures (say so), their learning results are unaffected.
    terrain=${phase#robots_}; iters=${ROBOT_ITERS:-300}; pids=()
    robots=${ROBOTS:-anymal_c anymal_b anymal_c_arm go1 cassie}
    for robot in $robots; do
      dir=$runs/${robot}_$terrain; resume=null  # a run cut by an earlier call's box goes on from its checkpoint,
      [ -n "$(newest_checkpoint $dir)" ] && resume=$dir  # else from one carried from an earlier session
      [ $resume = null ] && [ -f "${ROBOTS_CKPT_DIR:-/nonexistent}/${robot}_$terrain.pt" ] && resume=$ROBOTS_CKPT_DIR/${robot}_$terrain.pt
      box ${ROBOTS_S:-500} python -m leggedrl.train robot=$robot terrain=$terrain num_envs=${NUM_ENVS:-4096} max_iterations=$iters \
        save_interval=100 curriculum_image_interval=0 logger=none ${ROBOTS_EXTRA:-} resume=$resume hydra.run.dir=$dir \
        >> $runs/${robot}_$terrain.log 2>&1 & pids+=($!)
    done
    wait "${pids[@]}"
    for robot in $robots; do
      echo "--- $robot $terrain" | tee -a "$log"
      python scripts/summarize_run.py $runs/${robot}_$terrain/metrics.jsonl --every 100 2>&1 | tee -a "$log"
    done
    # metrics and logs in one archive (A1's own runs are other phases'); ROBOTS_BRING_CKPT=1: each robot's
    # newest checkpoint beside it as <robot>_<terrain>.pt (~7 MB each: the tool takes 16 MiB a file, 8 files)
    (cd $runs && tar -czf "$OUT/robots_$terrain.tar.gz" \
      $(for robot in $robots; do ls -d ${robot}_$terrain/metrics.jsonl ${robot}_$terrain.log; done 2>/dev/null))
    if [ "${ROBOTS_BRING_CKPT:-0}" = 1 ]; then
      for robot in $robots; do
        last=$(newest_checkpoint $runs/${robot}_$terrain)
        [ -n "$last" ] && cp "$last" "$OUT/${robot}_$terrain.pt"
      done
    fi ;;
  bench_update)  # our PPO update vs rsl_rl's on the same batch (rsl_rl's wheels carried in .whl/)
    python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --target /tmp/rsl_site .whl/*.whl \
      2>&1 | grep -v WARN
    PYTHONPATH=/tmp/rsl_site:$PYTHONPATH box ${BENCH_UPDATE_S:-120} python benchmarks/update_vs_rsl_rl.py \
      --num-envs ${NUM_ENVS:-4096} 2>&1 | grep -e "^|" -e "^#" | tee -a "$log" ;;
  bench_robots)  # every robot at NUM_ENVS, flat (env step and end to end); ANYmal C with PD instead of
    # its actuator network gives the network's cost per step
    bench_rows ${BENCH_ROBOT_S:-70} 60 2 "terrain=flat robot="{a1,go1,anymal_b,anymal_c,anymal_c_arm,cassie} \
      "terrain=flat robot=anymal_c robot.actuator=pd" ;;
  evaluate_rough)  # the paper's traversability test and flat tracking of the last A1 rough checkpoint
    box ${EVAL_S:-240} python -m leggedrl.evaluate checkpoint=${EVAL_CKPT:-$runs/a1_rough} terrain=rough out=$runs/eval_rough ${EVAL_EXTRA:-} \
      2>&1 | grep -v Warn | tail -30 | tee -a "$log"
    cat $runs/eval_rough/*.md >> "$log" 2>/dev/null
    (cd $runs && tar -czf "$OUT/eval_rough.tar.gz" eval_rough) ;;
  ablation)  # time-out bootstrapping: exact / rsl_rl / none, one seed, A1 flat, ABL_ITERS iterations each
    box ${ABLATION_S:-400} python -m leggedrl.train -m +sweep=timeout_ablation robot=a1 terrain=flat seed=1 \
      num_envs=${NUM_ENVS:-4096} max_iterations=${ABL_ITERS:-200} ${ABL_EXTRA:-} hydra.sweep.dir=$runs/ablation > $runs/ablation.log 2>&1
    python -m leggedrl.studies timeout_ablation $runs/ablation --out $runs/ablation_out 2>&1 | tail -8 | tee -a "$log"
    # the runs' metrics and configs too: the study can be redrawn from them
    (cd $runs && tar -czf "$OUT/ablation.tar.gz" ablation_out ablation.log $(ls ablation/*/metrics.jsonl ablation/*/config.json 2>/dev/null)) ;;
  parallelism)  # num_envs at one batch size (98,304), A1 flat, PAR_ITERS updates each
    box ${PARALLELISM_S:-400} python -m leggedrl.train -m +sweep=parallelism robot=a1 terrain=flat \
      study.batch_size=98304 num_envs=${PAR_ENVS:-1024,2048,4096,8192} max_iterations=${PAR_ITERS:-100} \
      hydra.sweep.dir=$runs/parallelism > $runs/parallelism.log 2>&1
    python -m leggedrl.studies parallelism $runs/parallelism --out $runs/parallelism_out 2>&1 | tail -10 | tee -a "$log"
    # the runs' metrics and configs too: the study can be redrawn from them
    (cd $runs && tar -czf "$OUT/parallelism.tar.gz" parallelism_out parallelism.log $(ls parallelism/*/metrics.jsonl parallelism/*/config.json 2>/dev/null)) ;;
  throughput_memory)  # time per part of the step and GPU memory against num_envs, A1 rough
    mkdir -p $runs/tm
    box ${TM_S:-200} python benchmarks/throughput_memory.py --num-envs ${TM_ENVS:-1024 4096 16384} --out $runs/tm/rough.json \
      robot=a1 terrain=rough 2>&1 | grep -v Warn | tail -12 | tee -a "$log"
    python -m leggedrl.studies throughput $runs/tm --out $runs/tm 2>&1 | tail -8 | tee -a "$log"
    (cd $runs && tar -czf "$OUT/throughput_memory.tar.gz" tm) ;;
  save_warp_cache)  # the compiled CUDA modules (binaries + metadata; sources left out)
    archive="$OUT/cuda_kernels.tar.xz"
    XZ_OPT=-T0 tar -C "$WARP_CACHE_PATH" -cJf "$archive" --exclude='*.cu' --exclude='*.cpp' --exclude='*.o' .
    note="$(du -h "$archive" | cut -f1) packed"
    # the device tool brings back files up to 16 MiB: a bigger archive would only cost transfer time
    if [ "$(stat -c %s "$archive")" -gt 16000000 ]; then rm "$archive"; note="$note, over 16 MB: left out"; fi
    echo "warp cache: $(cached_modules) modules, $note" | tee -a "$log" ;;
  pack)  # everything but session.log and the kernel cache as one pack.tar.gz (the tool brings back 8 files)
    (cd "$OUT" && tar -czf /tmp/pack.tar.gz --exclude=./session.log --exclude=./cuda_kernels.tar.xz . && mv /tmp/pack.tar.gz . \
      && find . -type f ! -name session.log ! -name cuda_kernels.tar.xz ! -name pack.tar.gz -delete && find . -type d -empty -delete) ;;
  *) echo "unknown phase '$phase' (the phases are listed at the top of scripts/gpu_session.sh)" | tee -a "$log" ;;
  esac
  echo "=== $phase done in $((SECONDS - t0)) s" | tee -a "$log"
done
ls -la "$OUT"

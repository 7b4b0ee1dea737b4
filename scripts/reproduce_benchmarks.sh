#!/usr/bin/env bash
# Reproduce the measurements of docs/benchmarks.md and docs/results.md on any CUDA machine:
#   bash scripts/reproduce_benchmarks.sh [PHASE ...]        (default: tests bench_flat bench_rough profile)
# Each phase runs in its own time box (<PHASE>_S seconds, default 600), all within SESSION_S (default
# unlimited); outputs go under $OUT (default ./bench_out): session.log with every table, one directory per
# training run, and an archive of it all (phase `pack`). Phases:
#   tests        the GPU tests (pytest -m gpu: graph vs eager rollouts and updates, latency, ...)
#   bench_flat   benchmarks/throughput.py, A1 flat: at 4096 envs the default config beside the pre-graph
#                path ('legacy': eager collector, TorchRL's reset, eager update, hand-set buffers), then the
#                default alone at BENCH_ENVS (8192 16384)
#   bench_rough  the same on rough terrain at 4096 envs
#   profile      benchmarks/profile_iteration.py, A1 flat, 4096 envs: GPU busy fraction, launches per step
#   train_flat   A1 flat, 4096 envs, FLAT_ITERS (300) iterations: time to walk
#   train_rough  A1 rough, 4096 envs, ROUGH_ITERS (1500) iterations, timed as the whole command
#   pack         everything under $OUT into bench_out.tar.gz
# EXTRA: Hydra overrides added to every training and benchmark run (e.g. 'algo.matmul_precision=high');
# TAG: a suffix for the training runs' names, so that a variant does not resume another's run.
# A training run stopped by its box gets SIGTERM, finishes its iteration and writes a checkpoint; run the
# phase again to resume it (logs/<robot>_<terrain>/ is kept under $OUT/runs).
set -uo pipefail
OUT=${OUT:-bench_out}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
log="$OUT/session.log"
export PYTHONUNBUFFERED=1 WANDB_MODE=${WANDB_MODE:-disabled}
EXTRA=${EXTRA:-}
deadline=$((SECONDS + ${SESSION_S:-1000000}))
# the configuration before the CUDA-graph rollout became the default (the baseline of docs/benchmarks.md),
# with the buffer sizes each terrain file set by hand then
LEGACY="algo/collector=lean sync_free_reset=false algo/update=eager"

# box SECONDS CMD...: run CMD for at most SECONDS, never past the session's deadline
box() {
  local s=$1 left=$((deadline - SECONDS - 10))
  shift
  [ "$left" -lt "$s" ] && s=$left
  if [ "$s" -lt 10 ]; then echo "(skipped: no time left) $*" | tee -a "$log"; return 0; fi
  timeout -k 10 "$s" "$@"
}
phase_s() { local var="${1^^}_S"; echo "${!var:-600}"; }
# newest run directory of a robot/terrain, where a resumed phase goes on
latest_run() { ls -d "$OUT"/runs/"$1"/*/ 2>/dev/null | sort | tail -1; }

train() {  # train NAME ITERATIONS OVERRIDES...
  local name=$1 iters=$2 resume="" start=$SECONDS
  shift 2
  local previous
  previous=$(latest_run "$name")
  [ -n "$previous" ] && ls "$previous"model_*.pt >/dev/null 2>&1 && resume="resume=$previous"
  echo "== train $name ($iters iterations) $resume" | tee -a "$log"
  local kind=${name#a1_}
  box "$(phase_s "train_${kind%%_*}")" python -m leggedrl.train "$@" max_iterations="$iters" logger=none $resume \
    "hydra.run.dir=${previous:-$OUT/runs/$name/$(date +%Y-%m-%d_%H-%M-%S)}" $EXTRA 2>&1 | tail -n 40 | tee -a "$log"
  echo "whole command: $((SECONDS - start)) s" | tee -a "$log"
  local run
  run=$(latest_run "$name")
  [ -n "$run" ] && python scripts/summarize_run.py "$run"metrics.jsonl --every 100 2>&1 | tee -a "$log"
}

run_phase() {
  echo "=== $1 ($(date -u +%H:%M:%S))" | tee -a "$log"
  case $1 in
    tests) box "$(phase_s tests)" python -m pytest -q -m gpu -p no:cacheprovider tests 2>&1 | tail -n 40 | tee -a "$log" ;;
    bench_flat)
      box "$(phase_s bench_flat)" python benchmarks/throughput.py --num-envs 4096 terrain=flat $EXTRA \
        --variant "legacy=$LEGACY env.buffers.nconmax=16 env.buffers.njmax=64" 2>&1 | tee -a "$log"
      box "$(phase_s bench_flat)" python benchmarks/throughput.py --num-envs ${BENCH_ENVS:-8192 16384} \
        --json "$OUT/bench_flat.json" terrain=flat $EXTRA 2>&1 | tee -a "$log" ;;
    bench_rough)
      box "$(phase_s bench_rough)" python benchmarks/throughput.py --num-envs 4096 terrain=rough $EXTRA \
        --variant "legacy=$LEGACY env.buffers.nconmax=32 env.buffers.njmax=192" 2>&1 | tee -a "$log" ;;
    profile)
      box "$(phase_s profile)" python benchmarks/profile_iteration.py --num-envs 4096 $EXTRA 2>&1 | tee -a "$log" ;;
    train_flat) train "a1_flat${TAG:+_$TAG}" "${FLAT_ITERS:-300}" robot=a1 terrain=flat ;;
    train_rough) train "a1_rough${TAG:+_$TAG}" "${ROUGH_ITERS:-1500}" robot=a1 terrain=rough ;;
    pack)  # written beside $OUT first: an archive growing inside the folder it packs would change under tar
      tar -C "$OUT" --exclude=bench_out.tar.gz -czf "$OUT.tar.gz.tmp" . && mv "$OUT.tar.gz.tmp" "$OUT/bench_out.tar.gz" ;;
    *) echo "unknown phase '$1'; phases: tests bench_flat bench_rough profile train_flat train_rough pack" \
         | tee -a "$log"; return 2 ;;
  esac
}

status=0
for p in "${@:-tests bench_flat bench_rough profile}"; do
  for q in $p; do run_phase "$q" || status=$?; done
done
exit $status

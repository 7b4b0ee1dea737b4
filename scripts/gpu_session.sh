#!/usr/bin/env bash
# One GPU-host session of measurements, time-boxed to fit one 10-minute device call, most important
# first: flat benchmark, A1 flat training, rough benchmark, A1 rough training, GPU tests.
#   bash scripts/gpu_session.sh     (after the bundle is installed; results under $OUT or ./gpu_out)
# Each piece's time box is an environment variable (seconds), e.g. TRAIN_FLAT_S=200.
# The device tool brings back at most 8 files: flat.log, train_flat.log, metrics_flat.jsonl,
# model_flat.pt (the last flat checkpoint), rough.log, train_rough.log, metrics_rough.jsonl, one picture.
set -uo pipefail
OUT=${OUT:-gpu_out}; mkdir -p "$OUT"
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 WANDB_MODE=disabled
runs=/tmp/runs
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee "$OUT/flat.log"

timeout ${BENCH_FLAT_S:-240} python benchmarks/throughput.py --num-envs 4096 1024 8192 --steps 60 --iterations 2 \
  robot=a1 terrain=flat 2>&1 | grep -v Warning | tee -a "$OUT/flat.log"

timeout ${TRAIN_FLAT_S:-200} python -m leggedrl.train robot=a1 terrain=flat num_envs=4096 max_iterations=${FLAT_ITERS:-300} \
  save_interval=100 logger=none hydra.run.dir=$runs/a1_flat > "$OUT/train_flat.log" 2>&1
tail -32 "$OUT/train_flat.log"; cp $runs/a1_flat/metrics.jsonl "$OUT/metrics_flat.jsonl" 2>/dev/null
last=$(ls $runs/a1_flat/model_*.pt 2>/dev/null | sort -t_ -k3 -n | tail -1); [ -n "$last" ] && cp "$last" "$OUT/model_flat.pt"

timeout ${BENCH_ROUGH_S:-100} python benchmarks/throughput.py --num-envs 4096 --steps 30 --iterations 1 \
  robot=a1 terrain=rough 2>&1 | grep -v Warning | tee "$OUT/rough.log"

resume=null; ls $runs/a1_rough/model_*.pt >/dev/null 2>&1 && resume=$runs/a1_rough
timeout ${TRAIN_ROUGH_S:-120} python -m leggedrl.train robot=a1 terrain=rough num_envs=4096 max_iterations=${ROUGH_ITERS:-1500} \
  save_interval=50 curriculum_image_interval=50 logger=none resume=$resume hydra.run.dir=$runs/a1_rough \
  > "$OUT/train_rough.log" 2>&1
tail -32 "$OUT/train_rough.log"; cp $runs/a1_rough/metrics.jsonl "$OUT/metrics_rough.jsonl" 2>/dev/null
cp $(ls $runs/a1_rough/curriculum/robots_*.png 2>/dev/null | tail -1) "$OUT/" 2>/dev/null

timeout ${TEST_S:-60} python -m pytest -q tests/test_gpu.py 2>&1 | tail -4 | tee -a "$OUT/rough.log"
ls -la "$OUT"

#!/usr/bin/env bash
# One GPU-host session of measurements (used through the device tool; see README "GPU host").
#   bash scripts/gpu_session.sh flat   # benchmark 1024/4096/8192 on flat + train A1 flat
#   bash scripts/gpu_session.sh rough  # benchmark rough 4096 + train A1 rough (resumes if a run exists)
# Writes logs and results under $OUT (or ./gpu_out).
set -uo pipefail
OUT=${OUT:-gpu_out}; mkdir -p "$OUT"
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 WANDB_MODE=disabled
mode=${1:-flat}
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee "$OUT/card.txt"
if [ "$mode" = flat ]; then
  timeout ${BENCH_S:-200} python benchmarks/throughput.py --num-envs 1024 4096 8192 --steps 100 --iterations 3 \
    --json "$OUT/bench_flat.json" robot=a1 terrain=flat 2>&1 | tee "$OUT/bench_flat.log"
  timeout ${TRAIN_S:-330} python -m leggedrl.train robot=a1 terrain=flat num_envs=4096 max_iterations=${ITERS:-400} \
    save_interval=100 logger=none hydra.run.dir=/tmp/runs/a1_flat 2>&1 | grep -v "it/s\]" > "$OUT/train_flat.log"
  tail -40 "$OUT/train_flat.log"
  cp /tmp/runs/a1_flat/metrics.jsonl "$OUT/metrics_flat.jsonl" 2>/dev/null
  timeout ${TEST_S:-90} python -m pytest -q tests/test_gpu.py 2>&1 | tail -5 | tee "$OUT/gpu_tests.log"
else
  timeout ${BENCH_S:-150} python benchmarks/throughput.py --num-envs 4096 --steps 50 --iterations 2 \
    --json "$OUT/bench_rough.json" robot=a1 terrain=rough 2>&1 | tee "$OUT/bench_rough.log"
  resume=null; [ -d /tmp/runs/a1_rough ] && ls /tmp/runs/a1_rough/model_*.pt >/dev/null 2>&1 && resume=/tmp/runs/a1_rough
  timeout ${TRAIN_S:-400} python -m leggedrl.train robot=a1 terrain=rough num_envs=4096 max_iterations=${ITERS:-1500} \
    save_interval=50 logger=none resume=$resume hydra.run.dir=/tmp/runs/a1_rough 2>&1 | grep -v "it/s\]" > "$OUT/train_rough.log"
  tail -40 "$OUT/train_rough.log"
  cp /tmp/runs/a1_rough/metrics.jsonl "$OUT/metrics_rough.jsonl" 2>/dev/null
  cp $(ls /tmp/runs/a1_rough/curriculum/*.png 2>/dev/null | tail -2) "$OUT/" 2>/dev/null
fi
ls -la "$OUT"

#!/usr/bin/env bash
# Reproduce the measurements of docs/benchmarks.md and docs/results.md on any CUDA machine:
#   bash scripts/reproduce_benchmarks.sh [PHASE ...]        (default: tests bench_flat bench_rough profile)
# Each phase runs in its own time box (<PHASE>_S seconds, default 600), all within SESSION_S (default
# unlimited); outputs go under $OUT (default ./bench_out): session.log with every table, one directory per
# training run, and an archive of it all (phase `pack`). Phases:
#   tests        the GPU tests (pytest -m gpu: graph vs eager rollouts and updates, latency, ...); their whole output
#                in $OUT/gpu_tests.log
#   bench_flat   benchmarks/throughput.py, A1 flat: at 4096 envs the default config beside the pre-graph
#                path ('legacy': eager collector, TorchRL's reset, eager update, hand-set buffers), then the
#                default at BENCH_ENVS (8192 16384)
#                (FLAT_VARIANTS="NAME=OVERRIDES;NAME=OVERRIDES": more rows at 4096 beside legacy, and at
#                BENCH_ENVS beside the default)
#   bench_rough  the same on rough terrain at 4096 envs (ROUGH_VARIANTS, same form, in place of legacy)
#   bench_ccd_level  the same on rough terrain at 4096 envs, the heightfield CCD modules at Warp's -O3, then at -O2
#                (env.physics.hfield_ccd_optimization_level=2), each in a command of its own
#   bench_rand   the same on rough terrain at 4096 envs: the default (the paper's randomization) beside issue 20's
#                full set (the throughput half of its target)
#   profile      benchmarks/profile_iteration.py, 4096 envs (PROFILE_TERRAIN, default flat): GPU busy fraction
#   cold_start   A1 flat, then A1 rough (COLD_TERRAINS), 5 iterations each on empty Warp, CUDA-driver and
#                Inductor/Triton kernel caches: from the start to the end of the first iteration (COLD_SERIAL=1:
#                flat once more, compiling serially; COLD_CUBIN=1: flat and rough once more with
#                env.physics.cuda_output=cubin; COLD_O2=1: rough once more with the heightfield CCD modules at -O2,
#                env.physics.hfield_ccd_optimization_level=2); what they compiled then joins the caches the later phases use
#                (Warp's; the driver's where it has none yet), so that run first on a fresh machine it costs them nothing
#   tf32         A1 flat, FLAT_ITERS iterations, seeds 0 and 1, algo.matmul_precision highest and high: the
#                four runs side by side on the card (their learning is compared, not their speed)
#   diagnose     the learning-result diagnosis: DIAG_ROBOT (anymal_c) on rough terrain, DIAG_ITERS (400)
#                iterations from each seed of DIAG_SEEDS (0; a GPU run is not reproducible to the bit, so one
#                run per factor is a weak comparison), once as it is and once per factor of DIAG_VARIANTS
#                ("NAME=OVERRIDES;...",
#                default: PD for the actuator net, stiffer contacts, no pushes, no friction randomization,
#                a heightfield twice as fine, legged_gym's base capsule, the net's torque unbounded, the privileged
#                critic, MJWarp's heightfield contacts as they are),
#                DIAG_PARALLEL (3) runs at a time on the card (learning is compared, not speed): the terrain
#                level per type at the end of each; DIAG_BASELINE= (set, empty) leaves the baseline out, for a
#                second half of the factors in another command
#   ablate_critic  issue 20's privileged-critic ablation: A1 rough, ABL_ITERS (1500) iterations, seeds ABL_SEEDS
#                (0 1 2), with and without env.critic_observation, ABL_PARALLEL (6) runs at a time
#   warm_anymal_c  ANYmal C flat and rough, 2 iterations each side by side: its kernels and compiled loss into
#                the caches, so that the ablations' processes do not all compile them at once
#   ablate_timeout  issue 21's time-out ablation (the paper's Fig. 9): TO_ROBOT (anymal_c) rough, ABL_ITERS (1500)
#                iterations, seeds ABL_SEEDS (0 1 2), the critic's target bootstrapped at time-outs (exact) or not
#                (none), ABL_PARALLEL (6) at a time; then the study's plot and table under $OUT/study_ablate_timeout
#   ablate_timeout_flat  the same on flat ground, ABL_FLAT_ITERS (250) iterations
#   rough_seeds  the default on rough terrain over seeds: SEEDS_ROBOT (a1), ROUGH_ITERS (1500) iterations, seeds
#                ROUGH_SEEDS (2 3: the default run is seed 1), SEEDS_PARALLEL (3) at a time; resumable like the ablations
#   resume_check  whether a resume early in learning sets a run back: per seed of RC_SEEDS (1), RC_ROBOT (anymal_c)
#                rough straight to RC_ITERS (200) beside the same seed stopped at RC_STOP (85) and resumed, side by
#                side; from scratch each time, so it needs one call (~4 min on an H100); compare_arms at the end
#   ablate_rand  issue 20's wider randomization: A1 rough, ABL_ITERS iterations, the paper's set beside the full
#                set (docs/randomization.md's example ranges), side by side (ABL_PARALLEL 2): level and s/iteration
#                (RAND_ARMS="full": the full set alone, against a paper-set run measured before)
#   bf16_flat    whether the bfloat16 update (algo.update.autocast=bf16) costs learning: A1 flat, FLAT_ITERS (300)
#                iterations, seeds BF16_SEEDS (0 1), the fp32 update beside bf16, the four side by side (learning compared)
#   bench_bf16   benchmarks/throughput.py, A1 flat at BF16_ENVS (16384) robots: the default beside the bf16 update
#   bf16_rough   the same question on rough terrain: A1 rough, ROUGH_ITERS (1500) iterations, seeds BF16_ROUGH_SEEDS (2 3),
#                fp32 beside bf16, the four side by side; resumable (its fp32 arm: two more seeds of the default)
#   parallelism  issue 21's parallelism study (the paper's Fig. 3): PAR_ROBOT (anymal_c) on terrain=parallelism_study
#                (no curriculum, every level, half-height steps), PAR_ITERS (1500) updates, seed PAR_SEED (1), for every
#                robot count of PAR_ENVS (512 1024 2048 4096 8192 16384) at every batch size of PAR_BATCHES (49152
#                98304 196608), PAR_PARALLEL (4) at a time, the fewest robots first (they take longest); resumable, a
#                whole run is not started again; then the study's table and plot ($OUT/study_parallelism). The runs
#                share the card, so their rewards are the study's and their times are not: parallelism_timing's are
#   parallelism_timing  each of those configurations alone on the card for PAR_TIME_ITERS (20) updates: the study's
#                median seconds per update, to be multiplied by 1500 ($OUT/study_parallelism_timing)
#   train_flat   A1 flat, 4096 envs, FLAT_ITERS (300) iterations: time to walk
#   train_rough  A1 rough, 4096 envs, ROUGH_ITERS (1500) iterations, timed as the whole command
#                (both trainings then export their policy to $OUT/export_<name>/: policy.onnx, policy.yaml)
#   distill      issue 20's student: an A1 rough teacher on privileged observations (+preset=teacher, TEACHER_ITERS
#                1500), then a student distilled from it by DAgger (+distill=student, STUDENT_ITERS 500), each in a
#                box of TRAIN_ROUGH_S and resumable; once both are done, both on stairs up at full scale (20 robots a
#                tile) and the student's success against the teacher's up to 0.15 m (scripts/compare_traversability.py)
#   train_anymal_c  issue 21's run: ANYmal C (actuator net) rough, 4096 envs, ANYMAL_ITERS (1500) iterations in
#                a box of TRAIN_ANYMAL_S; once its last iteration is done, the paper's traversability test at
#                full scale (20 robots a tile, evaluation tables under $OUT/eval_anymal_c_rough), and stairs up
#                backwards (the command reversed: $OUT/eval_anymal_c_stairs_backwards)
#   pack         everything under $OUT into bench_out.tar.gz
#   carry_out    every training run's newest checkpoint and its metrics.jsonl into $OUT/carry.tar.partNN (15 MiB
#                parts): what a machine that keeps nothing needs to go on with the runs in a later session (the
#                warm phase's runs and the groups named in CARRY_SKIP, e.g. "ablate_timeout_flat": metrics only);
#                CARRY_IN=DIR (a folder holding those parts) unpacks them under $OUT before the first phase, and the
#                trainings and comparisons then resume their runs from there
# On a lent machine that keeps nothing and limits each command, scripts/device_call.sh runs phases within one call
# (some side by side) and returns the carry parts and logs.
# EXTRA: Hydra overrides added to every training and benchmark run (e.g. 'algo.matmul_precision=high');
# TAG: a suffix for the training runs' names, so that a variant does not resume another's run.
# A training run stopped by its box gets SIGTERM, finishes its iteration and writes a checkpoint; run the
# phase again to resume it (logs/<robot>_<terrain>/ is kept under $OUT/runs), on this machine or, through
# carry_out and CARRY_IN, on another.
set -uo pipefail
OUT=${OUT:-bench_out}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
log="$OUT/session.log"
export PYTHONUNBUFFERED=1 WANDB_MODE=${WANDB_MODE:-disabled}
EXTRA=${EXTRA:-}
deadline=$((SECONDS + ${SESSION_S:-1000000}))
# the signals a command started here inherits blocked or ignored (grep's own): a box's SIGTERM asks a training for
# its checkpoint, and once (2026-12-24, H100) a run went on to the SIGKILL 10 s later without a word
[ -r /proc/self/status ] && echo "signal masks a command inherits: $(grep -E '^Sig(Blk|Ign)' /proc/self/status \
  | tr -s '\t\n' '  ')" >> "$log"
# runs carried from another machine (phase carry_out): go on with them; files already here are newer (a warm
# machine's later call with CARRY_IN still set) and stay
if [ -n "${CARRY_IN:-}" ]; then
  ls "$CARRY_IN"/carry.tar.part* >/dev/null 2>&1 || { echo "CARRY_IN=$CARRY_IN holds no carry.tar.part*"; exit 2; }
  cat "$CARRY_IN"/carry.tar.part* | tar -x --skip-old-files -C "$OUT" && echo "unpacked $CARRY_IN/carry.tar.part* under $OUT" | tee -a "$log"
fi
# the configuration before the CUDA-graph rollout became the default (the baseline of docs/benchmarks.md),
# with the buffer sizes each terrain file set by hand then
LEGACY="algo/collector=lean sync_free_reset=false algo/update=eager algo.matmul_precision=highest"
# issue 20's full randomization set (docs/randomization.md's example ranges), beside the paper's in ablate_rand
FULL_RAND="env.domain_rand.com_offset_range=[0.05,0.05,0.02] env.domain_rand.link_mass_scale_range=[0.8,1.2]"
FULL_RAND+=" env.domain_rand.kp_scale_range=[0.8,1.2] env.domain_rand.kd_scale_range=[0.5,1.5]"
FULL_RAND+=" env.domain_rand.motor_strength_range=[0.9,1.1] env.domain_rand.joint_friction_range=[0.0,0.3]"
FULL_RAND+=" env.domain_rand.armature_range=[0.0,0.01]"

# box SECONDS CMD...: run CMD for at most SECONDS, never past the session's deadline
box_s() { local s=$1 left=$((deadline - SECONDS - 10)); [ "$left" -lt "$s" ] && s=$left; echo "$s"; }
box() {
  local s
  s=$(box_s "$1")
  shift
  if [ "$s" -lt 10 ]; then echo "(skipped: no time left) $*" | tee -a "$log"; return 0; fi
  timeout -k 10 "$s" "$@"
}
# limit S: a training's own time limit inside a box of S seconds (time_limit_s: it stops at an iteration's end and
# writes its checkpoint 20 s before the box's SIGTERM, which once went unanswered: docs/benchmarks.md, 2026-12-24)
limit() { local s; s=$(box_s "$1"); [ "$s" -gt 40 ] && echo "time_limit_s=$((s - 20))"; }
# variant_args ARRAY "NAME=OVERRIDES;NAME=OVERRIDES": ARRAY set to benchmarks/throughput.py's --variant arguments
# (none for an empty list)
variant_args() {
  local -n args_out=$1
  local spec specs=()
  args_out=()
  [ -n "$2" ] && IFS=';' read -ra specs <<< "$2"
  for spec in "${specs[@]}"; do args_out+=(--variant "$spec"); done
}
phase_s() { local var="${1^^}_S"; echo "${!var:-600}"; }
# newest run directory of a robot/terrain, where a resumed phase goes on
latest_run() { ls -d "$OUT"/runs/"$1"/*/ 2>/dev/null | sort | tail -1; }
# whole_run NAME ITERATIONS: the newest run of NAME if it has reached ITERATIONS (its model_<ITERATIONS>.pt), else
# nothing: a box-stopped run resumes on the next call, and what needs it whole waits
whole_run() { local run; run=$(latest_run "$1"); [ -n "$run" ] && [ -f "${run}model_$2.pt" ] && echo "$run"; }

# keep_compiled WARP_CACHE DRIVER_CACHE: what a cold start compiled joins the caches the later phases use, so that a
# fresh machine does not compile it twice: Warp's modules into WARP_CACHE_PATH or, unset, Warp's own default folder
# (both hold one subfolder per Warp version); the driver's machine code only where its cache does not exist yet (a
# fresh machine), as an exact copy: that cache keeps an index, which a merge would not update
keep_compiled() {
  local warp_base=${WARP_CACHE_PATH:-} driver=${CUDA_CACHE_PATH:-$HOME/.nv/ComputeCache}
  [ -z "$warp_base" ] && warp_base=$(python -c "import os, warp as wp; wp.config.quiet = True; wp.init(); \
print(os.path.dirname(wp.config.kernel_cache_dir))" 2>/dev/null | tail -n 1)
  if [ -n "$warp_base" ]; then mkdir -p "$warp_base" && cp -rn "$1"/. "$warp_base"/; fi
  if [ ! -e "$driver" ] && [ -n "$(ls -A "$2" 2>/dev/null)" ]; then mkdir -p "$(dirname "$driver")" && cp -r "$2" "$driver"; fi
}

train() {  # train NAME ITERATIONS OVERRIDES...
  local name=$1 iters=$2 resume="" start=$SECONDS
  shift 2
  local previous
  previous=$(latest_run "$name")
  [ -n "$previous" ] && ls "$previous"model_*.pt >/dev/null 2>&1 && resume="resume=$previous"
  echo "== train $name ($iters iterations) $resume" | tee -a "$log"
  local kind=${name#a1_}
  box "$(phase_s "train_${kind%%_*}")" python -m leggedrl.train "$@" max_iterations="$iters" logger=none $resume \
    $(limit "$(phase_s "train_${kind%%_*}")") \
    "hydra.run.dir=${previous:-$OUT/runs/$name/$(date +%Y-%m-%d_%H-%M-%S)}" $EXTRA 2>&1 | tail -n 40 | tee -a "$log"
  echo "whole command: $((SECONDS - start)) s" | tee -a "$log"
  local run
  run=$(latest_run "$name")
  # the start-up line (cold start, kernels loaded) scrolls out of the tail above
  [ -n "$run" ] && grep -h "first iteration done" "$run"*.log 2>/dev/null | tail -n 1 | tee -a "$log"
  [ -n "$run" ] && python scripts/summarize_run.py "$run"metrics.jsonl --every 100 2>&1 | tee -a "$log"
  # the trained policy as a deployment takes it (policy.onnx + policy.yaml, docs/deployment.md), beside the
  # session log: small enough to come back from a machine that keeps nothing (the checkpoints stay in runs/)
  # (a privileged teacher has no deployable observation: the export refuses it)
  [ -n "$run" ] && [[ $name != *teacher* ]] && ls "$run"model_*.pt >/dev/null 2>&1 && box "$(phase_s export)" python -m leggedrl.export \
    checkpoint="$run" out="$OUT/export_$name" torchscript=false 2>&1 | tail -n 3 | tee -a "$log"
}

# compare GROUP ROBOT ITERATIONS PARALLEL "SEEDS" "NAME=OVERRIDES;..." [TERRAIN]: one run per variant and seed on
# TERRAIN (rough), PARALLEL at a time on the card (their learning is compared; side by side, their s/iteration too),
# then each run's summary (terrain level per type at the end) into session.log
compare() {
  local group=$1 robot=$2 iters=$3 parallel=$4 seeds=$5 terrain=${7:-rough} v name seed pids=() runs=()
  local variants
  IFS=';' read -ra variants <<< "$6"
  local resume
  for v in "${variants[@]}"; do
    for seed in $seeds; do
      name=${v%%=*}_seed$seed
      runs+=("$name=${v#*=}")
      # a run stopped by its box (or carried from another machine) goes on from its checkpoint
      resume=""
      ls "$OUT/runs/$group/$name"/model_*.pt >/dev/null 2>&1 && resume="resume=$OUT/runs/$group/$name"
      echo "== $group: start $name ${resume:-from scratch}" | tee -a "$log"
      box "$(phase_s "$group")" python -m leggedrl.train robot="$robot" terrain="$terrain" seed="$seed" \
        max_iterations="$iters" logger=none save_interval=100000 ${v#*=} $resume $(limit "$(phase_s "$group")") \
        "hydra.run.dir=$OUT/runs/$group/$name" $EXTRA >> "$OUT/${group}_$name.log" 2>&1 &
      pids+=($!)
      if [ "${#pids[@]}" -ge "$parallel" ]; then wait "${pids[@]}"; pids=(); fi
    done
  done
  [ "${#pids[@]}" -gt 0 ] && wait "${pids[@]}"
  for v in "${runs[@]}"; do
    echo "== $group: ${v%%=*} (${v#*=})" | tee -a "$log"
    python scripts/summarize_run.py "$OUT/runs/$group/${v%%=*}/metrics.jsonl" --every 100 2>&1 | tee -a "$log"
  done
  # the arms across their seeds at the iterations all runs reached (box-stopped runs end at different ones)
  python scripts/compare_arms.py "$OUT/runs/$group" 2>&1 | tee -a "$log"
}

run_phase() {
  echo "=== $1 ($(date -u +%H:%M:%S))" | tee -a "$log"
  case $1 in
    tests)  # the whole output beside the log: a failure's message is longer than the tail; and each failure's
      # report as it happens, since the box can stop pytest before its summary
      TEST_FAILURES_FILE="$OUT/gpu_test_failures.log" box "$(phase_s tests)" python -m pytest -q -m gpu \
        -p no:cacheprovider tests 2>&1 | tee "$OUT/gpu_tests.log" \
        | tail -n 40 | tee -a "$log" ;;
    bench_flat)
      local variants
      variant_args variants "legacy=$LEGACY env.buffers.nconmax=16 env.buffers.njmax=64${FLAT_VARIANTS:+;$FLAT_VARIANTS}"
      box "$(phase_s bench_flat)" python benchmarks/throughput.py --num-envs 4096 terrain=flat $EXTRA \
        "${variants[@]}" 2>&1 | tee -a "$log"
      variant_args variants "${FLAT_VARIANTS:-}"  # at the large sizes too (the legacy path only at 4096)
      box "$(phase_s bench_flat)" python benchmarks/throughput.py --num-envs ${BENCH_ENVS:-8192 16384} \
        --json "$OUT/bench_flat.json" terrain=flat $EXTRA "${variants[@]}" 2>&1 | tee -a "$log" ;;
    bench_rough)
      local variants
      variant_args variants "${ROUGH_VARIANTS:-legacy=$LEGACY env.buffers.nconmax=32 env.buffers.njmax=192}"
      box "$(phase_s bench_rough)" python benchmarks/throughput.py --num-envs 4096 --steps 100 terrain=rough $EXTRA \
        "${variants[@]}" --json "$OUT/bench_rough.json" 2>&1 | tee -a "$log" ;;
    profile)
      box "$(phase_s profile)" python benchmarks/profile_iteration.py --num-envs 4096 \
        terrain="${PROFILE_TERRAIN:-flat}" $EXTRA 2>&1 | tee -a "$log" ;;
    cold_start)
      local terrain option cache driver_cache start
      for terrain in ${COLD_TERRAINS:-flat rough} ${COLD_SERIAL:+flat_serial} ${COLD_CUBIN:+flat_cubin rough_cubin} \
        ${COLD_O2:+rough_o2}; do
        option=""
        case $terrain in
          *_serial) option=env.physics.compile_workers=0 ;;
          *_cubin) option=env.physics.cuda_output=cubin ;;
          *_o2) option=env.physics.hfield_ccd_optimization_level=2 ;;
        esac
        # every kernel cache empty: Warp's (its compiled modules), the CUDA driver's (the machine code it builds from
        # PTX when a module loads) and Inductor's and Triton's (the compiled loss), as on a machine that has never
        # run the code
        cache=$(mktemp -d) driver_cache=$(mktemp -d) inductor_cache=$(mktemp -d) start=$SECONDS
        WARP_CACHE_PATH=$cache CUDA_CACHE_PATH=$driver_cache TORCHINDUCTOR_CACHE_DIR=$inductor_cache \
          TRITON_CACHE_DIR=$inductor_cache/triton box "$(phase_s cold_start)" python -m leggedrl.train \
          robot=a1 terrain="${terrain%%_*}" max_iterations=5 logger=none $option "hydra.run.dir=$OUT/runs/cold_$terrain" \
          $EXTRA 2>&1 | grep -E "first iteration done|Error" | tee -a "$log"
        echo "cold start $terrain: whole command $((SECONDS - start)) s" | tee -a "$log"
        keep_compiled "$cache" "$driver_cache"
      done ;;
    tf32)
      local precision seed pids=()
      for precision in highest high; do
        for seed in 0 1; do
          box "$(phase_s tf32)" python -m leggedrl.train robot=a1 terrain=flat max_iterations="${FLAT_ITERS:-300}" \
            logger=none seed=$seed algo.matmul_precision=$precision save_interval=100000 \
            "hydra.run.dir=$OUT/runs/tf32/${precision}_seed$seed" $EXTRA > "$OUT/tf32_${precision}_$seed.log" 2>&1 &
          pids+=($!)
        done
      done
      wait "${pids[@]}"
      for precision in highest high; do
        for seed in 0 1; do
          echo "== tf32: matmul_precision=$precision seed=$seed" | tee -a "$log"
          python scripts/summarize_run.py "$OUT/runs/tf32/${precision}_seed$seed/metrics.jsonl" --every 50 2>&1 \
            | tee -a "$log"
        done
      done ;;
    diagnose)
      local factors="pd=robot.actuator._target_=leggedrl.envs.actuators.PDServos ~robot.actuator.file"
      factors+=";stiff_contact=env.physics.contact_solref=[0.01,1.0];no_push=env.domain_rand.push_robots=false"
      factors+=";no_friction_rand=env.domain_rand.randomize_friction=false"
      # steps as steeper faces: a 0.05 m heightfield pixel halves the ramp a step's edge becomes
      factors+=";fine_hfield=terrain.horizontal_scale=0.05"
      # the base as legged_gym's capsule instead of the envelope of the real shells (docs/robots.md 4.4)
      factors+=";legged_gym_base=robot.collision=legged_gym"
      # the actuator net's torque unbounded, as legged_gym's code leaves it (MuJoCo bounds it at the MJCF's 80 N m;
      # scripts/torque_saturation.py: how often that acts)
      factors+=";unclipped_net=robot.torque_limits=1.0e6"
      # the privileged critic, which made the A1 climb stairs better (docs/results.md section 17)
      factors+=";privileged_critic=env.critic_observation.enabled=true"
      # MJWarp's heightfield contacts as they are, the default before 2026-12-25 (docs/results.md section 19)
      factors+=";mjwarp_contacts=env.physics.hfield_side_contacts=mjwarp"
      compare diagnose "${DIAG_ROBOT:-anymal_c}" "${DIAG_ITERS:-400}" "${DIAG_PARALLEL:-3}" "${DIAG_SEEDS:-0}" \
        "${DIAG_BASELINE-baseline=;}${DIAG_VARIANTS:-$factors}" ;;
    ablate_critic)
      compare ablate_critic a1 "${ABL_ITERS:-1500}" "${ABL_PARALLEL:-6}" "${ABL_SEEDS:-0 1 2}" \
        "paper=;privileged=env.critic_observation.enabled=true" ;;
    warm_anymal_c)  # ANYmal C's kernels and compiled loss into the caches, flat and rough side by side, before
      # the ablations start six processes each that would otherwise all compile them at once
      local terrain pids=()
      for terrain in flat rough; do
        box "$(phase_s warm_anymal_c)" python -m leggedrl.train robot=anymal_c terrain=$terrain max_iterations=2 \
          logger=none save_interval=100000 "hydra.run.dir=$OUT/runs/warm/anymal_c_$terrain" $EXTRA \
          > "$OUT/warm_anymal_c_$terrain.log" 2>&1 &
        pids+=($!)
      done
      wait "${pids[@]}"
      grep -h "first iteration done" "$OUT"/runs/warm/anymal_c_*/*.log 2>/dev/null | tee -a "$log"
      return 0 ;;  # a log without the start-up line fails nothing
    ablate_timeout|ablate_timeout_flat)  # the paper's Fig. 9: the critic's target at a time-out bootstrapped
      # with V(s_final) (exact, the default) or not at all (none); reward and critic loss over the seeds
      local terrain=rough iters=${ABL_ITERS:-1500}
      [ "$1" = ablate_timeout_flat ] && terrain=flat iters=${ABL_FLAT_ITERS:-250}
      compare "$1" "${TO_ROBOT:-anymal_c}" "$iters" "${ABL_PARALLEL:-6}" "${ABL_SEEDS:-0 1 2}" \
        "exact=algo.value_estimator.timeout_bootstrap=exact;none=algo.value_estimator.timeout_bootstrap=none" \
        "$terrain"
      python -m leggedrl.studies timeout_ablation "$OUT/runs/$1" --out "$OUT/study_$1" 2>&1 | tail -n 8 \
        | tee -a "$log" ;;
    rough_seeds)  # the default's learning result over seeds (issue 21: A1 level >= 5 by 1000; issue 18: tracking >= 0.7)
      # seeds 2 and 3 by default: the runs of docs/results.md 19.1 and 19.2 are seed 1, the default one
      compare rough_seeds "${SEEDS_ROBOT:-a1}" "${ROUGH_ITERS:-1500}" "${SEEDS_PARALLEL:-3}" "${ROUGH_SEEDS:-2 3}" \
        "default=" ;;
    resume_check)  # does a resume early in learning set a run back (docs/results.md 20)? Per seed of RC_SEEDS (1), one
      # run straight to RC_ITERS (200) beside the same seed stopped at RC_STOP (85) and resumed to RC_ITERS, all side by
      # side on the card; from scratch each time (a box-stopped straight run would be a resumed one), so give it one call
      local robot=${RC_ROBOT:-anymal_c} iters=${RC_ITERS:-200} stop=${RC_STOP:-85} dir="$OUT/runs/resume_check" seed
      local common pids=()
      rm -rf "$dir"
      for seed in ${RC_SEEDS:-1}; do
        common="robot=$robot terrain=rough seed=$seed logger=none save_interval=100000"
        box "$(phase_s resume_check)" python -m leggedrl.train $common max_iterations="$iters" \
          "hydra.run.dir=$dir/straight_seed$seed" $EXTRA > "$OUT/resume_check_straight_$seed.log" 2>&1 &
        pids+=($!)
        { box "$(phase_s resume_check)" python -m leggedrl.train $common max_iterations="$stop" \
            "hydra.run.dir=$dir/resumed_seed$seed" $EXTRA \
          && box "$(phase_s resume_check)" python -m leggedrl.train $common max_iterations="$iters" \
            "resume=$dir/resumed_seed$seed" "hydra.run.dir=$dir/resumed_seed$seed" $EXTRA; } \
          > "$OUT/resume_check_resumed_$seed.log" 2>&1 &
        pids+=($!)
      done
      wait "${pids[@]}"
      python scripts/compare_arms.py "$dir" --every 25 --window 10 2>&1 | tee -a "$log" ;;
    bench_ccd_level)  # the rollout's cost of the heightfield CCD modules at -O2 (a faster cold start): two commands,
      # since one process compiles a module at one level
      local level
      for level in null 2; do
        box "$(phase_s bench_ccd_level)" python benchmarks/throughput.py --num-envs 4096 --steps 100 terrain=rough \
          env.physics.hfield_ccd_optimization_level=$level $EXTRA 2>&1 | tee -a "$log"
      done ;;
    bench_rand)
      box "$(phase_s bench_rand)" python benchmarks/throughput.py --num-envs 4096 --steps 100 terrain=rough $EXTRA \
        --variant "full_rand=$FULL_RAND" 2>&1 | tee -a "$log" ;;
    ablate_rand)
      local arms="" arm
      for arm in ${RAND_ARMS:-paper full}; do
        case $arm in
          paper) arms+="paper=;" ;;
          full) arms+="full=$FULL_RAND;" ;;
          *) echo "ablate_rand: RAND_ARMS takes paper and full, got '$arm'" | tee -a "$log"; return 2 ;;
        esac
      done
      compare ablate_rand a1 "${ABL_ITERS:-1500}" "${ABL_PARALLEL:-2}" "${ABL_SEEDS:-0}" "${arms%;}" ;;
    parallelism|parallelism_timing)
      local robot=${PAR_ROBOT:-anymal_c} iters=${PAR_ITERS:-1500} parallel=${PAR_PARALLEL:-4} group=$1 envs batch name
      local dir resume running=0
      [ "$1" = parallelism_timing ] && iters=${PAR_TIME_ITERS:-20} parallel=1
      for envs in ${PAR_ENVS:-512 1024 2048 4096 8192 16384}; do
        for batch in ${PAR_BATCHES:-49152 98304 196608}; do
          name=b${batch}_n${envs} dir="$OUT/runs/$group/b${batch}_n${envs}" resume=""
          [ -f "$dir/model_$iters.pt" ] && { echo "== $group: $name is whole" | tee -a "$log"; continue; }
          ls "$dir"/model_*.pt >/dev/null 2>&1 && resume="resume=$dir"
          echo "== $group: start $name ${resume:-from scratch}" | tee -a "$log"
          box "$(phase_s "$group")" python -m leggedrl.train +sweep=parallelism robot="$robot" terrain=parallelism_study \
            num_envs="$envs" study.batch_size="$batch" max_iterations="$iters" seed="${PAR_SEED:-1}" logger=none \
            $resume $(limit "$(phase_s "$group")") "hydra.run.dir=$dir" $EXTRA >> "$OUT/${group}_$name.log" 2>&1 &
          running=$((running + 1))
          if [ "$running" -ge "$parallel" ]; then wait -n; running=$((running - 1)); fi
        done
      done
      wait
      python -m leggedrl.studies parallelism "$OUT/runs/$group" --out "$OUT/study_$group" 2>&1 | tail -n 30 \
        | tee -a "$log" ;;
    bf16_flat)  # issue 18: the bf16 update would lift 16384 robots on an H100 to the 1.5 M target, if it learns alike
      compare bf16_flat a1 "${FLAT_ITERS:-300}" 4 "${BF16_SEEDS:-0 1}" "fp32=;bf16=algo.update.autocast=bf16" flat ;;
    bf16_rough)
      compare bf16_rough a1 "${ROUGH_ITERS:-1500}" 4 "${BF16_ROUGH_SEEDS:-2 3}" "fp32=;bf16=algo.update.autocast=bf16" ;;
    bench_bf16)
      box "$(phase_s bench_bf16)" python benchmarks/throughput.py --num-envs ${BF16_ENVS:-16384} --steps 50 terrain=flat \
        --variant bf16=algo.update.autocast=bf16 $EXTRA 2>&1 | tee -a "$log" ;;
    train_flat) train "a1_flat${TAG:+_$TAG}" "${FLAT_ITERS:-300}" robot=a1 terrain=flat ;;
    train_rough) train "a1_rough${TAG:+_$TAG}" "${ROUGH_ITERS:-1500}" robot=a1 terrain=rough ;;
    distill)
      local t_iters=${TEACHER_ITERS:-1500} s_iters=${STUDENT_ITERS:-500} teacher student who run
      # each stage only once the one before is whole
      train "a1_rough_teacher${TAG:+_$TAG}" "$t_iters" +preset=teacher robot=a1 terrain=rough
      teacher=$(whole_run "a1_rough_teacher${TAG:+_$TAG}" "$t_iters") \
        || { echo "distill: the teacher has not reached iteration $t_iters yet: run the phase again" | tee -a "$log"; return 0; }
      train "a1_rough_student${TAG:+_$TAG}" "$s_iters" +distill=student \
        "distill.teacher_checkpoint=${teacher}model_$t_iters.pt" robot=a1 terrain=rough
      student=$(whole_run "a1_rough_student${TAG:+_$TAG}" "$s_iters") \
        || { echo "distill: the student has not reached iteration $s_iters yet: run the phase again" | tee -a "$log"; return 0; }
      for who in teacher student; do
        [ "$who" = teacher ] && run="${teacher}model_$t_iters.pt" || run="${student}model_$s_iters.pt"
        box "$(phase_s eval)" python -m leggedrl.evaluate checkpoint="$run" terrain=stairs_up \
          traversability.robots_per_tile=20 tracking.enabled=false out="$OUT/eval_$who${TAG:+_$TAG}" 2>&1 \
          | tail -n 20 | tee -a "$log"
      done
      python scripts/compare_traversability.py "$OUT/eval_teacher${TAG:+_$TAG}/traversability.csv" \
        "$OUT/eval_student${TAG:+_$TAG}/traversability.csv" --terrain stairs_up --up-to 0.15 2>&1 | tee -a "$log" ;;
    train_anymal_c)
      local iters=${ANYMAL_ITERS:-1500} run
      train "anymal_c_rough${TAG:+_$TAG}" "$iters" robot=anymal_c terrain=rough
      # the test only once the training is whole
      if run=$(whole_run "anymal_c_rough${TAG:+_$TAG}" "$iters"); then
        box "$(phase_s eval)" python -m leggedrl.evaluate checkpoint="${run}model_$iters.pt" terrain=rough \
          traversability.robots_per_tile=20 out="$OUT/eval_anymal_c_rough${TAG:+_$TAG}" 2>&1 | tail -n 60 | tee -a "$log"
        # and up the stairs backwards, which the policies climb far better than forwards (docs/results.md 18)
        box "$(phase_s eval)" python -m leggedrl.evaluate checkpoint="${run}model_$iters.pt" terrain=stairs_up \
          traversability.robots_per_tile=20 traversability.forward_command=-0.75 tracking.enabled=false \
          out="$OUT/eval_anymal_c_stairs_backwards${TAG:+_$TAG}" 2>&1 | tail -n 20 | tee -a "$log"
      fi ;;
    carry_out)
      # the warm phase's runs and the groups of CARRY_SKIP carry their metrics only: a lent machine returns 64 MiB
      # at most, and twelve ANYmal C checkpoints (~6 MiB each) with the logs did not come back whole (2026-12-25)
      local run newest group files=() skip=" warm ${CARRY_SKIP:-} " bytes
      for run in "$OUT"/runs/*/*/; do
        group=$(basename "$(dirname "$run")")
        [ -f "${run}metrics.jsonl" ] && files+=("${run#"$OUT"/}metrics.jsonl")
        [[ $skip == *" $group "* ]] && continue
        newest=$(ls "$run"model_*.pt 2>/dev/null | sed 's/.*model_\([0-9]*\)\.pt/\1/' | sort -n | tail -1)
        [ -n "$newest" ] && files+=("${run#"$OUT"/}model_$newest.pt")
      done
      if [ "${#files[@]}" -eq 0 ]; then echo "carry_out: no run under $OUT/runs" | tee -a "$log"; return 0; fi
      rm -f "$OUT"/carry.tar.part*
      tar -C "$OUT" -cf - "${files[@]}" | split -b 15m -d - "$OUT/carry.tar.part" \
        && ls -l "$OUT"/carry.tar.part* | tee -a "$log" && printf '  %s\n' "${files[@]}" | tee -a "$log"
      bytes=$(cat "$OUT"/carry.tar.part* | wc -c)
      [ "$bytes" -gt $((48 << 20)) ] && echo "carry_out: $((bytes >> 20)) MiB, more than a lent machine returns beside" \
        "the logs (64 MiB in all): CARRY_SKIP=\"GROUP ...\" leaves those groups' checkpoints behind" | tee -a "$log"
      return 0 ;;
    pack)  # written beside $OUT first: an archive growing inside the folder it packs would change under tar
      tar -C "$OUT" --exclude=bench_out.tar.gz --exclude='*.pt' -czf "$OUT.tar.gz.tmp" . \
        && mv "$OUT.tar.gz.tmp" "$OUT/bench_out.tar.gz" ;;
    *) echo "unknown phase '$1'; phases: tests bench_flat bench_rough bench_ccd_level bench_rand profile cold_start tf32 diagnose" \
         "ablate_critic ablate_rand ablate_timeout ablate_timeout_flat warm_anymal_c rough_seeds resume_check bf16_flat bf16_rough bench_bf16 parallelism parallelism_timing distill train_flat train_rough train_anymal_c pack carry_out" \
         | tee -a "$log"; return 2 ;;
  esac
}

status=0
for p in "${@:-tests bench_flat bench_rough profile}"; do
  for q in $p; do run_phase "$q" || status=$?; done
done
exit $status

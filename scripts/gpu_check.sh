#!/usr/bin/env bash
# The GPU check: one command, no arguments, everything under $OUT (or the folder given), done in under
# nine minutes. On a machine without CUDA it runs what can run and says "no CUDA device" for the rest.
#
#   scripts/gpu_check.sh [OUTDIR]
#
# Stages (each bounded by what is left of the budget, the whole stopped by 530 s):
#   1. h2r-eval doctor --no-speed                       -> doctor.txt
#   2. the tests marked gpu (CUDA against the CPU, DP/ACT/BC on CUDA, a cell on CUDA, the cache hit)
#                                                      -> gpu_tests.txt
#   3. bench/gpu.py: features/s, gradient steps/s, episode throughput, a paper-preset PushT DP run,
#      the estimated hours of every paper table       -> bench.txt, gpu.json
#   4. scripts/numerics_ops.py against the AMD EPYC reference hashes, on this host's CPU (2 threads),
#      native and portable                             -> numerics.txt
# Environment: GPU_CHECK_PRESET (paper | smoke; default paper with CUDA, smoke without), GPU_CHECK_BUDGET (seconds; default 530),
# PYTHON (default: .venv/bin/python where it exists, else python3).
set -u
cd "$(dirname "$0")/.."
out="${1:-${OUT:-gpu-check}}"
mkdir -p "$out"
budget="${GPU_CHECK_BUDGET:-530}"
py="${PYTHON:-}"
if [ -z "$py" ]; then
  if [ -x .venv/bin/python ]; then py=.venv/bin/python; else py=python3; fi
fi
if "$py" -c "import torch, sys; sys.exit(0 if torch.cuda.is_available() else 1)" 2>/dev/null; then
  cuda=1; preset="${GPU_CHECK_PRESET:-paper}"
else  # the paper's sizes take hours on a CPU: the same stages at toy sizes
  cuda=0; preset="${GPU_CHECK_PRESET:-smoke}"
fi
export MUJOCO_GL="${MUJOCO_GL:-egl}" PYTHONUNBUFFERED=1
start=$(date +%s)
left() { echo $(( budget - ($(date +%s) - start) )); }
status=0

stage() {  # stage NAME SECONDS LOGFILE COMMAND...: run with a time limit, tee to the log, note the outcome
  local name="$1" limit="$2" log="$3"; shift 3
  if [ "$limit" -le 5 ]; then
    echo "[gpu_check] $name: skipped (no time left in the ${budget}s budget)" | tee -a "$out/summary.txt"
    return
  fi
  echo "[gpu_check] $name (up to ${limit}s)"
  timeout --kill-after=5 "$limit" "$@" > "$out/$log" 2>&1
  local rc=$?
  tail -n 40 "$out/$log"
  if [ $rc -eq 124 ] || [ $rc -eq 137 ]; then
    echo "[gpu_check] $name: stopped at its ${limit}s limit" | tee -a "$out/summary.txt"
  elif [ $rc -ne 0 ]; then
    echo "[gpu_check] $name: FAILED (exit $rc; $out/$log)" | tee -a "$out/summary.txt"
    status=1
  else
    echo "[gpu_check] $name: ok ($(( $(date +%s) - start ))s so far)" | tee -a "$out/summary.txt"
  fi
}

: > "$out/summary.txt"
if [ "$cuda" = 1 ]; then
  echo "[gpu_check] CUDA: $("$py" -c 'import torch; print(torch.cuda.get_device_name(0))')" | tee -a "$out/summary.txt"
else
  echo "[gpu_check] no CUDA device: the CUDA stages say so and the rest runs on the CPU" | tee -a "$out/summary.txt"
fi
stage doctor 60 doctor.txt "$py" -m h2r_eval.cli doctor --no-speed
stage "gpu tests" "$(( $(left) < 150 ? $(left) : 150 ))" gpu_tests.txt \
  "$py" -m pytest -q -rs -m gpu -p no:cacheprovider tests/eval/test_gpu.py
bench_limit=$(( $(left) - 60 ))
stage bench "$bench_limit" bench.txt "$py" bench/gpu.py --preset "$preset" --budget "$(( bench_limit - 20 ))" --out "$out"
export GPU_CHECK_PY="$py"
stage "numerics on this host's CPU" "$(( $(left) - 5 ))" numerics.txt bash -c '
  for mode in native portable; do
    H2R_NUMERICS=$mode H2R_TORCH_THREADS=2 "$GPU_CHECK_PY" scripts/numerics_ops.py \
      --compare "scripts/data/numerics-amd-epyc-$mode.json" || exit 1
  done' 
echo "[gpu_check] preset $preset; done in $(( $(date +%s) - start ))s; files in $out"
cat "$out/summary.txt"
exit $status

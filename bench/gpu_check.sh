#!/usr/bin/env bash
# One short GPU check of the MuJoCo Warp backend (docs/installation.md), to run as-is on a machine with a CUDA GPU:
#   1. env-steps/s at 4096 and 16384 envs (bench/speed/sim_throughput.py --backend warp --device cuda)
#   2. ~50 PPO iterations at 4096 envs (train.py --backend warp --device cuda), for the iteration time
# Results go to $RESULTS (default: $OUT/gpu_check.txt if $OUT is set, else bench/gpu_check.txt).
# Installs nothing when mujoco-warp, warp-lang and a CUDA torch are already importable. Each stage has its own
# timeout, so a stuck stage cannot eat the whole GPU lease; the first stage includes the CUDA JIT of the kernels.
set -uo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python}
if [ -x .venv/bin/python ] && [ -z "${PYTHON:-}" ]; then PY=.venv/bin/python; fi
RESULTS=${RESULTS:-${OUT:+$OUT/gpu_check.txt}}
RESULTS=${RESULTS:-bench/gpu_check.txt}
mkdir -p "$(dirname "$RESULTS")"
export OMP_WAIT_POLICY=PASSIVE
log() { echo "$*" | tee -a "$RESULTS"; }

: > "$RESULTS"
log "# omninet GPU check $(date -u +%Y-%m-%dT%H:%M:%SZ)"
log "# $(nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader 2>/dev/null || echo 'nvidia-smi: n/a')"
if ! "$PY" -c "import mujoco_warp, warp" 2>/dev/null; then
    log "# mujoco_warp missing: installing (needs network)"
    "$PY" -m pip install -q "mujoco-warp==4.0.0" "warp-lang==1.19.0" "mujoco==4.0.0" 2>&1 | tail -3 | tee -a "$RESULTS"
fi
"$PY" - <<'EOF' 2>&1 | tee -a "$RESULTS"
import importlib.metadata as md, torch
print("# versions:", {p: md.version(p) for p in ("torch", "mujoco", "mujoco-warp", "warp-lang")})
print("# cuda:", torch.cuda.is_available(), torch.cuda.get_device_name(0) if torch.cuda.is_available() else "")
EOF

run() {  # run <timeout_s> <label> <command...>
    local t=$1 label=$2; shift 2
    log "## $label: $*"
    local t0=$SECONDS
    timeout "$t" "$@" 2>&1 | tail -n 40 | tee -a "$RESULTS"
    log "## $label: exit ${PIPESTATUS[0]} after $((SECONDS - t0)) s"
}

run 240 "throughput-4096 (includes JIT)" "$PY" bench/speed/sim_throughput.py --backend warp --device cuda \
    --num-envs 4096 --warmup 20 --steps 50
run 120 "throughput-16384" "$PY" bench/speed/sim_throughput.py --backend warp --device cuda \
    --num-envs 16384 --warmup 10 --steps 30
run 230 "train-4096x50" "$PY" train.py --task jump --num-envs 4096 --max-iterations 50 --device cuda \
    --backend warp --run-name gpu_check
log "# done"

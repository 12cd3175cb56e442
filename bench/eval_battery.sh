#!/usr/bin/env bash
# The jump policy's evaluation battery: the command files behind a model card's headline, one run each.
#
#   bash bench/eval_battery.sh OUT_DIR --checkpoint RUN/model_2999.pt [evaluate flags ...]
#   bash bench/eval_battery.sh OUT_DIR --policy robots/go2/policies/jump.onnx --motor unitree
#
# Writes OUT_DIR/<name>/eval.{json,md} for: omni (bench/eval_commands_omni.json, 10 trials, seeds 10000+),
# long (eval_commands_long.json, 10 trials), wide (eval_commands_wide.json, 30 trials, seeds 30000+), far
# (eval_commands_far.json, 10 trials), stand (--script stand, 10 trials, seeds 10000 / 30000 / 50000) and demo
# (--script paper --controller, 10 trials; demo30: 30 more from seed 30000) and rough (eval_commands_rough.json on
# 4 and 8 cm bumps, 10 trials). All use the authors' terminations (no calf contact) like training.
# Set BATTERY="omni wide" to run a subset. Summaries: python bench/eval/results_table.py OUT_DIR/<name>/eval.json.
set -euo pipefail

if [[ $# -lt 2 ]]; then
    echo "usage: bash bench/eval_battery.sh OUT_DIR (--checkpoint PATH | --policy X.onnx) [evaluate flags ...]" >&2
    exit 2
fi
out=$1
shift
here=$(cd "$(dirname "$0")" && pwd)
python=${PYTHON:-python}
parts=${BATTERY:-"omni long wide far stand demo demo30 rough"}
mkdir -p "$out"

run() {
    local name=$1
    shift
    echo "[battery] $name: $*" >&2
    local start=$SECONDS
    "$python" -m omninet_rl.evaluate "$@" --terminations authors --no-plots --out "$out/$name" > "$out/$name.log" 2>&1 \
        || { echo "[battery] $name failed: see $out/$name.log" >&2; return 1; }
    echo "[battery] $name done in $((SECONDS - start)) s" >&2
}

for part in $parts; do
    case $part in
        omni) run omni "$@" --commands "$here/eval_commands_omni.json" --trials 10 ;;
        long) run long "$@" --commands "$here/eval_commands_long.json" --trials 10 ;;
        wide) run wide "$@" --commands "$here/eval_commands_wide.json" --trials 30 --eval-seed 30000 ;;
        far) run far "$@" --commands "$here/eval_commands_far.json" --trials 10 ;;
        stand)
            for seed in 10000 30000 50000; do
                run "stand-$seed" "$@" --script stand --trials 10 --eval-seed "$seed"
            done ;;
        demo) run demo "$@" --script paper --controller --trials 10 ;;
        demo30) run demo-30000 "$@" --script paper --controller --trials 30 --eval-seed 30000 ;;
        rough)
            for bump in 0.04 0.08; do
                run "rough-$bump" "$@" --commands "$here/eval_commands_rough.json" --trials 10 --terrain rough \
                    --roughness "$bump"
            done ;;
        *) echo "[battery] unknown part '$part' (omni long wide far stand demo demo30 rough)" >&2; exit 2 ;;
    esac
done

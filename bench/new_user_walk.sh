#!/usr/bin/env bash
# A new user's first half hour, scripted: a fresh venv installed as the README says, the gymnasium habits
# (numpy actions, spaces, check_env, make_vec, render, close), Ctrl-C during training and --resume latest, and the
# README's play and evaluate commands (shortened with --steps / --trials). Exits non-zero at the first failure.
#
#     bash bench/new_user_walk.sh [WORKDIR]      # default: a fresh temporary folder
set -euo pipefail
REPO="$(cd "$(dirname "$0")/.." && pwd)"
WORK="${1:-$(mktemp -d)}"
mkdir -p "$WORK" && cd "$WORK"
step() { printf '\n== %s\n' "$*"; }

step "install (README): a fresh venv, torch, the package"
python3 -m venv venv
. venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q torch==2.13.0
python -m pip install -q -e "$REPO"

step "gymnasium habits"
python - <<'EOF'
import gymnasium as gym, numpy as np, torch
from gymnasium.utils.env_checker import check_env
import omninet_gym
from omninet_gym import make_env
from omninet_gym.render import RenderError
from omninet_gym.wrappers import SingleEnv

env = gym.make("OmniJump-Go2-v0", num_envs=4)
obs, _ = env.reset(seed=0)
u = env.unwrapped
assert u.observation_space.contains({k: v.numpy() for k, v in obs.items()}), "reset() outside observation_space"
obs, r, term, trunc, _ = env.step(np.clip(env.action_space.sample(), -1, 1))   # numpy actions
print("step with numpy actions:", tuple(r.shape), "single spaces:", u.single_observation_space["policy"].shape,
      u.single_action_space.shape)
env.close()
try:
    env.step(np.zeros((4, 12), np.float32))
    raise SystemExit("a closed env still steps")
except RuntimeError as e:
    print("closed:", e)
check_env(SingleEnv(make_env("jump", "go2", num_envs=1)), skip_render_check=True)
print("check_env: passed on omninet_gym.wrappers.SingleEnv")
venv = gym.make_vec("OmniJump-Go2-v0", num_envs=3)
o, _ = venv.reset(seed=1)
assert venv.observation_space.contains(o)
venv.step(np.zeros((3, 12), np.float32))
venv.close()
print("make_vec:", type(venv).__name__)
try:
    frame = gym.make("OmniJump-Go2-v0", num_envs=1, render_mode="rgb_array").render()
    print("render:", frame.shape)
except RenderError as e:
    print("render: no offscreen GL here, and the error says so:", str(e)[:100], "...")
EOF

step "train (README), then Ctrl-C during training, then --resume latest"
python "$REPO/train.py" --task jump --robot go2 --num-envs 64 --max-iterations 3 2>&1 | tail -2
python "$REPO/train.py" --task jump --robot go2 --num-envs 64 --max-iterations 200 --recipe none \
    > ctrlc.log 2>&1 &
pid=$!
until grep -q "Learning iteration 1/" ctrlc.log 2>/dev/null; do sleep 1; kill -0 $pid 2>/dev/null || break; done
kill -INT $pid
set +e; wait $pid; rc=$?; set -e
tail -1 ctrlc.log
[ "$rc" -eq 130 ] || { echo "Ctrl-C exit status $rc, expected 130"; exit 1; }
grep -q "SIGINT: stopped after iteration" ctrlc.log
python "$REPO/train.py" --task jump --robot go2 --num-envs 64 --max-iterations 1 --recipe none --resume latest \
    2>&1 | tail -1

step "play and evaluate (README), shortened"
python "$REPO/play.py" --height 0.60 --rerun save up.rrd --steps 150 | tail -3
python "$REPO/play.py" --vx 1.5 --height 0.55 --rerun save forward.rrd --steps 150 | tail -1
python "$REPO/play.py" --vy 0.8 --height 0.50 --rerun save side.rrd --steps 150 | tail -1
python "$REPO/play.py" --yaw-rate 3.5 --height 0.50 --rerun save turn.rrd --steps 150 | tail -1
ls -la up.rrd forward.rrd side.rrd turn.rrd
python -m omninet_rl.evaluate --commands "$REPO/bench/eval_commands_omni.json" --trials 2 --out eval | tail -2

step "walk passed ($WORK)"

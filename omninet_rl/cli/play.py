"""Watch and measure an OmniNet policy in MuJoCo: rerun recording, optional video, the paper's jump metrics.

    python play.py --agent zero --rerun save zero.rrd --steps 200          # no policy needed
    python play.py --checkpoint latest --height 0.66 --vx 1.0 --rerun serve  # web viewer on localhost:9090
    python play.py --policy logs/jump-go2/<run>/exported/policy.onnx --script demo --rerun save demo.rrd
    python play.py --controller --trot-checkpoint latest --script walk-jump   # trot <-> jump switching (Fig. 8)
    python play.py --checkpoint latest --eval --trials 5                      # eval.json + eval.md + PNGs

With ``--agent trained`` (the default) and neither ``--checkpoint`` nor ``--policy``, the policy shipped in the robot
package (``robots/<robot>/policies/*.onnx`` + ``.json``) is used if there is one. Commands outside the ranges the
policy was trained on run, with a warning that they are extrapolation. At the end the paper's jump metrics (success
rate, apex, max speed, feet tuck, aerial time, distances, yaw, peak torques, estimator RMSE) are printed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

if "--video" in sys.argv:  # MuJoCo picks its GL backend when it is imported (below): offscreen EGL for videos
    os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import torch

from omninet_gym import make_cfg, make_env
from omninet_gym.utils.torch_ops import normalize_device
from omninet_rl.deploy.controller import ControlLoop, DirectLoop
from omninet_rl.deploy.policy import (
    PolicyError,
    find_shipped,
    load_agent,
    motor_for,
    require_compatible,
    trained_ranges,
)
from omninet_rl.evaluation import (
    CommandChecker,
    EvalCfg,
    EvalCommand,
    Trace,
    add_eval_args,
    default_out,
    default_ranges,
    eval_env_cfg,
    evaluate,
    parse_commands,
)
from omninet_rl.evaluation.commands import SCRIPTS, STAND, CommandSource, load_script
from omninet_rl.evaluation.console import print_metrics, print_segments
from omninet_rl.evaluation.rollout import rollout
from omninet_rl.overrides.flags import config_overrides
from omninet_rl.viz.recording import RerunLogger
from omninet_rl.viz.video import VideoError, VideoRecorder


# -- CLI --------------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0],
                                epilog="docs/evaluation.md has the details.",
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    src = p.add_argument_group("policy")
    src.add_argument("--checkpoint", default=None, metavar="PATH|latest",
                     help="checkpoint file (model_<it>.pt), run folder, or latest (newest under logs/<task>-<robot>)")
    src.add_argument("--policy", default=None, metavar="X.onnx", help="exported ONNX policy (its JSON beside it)")
    src.add_argument("--agent", default="trained", choices=("trained", "zero", "random"),
                     help="trained (default), zero actions, or uniform random actions (checks an MDP, no policy)")
    src.add_argument("--task", default="jump", choices=("jump", "trot"), help="env task and policy kind")
    src.add_argument("--robot", default="go2", choices=("go2", "aliengo"))
    src.add_argument("--log-root", default="logs", metavar="DIR", help="where --checkpoint latest looks (logs)")
    cmd = p.add_argument_group("commands")
    cmd.add_argument("--height", type=float, default=None, help="height command [m] (default: 0.66 jump, 0.32 trot)")
    cmd.add_argument("--vx", type=float, default=None, help="forward velocity command [m/s] (default 0)")
    cmd.add_argument("--vy", type=float, default=None, help="lateral velocity command [m/s] (default 0)")
    cmd.add_argument("--yaw-rate", type=float, default=None, help="yaw-rate command [rad/s] (default 0)")
    cmd.add_argument("--script", nargs="?", const="demo", default=None, metavar="NAME|FILE.json",
                     help=f"timed command sequence instead of fixed commands: {', '.join(SCRIPTS)} "
                     "(default demo: stand, forward jump, side jump, 270 deg yaw jump) or a JSON list of segments")
    run = p.add_argument_group("run")
    run.add_argument("--num-envs", type=int, default=1, metavar="N", help="robots simulated (default 1)")
    run.add_argument("--steps", type=int, default=None, metavar="K",
                     help="control steps at 50 Hz (default: the script's length, else 500)")
    run.add_argument("--seed", type=int, default=7, help="env seed (default 7)")
    run.add_argument("--terrain", default="flat", choices=("flat", "rough"))
    run.add_argument("--controller", action="store_true",
                     help="deploy-time controller: jump policy + trot policy + jump->stand state machine")
    run.add_argument("--trot-policy", default=None, metavar="X.onnx", help="trot policy for --controller")
    run.add_argument("--trot-checkpoint", default=None, metavar="PATH|latest", help="trot checkpoint for --controller")
    out = p.add_argument_group("output")
    out.add_argument("--rerun", nargs="+", default=None, metavar=("MODE", "PATH"),
                     help="save PATH.rrd | spawn (native viewer) | serve (web viewer on localhost, headless machines)")
    out.add_argument("--web-port", type=int, default=9090, help="--rerun serve: web viewer port (9090)")
    out.add_argument("--grpc-port", type=int, default=9876, help="--rerun serve: data port (9876)")
    out.add_argument("--serve-seconds", type=float, default=None, metavar="S",
                     help="--rerun serve: keep serving S seconds after the run (default: until Ctrl-C)")
    out.add_argument("--video", default=None, metavar="OUT.mp4|OUT.gif",
                     help="MuJoCo offscreen video of env 0 (EGL or OSMesa; mp4 needs imageio + imageio-ffmpeg)")
    out.add_argument("--camera", default="side", choices=("side", "front", "track"),
                     help="video camera: side (default) or front follow the base at a fixed height, so a jump is seen "
                          "rising against the ground grid; track follows the base in 3-D")
    out.add_argument("--eval", action="store_true",
                     help="run the evaluation (K trials per command, eval.json + eval.md + PNGs) instead of playing")
    add_eval_args(p)
    return p


def has_display() -> bool:
    """A native window can open: an X or Wayland display on Linux (macOS and Windows always have one)."""
    if sys.platform != "linux":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def parse_rerun(values: list[str] | None) -> tuple[str | None, str | None]:
    """``--rerun`` values -> (mode, path); raises ValueError with the usage."""
    if not values:
        return None, None
    mode, rest = values[0], values[1:]
    if mode == "save":
        if len(rest) != 1:
            raise ValueError("--rerun save needs exactly one file name: --rerun save run.rrd")
        if not rest[0].endswith(".rrd"):
            raise ValueError(f"--rerun save writes a .rrd file, got {rest[0]}")
        return mode, rest[0]
    if mode in ("spawn", "serve"):
        if rest:
            raise ValueError(f"--rerun {mode} takes no file name")
        if mode == "spawn" and not has_display():
            raise ValueError("--rerun spawn opens a native viewer window, but there is no display (DISPLAY / "
                             "WAYLAND_DISPLAY unset); use --rerun serve (web viewer) or --rerun save run.rrd")
        return mode, None
    raise ValueError(f"unknown --rerun mode {mode!r}; use save PATH.rrd, spawn or serve")


def fail(msg: str) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return 2


def resolve_trot(args: argparse.Namespace) -> Any | None:
    """The trot policy of ``--controller``: flags, else a shipped one, else None (the jump policy stands)."""

    if args.agent != "trained":
        return load_agent(args.agent, seed=args.seed + 1)
    if args.trot_policy or args.trot_checkpoint:
        return load_agent("trained", robot=args.robot, task="trot", checkpoint=args.trot_checkpoint,
                          policy=args.trot_policy, log_root=args.log_root)
    if find_shipped(args.robot, "trot") is not None:
        return load_agent("trained", robot=args.robot, task="trot")
    return None


def main(argv: list[str] | None = None) -> int:
    """Parse, build, run; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        rerun_mode, rerun_path = parse_rerun(args.rerun)

        normalize_device(args.device)
    except ValueError as e:
        return fail(str(e))
    if args.num_envs < 1:
        return fail("--num-envs must be >= 1")
    if args.steps is not None and args.steps < 1:
        return fail("--steps must be >= 1")
    flags = {"vx": args.vx, "vy": args.vy, "yaw_rate": args.yaw_rate, "height": args.height}
    if args.script is not None and any(v is not None for v in flags.values()):
        return fail("pass either fixed command flags (--height/--vx/--vy/--yaw-rate) or --script, not both")
    if args.controller and args.task != "jump":
        return fail("--controller drives a jump policy (--task jump) and a trot policy "
                    "(--trot-policy/--trot-checkpoint)")



    torch.set_num_threads(1)
    try:
        agent = load_agent(args.agent, robot=args.robot, task=args.task, checkpoint=args.checkpoint,
                           policy=args.policy, seed=args.seed, log_root=args.log_root)
        trot = resolve_trot(args) if args.controller else None
    except PolicyError as e:
        return fail(str(e))
    if args.eval:
        return run_eval(args, agent, trot, flags)
    try:
        return play(args, agent, trot, flags, rerun_mode, rerun_path)
    except PolicyError as e:
        return fail(str(e))


def run_eval(args: argparse.Namespace, agent: Any, trot: Any, flags: dict[str, float | None]) -> int:
    """``--eval``: the evaluation of :mod:`omninet_rl.evaluate` with this policy."""

    try:
        if any(v is not None for v in flags.values()):
            h = flags["height"] if flags["height"] is not None else 0.66
            commands = [EvalCommand("custom", vx=flags["vx"] or 0.0, vy=flags["vy"] or 0.0,
                                    yaw_rate=flags["yaw_rate"] or 0.0, height=h)]
        else:
            commands = parse_commands(args.commands)
        cfg = EvalCfg.from_args(args)
        out = Path(args.out) if args.out else default_out(args.task, args.robot)
        evaluate(agent, args.task, args.robot, commands, cfg, out, trot_agent=trot)
    except (PolicyError, ValueError) as e:
        return fail(str(e))
    print(f"[play] evaluation written to {out}/eval.json, eval.md and PNGs")
    return 0


def play(args: argparse.Namespace, agent: Any, trot: Any, flags: dict[str, float | None], rerun_mode: str | None,
         rerun_path: str | None) -> int:
    """The play loop."""

    env = make_env(args.task, args.robot, num_envs=args.num_envs, seed=args.seed, device=args.device,
                   cfg=eval_env_cfg(args.task, args.robot, args.terrain, randomize=False,
                                    motor=motor_for(agent, args.motor), env_fields=config_overrides(args, "env")))
    try:
        info = env.deployment_info()
        require_compatible(agent, info, args.task)
        if trot is not None:
            require_compatible(trot, info, None, role="trot policy")
        dt = env.step_dt
        if args.script is not None:
            try:
                source = CommandSource(script=load_script(args.script), dt=dt)
            except ValueError as e:
                return fail(str(e))
        else:
            h = flags["height"] if flags["height"] is not None else (0.66 if args.task == "jump" else STAND)
            source = CommandSource(np.array([flags["vx"] or 0.0, flags["vy"] or 0.0, flags["yaw_rate"] or 0.0, h]))
        steps = args.steps or source.num_steps or 500
        cc = make_cfg(args.task, args.robot).commands
        checker = CommandChecker(trained_ranges(agent, default_ranges(args.task, args.robot)), cc.jump_min_height,
                                 cc.stand_height)
        if args.controller:
            loop: Any = ControlLoop(env, agent, trot)
            if trot is None:
                print("[play] controller: no trot policy (--trot-policy/--trot-checkpoint, none shipped): the jump "
                      "policy also stands and walks, with the stand height command")
            if not agent.has_estimator:
                print(f"[play] controller: agent {agent.name} has no estimator (NaN h_est): it never switches")
        else:
            loop = DirectLoop(env, agent)
        viz = video = None
        if rerun_mode:

            viz = RerunLogger(env, rerun_mode, rerun_path, controller=args.controller, web_port=args.web_port,
                              grpc_port=args.grpc_port)
            if viz.url:
                print(f"[play] rerun web viewer: {viz.url}", flush=True)
        if args.video:

            try:
                video = VideoRecorder(env, args.video, camera=args.camera)
            except VideoError as e:
                return fail(f"--video: {e}")
        print(f"[play] {agent.name} | {args.task}-{args.robot} | {args.num_envs} env(s) | {steps} steps "
              f"({steps * dt:.1f} s) | terrain {args.terrain}" + (" | controller" if args.controller else ""),
              flush=True)
        trace = Trace(args.num_envs, dt)
        state: dict[str, Any] = {"label": None, "msgs": [], "labels": []}

        def command_at(k: int) -> np.ndarray:
            cmd, lab = source.at(k)
            user = np.tile(cmd, (args.num_envs, 1))
            state["msgs"] = checker.check(user, warn=False)
            for m in state["msgs"]:
                print(f"warning: {m}", file=sys.stderr, flush=True)
            if viz is not None and lab != state["label"]:
                viz.set_step(k)
                viz.event(f"script: {lab} {np.round(cmd, 2).tolist()}")
            state["label"] = lab
            state["labels"].append(lab)
            return user

        def before_step(k: int, d: Any, user: np.ndarray) -> None:
            if viz is not None:
                viz.log_step(k, d, user, state["msgs"])
            if video is not None:
                video.add()

        def on_done(ids: np.ndarray, term: np.ndarray) -> None:
            if viz is not None:
                viz.reset_trails(ids)
                viz.event(f"env(s) {ids.tolist()} {'terminated' if term.any() else 'truncated'}: new episode",
                          level="WARN")

        t0 = time.time()
        result = rollout(env, loop, command_at, steps, trace, keep_going=True, before_step=before_step,
                         on_done=on_done)
        terminations = result.num_terminations
        wall = time.time() - t0
        print(f"[play] ran {steps} steps in {wall:.1f} s ({steps / max(wall, 1e-9):.0f} steps/s)")
        metrics = print_metrics(trace, env, terminations, args.controller, agent)
        if args.script is not None and metrics.get("jumps"):
            print_segments(metrics["jumps"], state["labels"])
        if video is not None:
            print(f"[play] video: {video.close()} ({video.frames} frames)")
        if viz is not None:
            viz.close()
            if rerun_path:
                print(f"[play] rerun recording: {rerun_path} (open with: rerun {rerun_path})")
            if rerun_mode == "serve":
                serve_forever(viz.url, args.serve_seconds)
        return 0
    finally:
        env.close()


def serve_forever(url: str | None, seconds: float | None) -> None:
    """Keep the process (and with it the served recording) alive."""
    print(f"[play] serving the recording at {url}" + (f" for {seconds:g} s" if seconds else " (Ctrl-C to stop)"),
          flush=True)
    end = time.time() + seconds if seconds else float("inf")
    try:
        while time.time() < end:
            time.sleep(min(0.5, max(0.0, end - time.time())))
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    raise SystemExit(main())

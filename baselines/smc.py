"""Reproduce Section 5.1 of the paper: the sliding-mode controller on the circle, in WMRTrack-v0 (pymunk robot,
DC motors under PI at 100 Hz) and on the ideal kinematic model (7) with perfect actuators.

    python baselines/smc.py                       # the paper's scenario, figures and metrics in out/smc/
    python baselines/smc.py --controller kanayama --seconds 30 --out out/kanayama
    python baselines/smc.py --controller mpc --out out/mpc     # nonlinear MPC (needs the mpc extra: CasADi)

Writes trajectory.png (Fig. 5), errors.png (Fig. 6), velocities.png (Fig. 7), wheels.png and metrics.json, and
prints a metrics table. The ideal-model run (perfect actuators) is made for the laws on the error state (smc,
kanayama); the MPC plans on the previewed reference and runs in the env only.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np

import wmr_gym  # noqa: F401  (registers the ids)
from wmr_gym.controllers import env_command_limits
from wmr_gym.controllers.registry import REGISTRY, controller_entry
from wmr_gym.envs.track import PAPER_INITIAL_ERROR, STARTS
from wmr_gym.experiments.cli import folder_argument, path_argument, real_number, whole_number
from wmr_gym.experiments.metrics import tracking_metrics
from wmr_gym.experiments.plots import save_figure
from wmr_gym.experiments.rollouts import EpisodeRecord, run_episode, simulate_ideal
from wmr_gym.model.disturbances import PRESETS
from wmr_gym.model.params import RobotParams
from wmr_gym.model.references import REFERENCES
from wmr_gym.registration import ENV_IDS


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="smc.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--controller", choices=list(REGISTRY), default="smc",
                        help="a registered controller (default smc: the paper's law and gains)")
    parser.add_argument("--seconds", type=real_number(0.0, 3600.0, low_open=True, unit="s"), default=20.0,
                        help="episode length in s (default 20; an hour at most)")
    parser.add_argument("--start", choices=STARTS, default="paper", help="initial state (default: the paper's)")
    parser.add_argument("--seed", type=whole_number(0), default=0, help="seed of the env (used by --start random)")
    parser.add_argument("--reference", choices=sorted(REFERENCES), default=None, help="default: the id's (circle)")
    parser.add_argument("--disturbance", choices=PRESETS, default=None, help="disturbance preset (default: the id's)")
    parser.add_argument("--env-id", default="WMRTrack-v0", help="registered id to run (default WMRTrack-v0)")
    parser.add_argument("--out", type=folder_argument, default=Path("out/smc"), help="folder for figures and metrics")
    parser.add_argument("--video", type=path_argument, default=None, help="also record the run to this .mp4 or .gif")
    parser.add_argument("--video-every", type=whole_number(1, 1000), default=4,
                        help="keep one frame in this many (default 4)")
    parser.add_argument("--video-shrink", type=whole_number(1, 64), default=1,
                        help="keep one pixel in this many (default 1)")
    args = parser.parse_args(argv)
    if args.env_id not in ENV_IDS:
        parser.error(f"--env-id must be a WMRTrack id, one of {list(ENV_IDS)}, got {args.env_id!r}")
    return args


def run(args: argparse.Namespace) -> dict:
    steps = int(round(args.seconds / RobotParams().control_dt_s))
    env_kwargs = {"max_episode_steps": steps}
    if args.reference is not None:
        env_kwargs["reference"] = args.reference
    if args.disturbance is not None:
        env_kwargs["disturbance"] = args.disturbance
    if args.video is not None:
        env_kwargs["render_mode"] = "rgb_array"
    env = gym.make(args.env_id, **env_kwargs)
    entry = controller_entry(args.controller)
    controller = entry.cls.for_env(env) if entry.planner else entry.build().with_limits(*env_command_limits(env))
    if args.video is not None:
        from gymnasium.wrappers import RenderCollection

        env = RenderCollection(env)
    record = run_episode(env, controller, seed=args.seed, options={"start": args.start})
    frames = env.render() if args.video is not None else []
    reference = env.unwrapped.reference
    initial_error = tuple(record.error[0])
    ideal = None
    if not entry.planner:  # the same law on the ideal kinematic model (7)
        ideal = simulate_ideal(entry.build(), reference, initial_error, args.seconds)
    env.close()

    args.out.mkdir(parents=True, exist_ok=True)
    metrics = {
        "scenario": {
            "env_id": args.env_id,
            "controller": args.controller,
            "reference": env.unwrapped.reference.name,
            "disturbance": env.unwrapped.disturbance_model.preset,
            "start": args.start,
            "seed": args.seed,
            "seconds": args.seconds,
            "initial_error": list(initial_error),
            "paper_initial_error": list(PAPER_INITIAL_ERROR),
        },
        "wmrtrack": tracking_metrics(record),
        "ideal_kinematic": None if ideal is None else tracking_metrics(ideal),
    }
    if hasattr(controller, "stats"):  # the MPC's solver: solves, fallbacks, solve time
        times = controller.stats["solve_times_s"]
        metrics["solver"] = {
            "solves": controller.stats["solves"],
            "fallbacks": controller.stats["fallbacks"],
            "median_solve_ms": 1e3 * float(np.median(times)),
            "p99_solve_ms": 1e3 * float(np.percentile(times, 99)),
        }
    (args.out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    title = textwrap.fill(
        f"{args.controller.upper()} on the {env.unwrapped.reference.name}, start '{args.start}', "
        f"disturbance '{env.unwrapped.disturbance_model.preset}' ({args.env_id})",
        width=60,
    )  # wrapped: a long id's title is not cut off
    plot_all(record, ideal, args.out, title)
    if args.video is not None:
        from wmr_gym.envs.render import save_video

        kept = len(frames[:: args.video_every])
        print(f"encoding {kept} frames to {args.video} (about {kept // 25 + 1} s) ...", flush=True)
        save_video(
            frames,
            args.video,
            fps=env.unwrapped.metadata["render_fps"],
            every=args.video_every,
            shrink=args.video_shrink,
        )
        print(f"wrote {args.video}", flush=True)
    print_table(metrics)
    if "solver" in metrics:
        print("solver: " + ", ".join(f"{key} {value:.4g}" for key, value in metrics["solver"].items()))
    print(f"wrote {args.out}/metrics.json and the figures there")
    return metrics


def plot_all(record: EpisodeRecord, ideal: EpisodeRecord | None, out: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # Fig. 5: the x-y plane
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(record.reference_pose[:, 0], record.reference_pose[:, 1], "k--", lw=1.5, label="reference")
    if ideal is not None:
        ax.plot(ideal.pose[:, 0], ideal.pose[:, 1], color="tab:orange", lw=1.2, label="ideal kinematic model (7)")
    ax.plot(record.pose[:, 0], record.pose[:, 1], color="tab:blue", lw=1.5, label="WMRTrack (motors, PI, pymunk)")
    ax.plot(*record.pose[0, :2], "o", color="tab:blue")
    ax.plot(*record.reference_pose[0, :2], "ks")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3, fontsize=8)  # below: never over the path
    ax.set_title(f"Motion in the x-y plane (Fig. 5)\n{title}", fontsize=10)
    save_figure(fig, out / "trajectory.png", dpi=120)

    # Fig. 6: the error states
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for i, (label, unit) in enumerate((("x_e", "m"), ("y_e", "m"), ("theta_e", "rad"))):
        if ideal is not None:
            axes[i].plot(ideal.time, ideal.error[:, i], color="tab:orange", lw=1.2, label="ideal kinematic model")
        axes[i].plot(record.time, record.error[:, i], color="tab:blue", lw=1.5, label="WMRTrack")
        axes[i].axhline(0.0, color="k", lw=0.6)
        axes[i].set_ylabel(f"{label} ({unit})")
        axes[i].grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"Error states (Fig. 6)\n{title}", fontsize=10)
    save_figure(fig, out / "errors.png", dpi=120)

    # Fig. 7: velocities, commanded and measured
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for i, (label, unit) in enumerate((("v", "m/s"), ("w", "rad/s"))):
        if ideal is not None:
            axes[i].plot(ideal.time[1:], ideal.command[1:, i], color="tab:orange", lw=1.0, label="ideal model")
        axes[i].plot(record.time[1:], record.command[1:, i], color="tab:green", lw=1.2, label="commanded (limited)")
        axes[i].plot(record.time, record.measured_velocity[:, i], color="tab:blue", lw=1.2, label="measured")
        axes[i].set_ylabel(f"{label} ({unit})")
        axes[i].grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"Velocities (Fig. 7)\n{title}", fontsize=10)
    save_figure(fig, out / "velocities.png", dpi=120)

    # The actuator layer
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for i, (side, color) in enumerate((("right", "tab:red"), ("left", "tab:purple"))):
        axes[0].plot(record.time, record.wheel_setpoints[:, i], "--", color=color, lw=1.0, label=f"{side} set-point")
        axes[0].plot(record.time, record.wheel_speeds[:, i], color=color, lw=1.3, label=f"{side} speed")
        axes[1].plot(record.time, record.voltages[:, i], color=color, lw=1.2, label=f"{side} voltage")
    axes[1].axhline(record.supply_voltage_v, color="k", lw=0.6, ls=":")
    axes[1].axhline(-record.supply_voltage_v, color="k", lw=0.6, ls=":", label="supply")
    axes[0].set_ylabel("wheel speed (rad/s)")
    axes[1].set_ylabel("voltage (V)")
    axes[1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=2)
    fig.suptitle(f"Wheel set-points, speeds and PI voltages\n{title}", fontsize=10)
    save_figure(fig, out / "wheels.png", dpi=120)


def print_table(metrics: dict) -> None:
    rows = metrics["wmrtrack"].keys()
    ideal = metrics["ideal_kinematic"] or {}
    print(f"{'metric':40s} {'WMRTrack':>14s} {'ideal (7)':>14s}")
    for key in rows:
        values = [metrics["wmrtrack"][key], ideal.get(key)]
        cells = ["never" if v is None else f"{v:14.5g}" for v in values]
        cells[1] = cells[1] if ideal else "-"
        print(f"{key:40s} {cells[0]:>14s} {cells[1]:>14s}")


def main(argv: list[str] | None = None) -> int:
    run(parse_args(argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())

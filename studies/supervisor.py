"""Choosing the safety supervisor's monitor on the validation set, and showing that its fallback recovers.

    python studies/supervisor.py                 # every shipped agent, seeds 0 and 1, 20 validation episodes a cell
    python studies/supervisor.py --quick         # CI's small mode: one agent, a few episodes

Three parts, all on validation env seeds (20000 onwards) and never on the test set (env seeds 1000-1009):

1. **Recovery under runaway** (the certificate by simulation). A runaway policy tracks with the fallback for a while
   and then drives a constant command, for each command of a grid of speeds and turn rates, on every reference of
   the validation cells. The supervisor with each candidate monitor hands control to the fallback when it trips;
   the runaway takes over again when it hands back. Recorded: every takeover state (the error state when the monitor
   tripped) and the worst position error after it. A candidate is safe when no robot is lost and the worst error
   stays below ``SAFE_MARGIN_M``.
2. **Interference.** Every agent runs unsupervised on the validation cells; each candidate monitor is replayed on
   the position errors of those episodes (a monitor that never trips leaves an episode unchanged, bit for bit). It
   must trip on every episode that was lost, before the loss; among those candidates the one with the fewest robots
   lost on the runaway grid is chosen, then the one that alters the fewest episodes that were not lost, the larger
   trip bound breaking ties. (No candidate keeps every runaway robot: on random_fast the reference runs at 0.32-0.36
   m/s against the nominal robot's 0.39 m/s top speed, and on one randomized robot of the grid the fallback alone,
   from its random start, reaches 0.88 m: 0.2 s of runaway there is not recoverable.)
3. **Confirmation.** The chosen monitor supervises every agent on the validation cells: lost episodes, takeovers
   and time under the fallback.

Writes selection.json and takeovers.png into --out (default a new out/supervisor-<time>; the committed ones are
benchmarks/results/supervisor/selection.json and docs/safety/takeovers.png, copied there; takeovers coloured by
the worst error after them), and prints the tables.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wmr_gym.envs.splits import VALIDATION_SEED  # noqa: E402
from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out, whole_number  # noqa: E402
from wmr_gym.experiments.progress import progress_bar  # noqa: E402
from wmr_gym.experiments.rollouts import run_vector_episodes  # noqa: E402
from wmr_gym.rl.policies import AGENTS, agent_seeds, load_policy, shipped_agents  # noqa: E402
from wmr_gym.rl.supervisor import DEFAULT_FALLBACK, Monitor, Supervised  # noqa: E402

SAFE_MARGIN_M = 0.9  # "safe": no grid robot lost and none past this error (the env loses the robot at 1 m)
STEPS = 2000  # 20 s
# the validation cells: the training distribution, and the kinds of reference the learned agents lose on
CELLS = {
    "random/none": ("WMRTrackRandom-v0", {"disturbance": "none"}),
    "random/randomized": ("WMRTrackRandom-v0", {"disturbance": "randomized"}),
    "random_fast/none": ("WMRTrackRandom-v0", {"reference": "random_fast", "disturbance": "none"}),
    "random_fast/randomized": ("WMRTrackRandom-v0", {"reference": "random_fast", "disturbance": "randomized"}),
    "random_reverse/none": ("WMRTrackRandom-v0", {"reference": "random_reverse", "disturbance": "none"}),
    "random_reverse/randomized": ("WMRTrackRandom-v0", {"reference": "random_reverse", "disturbance": "randomized"}),
    "circle_reverse/randomized": ("WMRTrackReverse-v0", {"disturbance": "randomized"}),
    "circle_tight/randomized": ("WMRTrack-v0", {"reference": "circle_tight", "disturbance": "randomized"}),
}
CANDIDATES = {
    "position 0.5 m": Monitor(trip_position_m=0.5, trip_growth_m=10.0),
    "position 0.6 m": Monitor(trip_position_m=0.6, trip_growth_m=10.0),
    "0.6 m, or 0.1 m growth in 0.5 s past 0.3 m": Monitor(trip_position_m=0.6),
    "0.6 m, or 0.05 m growth in 0.25 s past 0.3 m": Monitor(trip_position_m=0.6, trip_growth_m=0.05,
                                                            growth_window_steps=25),
    "0.7 m, or 0.05 m growth in 0.25 s past 0.3 m": Monitor(trip_position_m=0.7, trip_growth_m=0.05,
                                                            growth_window_steps=25),
    "0.6 m, or 0.05 m growth in 0.25 s past 0.4 m": Monitor(trip_position_m=0.6, watch_position_m=0.4,
                                                            trip_growth_m=0.05, growth_window_steps=25),
    "0.6 m, or 0.075 m growth in 0.25 s past 0.4 m": Monitor(trip_position_m=0.6, watch_position_m=0.4,
                                                             trip_growth_m=0.075, growth_window_steps=25),
    "0.65 m, or 0.05 m growth in 0.25 s past 0.45 m": Monitor(trip_position_m=0.65, watch_position_m=0.45,
                                                              trip_growth_m=0.05, growth_window_steps=25),
}  # fmt: skip
# the hand-back rules, on the trip rule chosen first (0.6 m, or 0.05 m growth in 0.25 s past 0.4 m): issue 40's
# runaway was handed the robot back after every hold and left it 0.36 m away over the last 5 s
_TRIP = {"trip_position_m": 0.6, "watch_position_m": 0.4, "trip_growth_m": 0.05, "growth_window_steps": 25}
_FREE = {"hold_growth": 1, "probation_position_m": 10.0, "lockout_takeovers": 0}
HAND_BACK = {
    "hand back after every hold (the first rule)": Monitor(**_TRIP, **_FREE),
    "hold doubling at every takeover": Monitor(**_TRIP, **{**_FREE, "hold_growth": 2}),
    "lock-out at the second takeover": Monitor(**_TRIP, **{**_FREE, "lockout_takeovers": 2}),
    "shadow actions within 0.1 for 0.5 s": Monitor(**_TRIP, **{**_FREE, "agreement_steps": 50}),
    "probation 0.15 m, lock-out at the second takeover": Monitor(**_TRIP, hold_growth=2, probation_position_m=0.15,
                                                                 lockout_takeovers=2),
    "probation 0.1 m, lock-out at the second takeover": Monitor(**_TRIP, hold_growth=2, probation_position_m=0.1,
                                                                lockout_takeovers=2),
}  # fmt: skip
# the hand-back rules whose cost to the agents is measured (a supervised validation pass each): the first rule, and
# the best of each kind on the runaway grid
CONFIRMED = ("hand back after every hold (the first rule)", "lock-out at the second takeover",
             "shadow actions within 0.1 for 0.5 s", "probation 0.1 m, lock-out at the second takeover")
CANDIDATES = {**{k: v for k, v in CANDIDATES.items() if v not in HAND_BACK.values()}, **HAND_BACK}
RUNAWAY_V = (-1.0, -0.5, 0.5, 1.0)  # normalised commands of the runaway grid
RUNAWAY_W = (-1.0, -0.25, 0.0, 0.25, 1.0)
RUNAWAY_AFTER_STEPS = (0, 300)  # runaway from the start, or after 3 s of tracking


class Runaway:
    """Robot i tracks with the fallback for ``after_steps`` control periods, then drives ``actions[i]`` (a
    normalised command) whenever it is given control."""

    def __init__(self, actions: np.ndarray, after_steps: int, fallback: str = DEFAULT_FALLBACK) -> None:
        self.actions = np.asarray(actions, dtype=np.float32)
        self.after_steps = after_steps
        self.tracker = load_policy(fallback)
        self.steps = 0
        self.name, self.env_kwargs, self.observed = "runaway", {}, "runaway"

    def bind(self, env):
        self.tracker.bind(env)
        self.steps = 0
        return self

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.steps += 1
        if self.steps <= self.after_steps:
            return self.tracker.predict(observation)
        return self.actions.copy(), state


def runaway_grid(monitor: Monitor, episodes: int) -> dict:
    """Part 1 for one monitor: takeover states, the worst error after a takeover, lost robots."""
    commands = np.array([(v, w) for v in RUNAWAY_V for w in RUNAWAY_W], dtype=np.float32)
    takeovers, worst, lost, runs, last_5s = [], 0.0, 0, 0, []
    for env_id, kwargs in CELLS.values():
        for after in RUNAWAY_AFTER_STEPS:
            n = len(commands) * episodes
            policy = Supervised(Runaway(np.tile(commands, (episodes, 1)), after), monitor=monitor)
            records = run_vector_episodes(env_id, policy, VALIDATION_SEED, n, start="random", max_steps=STEPS,
                                          **kwargs)  # fmt: skip
            for record in records:
                active = record.extra["fallback_active"]
                runs += 1
                lost += record.terminated
                last_5s.append(float(record.position_error[-500:].mean()) if not record.terminated else 1.0)
                starts = np.flatnonzero(active[1:] & ~active[:-1])  # sample k: the observation of the takeover
                for k in starts:
                    takeovers.append([*record.error[k].tolist(), float(record.position_error[k])])
                if len(starts):
                    worst = max(worst, float(record.position_error[starts[0] :].max()))
    return {"runs": runs, "lost": int(lost), "worst_error_after_takeover_m": worst, "takeovers": takeovers,
            "mean_error_last_5s_m": float(np.mean(last_5s)), "runs_within_2cm_last_5s": int(np.sum(np.array(last_5s)
                                                                                                 < 0.02))}  # fmt: skip


def replay(monitor: Monitor, errors: list[np.ndarray]) -> np.ndarray:
    """The first control period at which ``monitor`` would trip on each position-error series (-1: never)."""
    length = max(len(e) for e in errors)
    table = np.stack([np.pad(e, (0, length - len(e)), mode="edge") for e in errors])
    supervisor = Supervised(DEFAULT_FALLBACK, monitor=monitor)
    supervisor._reset(len(errors))
    first = np.full(len(errors), -1)
    for k in range(length):
        active = supervisor.monitor_step(table[:, k])
        first[(first < 0) & active] = k
    return first


def validation_runs(specs: list[tuple[str, int]], episodes: int, monitor: Monitor | None) -> list[dict]:
    """Every (agent, seed) on every validation cell, supervised by ``monitor`` or not: one row an episode (a
    progress bar with the time left on a terminal)."""
    rows = []
    bar = progress_bar(len(specs) * len(CELLS), "validation runs" + ("" if monitor is None else ", supervised"),
                       unit="cell")  # fmt: skip
    for agent, seed in specs:
        policy = load_policy(agent, seed=seed)
        runner = policy if monitor is None else Supervised(policy, monitor=monitor)
        for cell, (env_id, kwargs) in CELLS.items():
            bar.update(1)
            records = run_vector_episodes(env_id, runner, VALIDATION_SEED, episodes, start="random", max_steps=STEPS,
                                          **kwargs, **policy.env_kwargs)  # fmt: skip
            for k, record in enumerate(records):
                active = record.extra.get("fallback_active", np.zeros(1, dtype=bool))
                rows.append({"agent": agent, "seed": seed, "cell": cell, "episode": k, "lost": record.terminated,
                             "rms_m": float(np.sqrt(np.mean(record.position_error[1:] ** 2))),
                             "position_error": record.position_error,
                             "takeovers": int(np.sum(active[1:] & ~active[:-1])),
                             "fallback_s": float(np.sum(active[1:]) * record.dt)})  # fmt: skip
    bar.close()
    return rows


def _trip(monitor: Monitor) -> tuple:
    """A monitor's trip rule (what the hand-back rules share)."""
    return (monitor.trip_position_m, monitor.watch_position_m, monitor.trip_growth_m, monitor.growth_window_steps)


def confirm(agents: list[str], plain: list[dict], supervised: list[dict]) -> dict[str, dict]:
    """Per agent: episodes, lost without and with the supervisor, takeovers, time under the fallback and the mean
    RMS change where the unsupervised episode was not lost."""
    per_agent = {}
    for agent in agents:
        mine = [(p, s) for p, s in zip(plain, supervised, strict=True) if p["agent"] == agent]
        kept = [(p, s) for p, s in mine if not p["lost"]]
        per_agent[agent] = {
            "episodes": len(mine), "lost_unsupervised": sum(p["lost"] for p, _ in mine),
            "lost_supervised": sum(s["lost"] for _, s in mine), "takeovers": sum(s["takeovers"] for _, s in mine),
            "time_under_fallback_s": sum(s["fallback_s"] for _, s in mine),
            "mean_rms_change_where_not_lost_m": float(np.mean([s["rms_m"] - p["rms_m"] for p, s in kept]))
            if kept else 0.0,
        }  # fmt: skip
    return per_agent


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agents", nargs="+", help="shipped agents by name (default: every one)")
    parser.add_argument("--seeds", type=whole_number(1, 100), default=1,
                        help="the first N training seeds of each agent (default 1)")
    parser.add_argument("--episodes", type=whole_number(1, 10_000), default=20,
                        help="validation episodes a cell (default 20)")
    parser.add_argument("--reselect-trip", action="store_true",
                        help="choose the trip rule anew too (default: keep the first selection's, 0.6 m)")
    parser.add_argument("--quick", action="store_true", help="one agent, one seed, 2 episodes: the CI smoke mode")
    parser.add_argument("--out", type=folder_argument, default=None)
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("supervisor", ROOT)
    check_distinct(parser, "--agents", args.agents)
    import torch

    torch.set_num_threads(1)
    agents = args.agents or shipped_agents()
    unknown = [a for a in agents if a not in shipped_agents()]
    if unknown:
        parser.error(f"--agents: not shipped agents: {unknown} (the shipped ones: {shipped_agents()})")
    episodes, grid_episodes = (2, 1) if args.quick else (args.episodes, 2)
    if args.quick:
        agents = agents[:1]
    short = {a: len(agent_seeds(AGENTS / a)) for a in agents if len(agent_seeds(AGENTS / a)) < args.seeds}
    if short and not args.quick:
        parser.error(f"--seeds {args.seeds}: " + ", ".join(f"{a} has {n}" for a, n in short.items()))
    specs = [(a, s) for a in agents for s in agent_seeds(AGENTS / a)[: 1 if args.quick else args.seeds]]
    started = time.perf_counter()

    grid = {name: runaway_grid(monitor, grid_episodes) for name, monitor in CANDIDATES.items()}
    print(f"runaway grid: {time.perf_counter() - started:.0f} s", flush=True)
    plain = validation_runs(specs, episodes, None)
    print(f"unsupervised validation runs: {time.perf_counter() - started:.0f} s", flush=True)
    lost = np.array([r["lost"] for r in plain])
    candidates = {}
    for name, monitor in CANDIDATES.items():
        first = replay(monitor, [r["position_error"][:-1] for r in plain])
        g = grid[name]
        candidates[name] = {
            "monitor": asdict(monitor),
            "grid_runs": g["runs"], "grid_lost": g["lost"],
            "worst_error_after_takeover_m": g["worst_error_after_takeover_m"],
            "grid_mean_error_last_5s_m": g["mean_error_last_5s_m"],
            "grid_runs_within_2cm_last_5s": g["runs_within_2cm_last_5s"],
            "safe": g["lost"] == 0 and g["worst_error_after_takeover_m"] < SAFE_MARGIN_M,
            "lost_episodes_caught": int(np.sum(lost & (first >= 0))), "lost_episodes": int(lost.sum()),
            "altered_episodes_not_lost": int(np.sum(~lost & (first >= 0))), "episodes": len(plain),
        }  # fmt: skip
        missed = [f"{r['agent']} seed {r['seed']} {r['cell']} #{r['episode']}"
                  for r, f in zip(plain, first, strict=True) if r["lost"] and f < 0]  # fmt: skip
        candidates[name]["lost_episodes_missed"] = missed
    print("| monitor | grid: lost / worst error after takeover | grid: last 5 s mean (mm) / runs within 2 cm | lost "
          "caught | not-lost episodes altered |")
    print("|---|---|---|---|---|")
    for name, c in candidates.items():
        print(f"| {name} | {c['grid_lost']} of {c['grid_runs']} / {c['worst_error_after_takeover_m']:.3f} m | "
              f"{1000 * c['grid_mean_error_last_5s_m']:.1f} / {c['grid_runs_within_2cm_last_5s']} | "
              f"{c['lost_episodes_caught']} of {c['lost_episodes']} | {c['altered_episodes_not_lost']} of "
              f"{c['episodes'] - c['lost_episodes']} |", flush=True)  # fmt: skip
        if c["lost_episodes_missed"]:
            print(f"    missed: {c['lost_episodes_missed'][:10]}")
    eligible = [n for n, c in candidates.items() if c["lost_episodes_caught"] == c["lost_episodes"]]
    if not eligible:
        raise SystemExit("no candidate monitor catches every lost validation episode")
    # the trip rule: the fewest robots lost on the runaway grid, then the least interference, then the larger trip
    # bound (each under the default hand-back); reported, and kept as the first selection chose it (0.6 m, or 0.05 m
    # growth in 0.25 s past 0.4 m: ``_TRIP``) unless --reselect-trip, since every supervised result rests on it
    trip_rules = [n for n in eligible if n not in HAND_BACK or CANDIDATES[n] == Monitor(**_TRIP)]
    best_trip = min(trip_rules, key=lambda n: (candidates[n]["grid_lost"], candidates[n]["altered_episodes_not_lost"],
                                               -CANDIDATES[n].trip_position_m))  # fmt: skip
    trip_rule = best_trip if args.reselect_trip else next(n for n in trip_rules if CANDIDATES[n] == Monitor(**_TRIP))
    print(f"trip rule: {trip_rule} (by the selection rule on these runs: {best_trip})", flush=True)
    # the hand-back rule: each confirmed one supervises every agent on the validation cells; the fewest episodes
    # lost, then the least RMS cost to the agents where they were not lost (to 0.5 mm), then the runaway grid's
    # robots nearest the reference over the last 5 s
    same_trip = [n for n in CONFIRMED if n in eligible and _trip(CANDIDATES[n]) == _trip(CANDIDATES[trip_rule])]
    same_trip = same_trip or [trip_rule]  # no confirmed hand-back shares it: the trip rule's own (the default)
    confirmations = {}
    for name in same_trip if not args.quick else same_trip[-1:]:
        supervised = validation_runs(specs, episodes, CANDIDATES[name])
        confirmations[name] = confirm(agents, plain, supervised)
        cost = [a["mean_rms_change_where_not_lost_m"] for a in confirmations[name].values()]
        candidates[name]["validation_lost_supervised"] = sum(a["lost_supervised"] for a in confirmations[name].values())
        candidates[name]["validation_mean_rms_change_m"] = float(np.mean(cost))
        candidates[name]["validation_worst_rms_change_m"] = float(np.max(cost))
        print(f"supervised validation runs, {name}: {time.perf_counter() - started:.0f} s; lost "
              f"{candidates[name]['validation_lost_supervised']}, RMS change {1000 * np.mean(cost):+.2f} mm mean, "
              f"{1000 * np.max(cost):+.2f} mm worst agent", flush=True)  # fmt: skip
    chosen = min(confirmations, key=lambda n: (candidates[n]["validation_lost_supervised"],
                                               round(2000 * candidates[n]["validation_mean_rms_change_m"]),
                                               round(candidates[n]["grid_mean_error_last_5s_m"], 4)))  # fmt: skip
    per_agent = confirmations[chosen]
    result = {"validation_seed": VALIDATION_SEED, "episodes_per_cell": episodes, "cells": list(CELLS),
              "agents": [f"{a} seed {s}" for a, s in specs], "safe_margin_m": SAFE_MARGIN_M,
              "candidates": candidates, "trip_rule": trip_rule, "trip_rule_by_the_selection_rule": best_trip,
              "chosen": chosen,
              "chosen_monitor": asdict(CANDIDATES[chosen]),
              "confirmation": per_agent, "seconds": time.perf_counter() - started}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "selection.json").write_text(json.dumps(result, indent=2))
    print(f"chosen: {chosen}")
    print("\n| agent | lost unsupervised | lost supervised | takeovers | time under fallback (s) | RMS change (mm) |")
    print("|---|---|---|---|---|---|")
    for agent, a in per_agent.items():
        print(f"| {agent} | {a['lost_unsupervised']} / {a['episodes']} | {a['lost_supervised']} | {a['takeovers']} | "
              f"{a['time_under_fallback_s']:.1f} | {1000 * a['mean_rms_change_where_not_lost_m']:+.2f} |")  # fmt: skip
    plot_takeovers(grid[chosen]["takeovers"], args.out / "takeovers.png", chosen)
    print(f"wrote {args.out / 'selection.json'} and {args.out / 'takeovers.png'}")


def plot_takeovers(takeovers: list[list[float]], path: Path, name: str) -> None:
    """The takeover states of the runaway grid in the robot's frame (x_e, y_e), coloured by heading error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.array(takeovers).reshape(-1, 4)
    fig, ax = plt.subplots(figsize=(6, 5))
    points = ax.scatter(data[:, 0], data[:, 1], c=data[:, 2], s=6, cmap="twilight", vmin=-np.pi, vmax=np.pi)
    fig.colorbar(points, label="heading error at takeover (rad)")
    ax.set_xlabel("x_e at takeover (m)")
    ax.set_ylabel("y_e at takeover (m)")
    ax.set_aspect("equal")
    ax.set_title(f"runaway takeovers, monitor: {name}", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()

"""The distilled student's correction faded out near the reference: the fade chosen on validation seeds only.

    python studies/student_fade.py                    # seed 0 of mpc_student_kanayama, every candidate fade
    python studies/student_fade.py --seeds 0 1 --fades 0.01 0.02
    python studies/student_fade.py --seeds 0 1 2 --write-agent agents/pretrained/mpc_student_kanayama_faded
    python studies/student_fade.py --agent mpc_student_kanayama_ahead --law kanayama_tuned_ahead --seeds 0 \
        --fades 0.7 --out benchmarks/results/deployment/ahead \
        --write-agent agents/pretrained/mpc_student_kanayama_ahead_faded

The student on the tuned Kanayama law (agents/pretrained/mpc_student_kanayama) imitates the MPC's large
corrections well and its millimetre ones badly: at steady state its network leaves an offset, most of all on the
references outside its training range. ``ResidualControl``'s fade scales the correction by the position error's
distance from the reference (0 at the reference, 1 from ``fade_m`` on), so that near the reference the tuned
Kanayama law acts alone and far from it the correction does. This script runs the student with each candidate
``fade_m`` on the supervisor's validation cells (studies/supervisor.py: the training distribution and the kinds
of reference learned agents lose on, env seeds from 20000, never the test set's), from random starts (20 s: the RMS
error) and from near starts (10 s: the mean error over the last 5 s), against the tuned Kanayama law alone, and
writes results/deployment/fade_selection.json. The chosen fade is the one with the lowest mean of the two
normalised errors (each divided by the unfaded student's), an RMS error at most 1 % above the unfaded student's.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "studies"), str(ROOT / "benchmarks")]

from student_validation import measure_cells  # noqa: E402
from supervisor import CELLS  # noqa: E402

from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out, real_number, whole_number  # noqa: E402
from wmr_gym.rl.policies import load_policy  # noqa: E402

AGENT = "mpc_student_kanayama"
FADES = (None, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
RMS_TOLERANCE = 1.01  # the chosen fade's RMS error at most 1 % above the unfaded student's


def with_fade(policy, fade_m: float | None, fade_start_m: float = 0.0):
    """A copy of the SB3Policy ``policy`` whose residual fades over ``fade_m`` (None: no fade), to zero at
    ``fade_start_m``."""
    faded = copy.copy(policy)
    faded.residual = {**policy.residual, "fade_m": fade_m, "fade_start_m": fade_start_m if fade_m else 0.0}
    return faded


def measure(policy, episodes: int) -> dict[str, float]:
    """The two errors' means over the validation cells (each cell's mean over its ``episodes``)."""
    cells = measure_cells(policy, episodes).values()
    return {"rms_m": float(np.mean([c["rms_m"] for c in cells])),
            "last_5s_m": float(np.mean([c["last_5s_m"] for c in cells]))}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agent", default=AGENT, help=f"a shipped residual agent (default {AGENT})")
    parser.add_argument("--seeds", type=whole_number(0, 99), nargs="+", default=[0], help="training seeds (0)")
    parser.add_argument("--fades", type=real_number(0.0, 1.0, low_open=True, unit="m"), nargs="+",
                        help="candidate fade_m values (default 0.005 to 1, and none)")
    parser.add_argument("--law", default="kanayama_tuned",
                        help="the student's base law, measured alone beside it (default kanayama_tuned)")  # fmt: skip
    parser.add_argument("--fade-start-m", type=real_number(0.0, 0.5, unit="m"), default=0.0,
                        help="where every candidate fade reaches zero: below it the law acts alone (default 0)")
    parser.add_argument("--episodes", type=whole_number(1, 256), default=8, help="episodes a cell and start (8)")
    parser.add_argument("--out", type=folder_argument, default=None)
    parser.add_argument("--write-agent", type=folder_argument, metavar="FOLDER",
                        help="then write the agent with the chosen fade, every seed of --agent, into FOLDER "
                             "(agents/pretrained/mpc_student_kanayama_faded)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("student_fade", ROOT)
    check_distinct(parser, "--seeds", args.seeds)
    check_distinct(parser, "--fades", args.fades)
    import torch

    torch.set_num_threads(1)
    fades = [None, *args.fades] if args.fades else list(FADES)
    if any(fade is not None and fade <= args.fade_start_m for fade in fades):
        parser.error(f"--fade-start-m {args.fade_start_m:g} must lie below every candidate fade ({fades[1:]})")
    students = {}
    for seed in args.seeds:  # every one loaded before anything runs
        try:
            students[seed] = load_policy(args.agent, seed=seed)
        except ValueError as exc:
            parser.error(f"--agent {args.agent!r} --seeds {seed}: {exc}")
        if not getattr(students[seed], "residual", None):
            parser.error(f"--agent {args.agent} is not a residual agent: it has no correction to fade")
    results: dict = {"cells": list(CELLS), "episodes_per_cell_and_start": args.episodes, "seeds": {}}
    try:
        law = load_policy(args.law)
    except ValueError as exc:
        parser.error(f"--law {args.law!r}: {exc}")
    results[args.law] = measure(law, args.episodes)
    print(f"{args.law}: {results[args.law]}", flush=True)
    for seed, student in students.items():
        rows = {}
        for fade in fades:
            rows[str(fade)] = measure(with_fade(student, fade, args.fade_start_m), args.episodes)
            print(f"{args.agent} seed {seed}, fade_m {fade}: {rows[str(fade)]}", flush=True)
        results["seeds"][str(seed)] = rows
    plain = {s: rows["None"] for s, rows in results["seeds"].items()}
    cost = {}
    for fade in map(str, fades):
        ratios = [(rows[fade]["rms_m"] / plain[s]["rms_m"], rows[fade]["last_5s_m"] / plain[s]["last_5s_m"])
                  for s, rows in results["seeds"].items()]  # fmt: skip
        if max(r for r, _ in ratios) <= RMS_TOLERANCE:
            cost[fade] = float(np.mean([(r + q) / 2 for r, q in ratios]))
    results["chosen_fade_m"] = min(cost, key=cost.__getitem__)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fade_selection.json").write_text(json.dumps(results, indent=2))
    print(f"chosen fade_m: {results['chosen_fade_m']}; wrote {args.out / 'fade_selection.json'}")
    if args.write_agent is not None:
        chosen = results["chosen_fade_m"]
        write_faded_agent(args.agent, None if chosen == "None" else float(chosen), args.write_agent, args.fade_start_m)
    return 0


def write_faded_agent(agent: str, fade_m: float | None, folder: Path, fade_start_m: float = 0.0) -> None:
    """Every seed of ``agent`` with its residual's fade set to ``fade_m``: the same files (the same network and
    normaliser, their checksums unchanged) and a manifest that records the fade and where it came from."""
    import shutil
    import time

    from wmr_gym.rl.policies import agent_folder, agent_seeds

    source = agent_folder(agent)
    if source is None:
        raise SystemExit(f"student_fade.py: error: --agent {agent!r} is not a shipped agent")
    for seed in agent_seeds(source):
        target = folder / f"seed_{seed}"
        if target.exists():
            shutil.rmtree(target)
        shutil.copytree(source / f"seed_{seed}", target, ignore=shutil.ignore_patterns("checkpoints", "best",
                                                                                        "tensorboard"))  # fmt: skip
        manifest = json.loads((target / "manifest.json").read_text())
        manifest["residual"] = {**manifest["residual"], "fade_m": fade_m,
                                "fade_start_m": fade_start_m if fade_m else 0.0}  # fmt: skip
        manifest["name"] = f"{folder.name}_seed{seed}"
        manifest["source"] = "studies/student_fade.py"
        manifest["command"] = " ".join(["python", *sys.argv])
        manifest["date"] = time.strftime("%Y-%m-%d %H:%M:%S")
        (target / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
        print(f"wrote {target} (fade_m {fade_m}, fade_start_m {fade_start_m if fade_m else 0.0})")


if __name__ == "__main__":
    raise SystemExit(main())

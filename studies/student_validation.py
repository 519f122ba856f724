"""Controllers side by side on the validation cells, cell by cell: how a training choice was judged before the test set.

    python studies/student_validation.py --policies kanayama_tuned_ahead mpc_student_kanayama_ahead:0 \
        agents/pretrained/mpc_student_kanayama_ahead_envelope/seed_0 --out benchmarks/results/deployment/envelope

Each policy (a registry name, a shipped agent as ``NAME:SEED``, or a run folder) runs on the supervisor's
validation cells (studies/supervisor.py: the training distribution and the kinds of reference outside it,
env seeds from 20000, never the test set's), ``--episodes`` a cell from random starts (20 s: the RMS error) and from
near starts (10 s: the mean error over the last 5 s), seeded as studies/student_fade.py seeds them. It prints a
table of both errors per cell and their means over the cells, and writes ``validation.json`` (and ``validation.md``)
under ``--out``. The MPC (``--policies mpc``) takes about a minute a cell at the default 8 episodes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "studies"), str(ROOT / "benchmarks")]

from supervisor import CELLS  # noqa: E402

from wmr_gym.envs.splits import VALIDATION_SEED  # noqa: E402
from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out, whole_number  # noqa: E402
from wmr_gym.experiments.rollouts import run_vector_episodes  # noqa: E402
from wmr_gym.rl.policies import load_policy  # noqa: E402

CELL_SEED_STRIDE = 100  # cell k's episodes: env seeds 20000 + 100 k onwards (as studies/student_fade.py)


def measure_cells(policy, episodes: int, cells: list[str] | None = None) -> dict[str, dict[str, float | int]]:
    """{cell: {"rms_m": mean RMS position error from random starts, "last_5s_m": mean error over the last 5 s from
    near starts, "lost": episodes lost of both}} on every validation cell (or those named in ``cells``; each keeps
    its own seeds)."""
    result = {}
    for k, (cell, (env_id, kwargs)) in enumerate(CELLS.items()):
        if cells is not None and cell not in cells:
            continue
        seed = VALIDATION_SEED + CELL_SEED_STRIDE * k
        kwargs = {**kwargs, **getattr(policy, "env_kwargs", {})}
        transient = run_vector_episodes(env_id, policy, seed, episodes, start="random", max_steps=2000, **kwargs)
        steady = run_vector_episodes(env_id, policy, seed, episodes, start="near", max_steps=1000, **kwargs)
        result[cell] = {"rms_m": float(np.mean([np.sqrt(np.mean(r.position_error**2)) for r in transient])),
                        "last_5s_m": float(np.mean([np.mean(r.position_error[-500:]) for r in steady])),
                        "lost": sum(int(r.terminated) for r in [*transient, *steady])}  # fmt: skip
    return result


def resolve(spec: str):
    """A policy from a registry name, ``NAME:SEED`` of a shipped agent, or a run folder."""
    name, _, seed = spec.rpartition(":") if ":" in spec else (spec, "", "")
    if seed:
        if not seed.isdigit():
            raise ValueError(f"{spec!r}: the seed after ':' must be a whole number, got {seed!r}")
        return load_policy(name, seed=int(seed))
    return load_policy(spec)


def table(results: dict[str, dict[str, dict[str, float]]]) -> str:
    names = list(results)
    lines = ["| cell | " + " | ".join(f"{n}: RMS (mm) / last 5 s (mm)" for n in names) + " |",
             "|---|" + "---|" * len(names)]  # fmt: skip
    for cell in [*next(iter(results.values())), "mean"]:
        values = []
        for name in names:
            if cell == "mean":
                rms = np.mean([v["rms_m"] for v in results[name].values()])
                last = np.mean([v["last_5s_m"] for v in results[name].values()])
            else:
                rms, last = results[name][cell]["rms_m"], results[name][cell]["last_5s_m"]
            lost = sum(v["lost"] for v in results[name].values()) if cell == "mean" else results[name][cell]["lost"]
            values.append(f"{1000 * rms:.1f} / {1000 * last:.2f}" + (f" ({lost} lost)" if lost else ""))
        lines.append(f"| {cell} | " + " | ".join(values) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", nargs="+", required=True,
                        help="registry names, NAME:SEED of shipped agents, or run folders")  # fmt: skip
    parser.add_argument("--episodes", type=whole_number(1, 100), default=8, help="episodes a cell and start (8)")
    parser.add_argument("--cells", nargs="+", choices=list(CELLS), help="only these cells (default: all eight)")
    parser.add_argument("--out", type=folder_argument,
                        default=None)
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("student_validation", ROOT)
    check_distinct(parser, "--policies", args.policies)
    check_distinct(parser, "--cells", args.cells)
    import torch

    torch.set_num_threads(1)
    policies = {}
    for spec in args.policies:  # every one loaded before anything runs
        try:
            policies[spec] = resolve(spec)
        except ValueError as exc:
            parser.error(f"--policies {spec!r}: {exc}")
    results = {}
    for spec, policy in policies.items():
        results[spec] = measure_cells(policy, args.episodes, args.cells)
        mean_rms = np.mean([v["rms_m"] for v in results[spec].values()])
        mean_last = np.mean([v["last_5s_m"] for v in results[spec].values()])
        print(f"{spec}: mean RMS {1000 * mean_rms:.2f} mm, mean last 5 s {1000 * mean_last:.3f} mm", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    payload = {"cells": args.cells or list(CELLS), "episodes_per_cell_and_start": args.episodes,
               "validation_seed": VALIDATION_SEED, "cell_seed_stride": CELL_SEED_STRIDE, "policies": results}
    (args.out / "validation.json").write_text(json.dumps(payload, indent=2) + "\n")
    (args.out / "validation.md").write_text(table(results))
    print(table(results), end="")
    print(f"wrote {args.out / 'validation.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

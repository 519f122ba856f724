"""The test set's scores, computed on the validation cells: how a candidate is judged by the target's own measure
before the test set is run.

    python studies/validation_scores.py benchmarks/results/deployment/transients/validation_smc/validation.json \
        benchmarks/results/deployment/preview_top/validation_faded/validation.json

Reads the ``validation.json`` files of ``studies/student_validation.py``: the first must hold the SMC (the scores'
reference, as in the comparison), the rest the candidates. For each candidate agent (its seeds grouped: ``NAME:K``
and ``.../seed_K`` are seed K of NAME) it prints the RMS score and the steady-state score as docs/results.md defines
them on the test set: per seed and cell the SMC's error over the candidate's (the RMS error from random starts, the
mean error over the last 5 s of near starts, both floored at 0.1 mm), then the IQM over seeds and cells together,
and each seed's IQM over its cells, with the lost episodes. The validation cells are the supervisor's (the training
distribution and the kinds of reference outside it, env seeds from 20000), not the test set's, so the numbers rank
candidates; they do not predict the test set's.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from supervisor_report import iqm  # noqa: E402

from wmr_gym.experiments.cli import check_distinct, path_argument
from wmr_gym.experiments.statistics import normalised_score
from wmr_gym.experiments.testset import SCORE_REFERENCE

METRICS = {"rms": "rms_m", "steady_state": "last_5s_m"}  # score -> validation.json's field


def agent_and_seed(name: str) -> tuple[str, int | None]:
    """("NAME", K) for ``NAME:K`` or ``.../NAME/seed_K``; (name, None) otherwise."""
    match = re.fullmatch(r"(.+):(\d+)", name) or re.fullmatch(r"(.+)/seed_(\d+)/?", name)
    return (match.group(1), int(match.group(2))) if match else (name, None)


def check_cells(name: str, cells: object) -> dict:
    """``cells`` as validation.json holds a policy's: {cell: {"rms_m", "last_5s_m": errors >= 0 in m, "lost": a
    count}}; ValueError naming the policy, the cell and the field otherwise."""
    if not isinstance(cells, dict) or not cells:
        raise ValueError(f"{name}: expected its cells as a non-empty mapping, got {cells!r}")
    for cell, entry in cells.items():
        for field in METRICS.values():
            value = entry.get(field) if isinstance(entry, dict) else None
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < float("inf"):
                raise ValueError(f"{name}, cell {cell}: {field} must be an error >= 0 in m, got {value!r}")
        lost = entry.get("lost", 0)
        if isinstance(lost, bool) or not isinstance(lost, int) or lost < 0:
            raise ValueError(f"{name}, cell {cell}: lost must be a count of episodes >= 0, got {lost!r}")
    return cells


def validation_scores(reference: dict, candidates: dict) -> dict[str, dict]:
    """{agent: {"rms": IQM, "steady_state": IQM, "lost": n, "seeds": {K: {"rms", "steady_state", "lost"}}}} for
    ``candidates`` ({policy name: {cell: {"rms_m", "last_5s_m", "lost"}}}) against ``reference`` (the SMC's cells)."""
    check_cells(SCORE_REFERENCE, reference)
    grouped: dict[str, dict] = {}
    for name, cells in candidates.items():
        check_cells(name, cells)
        agent, seed = agent_and_seed(name)
        if seed in grouped.get(agent, {}):
            raise ValueError(f"{name}: seed {seed} of {agent} is given twice")
        missing = sorted(set(cells) - set(reference))
        if missing:
            raise ValueError(f"{name}: the reference has no cell {', '.join(missing)}")
        scores = {score: [float(normalised_score(np.array(reference[c][field]), np.array(cells[c][field])))
                          for c in cells] for score, field in METRICS.items()}  # fmt: skip
        lost = int(sum(cells[c].get("lost", 0) for c in cells))
        grouped.setdefault(agent, {})[seed] = {"cells": scores, "lost": lost}
    result = {}
    for agent, seeds in grouped.items():
        entry: dict = {score: iqm([v for s in seeds.values() for v in s["cells"][score]]) for score in METRICS}
        entry["lost"] = sum(s["lost"] for s in seeds.values())
        entry["seeds"] = {seed: {**{score: iqm(s["cells"][score]) for score in METRICS}, "lost": s["lost"]}
                          for seed, s in seeds.items()}  # fmt: skip
        result[agent] = entry
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("reference", type=path_argument, help=f"validation.json holding {SCORE_REFERENCE}")
    parser.add_argument("candidates", type=path_argument, nargs="+", help="validation.json files of the candidates")
    parser.add_argument("--out", type=path_argument, default=None, help="write the scores to this JSON file")
    args = parser.parse_args(argv)
    check_distinct(parser, "candidates", args.candidates)
    files = {}
    for path in [args.reference, *args.candidates]:
        try:
            files[path] = json.loads(Path(path).read_text())["policies"]
        except (OSError, ValueError, KeyError, TypeError) as error:
            parser.error(f"{path}: not a validation.json of studies/student_validation.py ({error})")
        if not isinstance(files[path], dict):
            parser.error(f"{path}: its policies must be a mapping of policy names to cells, got {files[path]!r}")
    if SCORE_REFERENCE not in files[args.reference]:
        parser.error(f"{args.reference} holds no {SCORE_REFERENCE}: run student_validation.py --policies "
                     f"{SCORE_REFERENCE} for the scores' reference")  # fmt: skip
    candidates: dict = {}
    for path in args.candidates:
        for name, cells in files[path].items():
            if name in candidates:
                parser.error(f"{name} is in two of the candidates' files: keep one")
            if name != SCORE_REFERENCE:
                candidates[name] = cells
    try:
        scores = validation_scores(files[args.reference][SCORE_REFERENCE], candidates)
    except ValueError as error:
        parser.error(str(error))
    print("| agent | seeds | RMS score IQM | per seed | steady-state score IQM | per seed | lost |")
    print("|---|---|---|---|---|---|---|")
    for agent, entry in scores.items():
        seeds = entry["seeds"]
        per = {score: " / ".join(f"{seeds[s][score]:.3f}" for s in seeds) for score in METRICS}
        print(f"| {agent} | {len(seeds)} | {entry['rms']:.3f} | {per['rms']} | {entry['steady_state']:.3f} | "
              f"{per['steady_state']} | {entry['lost']} |")
    if args.out is not None:
        Path(args.out).write_text(json.dumps(scores, indent=1, default=str) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

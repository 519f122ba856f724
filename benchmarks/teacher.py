"""A teacher above the MPC: the oracle's set-point plan tracked by the tuned Kanayama law, on every test cell.

    python benchmarks/teacher.py                          # all 34 cells, 10 episodes each (about 15 minutes here)
    python benchmarks/teacher.py --episodes 2 --out /tmp/teacher

The teacher (``wmr_gym.experiments.optimal.teacher_episode``) is allowed to be slow and privileged, as teachers of
teacher-student learning are: for each episode it solves the set-point plan through the PI loops (29) on the
episode's own robot (its sampled parameters on the randomized and hardware presets) with the whole reference known,
then the tuned Kanayama law tracks the plan's poses in the env, fed the plan's commanded velocities, so that the
pushes, the sensors and the model's error are met by feedback. It reads the true pose. ``--nominal-model`` plans
on the nominal robot instead (the fair row). Scores are the comparison's
(``docs/comparison``: the paper-gain SMC's mean error over a cell's episodes divided by the teacher's, floored at
0.1 mm; the RMS score on the transient cells, the steady-state score on the near-start cells), as IQMs over the
cells with 95 % stratified-bootstrap intervals (rliable; one "seed"), beside the MPC's from the same rows.
Writes OUT/teacher.json (one row an episode) and OUT/teacher_scores.json; ``--rows teacher.json`` scores an
earlier run's episodes without running them again.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wmr_gym.experiments.cli import folder_argument, fresh_out, path_argument, whole_number  # noqa: E402

# the comparison's scores (wmr_gym.experiments.benchmark.SCORES): the RMS on the transient cells, the last 5 s on the
# near starts
SCORES = {"rms": ("rms_position_error_m", ("transient",)), "steady_state": ("mean_position_error_last_5s_m",
                                                                              ("steady",))}  # fmt: skip


def _teach(task: tuple) -> dict:
    from wmr_gym.experiments.optimal import teacher_episode
    from wmr_gym.experiments.testset import TEST_REFERENCES

    cell, seed, nominal = task
    env_id, kwargs = TEST_REFERENCES[cell.reference]
    row = teacher_episode(env_id, seed, {"start": cell.start}, cell.seconds, nominal_model=nominal,
                          disturbance=cell.preset, **kwargs)  # fmt: skip
    return {"policy": "teacher (nominal model)" if nominal else "teacher", "kind": cell.kind,
            "reference": cell.reference, "disturbance": cell.preset, "start": cell.start, "seed": seed,
            **row}  # fmt: skip


def _cell(row: dict) -> tuple:
    return row["kind"], row["reference"], row["disturbance"], row["start"]


def cell_scores(rows: list[dict], reference_rows: list[dict]) -> dict[str, list[float]]:
    """score -> the policy's normalised score on each cell its rows cover (the reference's mean over the cell's
    episodes over the policy's)."""
    from wmr_gym.experiments.statistics import normalised_score

    out: dict[str, list[float]] = {}
    for score, (metric, kinds) in SCORES.items():
        cells = sorted({_cell(r) for r in rows if r["kind"] in kinds})
        values = []
        for cell in cells:
            reference = np.mean([float(r[metric]) for r in reference_rows if _cell(r) == cell])
            mine = np.mean([float(r[metric]) for r in rows if _cell(r) == cell])
            values.append(float(normalised_score(np.array([reference]), np.array([mine]))[0]))
        out[score] = values
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=whole_number(1, 10), default=10, help="episodes a cell (default 10)")
    parser.add_argument("--workers", type=whole_number(1, 64), default=2, help="processes (default 2)")
    parser.add_argument("--comparison", type=path_argument, default=ROOT / "docs" / "comparison",
                        help="the comparison whose SMC and MPC rows score it (default docs/comparison)")  # fmt: skip
    parser.add_argument("--out", type=folder_argument, help="where the JSON goes (default out/teacher-<time>)")
    parser.add_argument("--nominal-model", action="store_true", help="plan on the nominal robot, not the episode's "
                        "sampled one (the teacher a fair comparison row would be)")
    parser.add_argument("--rows", type=path_argument, help="an earlier run's teacher.json: score it, run nothing")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    from wmr_gym.experiments.progress import map_in_processes
    from wmr_gym.experiments.report import episodes_file, read_episodes
    from wmr_gym.experiments.statistics import aggregate
    from wmr_gym.experiments.testset import BASE_SEED, SCORE_REFERENCE, scenario_cells

    if episodes_file(args.comparison) is None:
        parser.error(f"--comparison {args.comparison} holds no episodes.csv: give a compare.py --out folder")
    out = args.out or fresh_out("teacher", ROOT)
    if args.rows is not None:
        from wmr_gym.rl.run_files import read_json

        rows = read_json(args.rows, "--rows")
    else:
        tasks = [(cell, BASE_SEED + k, args.nominal_model) for cell in scenario_cells() for k in range(args.episodes)]
        rows = map_in_processes(_teach, tasks, args.workers, "teacher", not args.quiet, unit="episode")
    seeds = {int(r["seed"]) for r in rows}
    comparison = [r for r in read_episodes(args.comparison) if int(r["seed"]) in seeds]
    reference = [r for r in comparison if r["policy"] == SCORE_REFERENCE]
    table = {}
    teacher = rows[0]["policy"] if rows else "teacher"
    for name, policy_rows in ((teacher, rows), ("mpc", [r for r in comparison if r["policy"] == "mpc"])):
        scores = cell_scores(policy_rows, reference)
        entry = {"lost": sum(str(r["terminated"]) == "True" for r in policy_rows), "episodes": len(policy_rows)}
        for score, values in scores.items():
            agg = aggregate({name: np.array([values])})[name]
            entry[score] = {"iqm": agg["iqm"], "ci_low": agg["iqm_ci_low"], "ci_high": agg["iqm_ci_high"],
                            "cells": len(values)}  # fmt: skip
        table[name] = entry
    table[rows[0]["policy"]]["solve_s_median"] = float(np.median([r["solve_s"] for r in rows]))
    out.mkdir(parents=True, exist_ok=True)
    if args.rows is None or args.rows.resolve() != (out / "teacher.json").resolve():
        (out / "teacher.json").write_text(json.dumps(rows, indent=1) + "\n")
    (out / "teacher_scores.json").write_text(json.dumps(table, indent=1) + "\n")
    print("| policy | RMS score IQM [95 % CI] | steady-state score IQM [95 % CI] | lost |")
    print("|---|---|---|---|")
    for name, entry in table.items():
        r, s = entry["rms"], entry["steady_state"]
        print(f"| {name} | {r['iqm']:.2f} [{r['ci_low']:.2f}, {r['ci_high']:.2f}] | {s['iqm']:.2f} [{s['ci_low']:.2f}, "
              f"{s['ci_high']:.2f}] | {entry['lost']}/{entry['episodes']} |")  # fmt: skip
    print(f"wrote {out / 'teacher.json'} and {out / 'teacher_scores.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

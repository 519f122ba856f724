"""A teacher above the MPC: the oracle's set-point plan tracked by the tuned Kanayama law, on every test cell.

    python benchmarks/teacher.py                          # all 34 cells, 10 episodes each (about 15 minutes here)
    python benchmarks/teacher.py --episodes 2 --out /tmp/teacher

The teacher (``wmr_gym.experiments.optimal.teacher_episode``) is allowed to be slow and privileged, as teachers of
teacher-student learning are: for each episode it solves the set-point plan through the PI loops (29) on the
episode's own robot (its sampled parameters on the randomized and hardware presets) with the whole reference known,
then the tuned Kanayama law tracks the plan's poses in the env, fed the plan's commanded velocities, so that the
pushes, the sensors and the model's error are met by feedback. It reads the true pose. ``--nominal-model`` plans
on the nominal robot instead (the fair row). It is scored as ``wmr-gym compare`` scores a policy
(``wmr_gym.experiments.benchmark.score_table``): against the shipped rows of the paper-gain SMC, beside the MPC's
and the deployment answer's, RMS and steady-state score IQMs over the cells with 95 % stratified-bootstrap
intervals (rliable). Writes OUT/teacher.json (one row an episode) and OUT/teacher_scores.json;
``--rows teacher.json`` scores an earlier run's episodes without running them again.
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

BESIDE = ("mpc", "mpc_student_kanayama_ahead_envelope_top_faded")  # the shipped rows it is scored beside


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=whole_number(1, 10), default=10, help="episodes a cell (default 10)")
    parser.add_argument("--workers", type=whole_number(1, 64), default=2, help="processes (default 2)")
    parser.add_argument("--out", type=folder_argument, help="where the JSON goes (default out/teacher-<time>)")
    parser.add_argument("--nominal-model", action="store_true", help="plan on the nominal robot, not the episode's "
                        "sampled one (the teacher a fair comparison row would be)")
    parser.add_argument("--rows", type=path_argument, help="an earlier run's teacher.json: score it, run nothing")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    from wmr_gym.experiments.benchmark import cell_means, markdown, score_table, shipped_rows
    from wmr_gym.experiments.progress import map_in_processes
    from wmr_gym.experiments.testset import BASE_SEED, SCORE_REFERENCE, scenario_cells

    out = args.out or fresh_out("teacher", ROOT)
    if args.rows is not None:
        from wmr_gym.rl.run_files import read_json

        rows = read_json(args.rows, "--rows")
    else:
        tasks = [(cell, BASE_SEED + k, args.nominal_model) for cell in scenario_cells() for k in range(args.episodes)]
        rows = map_in_processes(_teach, tasks, args.workers, "teacher", not args.quiet, unit="episode")
    shipped = shipped_rows()
    teacher = rows[0]["policy"] if rows else "teacher"
    entries = {name: shipped[name] for name in (SCORE_REFERENCE, *BESIDE)} | {teacher: {"0": cell_means(rows)}}
    table = [{**row, "new": row["policy"] == teacher} for row in score_table(entries)]
    summary = {"scores": table, "solve_s_median": float(np.median([r["solve_s"] for r in rows]))}
    out.mkdir(parents=True, exist_ok=True)
    if args.rows is None or args.rows.resolve() != (out / "teacher.json").resolve():
        (out / "teacher.json").write_text(json.dumps(rows, indent=1) + "\n")
    (out / "teacher_scores.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(markdown(table), end="")
    print(f"wrote {out / 'teacher.json'} and {out / 'teacher_scores.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

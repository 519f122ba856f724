"""How far ahead a law should read the reference: the lead of the ``reference_ahead`` feature, chosen on validation.

    python benchmarks/reference_ahead.py                       # leads of 0 to 60 control periods
    python benchmarks/reference_ahead.py --leads 0 20 --episodes 4

The command reaches the robot's body through the PI loops and the motors' lag, so a tracking law fed the reference's
velocities of now follows a turn late. This script runs the tuned Kanayama law with its v_r and w_r taken ``lead``
control periods (10 ms) ahead, read from the env's reference preview, on the supervisor's validation cells without
disturbance (benchmarks/supervisor.py: random references, fast ones and backward ones, env seeds from 20000, never
the test set's): the mean position error over the last 5 s of 10 s episodes from near starts, and the RMS error of
20 s episodes from random starts. The chosen lead is the one with the lowest mean of the last-5-s errors over the
cells; ``wmr_gym.envs.observation.REFERENCE_AHEAD_S`` is that lead. Writes
results/deployment/reference_ahead.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from student_validation import measure_cells  # noqa: E402
from supervisor import CELLS  # noqa: E402

from wmr_gym.controllers.base import env_command_limits  # noqa: E402
from wmr_gym.controllers.registry import controller_entry  # noqa: E402
from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out, whole_number  # noqa: E402

LEADS = (0, 5, 10, 15, 20, 25, 30, 45, 60)  # control periods of 10 ms
NOMINAL = tuple(name for name in CELLS if name.endswith("/none"))


class LeadLaw:
    """The tuned Kanayama law fed v_r and w_r ``lead`` control periods ahead (from the env's reference preview)."""

    def __init__(self, lead: int) -> None:
        self.lead = lead
        self.law = controller_entry("kanayama_tuned").build()
        self.env: Any = None

    def bind(self, env: Any) -> LeadLaw:
        self.env = env.unwrapped
        self.law.with_limits(*env_command_limits(env))
        return self

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.array(observation, dtype=np.float64)
        if self.lead:
            preview = self.env.reference_preview(self.lead + 1)  # (robots, lead + 1, 5)
            obs[:, 3:5] = preview[:, self.lead, 3:5]
        return self.law.predict(obs, state)


def measure(lead: int, episodes: int) -> dict[str, dict[str, float | int]]:
    """Per nominal validation cell: the mean last-5-s error (near starts) and the RMS error (random starts), m."""
    return measure_cells(LeadLaw(lead), episodes, list(NOMINAL))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--leads", type=whole_number(0, 500), nargs="+", default=list(LEADS),
                        help="leads in control periods of 10 ms (default 0 to 60)")  # fmt: skip
    parser.add_argument("--episodes", type=whole_number(1, 256), default=16, help="episodes a cell and start (16)")
    parser.add_argument("--out", type=folder_argument, default=None)
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("reference_ahead", ROOT)
    check_distinct(parser, "--leads", args.leads)
    results: dict[str, Any] = {"cells": list(NOMINAL), "episodes_per_cell_and_start": args.episodes, "leads": {}}
    for lead in args.leads:
        cells = measure(lead, args.episodes)
        mean_last = float(np.mean([c["last_5s_m"] for c in cells.values()]))
        mean_rms = float(np.mean([c["rms_m"] for c in cells.values()]))
        results["leads"][str(lead)] = {"cells": cells, "mean_last_5s_m": mean_last, "mean_rms_m": mean_rms}
        detail = ", ".join(f"{name} {c['last_5s_m'] * 1e3:.3f} mm" for name, c in cells.items())
        print(f"lead {lead * 10:4d} ms: last 5 s {mean_last * 1e3:.3f} mm ({detail}); RMS {mean_rms * 1e3:.1f} mm",
              flush=True)  # fmt: skip
    results["chosen_lead_periods"] = int(min(results["leads"], key=lambda k: results["leads"][k]["mean_last_5s_m"]))
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "reference_ahead.json"
    path.write_text(json.dumps(results, indent=2) + "\n")
    print(f"chosen lead: {results['chosen_lead_periods'] * 10} ms; wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

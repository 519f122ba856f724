"""Whether a better-tuned MPC would be a better expert to distil: variants of the MPC on the validation cells.

    python benchmarks/mpc_variants.py                              # every variant, 4 episodes a cell
    python benchmarks/mpc_variants.py --variants default nolag --episodes 2 --out /tmp/mpc_variants

Each variant of ``MPCController`` (the comparison's default; no wheel lag in its model; looser rate and effort
weights; a tighter position weight; two Gauss-Newton iterations a period instead of one) runs on the supervisor's
validation cells (benchmarks/supervisor.py: env seeds from 20000, never the test set's), as
benchmarks/student_validation.py runs a policy: ``--episodes`` a cell from random starts (the RMS error over 20 s)
and from near starts (the mean error over the last 5 s). It prints each variant's mean over the cells and writes
``mpc_variants.json`` under ``--out``. About 3 minutes a variant at 4 episodes a cell. A student can only track as
well as what it imitates, so a variant that tracked markedly better would have been the expert to label with.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from student_validation import measure_cells  # noqa: E402

from wmr_gym.controllers.mpc import MPCWeights  # noqa: E402
from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out, whole_number  # noqa: E402
from wmr_gym.rl.policies import MPCPolicy  # noqa: E402

VARIANTS = {  # name -> MPCController options
    "default": {},
    "nolag": {"wheel_lag_s": None},
    "loose_rate": {"weights": MPCWeights(rate_rad_per_s=10.0, effort_rad_per_s=40.0)},
    "pos005": {"weights": MPCWeights(position_m=0.005)},
    "iter2": {"iterations_per_step": 2},
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--episodes", type=whole_number(1, 1000), default=4, help="episodes a cell (default 4)")
    parser.add_argument("--out", type=folder_argument,
                        default=None)
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("mpc_variants", ROOT)
    check_distinct(parser, "--variants", args.variants)
    import torch

    torch.set_num_threads(1)
    results = {}
    for name in args.variants:
        started = time.perf_counter()
        cells = measure_cells(MPCPolicy(**VARIANTS[name]), args.episodes)
        rms = sum(c["rms_m"] for c in cells.values()) / len(cells)
        last = sum(c["last_5s_m"] for c in cells.values()) / len(cells)
        results[name] = {"cells": cells, "mean_rms_m": rms, "mean_last_5s_m": last,
                         "seconds": time.perf_counter() - started}  # fmt: skip
        print(f"{name}: mean RMS {rms * 1000:.1f} mm, mean last 5 s {last * 1000:.2f} mm "
              f"({results[name]['seconds']:.0f} s)", flush=True)  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    command = " ".join(["python", "benchmarks/mpc_variants.py", *(argv if argv is not None else sys.argv[1:])])
    (args.out / "mpc_variants.json").write_text(json.dumps({"command": command, "episodes": args.episodes,
                                                            "variants": results}, indent=2))  # fmt: skip
    print(f"wrote {args.out / 'mpc_variants.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

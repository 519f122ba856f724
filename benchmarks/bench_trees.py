"""The env's speed in two source trees, measured alternately in one run: did a refactor slow it down?

    git worktree add /tmp/before <commit>
    python benchmarks/bench_trees.py /tmp/before .          # before, after: prints the ratios, writes JSON

Each round runs one subprocess per tree (its ``wmr_gym`` first on PYTHONPATH) that measures the single env
(``gym.make("WMRTrack-v0")``, random actions, ``gymnasium.utils.performance.benchmark_step``) and the native vector
env (robot-steps/s at N = 64 and 1024, random batched actions); the trees alternate, and each figure's best round
is compared (slower rounds measure the machine's other load). Writes results/bench_trees.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from wmr_gym.experiments.cli import fresh_out, path_argument, real_number, whole_number

ROOT = Path(__file__).resolve().parents[1]
PROBE = r"""
import json, time
import gymnasium as gym, numpy as np
import wmr_gym
from gymnasium.utils.performance import benchmark_step
out = {"tree": wmr_gym.__file__}
env = gym.make("WMRTrack-v0"); env.reset(seed=0); env.action_space.seed(0)
out["single_steps_per_s"] = benchmark_step(env, target_duration=SECONDS)
for n in (64, 1024):
    venv = gym.make_vec("WMRTrack-v0", num_envs=n); venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (256, n, 2)).astype(np.float32)
    steps, started = 0, time.perf_counter()
    while time.perf_counter() - started < SECONDS:
        venv.step(actions[steps % 256]); steps += 1
    out[f"vector_{n}_robot_steps_per_s"] = steps * n / (time.perf_counter() - started)
print(json.dumps(out))
"""


def measure(tree: Path, seconds: float) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree.resolve()), "SDL_VIDEODRIVER": "dummy"}
    done = subprocess.run([sys.executable, "-c", PROBE.replace("SECONDS", repr(seconds))], env=env, check=True,
                          capture_output=True, text=True, cwd="/")  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("before", type=path_argument, help="the source tree before (a git worktree)")
    parser.add_argument("after", type=path_argument, help="the source tree after")
    parser.add_argument("--rounds", type=whole_number(1, 10_000), default=5, help="rounds per tree (default 5)")
    parser.add_argument("--seconds", type=real_number(0.0, 3600.0, low_open=True, unit="s"), default=1.0,
                        help="seconds per figure and round (default 1)")
    parser.add_argument("--out", type=path_argument, default=None)
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("bench_trees", ROOT) / "bench_trees.json"
    for tree in (args.before, args.after):
        if not (tree / "wmr_gym" / "__init__.py").exists():
            parser.error(f"{tree} holds no wmr_gym package")
    if args.rounds < 1 or not args.seconds > 0:
        parser.error("--rounds must be >= 1 and --seconds > 0")
    rounds: dict[str, list[dict]] = {"before": [], "after": []}
    for _ in range(args.rounds):
        for name in ("before", "after"):
            rounds[name].append(measure(getattr(args, name), args.seconds))
    keys = [k for k in rounds["before"][0] if k != "tree"]
    best = {name: {k: max(r[k] for r in rs) for k in keys} for name, rs in rounds.items()}
    ratios = {k: best["after"][k] / best["before"][k] for k in keys}
    for k in keys:
        print(f"{k:32s} before {best['before'][k]:12,.0f}  after {best['after'][k]:12,.0f}  ratio {ratios[k]:.3f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"before": str(args.before), "after": str(args.after), "rounds": rounds,
                                    "best": best, "ratio_after_over_before": ratios}, indent=2))  # fmt: skip
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

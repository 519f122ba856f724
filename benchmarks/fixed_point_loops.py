"""The fixed-point firmware in closed loop: how far the C's robot drifts from Python's, and how far the loop itself
amplifies a millionth of an action.

    python benchmarks/fixed_point_loops.py                     # every shipped network family, four cells
    python benchmarks/fixed_point_loops.py --agents agents/pretrained/sac/seed_0 --out /tmp/loops.json

For each network family of the fixed-point export (``python -m wmr_gym.export RUN --fixed-point``; PPO, the
residuals on the SMC, the tuned SMC and the feedforward, the travel and speed frames, SAC, the distilled students)
the export is compiled for this machine and drives the robot in place of the Python policy: on the paper's 20 s
and on one cell of each kind of the test set (a transient cell of the held-out, the in-distribution and the
out-of-distribution references, and a steady-state cell), nominal robot, the test set's first env seed. The drift
is the largest distance between the two robots' positions over the episode (the issue's target: 1 mm). Beside
it, the same Python loop with every action moved by uniform noise of +-1e-6 (two noise seeds): a loop that
amplifies a millionth of an action past 1 mm cannot be reproduced to 1 mm by any arithmetic other than the very
same, whether fixed point or float32 C. Writes benchmarks/results/deployment/fixed_point_loops.json and .md. Needs
a C compiler; a benchmark, not part of CI.

``--actions`` instead gives each network's largest action error, C against Python, on 10,000 real observations
(benchmarks/results/deployment/fixed_point_actions.json). ``--error-sources`` instead splits each network's
fixed-point error into its sources, in float64 on 4,000 real observations (the network's output layer before the
squash): the integer network (the NumPy twin, bit for bit the C's, from the observation through its input stage)
against the float network, and the float network with only the inputs (their input format), only the weights (their
int16 formats) or only the hidden activations (Q14) rounded.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np

import wmr_gym  # noqa: F401
from wmr_gym.envs.splits import TEST_SEED
from wmr_gym.experiments.cli import check_distinct, fresh_out, path_argument
from wmr_gym.experiments.testset import TEST_REFERENCES
from wmr_gym.export.native import COMPILER, NativePolicy, episode_observations
from wmr_gym.rl.policies import load_policy

ROOT = Path(__file__).resolve().parents[1]
AGENTS = [f"agents/legacy/{name}" for name in ("ppo", "residual_ppo")] + [
    f"agents/pretrained/{name}/seed_0"
    for name in ("residual_ppo_tuned", "residual_ppo_tuned_frames", "ppo_feedforward_speed", "ppo_feedforward",
                 "sac", "mpc_student_kanayama", "mpc_student_kanayama_faded",
                 "mpc_student_kanayama_ahead_envelope_faded", "mpc_student_kanayama_ahead_envelope_top_faded")
]  # fmt: skip
# (label, reference of TEST_REFERENCES, start, seconds): the paper's scenario, then one cell of each kind
CELLS = [("paper", "circle", "paper", 20.0), ("transient, held out", "figure8", "random", 20.0),
         ("transient, in distribution", "random", "random", 20.0),
         ("transient, out of distribution", "random_reverse", "random", 20.0),
         ("steady state", "circle_tight", "near", 10.0)]  # fmt: skip
NOISE = 1e-6


def positions(policy, reference: str, start: str, seconds: float, act=None, noise: float = 0.0,
              noise_seed: int = 0) -> np.ndarray:  # fmt: skip
    """The robot's (x, y) at every control instant (steps + 1, 2) under ``act`` (default: the Python policy),
    each action moved by uniform noise of +-``noise``; shorter if the episode ends early."""
    env_id, kwargs = TEST_REFERENCES[reference]
    env = gym.make(env_id, **kwargs, **policy.env_kwargs)
    policy.bind(env)
    rng = np.random.default_rng(noise_seed)
    obs, info = env.reset(seed=TEST_SEED, options={"start": start})
    out = [info["pose"][:2]]
    for _ in range(int(round(seconds / 0.01))):
        action = policy.predict(obs)[0] if act is None else act(obs)
        if noise:
            action = np.clip(action + rng.uniform(-noise, noise, np.shape(action)), -1.0, 1.0).astype(np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        out.append(info["pose"][:2])
        if terminated or truncated:
            break
    env.close()
    return np.array(out)


def drift_m(a: np.ndarray, b: np.ndarray) -> float:
    n = min(len(a), len(b))
    return float(np.linalg.norm(a[:n] - b[:n], axis=1).max())


def measure(agent: str) -> dict:
    policy = load_policy(str(ROOT / agent) if (ROOT / agent).exists() else agent)
    with tempfile.TemporaryDirectory() as folder:
        native = NativePolicy.build(str(ROOT / agent) if (ROOT / agent).exists() else agent, Path(folder),
                                    fixed_point=True)  # fmt: skip
        cells = {}
        for label, reference, start, seconds in CELLS:
            python = positions(policy, reference, start, seconds)
            firmware = positions(policy, reference, start, seconds, act=native.act)
            noisy = [drift_m(python, positions(policy, reference, start, seconds, noise=NOISE, noise_seed=s))
                     for s in (1, 2)]  # fmt: skip
            cells[label] = {"reference": reference, "start": start, "seconds": seconds,
                            "fixed_point_drift_m": drift_m(python, firmware),
                            "noise_1e-6_drift_m": max(noisy)}  # fmt: skip
            print(f"{agent:55s} {label:32s} fixed point {1000 * cells[label]['fixed_point_drift_m']:8.3f} mm   "
                  f"Python, 1e-6 noise {1000 * max(noisy):8.3f} mm", flush=True)
    return cells


def action_errors(agent: str, count: int = 10_000) -> dict[str, float]:
    """The largest |C - Python| per action component over ``count`` real observations: half from the agent's own
    training references, a quarter each from reversed and fast ones (where the frames act), as
    tests/integration/test_export.py draws them."""
    spec = str(ROOT / agent) if (ROOT / agent).exists() else agent
    policy = load_policy(spec)
    observations = episode_observations(policy, count)
    quarter = count // 4
    observations[2 * quarter : 3 * quarter] = episode_observations(policy, quarter, reference="random_reverse")
    observations[3 * quarter :] = episode_observations(policy, count - 3 * quarter, reference="random_fast")
    with tempfile.TemporaryDirectory() as folder:
        native = NativePolicy.build(spec, Path(folder), fixed_point=True)
        firmware = np.array([native.act(obs) for obs in observations])
    error = float(np.abs(firmware - policy.predict(observations)[0]).max())
    return {"observations": count, "largest_action_error": error}


def error_sources(agent: str, count: int = 4000) -> dict[str, float]:
    """The largest |output - float output| over ``count`` real observations, each source of rounding alone."""
    from wmr_gym.export.common import mlp_layers, normalizer_constants
    from wmr_gym.export.quantize import TANH_FRACTION, FixedPointNetwork
    from wmr_gym.rl.policies import agent_observation

    policy = load_policy(str(ROOT / agent) if (ROOT / agent).exists() else agent)
    layers, activation, _, _ = mlp_layers(policy)
    seen = agent_observation(episode_observations(policy, count), policy.observation_features, *policy._frames)
    x = policy.normalizer.normalize_obs(seen).astype(np.float64) if policy.normalizer is not None else seen
    mean, inv_std, clip = normalizer_constants(policy)
    fixed = FixedPointNetwork(layers, activation, clip, mean=mean, inv_std=inv_std)

    def forward(inputs: bool = False, weights: bool = False, activations: bool = False) -> np.ndarray:
        h = fixed.quantize_observation(seen) / 2**fixed.input_fraction if inputs else x
        for k, (w, b) in enumerate(layers):
            q = fixed.layers[k]
            if weights:
                w, b = q.weights / np.exp2(q.weight_fraction)[:, None], q.bias / np.exp2(q.accumulator_fraction)
            h = h @ np.asarray(w, np.float64).T + np.asarray(b, np.float64)
            if k < len(layers) - 1:
                h = np.tanh(h) if activation == "Tanh" else np.maximum(h, 0.0)
                if activations:
                    h = np.round(h * 2**TANH_FRACTION) / 2**TANH_FRACTION
        return h

    exact = forward()
    return {"integer_network": float(np.abs(fixed.forward_observation(seen) - exact).max()),
            "inputs_alone": float(np.abs(forward(inputs=True) - exact).max()),
            "weights_alone": float(np.abs(forward(weights=True) - exact).max()),
            "activations_alone": float(np.abs(forward(activations=True) - exact).max())}  # fmt: skip


def write_table(results: dict, path: Path) -> None:
    labels = [label for label, *_ in CELLS]
    lines = ["| agent (seed 0) | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for agent, cells in results.items():
        lines.append(f"| {agent} | " + " | ".join(
            f"{1000 * cells[k]['fixed_point_drift_m']:.3f} ({1000 * cells[k]['noise_1e-6_drift_m']:.3f})"
            for k in labels) + " |")  # fmt: skip
    path.write_text("Largest distance (mm) between the fixed-point firmware's robot and Python's; in brackets, "
                    "between Python's and Python's with +-1e-6 noise on every action. `python "
                    "benchmarks/fixed_point_loops.py`.\n\n" + "\n".join(lines) + "\n")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agents", nargs="+", default=AGENTS, help="run folders (default: every shipped family)")
    parser.add_argument("--out", type=path_argument, default=None, help="the JSON (and the .md beside it)")
    parser.add_argument("--error-sources", action="store_true",
                        help="instead, each network's fixed-point error split into its sources (prints only)")
    parser.add_argument("--actions", action="store_true",
                        help="instead, the largest |C - Python| action on 10,000 real observations an agent "
                             "(writes fixed_point_actions.json beside --out)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("fixed_point_loops", ROOT) / "fixed_point_loops.json"
    check_distinct(parser, "--agents", args.agents)
    if COMPILER is None and not args.error_sources:
        parser.error("no C compiler (cc or gcc) found: the export is compiled for this machine")

    def each_agent(measure_one, line=None):
        """{agent: measure_one(agent)} over --agents, each result printed by ``line`` (agent, result) where given;
        a folder that is not a shipped run is the CLI's one-line error."""
        out = {}
        for agent in args.agents:
            try:
                out[agent] = measure_one(agent)
            except (ValueError, FileNotFoundError) as exc:
                parser.error(f"--agents {agent}: {exc}")
            if line is not None:
                print(line(agent, out[agent]), flush=True)
        return out

    if args.error_sources:
        each_agent(error_sources, lambda agent, sources: f"{agent:55s} " + "   ".join(
            f"{k} {v:.2e}" for k, v in sources.items()))  # fmt: skip
        return None
    if args.actions:
        path = args.out.with_name("fixed_point_actions.json")
        errors = each_agent(action_errors, lambda agent, error: f"{agent:70s} largest |C - Python| "
                                                                f"{error['largest_action_error']:.2e}")  # fmt: skip
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(errors, indent=2) + "\n")
        print(f"wrote {path}")
        return None
    results = each_agent(measure)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"noise": NOISE, "test_seed": TEST_SEED, "agents": results}, indent=2) + "\n")
    write_table(results, args.out.with_suffix(".md"))
    print(f"wrote {args.out} and {args.out.with_suffix('.md')}")


if __name__ == "__main__":
    sys.exit(main())

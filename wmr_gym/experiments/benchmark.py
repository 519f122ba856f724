"""The benchmark as a product: your policy scored on the test set beside the shipped rows, which are not re-run.

    from wmr_gym.experiments.benchmark import score, load_user_policy
    table = score({"mine": load_user_policy("mypkg.controllers:make_policy")})   # 340 episodes, then the table

The test set is ``wmr_gym.experiments.testset``'s 34 cells (held-out, random and out-of-distribution references,
random starts for 20 s and near starts for 10 s), 10 seed-matched episodes each (env seeds 1000-1009). A score is
the paper's SMC's error over the policy's, per cell, aggregated as the IQM over training seeds and cells with
rliable (``wmr_gym.experiments.statistics``): the RMS score on the transient cells, the steady-state score (the mean
error over the last 5 s) on the near starts. The shipped rows are the per-cell means the comparisons recorded
(``data/test_set_cells.json``, written by ``scripts/benchmark_rows.py`` from docs/comparison/ and the deployment
comparisons), so scoring one policy costs that policy's episodes alone.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.experiments.progress import progress_bar
from wmr_gym.experiments.testset import BASE_SEED, SCORE_REFERENCE, TEST_REFERENCES, Cell, scenario_cells
from wmr_gym.model.checks import check_predict, whole

SHIPPED_ROWS = Path(__file__).resolve().parent / "data" / "test_set_cells.json"
# the scores: (the cells' kind, the metric whose per-cell mean is compared with the SMC's)
SCORES = {"rms": ("transient", "rms_position_error_m"), "steady_state": ("steady", "mean_position_error_last_5s_m")}
EPISODES = 10  # a cell's seed-matched episodes in the shipped rows


def policy_cell_rows(policy: Any, name: str, training_seed: int | None, cell: Cell, episodes: int):
    """The episodes of one cell for ``policy`` (an object with SB3's predict): (metric rows, the first episode's
    record where the cell is the paper's scenario and the seed the first)."""
    from wmr_gym.experiments.metrics import tracking_metrics
    from wmr_gym.experiments.rollouts import run_vector_episodes
    from wmr_gym.model.params import RobotParams

    env_id, kwargs = TEST_REFERENCES[cell.reference]
    steps = int(round(cell.seconds / RobotParams().control_dt_s))
    observed = getattr(policy, "env_kwargs", None) or {}  # what the policy needs the env to observe
    records = run_vector_episodes(env_id, policy, BASE_SEED, episodes, start=cell.start, max_steps=steps,
                                  disturbance=cell.preset, **kwargs, **observed)  # fmt: skip
    fallbacks = getattr(getattr(policy, "controller", None), "episode_fallbacks", None) or [0] * len(records)
    rows = [
        {"policy": name, "training_seed": training_seed, "kind": cell.kind, "reference": cell.reference,
         "disturbance": cell.preset, "start": cell.start, "seed": BASE_SEED + k, "terminated": record.terminated,
         "solver_fallbacks": fallbacks[k], **tracking_metrics(record)}
        for k, record in enumerate(records)
    ]  # fmt: skip
    if any("interventions" in row for row in rows):  # every row of a supervised run: its takeovers, time under them
        for row in rows:
            row.setdefault("interventions", 0.0)
            row.setdefault("time_under_fallback_s", 0.0)
    example = records[0] if cell.kind == "paper" and training_seed in (None, 0) else None
    return rows, example


def cell_means(rows: list[dict]) -> dict[str, dict[str, Any]]:
    """cell label -> {"kind": the cell's kind, metric: the mean over its episodes (NaN-free), "lost": episodes lost,
    "episodes": count}."""
    out: dict[str, dict[str, Any]] = {}
    for label in dict.fromkeys(f"{r['reference']}/{r['disturbance']}/{r['start']}" for r in rows):
        mine = [r for r in rows if f"{r['reference']}/{r['disturbance']}/{r['start']}" == label]
        entry: dict[str, Any] = {"kind": mine[0]["kind"], "lost": float(sum(r["terminated"] for r in mine)),
                                 "episodes": float(len(mine))}
        for _, metric in SCORES.values():
            values = [r[metric] for r in mine if r.get(metric) is not None and np.isfinite(r[metric])]
            entry[metric] = float(np.mean(values)) if values else float("nan")
        out[label] = entry
    return out


def shipped_rows() -> dict[str, dict[str, dict[str, dict[str, float]]]]:
    """policy -> training seed ("none" for a classical law) -> cell label -> its means, as recorded."""
    data = json.loads(SHIPPED_ROWS.read_text())
    return data["policies"]


def score_matrices(entries: dict[str, dict[str, dict[str, dict[str, float]]]], kind: str, metric: str):
    """Per policy, its (training seeds, cells of ``kind``) matrix of normalised scores against the SMC's cells."""
    from wmr_gym.experiments.statistics import normalised_score

    reference = next(iter(entries[SCORE_REFERENCE].values()))
    cells = [label for label, entry in reference.items() if entry["kind"] == kind]
    smc = np.array([reference[c][metric] for c in cells])
    matrices = {}
    for policy, seeds in entries.items():
        missing = [c for seed in seeds.values() for c in cells if c not in seed]
        if missing:
            raise ValueError(f"{policy} has no rows for the cells {sorted(set(missing))[:4]}: score it on every cell")
        matrices[policy] = np.stack([normalised_score(smc, np.array([seed[c][metric] for c in cells]))
                                     for seed in seeds.values()])  # fmt: skip
    return matrices, cells


def score_table(entries: dict[str, dict[str, dict[str, dict[str, float]]]], reps: int = 2000) -> list[dict]:
    """One row a policy: training seeds, each score's IQM and 95 % interval (rliable), lost episodes, episodes."""
    from wmr_gym.experiments.statistics import aggregate

    rows = {policy: {"policy": policy, "seeds": len(seeds)} for policy, seeds in entries.items()}
    for name, (kind, metric) in SCORES.items():
        matrices, _ = score_matrices(entries, kind, metric)
        for policy, stats in aggregate(matrices, reps=reps).items():
            rows[policy][name] = (stats["iqm"], stats["iqm_ci_low"], stats["iqm_ci_high"])
    for policy, seeds in entries.items():
        rows[policy]["lost"] = int(sum(c["lost"] for seed in seeds.values() for c in seed.values()))
        rows[policy]["episodes"] = int(sum(c["episodes"] for seed in seeds.values() for c in seed.values()))
    return sorted(rows.values(), key=lambda row: -row["rms"][0])


def run_policy(policy: Any, name: str, episodes: int = EPISODES, max_seconds: float | None = None,
               progress: bool = True) -> dict[str, dict[str, dict[str, float]]]:  # fmt: skip
    """Every test-set cell for ``policy``: {"0": cell label -> its means} (one training seed), with a progress bar
    (tqdm, on stderr) unless ``progress`` is False."""
    import torch

    torch.set_num_threads(1)  # the comparison's arithmetic (runner.one_thread)
    whole("episodes", episodes, 1, 1000)
    check_predict("policy", policy)
    cells = scenario_cells(max_seconds)
    rows: list[dict] = []
    bar = progress_bar(len(cells), f"{name}: test-set cells", progress, unit="cell")
    started = time.perf_counter()
    for cell in cells:
        rows += policy_cell_rows(policy, name, None, cell, episodes)[0]
        bar.update(1)
    bar.close()
    if progress and not bar.shown:  # not on a terminal: one line when done
        print(f"{name}: {len(cells)} cells in {time.perf_counter() - started:.0f} s", file=sys.stderr)
    return {"0": cell_means(rows)}


def score(policies: dict[str, Any], episodes: int = EPISODES, max_seconds: float | None = None,
          shipped: bool = True, progress: bool = True, reps: int = 2000) -> list[dict]:
    """The score table of ``policies`` (name -> a policy object) on the test set, beside the shipped rows (read,
    not re-run; ``shipped=False``: the SMC's row alone, which the scores need). A policy's row has ``"new": True``.

    ``max_seconds`` shortens every cell (a smoke run): then the SMC is re-run on the same shortened cells, since its
    recorded rows are for the whole test set."""
    recorded = shipped_rows()
    if max_seconds is not None or episodes != EPISODES:  # not the recorded protocol: the reference re-run alike
        from wmr_gym.rl.policies import load_policy

        entries = {SCORE_REFERENCE: run_policy(load_policy(SCORE_REFERENCE), SCORE_REFERENCE, episodes, max_seconds,
                                                progress)}  # fmt: skip
    else:
        entries = {SCORE_REFERENCE: recorded[SCORE_REFERENCE]}
        if shipped:
            entries |= {k: v for k, v in recorded.items() if k != SCORE_REFERENCE}
    for name, policy in policies.items():
        if name in entries:
            raise ValueError(f"a policy named {name!r} is already a row of the table: give yours another name")
        entries[name] = run_policy(policy, name, episodes, max_seconds, progress)
    rows = score_table(entries, reps)
    for row in rows:
        row["new"] = row["policy"] in policies
    return rows


def markdown(rows: list[dict]) -> str:
    """The score table as Markdown, the new rows in bold."""
    lines = ["| policy | training seeds | RMS score IQM [95 % CI] | steady-state score IQM [95 % CI] | lost |",
             "|---|---|---|---|---|"]  # fmt: skip
    for row in rows:
        name = f"**{row['policy']}** (yours)" if row.get("new") else row["policy"]
        rms, steady = row["rms"], row["steady_state"]
        lines.append(f"| {name} | {row['seeds']} | {rms[0]:.2f} [{rms[1]:.2f}, {rms[2]:.2f}] | {steady[0]:.2f} "
                     f"[{steady[1]:.2f}, {steady[2]:.2f}] | {row['lost']}/{row['episodes']} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def load_user_policy(spec: str, trusted: bool = False) -> Any:
    """A policy from what a user gives: ``module:attribute`` (an importable factory called with no arguments, or
    an object with SB3's predict; the module is imported only because the user named it), an SB3 ``.zip`` (with
    ``trusted=True``: SB3 unpickles it), or anything ``load_policy`` takes (a name, a run folder)."""
    from wmr_gym.rl.policies import load_policy

    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"policy must be module:attribute, an SB3 .zip or a name or run folder, got {spec!r}")
    if ":" in spec and not Path(spec).exists():
        module_name, _, attribute = spec.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise ValueError(f"cannot import {module_name!r} for the policy {spec!r}: {exc}") from None
        if not hasattr(module, attribute):
            raise ValueError(f"{module_name!r} has no attribute {attribute!r} (the policy {spec!r})")
        target = getattr(module, attribute)
        if hasattr(target, "predict"):
            policy = target
        elif callable(target):
            try:
                policy = target()
            except TypeError as exc:
                raise ValueError(f"the policy factory {spec!r} must be callable with no arguments: {exc}") from None
        else:
            raise ValueError(f"{spec!r} is neither a policy (SB3's predict) nor a factory of one")
        check_predict(f"the policy {spec!r}", policy)
        return policy
    if spec.endswith(".zip") and Path(spec).is_file():
        if not trusted:
            raise ValueError(f"{spec} is an SB3 zip, which unpickles when loaded and can run code: pass trusted=True "
                             "(--trusted) if you trust where it came from")  # fmt: skip
        return _sb3_zip(Path(spec))
    return load_policy(spec, trusted=trusted)


def _sb3_zip(path: Path) -> Any:
    """An SB3 model saved with ``model.save`` (PPO, SAC, TD3, A2C, DDPG), as a policy: its own ``predict``."""
    import stable_baselines3 as sb3

    for name in ("PPO", "SAC", "TD3", "A2C", "DDPG"):
        try:
            return getattr(sb3, name).load(path, device="cpu")
        except Exception:  # noqa: BLE001, S112  (another algorithm's zip: try the next)
            continue
    raise ValueError(f"{path} is not a model of SB3's PPO, SAC, TD3, A2C or DDPG")


__all__ = ["SCORES", "SHIPPED_ROWS", "cell_means", "load_user_policy", "markdown", "policy_cell_rows", "run_policy",
           "score", "score_table", "shipped_rows"]

"""Running the test set: every (policy, cell) task serially, in processes or on Ray, bit for bit the same
(torch on one thread everywhere), with an optional cache of each task's result."""

from __future__ import annotations

import functools
import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers.registry import controller_names
from wmr_gym.experiments.benchmark import policy_cell_rows
from wmr_gym.experiments.plots import plot_all, plot_learning_curves
from wmr_gym.experiments.progress import progress_bar
from wmr_gym.experiments.report import (
    POI_RESAMPLES,
    aggregate_scores,
    markdown_tables,
    summarise,
    training_costs,
    training_table,
    write_csv,
)
from wmr_gym.experiments.rollouts import EpisodeRecord
from wmr_gym.experiments.testset import BASE_SEED, Cell, scenario_cells
from wmr_gym.rl.policies import AGENTS, load_policy, shipped_agents

SUPERVISED = "supervised:"  # a spec's prefix: the policy under wmr_gym.rl.supervisor's default monitor and fallback


@dataclass(frozen=True)
class PolicyRun:
    """One policy of a comparison, as the runner carries it to its workers.

    Attributes:
        agent: the name its rows carry (``policy``): an agent's folder name, a controller's, a run folder's;
            ``<agent>+supervisor`` under the supervisor.
        training_seed: the agent's training seed, or None (a controller, a single run).
        spec: what ``load_policy`` loads: a controller's name or a run folder.
        supervised: it runs under ``wmr_gym.rl.supervisor.Supervised`` (the default monitor and fallback).
    """

    agent: str
    training_seed: int | None
    spec: str
    supervised: bool = False


def expand_policies(specs: list[str]) -> list[PolicyRun]:
    """The policy runs of ``specs``: an agent folder of seed_<k>/ run folders (or a shipped agent's name) gives one
    per seed; a run folder seed_<k>/ is that agent's seed k. A spec ``supervised:<spec>`` is ``<spec>`` under the
    safety supervisor, its agent named ``<agent>+supervisor``."""
    runs: list[PolicyRun] = []
    for spec in specs:
        if spec.startswith(SUPERVISED):
            inner = expand_policies([spec.removeprefix(SUPERVISED)])
            runs += [PolicyRun(f"{r.agent}+supervisor", r.training_seed, r.spec, supervised=True) for r in inner]
            continue
        path = Path(spec)
        if spec in shipped_agents() and not path.exists():  # a shipped agent by name: every seed of it
            path = AGENTS / spec
            spec = str(path)
        seeds = sorted(path.glob("seed_*/manifest.json"), key=lambda p: int(p.parent.name.split("_")[1]))
        if seeds:  # an agent folder: its seeds (a run at its top, such as a single-seed shipped agent, is not one)
            runs += [PolicyRun(path.name, int(p.parent.name.split("_")[1]), str(p.parent)) for p in seeds]
        elif path.name.startswith("seed_") and (path / "manifest.json").exists():
            runs.append(PolicyRun(path.parent.name, int(path.name.split("_")[1]), spec))
        elif path.is_dir():
            runs.append(PolicyRun(path.name, None, spec))
        else:
            runs.append(PolicyRun(spec, None, spec))
    return runs


def check_distinct(specs: list[str]) -> list[PolicyRun]:
    """``expand_policies(specs)``, refused (ValueError) where two of them are the same (agent, training seed): its
    rows would be counted twice under one name, or two different policies would share one."""
    runs = expand_policies(specs)
    seen: dict[tuple[str, int | None], str] = {}
    for run in runs:
        key = (run.agent, run.training_seed)
        given = SUPERVISED + run.spec if run.supervised else run.spec
        if key in seen:
            which = run.agent if run.training_seed is None else f"{run.agent} seed {run.training_seed}"
            raise ValueError(f"{which} comes twice (from {seen[key]!r} and {given!r}): give each policy once")
        seen[key] = given
    return runs


def default_policies(pretrained: Path) -> list[str]:
    """The classical side and every agent folder under ``pretrained`` (wmr_gym/agents/) that holds seeds."""
    agents = sorted(p.parent.parent for p in Path(pretrained).glob("*/seed_*/manifest.json"))
    return [*controller_names(in_comparison=True), *(str(p) for p in dict.fromkeys(agents))]


def one_thread() -> None:
    """torch on one thread in every process: the workers share the cores, and the serial run must compute the
    networks with the same arithmetic as the workers for their results to agree bit for bit."""
    import torch

    torch.set_num_threads(1)


@functools.cache
def _policy(run: PolicyRun):
    policy = load_policy(run.spec)
    if run.supervised:
        from wmr_gym.rl.supervisor import Supervised

        return Supervised(policy)
    return policy


def run_cell(run: PolicyRun, cell: Cell, episodes: int):
    """The episodes of one cell for one policy: (metric rows, the first episode's record for the paper scenario)."""
    one_thread()
    return policy_cell_rows(_policy(run), run.agent, run.training_seed, cell, episodes)


def _ray_cell(*args):
    return run_cell(*args)


def fingerprint(spec: str, supervised: bool = False) -> str:
    """What a cached result depends on besides the cell: the run folder's manifest (its checksums), or the tuned
    gains file for the tuned controllers, or the name; under the supervisor, its monitor and fallback too."""
    import hashlib

    from wmr_gym.controllers.registry import REGISTRY
    from wmr_gym.controllers.tuned import TUNED_GAINS

    if supervised:
        import dataclasses

        from wmr_gym.rl.supervisor import DEFAULT_FALLBACK, Monitor

        monitor = json.dumps([DEFAULT_FALLBACK, dataclasses.asdict(Monitor())]).encode()
        return hashlib.sha256(monitor + fingerprint(spec).encode()).hexdigest()
    path = Path(spec) / "manifest.json"
    if path.exists():
        content = path.read_bytes()
    elif spec in REGISTRY and REGISTRY[spec].gains == "tuned" and TUNED_GAINS.exists():
        content = TUNED_GAINS.read_bytes()
    else:
        content = spec.encode()
    return hashlib.sha256(content).hexdigest()


def cached(task: tuple, cache: Path | None):
    """run_cell(*task), read from ``cache`` when a run of the same policy, cell and episodes is there. A cached
    result is data, not a pickle (``save_result``): reading a cache folder never runs code from it."""
    if cache is None:
        return run_cell(*task)
    import dataclasses
    import hashlib

    run, cell, episodes = task
    key = json.dumps([run.agent, run.training_seed, fingerprint(run.spec, run.supervised), dataclasses.asdict(cell),
                      episodes, BASE_SEED])  # fmt: skip
    path = cache / f"{hashlib.sha256(key.encode()).hexdigest()}.npz"
    if path.exists():
        return load_result(path)
    result = run_cell(*task)
    cache.mkdir(parents=True, exist_ok=True)
    save_result(path, result)
    return result


def _plain(value: Any) -> Any:
    """A NumPy scalar as the Python number it holds (for JSON); anything else refused."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"a cached row holds {value!r} of type {type(value).__name__}, which JSON cannot keep")


def save_result(path: Path, result: tuple[list[dict], EpisodeRecord | None]) -> None:
    """One task's (rows, example) as an .npz of plain arrays: the rows as JSON text (Python's float repr, so every
    number comes back bit for bit), the example record's arrays under ``example.<field>`` and
    ``example.extra.<key>``."""
    import dataclasses

    rows, example = result
    arrays: dict[str, np.ndarray] = {"rows": np.array(json.dumps(rows, default=_plain))}
    if example is not None:
        for item in dataclasses.fields(example):
            value = getattr(example, item.name)
            if item.name == "extra":
                arrays.update({f"example.extra.{key}": np.asarray(v) for key, v in value.items()})
            else:
                arrays[f"example.{item.name}"] = np.asarray(value)
    with open(path, "wb") as f:
        np.savez(f, **arrays)  # type: ignore[arg-type]  # NumPy's stubs


def load_result(path: Path) -> tuple[list[dict], EpisodeRecord | None]:
    """``save_result``'s file read back with ``allow_pickle=False``: nothing in it can run code."""
    import dataclasses

    try:
        data = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as exc:  # a pickle among them: NumPy refuses it unread
        raise ValueError(f"{path} is not a cached result (an .npz of plain arrays, read without pickle): "
                         f"{exc}") from exc
    with data:
        rows = json.loads(str(data["rows"]))
        if "example.time" not in data.files:
            return rows, None
        fields: dict[str, Any] = {"extra": {}}
        scalars = {"dt": float, "supply_voltage_v": float, "terminated": bool}
        for item in dataclasses.fields(EpisodeRecord):
            if item.name != "extra":
                value = data[f"example.{item.name}"]
                fields[item.name] = scalars[item.name](value) if item.name in scalars else value
        for name in data.files:
            if name.startswith("example.extra."):
                fields["extra"][name.removeprefix("example.extra.")] = data[name]
    return rows, EpisodeRecord(**fields)


def run(specs: list[str], episodes: int, out: Path, workers: int = 1, use_ray: bool = False,
        address: str | None = None, max_seconds: float | None = None, cells: list[Cell] | None = None,
        cache: Path | None = None, bootstrap_reps: int = 2000, figures: bool = True,
        progress: bool = True) -> list[dict]:  # fmt: skip
    """Evaluate every policy (every seed of every agent) on the test set, or on ``cells``, and write the outputs
    (``figures=False``: the tables alone). ``progress``: a bar with a count and the time left on a terminal, one line
    per policy elsewhere (False: neither)."""
    one_thread()
    entries = check_distinct(specs)
    cells = cells if cells is not None else scenario_cells(max_seconds)
    tasks = [(run, cell, episodes) for run in entries for cell in cells]
    print(f"{len(entries)} policies x {len(cells)} cells x {episodes} episodes", flush=True)
    started = time.perf_counter()
    bar = progress_bar(len(tasks), "comparison", progress, unit="cell")
    if use_ray:
        results = _on_ray(tasks, address, bar)
    elif workers > 1:
        with ProcessPoolExecutor(workers, initializer=one_thread) as pool:
            results = []
            for result in pool.map(cached, tasks, [cache] * len(tasks), chunksize=1):
                results.append(result)
                bar.update(1)
    else:
        results = []
        for k, task in enumerate(tasks, 1):
            results.append(cached(task, cache))
            bar.update(1)
            if k % len(cells) == 0 and not bar.shown and progress:
                print(f"  {task[0].agent} seed {task[0].training_seed}: {time.perf_counter() - started:.0f} s",
                      flush=True)  # fmt: skip
    bar.close()
    print(f"evaluated in {time.perf_counter() - started:.0f} s", flush=True)
    rows = [row for cell_rows, _ in results for row in cell_rows]
    examples = {(task[0].agent, task[1].preset): example for task, (_, example) in zip(tasks, results, strict=True)
                if example is not None}  # fmt: skip
    write_outputs(rows, examples, entries, out, bootstrap_reps, figures)
    return rows


def _on_ray(tasks: list[tuple], address: str | None, bar: Any) -> list:
    """Every task on Ray (a local cluster, or the one at ``address``), the bar moved as they finish."""
    import ray

    ray.init(address=address, log_to_driver=False, **({} if address else {"include_dashboard": False}))  # type: ignore[arg-type]  # Ray's stubs
    remote = ray.remote(num_cpus=1)(_ray_cell)
    pending = [remote.remote(*task) for task in tasks]
    remaining = list(pending)
    while remaining:  # as they finish, for the bar
        done, remaining = ray.wait(remaining, num_returns=1)
        bar.update(len(done))
    results = ray.get(pending)
    ray.shutdown()
    return results


def write_outputs(rows: list[dict], examples: dict, entries: list[PolicyRun], out: Path, bootstrap_reps: int = 2000,
                  figures: bool = True) -> None:  # fmt: skip
    """episodes.csv, summary.csv, aggregate.json (``bootstrap_reps`` resamples), table.md and (``figures``) the
    figures."""
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "episodes.csv", rows)
    summary = summarise(rows)
    write_csv(out / "summary.csv", summary)
    aggregates = aggregate_scores(rows, bootstrap_reps, min(bootstrap_reps, POI_RESAMPLES))
    (out / "aggregate.json").write_text(json.dumps(aggregates, indent=2))
    observed = {run.agent: _policy(run).observed for run in entries}
    (out / "table.md").write_text(markdown_tables(summary, aggregates, observed))
    if figures:
        plot_all(rows, examples, aggregates, out)
    agent_folders = {run.agent: Path(run.spec).parent for run in entries if run.training_seed is not None}
    if agent_folders:
        if figures:
            plot_learning_curves(agent_folders, out / "learning_curves.png")
        costs = training_costs(agent_folders)
        (out / "training.json").write_text(json.dumps(costs, indent=2))
        with open(out / "table.md", "a") as f:
            f.write("\n" + training_table(costs))
    print(f"wrote episodes.csv, summary.csv, aggregate.json, table.md{' and the figures' if figures else ''} to {out}/")

"""Progress on long jobs: a tqdm bar (a count and the time left) on a terminal, nothing elsewhere or when quiet."""

from __future__ import annotations

import sys
from typing import Any


class NoBar:
    """A bar that shows nothing (not on a terminal, quiet, or tqdm missing)."""

    shown = False

    def update(self, n: int = 1) -> None: ...

    def close(self) -> None: ...


def progress_bar(total: int, description: str, enabled: bool = True, unit: str = "task") -> Any:
    """A tqdm bar of ``total`` steps on stderr where ``enabled`` and stderr is a terminal; otherwise a ``NoBar``."""
    if not enabled or not sys.stderr.isatty():
        return NoBar()
    try:
        from tqdm import tqdm
    except ImportError:
        return NoBar()
    bar = tqdm(total=total, desc=description, unit=unit, file=sys.stderr, dynamic_ncols=True)
    bar.shown = True
    return bar


__all__ = ["NoBar", "progress_bar"]


def map_in_processes(function: Any, tasks: list, workers: int, description: str, enabled: bool = True,
                     unit: str = "task") -> list:  # fmt: skip
    """``[function(task) for task in tasks]`` on ``workers`` processes, in order, with a progress bar of the tasks
    (``progress_bar``: on a terminal only, and not when ``enabled`` is False)."""
    from concurrent.futures import ProcessPoolExecutor

    bar = progress_bar(len(tasks), description, enabled=enabled, unit=unit)
    results = []
    with ProcessPoolExecutor(workers) as pool:
        for result in pool.map(function, tasks):
            bar.update()
            results.append(result)
    bar.close()
    return results

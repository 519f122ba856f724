"""argparse types that every command-line script of the suite shares: a bad value is refused in one line naming
the argument (argparse adds the name), with exit status 2, and the same range means the same thing everywhere."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path


def whole_number(low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse type: a whole number in [low, high] (high None: no upper bound)."""
    allowed = f">= {low}" if high is None else f"in [{low}, {high}]"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be a whole number {allowed}, got {text!r}")
        return value

    return parse


def real_number(low: float, high: float, low_open: bool = False, unit: str = "") -> Callable[[str], float]:
    """An argparse type: a finite number in [low, high], or (low, high] with ``low_open``."""
    allowed = f"{'(' if low_open else '['}{low:g}, {high:g}]{' ' + unit if unit else ''}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and (low < value if low_open else low <= value) and value <= high):
            raise argparse.ArgumentTypeError(f"must be a number in {allowed}, got {text!r}")
        return value

    return parse


def path_argument(text: str) -> Path:
    """An argparse type: a file or folder path, refused when empty (``Path("")`` is the current folder, where no
    script should write or read by accident) or holding a NUL byte (which no file system takes)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"must name a file or folder, got an empty path {text!r}")
    if "\0" in text:
        raise argparse.ArgumentTypeError(f"must be a path without NUL bytes, got {text!r}")
    return Path(text)


def folder_argument(text: str) -> Path:
    """An argparse type: a folder to write into, new or existing; ``path_argument``'s refusals, and an existing
    file (which ``mkdir`` would meet with a FileExistsError after the work was done)."""
    path = path_argument(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"must name a folder (new or existing), got the file {text!r}")
    return path


def fresh_out(name: str, root: Path | None = None) -> Path:
    """Where a script writes when ``--out`` is not given: a new folder ``out/<name>-<UTC time>`` under ``root`` (the
    current folder by default; ``out/`` is ignored by git), so that a run never writes over a tracked result. Pass
    ``--out`` to write elsewhere, the committed results' folder included."""
    import datetime

    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%d-%H%M%S-%f")
    return (root if root is not None else Path()) / "out" / f"{name}-{stamp}"


def check_distinct(parser: argparse.ArgumentParser, option: str, values: list | None) -> None:
    """Refuse (one line, exit status 2) an option given the same value twice: two runs of one seed would write one
    folder, and two columns of one policy would count its episodes twice."""
    if values is not None and len(set(values)) != len(values):
        repeated = sorted({str(v) for v in values if values.count(v) > 1})
        parser.error(f"{option} must be distinct, got {', '.join(repeated)} more than once")


__all__ = ["check_distinct", "folder_argument", "fresh_out", "path_argument", "real_number", "whole_number"]

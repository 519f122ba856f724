"""What the scripts that generate committed files share: write them, or check that they are up to date."""

from __future__ import annotations

import sys
from pathlib import Path


def write_or_check(expected: dict[Path, bytes], root: Path, command: str, check: bool,
                   extra: set[Path] | None = None) -> int:  # fmt: skip
    """Write every file of ``expected`` (path -> content), or with ``check`` return 1 (naming them) if any differs
    from what is on disk or if a file of ``extra`` (found there) would not be written. Returns the exit status."""
    if check:
        stale = [str(p.relative_to(root)) for p, content in expected.items()
                 if not p.exists() or p.read_bytes() != content]  # fmt: skip
        stale += [str(p.relative_to(root)) for p in (extra or set()) - set(expected)]
        if stale:
            print(f"out of date: {stale}: run {command}", file=sys.stderr)
            return 1
        return 0
    for path, content in expected.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)
    return 0

"""The gains baselines/tune.py found on the validation set (``tuned_gains.json``), by law."""

from __future__ import annotations

import json
from pathlib import Path

TUNED_GAINS = Path(__file__).resolve().parent / "tuned_gains.json"  # written by baselines/tune.py


def tuned_gains(law: str) -> dict[str, float]:
    """The tuned gains of ``law`` ("smc" or "kanayama"), by name."""
    shipped = json.loads(TUNED_GAINS.read_text()) if TUNED_GAINS.exists() else {}
    if law not in shipped:
        raise ValueError(f"no tuned gains for {law!r} in {TUNED_GAINS} (it has {sorted(shipped)}): "
                         "run python baselines/tune.py --write")  # fmt: skip
    return dict(shipped[law]["gains"])


__all__ = ["TUNED_GAINS", "tuned_gains"]

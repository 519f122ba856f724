"""The gains baselines/tune.py found on the validation set (``tuned_gains.json``), by law."""

from __future__ import annotations

import json
from pathlib import Path

from wmr_gym.controllers.base import TrackingController

TUNED_GAINS = Path(__file__).resolve().parent / "tuned_gains.json"  # written by baselines/tune.py


def tuned_gains(law: str) -> dict[str, float]:
    """The tuned gains of ``law`` ("smc" or "kanayama"), by name."""
    shipped = json.loads(TUNED_GAINS.read_text()) if TUNED_GAINS.exists() else {}
    if law not in shipped:
        raise ValueError(f"no tuned gains for {law!r} in {TUNED_GAINS} (it has {sorted(shipped)}): "
                         "run python baselines/tune.py --write")  # fmt: skip
    return dict(shipped[law]["gains"])


def tuned_controller(law: str) -> TrackingController:
    """The controller of ``law`` ("smc" or "kanayama") with its tuned gains: the registry's ``<law>_tuned``."""
    from wmr_gym.controllers.registry import controller_entry

    return controller_entry(f"{law}_tuned").build()


__all__ = ["TUNED_GAINS", "tuned_controller", "tuned_gains"]

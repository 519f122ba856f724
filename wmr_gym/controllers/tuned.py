"""The classical controllers with the gains baselines/tune.py found on the validation set (``tuned_gains.json``)."""

from __future__ import annotations

import json
from pathlib import Path

from wmr_gym.controllers.base import TrackingController
from wmr_gym.controllers.kanayama import KanayamaController
from wmr_gym.controllers.smc import SlidingModeController

TUNED_GAINS = Path(__file__).resolve().parent / "tuned_gains.json"  # written by baselines/tune.py
_LAWS: dict[str, type[TrackingController]] = {"smc": SlidingModeController, "kanayama": KanayamaController}


def tuned_controller(name: str) -> TrackingController:
    """The controller ``name`` ("smc" or "kanayama") with the gains baselines/tune.py found on the validation set."""
    if name not in _LAWS:
        raise ValueError(f"tuned gains exist for {sorted(_LAWS)}, got {name!r}")
    shipped = json.loads(TUNED_GAINS.read_text()) if TUNED_GAINS.exists() else {}
    if name not in shipped:
        raise ValueError(f"no tuned gains for {name!r} in {TUNED_GAINS}: run python baselines/tune.py --write")
    return _LAWS[name](**shipped[name]["gains"])


__all__ = ["TUNED_GAINS", "tuned_controller"]

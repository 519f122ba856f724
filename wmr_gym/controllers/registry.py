"""Every classical controller of the suite by name, in one table: a new law is one ``register_controller`` call.

    entry = controller_entry("smc_tuned")
    controller = entry.build()            # a TrackingController (the MPC: see wmr_gym.rl.policies.MPCPolicy)

Each entry says what the rest of the suite needs to know about a name: how to build it (its class and where its
gains come from), its label in tables, whether a residual agent can correct it, whether the comparison runs it,
which C export has it (``c_law``) and, for a law that ``baselines/tune.py`` tunes, its search space. The names are
the ones run manifests record (``"smc"``, ``"smc_tuned"``, ``"feedforward"``): they never change meaning.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from wmr_gym.controllers.base import TrackingController
from wmr_gym.controllers.feedforward import FeedforwardController
from wmr_gym.controllers.kanayama import KanayamaController
from wmr_gym.controllers.mpc import MPCController
from wmr_gym.controllers.smc import SlidingModeController
from wmr_gym.controllers.tuned import tuned_gains

GAIN_SOURCES = ("paper", "tuned", "none")
# a law's (default gains, {gain: (low, high)} searched log-uniformly)
SearchSpace = tuple[Mapping[str, float], Mapping[str, tuple[float, float]]]


@dataclass(frozen=True)
class ControllerEntry:
    """One named controller.

    Attributes:
        name: the name load_policy, ResidualControl, manifests and the comparison use.
        cls: its class; built with no arguments (``gains="paper"`` or ``"none"``) or with the tuned gains of
            ``law`` (``gains="tuned"``).
        label: how tables and descriptions name it ("the tuned SMC").
        law: the control law it is an instance of ("smc" for "smc_tuned"): the key of its tuned gains and search
            space.
        gains: "paper" (the class's defaults: Table 2 for the SMC), "tuned" (baselines/tune.py's, validation set)
            or "none" (a law without gains).
        planner: it reads the env's reference preview, so it is built per env (the MPC) rather than once.
        residual_base: a residual agent can correct it (``ResidualControl(controller=name)``).
        in_comparison: benchmarks/compare.py runs it on the classical side.
        c_law: the law the C export writes for it ("smc", "kanayama", "feedforward"), or None if it has none.
        fixed_point: the fixed-point C export has it too.
        search_space: what baselines/tune.py searches for this law (on the paper-gains entry), or None.
        reads_ahead: it reads v_r and w_r 0.2 s ahead (the env's ``reference_ahead`` feature) in place of the
            current ones, so that its feedforward anticipates the motors' lag.
    """

    name: str
    cls: type
    label: str
    law: str
    gains: str = "paper"
    planner: bool = False
    residual_base: bool = False
    in_comparison: bool = True
    c_law: str | None = None
    fixed_point: bool = False
    search_space: SearchSpace | None = field(default=None, compare=False)
    reads_ahead: bool = False

    def __post_init__(self) -> None:
        if self.gains not in GAIN_SOURCES:
            raise ValueError(f"gains must be one of {list(GAIN_SOURCES)}, got {self.gains!r}")
        if not self.planner and not issubclass(self.cls, TrackingController):
            raise ValueError(f"cls must be a TrackingController subclass (or planner=True), got {self.cls!r}")

    def build(self, **gains: float) -> TrackingController:
        """A fresh controller: the entry's gains, with ``gains`` (by name) replacing them."""
        if self.planner:
            raise ValueError(f"{self.name!r} plans over the env's reference: build it with load_policy(name, env)")
        if self.gains == "tuned":
            gains = {**tuned_gains(self.law), **gains}
        return self.cls(**gains)


_REGISTRY: dict[str, ControllerEntry] = {}
REGISTRY: Mapping[str, ControllerEntry] = MappingProxyType(_REGISTRY)  # name -> entry, in registration order


def register_controller(entry: ControllerEntry) -> ControllerEntry:
    """Add ``entry`` (its name must be new); returns it."""
    if entry.name in _REGISTRY:
        raise ValueError(f"a controller named {entry.name!r} is registered already")
    _REGISTRY[entry.name] = entry
    return entry


def unregister_controller(name: str) -> None:
    """Remove a registered name (for tests that register a toy law)."""
    _REGISTRY.pop(name, None)


def controller_entry(name: str) -> ControllerEntry:
    """The entry of ``name``; a ValueError naming the registered ones (and the closest) otherwise."""
    if isinstance(name, str) and name in _REGISTRY:
        return _REGISTRY[name]
    close = difflib.get_close_matches(str(name), list(_REGISTRY), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ValueError(f"controller must be one of {list(_REGISTRY)}, got {name!r}{hint}")


def controller_names(**where: object) -> tuple[str, ...]:
    """The registered names whose entries have every attribute in ``where`` equal to the value given, in order:
    ``controller_names(residual_base=True)``."""
    return tuple(e.name for e in _REGISTRY.values() if all(getattr(e, k) == v for k, v in where.items()))


register_controller(ControllerEntry(
    "smc", SlidingModeController, "the SMC", "smc", residual_base=True, c_law="smc", fixed_point=True,
    search_space=(
        {"c1": 0.6, "eta1": 1.2, "eta2": 0.1, "delta1": 0.05, "delta2": 0.01},  # Table 2
        {"c1": (0.55, 6.0), "eta1": (0.1, 10.0), "eta2": (0.01, 1.0), "delta1": (0.005, 0.5), "delta2": (0.001, 0.1)},
    ),
))  # fmt: skip
register_controller(ControllerEntry(
    "smc_tuned", SlidingModeController, "the tuned SMC", "smc", gains="tuned", residual_base=True, c_law="smc",
    fixed_point=True,
))  # fmt: skip
register_controller(ControllerEntry(
    "kanayama", KanayamaController, "Kanayama", "kanayama", residual_base=True, c_law="kanayama", fixed_point=True,
    search_space=(
        {"kx": 1.0, "ky": 16.0, "ktheta": 8.0},
        {"kx": (0.1, 10.0), "ky": (1.0, 100.0), "ktheta": (0.5, 50.0)},
    ),
))  # fmt: skip
register_controller(ControllerEntry(
    "kanayama_tuned", KanayamaController, "tuned Kanayama", "kanayama", gains="tuned", residual_base=True,
    c_law="kanayama", fixed_point=True,
))  # fmt: skip
# the tuned law fed the reference 0.2 s ahead (docs/deployment.md): the same gains, a preview of the reference
register_controller(ControllerEntry(
    "kanayama_tuned_ahead", KanayamaController, "tuned Kanayama, 0.2 s ahead", "kanayama", gains="tuned",
    in_comparison=False, c_law="kanayama", fixed_point=True, reads_ahead=True,
))  # fmt: skip
register_controller(ControllerEntry("mpc", MPCController, "the MPC", "mpc", planner=True))
register_controller(ControllerEntry(
    "feedforward", FeedforwardController, "the feedforward", "feedforward", gains="none", residual_base=True,
    in_comparison=False, c_law="feedforward",
))  # fmt: skip


def tuned_controller(law: str) -> TrackingController:
    """The controller of ``law`` ("smc" or "kanayama") with its tuned gains: the registry's ``<law>_tuned``."""
    return controller_entry(f"{law}_tuned").build()


def search_spaces() -> dict[str, SearchSpace]:
    """law -> its search space, for every registered law that has one (baselines/tune.py)."""
    return {e.law: e.search_space for e in _REGISTRY.values() if e.search_space is not None}


__all__ = [
    "ControllerEntry",
    "REGISTRY",
    "controller_entry",
    "controller_names",
    "register_controller",
    "search_spaces",
    "tuned_controller",
    "unregister_controller",
]

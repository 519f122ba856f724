"""What an env step returns, defined once for the single env (Python floats) and the vector env (arrays).

* The observation's features, in a table (name, unit, bound): the error state (10) in the robot's frame, the
  reference velocities, and the optional ``EXTRA_OBSERVATIONS``.
* The reward of the Rewards section (``tracking_reward``) and its costs.
* The info dictionary's keys (``INFO_KEYS``, with units) and its in-domain flag (15).

The functions are elementwise: Python floats with ``ScalarOps``, NumPy arrays with ``ArrayOps``, with the same
IEEE arithmetic either way, so the single and the vector env agree bit for bit.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from wmr_gym.model.ops import ScalarOps

DEFAULT_REWARD_WEIGHTS = (0.8, 0.1, 0.1)  # position, heading, action rate
MAX_ACTION_CHANGE = 2.0 * math.sqrt(2.0)  # |a_t - a_(t-1)| between opposite corners of the action box
POSITION_SCALES_M = (0.02, 0.5)  # the position cost's fine and coarse scales
HEADING_SCALE_RAD = 0.5  # the heading cost's scale
POSITION_BOUND_LOST_DISTANCES = 2.0  # x_e and y_e are clipped to this many lost distances
WHEEL_SPEED_BOUND = 1.5  # measured wheel speeds over the no-load top speed are clipped to +-1.5
ERROR_INTEGRAL_LIMIT_METRE_SECONDS = 1.0  # the integrals of x_e and y_e (m s) are clipped to +-1 m s
# the fine_error feature's scale: tanh(x_e / 5 mm) resolves millimetres, where the running normalisation of x_e
# (sigma of about 6-10 cm over training) leaves 1 mm at 0.01-0.016 sigma
FINE_ERROR_SCALE_M = 0.005
# the reference_ahead feature's lead: the reference's velocities 0.2 s ahead. The command reaches the body through
# the PI loops and the motors' lag, so a law fed the velocities of 0.2 s later anticipates a turn instead of
# following it (chosen on the validation cells, the tuned Kanayama law's steady state: docs/deployment.md)
REFERENCE_AHEAD_S = 0.2
# the reference_preview feature's leads: the reference's velocities 0.5 s and 1 s ahead. The MPC plans 1.5 s ahead,
# and cut to 0.5 s it tracks the random references 6 % worse (docs/deployment.md, the MPC's horizons), so a student
# that imitates it needs to see the reference about as far ahead
REFERENCE_PREVIEW_S = (0.5, 1.0)
DOMAIN_C1 = 0.6  # c1 of Table 2, for the in-domain flag (15) in info


class Feature(NamedTuple):
    """One entry of the observation: its name, unit and the bound it is clipped to (or lies within), as text and,
    where it does not depend on the env's configuration, as the number of the observation space."""

    name: str
    unit: str
    bound: str
    limit: float | None = None


OBSERVATION_FEATURES = (
    Feature("x_e", "m", "+-2 lost_distance_m"),
    Feature("y_e", "m", "+-2 lost_distance_m"),
    Feature("theta_e", "rad", "[-pi, pi]"),
    Feature("v_r", "m/s", "+-max_linear_speed_m_per_s"),
    Feature("w_r", "rad/s", "+-max_angular_speed_rad_per_s"),
)
class FeatureInputs(NamedTuple):
    """What an optional feature's value is computed from, for one robot (floats) or a batch ((N,) arrays):
    ``base`` the first five entries of the observation (x_e and y_e as observed, clipped; theta_e; v_r; w_r),
    ``wheel_speeds`` measured (right, left) in rad/s, ``last_action`` (v, w), ``error_integral`` (x, y) in m s,
    ``max_wheel_speed`` the no-load top speed in rad/s, ``reference_ahead`` the reference's (v_r, w_r)
    ``REFERENCE_AHEAD_S`` ahead in m/s and rad/s and ``reference_preview`` its (v_r, w_r) at each lead of
    ``REFERENCE_PREVIEW_S``, flat: (v_r at 0.5 s, w_r at 0.5 s, v_r at 1 s, w_r at 1 s)."""

    base: Any  # sequences of floats or of (N,) arrays, or (k, N) arrays
    wheel_speeds: Any
    last_action: Any
    error_integral: Any
    max_wheel_speed: float
    reference_ahead: Any = None  # (v_r, w_r) REFERENCE_AHEAD_S ahead, where the env observes them
    reference_preview: Any = None  # (v_r, w_r) at each lead of REFERENCE_PREVIEW_S, where the env observes them


@dataclass(frozen=True)
class ObservationFeature:
    """An optional observation feature (``extra_observations=[name, ...]``), everything about it in one place.

    Attributes:
        name: what ``extra_observations`` names it by.
        entries: its entries in the observation, in order (name, unit, bound, the space's limit).
        values: its entries' values from ``FeatureInputs``, elementwise with ``ops`` (ScalarOps or ArrayOps), so
            that the single and the vector env agree bit for bit.
        travel: per entry, (the entry whose value it takes in the travel frame, the sign): driving backwards the
            robot's front and back are exchanged.
        speed_power: per entry, the power of k = |v_r| / 0.2 m/s it is multiplied by in the speed frame.
        c_values: C statements that append its entries to ``obs[k++]`` in the export's firmware step (they read
            ``obs``, ``wheel_speeds`` and the state ``s``); None where the C export does not have it.
        c_comment: a comment for its C branch.
        c_constants: the C constants (name -> value) its statements read, given the robot's no-load top speed.
    """

    name: str
    entries: tuple[Feature, ...]
    values: Callable[[FeatureInputs, Any], list]
    travel: tuple[tuple[str, float], ...]
    speed_power: tuple[int, ...]
    c_values: tuple[str, ...] | None = None
    c_comment: str = ""
    c_constants: Callable[[float], dict[str, float]] = field(default=lambda max_wheel_speed: {})

    def __post_init__(self) -> None:
        if not (len(self.entries) == len(self.travel) == len(self.speed_power)):
            raise ValueError(f"feature {self.name!r}: entries, travel and speed_power must have one item per entry")


def _wheel_speed_values(inputs: FeatureInputs, ops: Any) -> list:  # measured, over the no-load top speed
    return [ops.clip(w / inputs.max_wheel_speed, -WHEEL_SPEED_BOUND, WHEEL_SPEED_BOUND) for w in inputs.wheel_speeds]


def _fine_error_values(inputs: FeatureInputs, ops: Any) -> list:
    return [ops.tanh(e / FINE_ERROR_SCALE_M) for e in inputs.base[:2]]


_FEATURES: dict[str, ObservationFeature] = {}


def register_feature(feature: ObservationFeature) -> ObservationFeature:
    """Make ``feature`` available to ``extra_observations`` (its name and entry names must be new); returns it."""
    taken = {e.name for e in OBSERVATION_FEATURES} | {e.name for f in _FEATURES.values() for e in f.entries}
    if feature.name in _FEATURES or taken & {e.name for e in feature.entries}:
        raise ValueError(f"a feature named {feature.name!r} (or one of its entries) is registered already")
    _FEATURES[feature.name] = feature
    return feature


def unregister_feature(name: str) -> None:
    """Remove a registered feature (for tests that register a toy one)."""
    _FEATURES.pop(name, None)


def observation_feature(name: str) -> ObservationFeature:
    return _FEATURES[name]


def feature_registry() -> dict[str, ObservationFeature]:
    """name -> feature, every optional feature in registration order (a copy)."""
    return dict(_FEATURES)


register_feature(ObservationFeature(
    "wheel_speeds",
    (Feature("wheel_speed_right", "1 (over the no-load top speed)", "+-1.5", WHEEL_SPEED_BOUND),
     Feature("wheel_speed_left", "1 (over the no-load top speed)", "+-1.5", WHEEL_SPEED_BOUND)),
    _wheel_speed_values,
    travel=(("wheel_speed_left", -1.0), ("wheel_speed_right", -1.0)),  # the other wheel, turning the other way
    speed_power=(-1, -1),
    c_values=("obs[k++] = clampf(wheel_speeds[0] * INV_MAX_WHEEL_SPEED, -WHEEL_SPEED_BOUND, WHEEL_SPEED_BOUND);",
              "obs[k++] = clampf(wheel_speeds[1] * INV_MAX_WHEEL_SPEED, -WHEEL_SPEED_BOUND, WHEEL_SPEED_BOUND);"),
    c_constants=lambda top: {"INV_MAX_WHEEL_SPEED": 1.0 / top, "WHEEL_SPEED_BOUND": WHEEL_SPEED_BOUND},
))  # fmt: skip
register_feature(ObservationFeature(
    "last_action",
    (Feature("last_action_v", "1", "+-1", 1.0), Feature("last_action_w", "1", "+-1", 1.0)),
    lambda inputs, ops: list(inputs.last_action),
    travel=(("last_action_v", -1.0), ("last_action_w", 1.0)), speed_power=(-1, -1),
    c_values=("obs[k++] = s->last_action[0];", "obs[k++] = s->last_action[1];"),
))  # fmt: skip
register_feature(ObservationFeature(
    "error_integral",
    (Feature("integral_x_e", "m s", "+-1", ERROR_INTEGRAL_LIMIT_METRE_SECONDS),
     Feature("integral_y_e", "m s", "+-1", ERROR_INTEGRAL_LIMIT_METRE_SECONDS)),
    lambda inputs, ops: list(inputs.error_integral),
    travel=(("integral_x_e", -1.0), ("integral_y_e", -1.0)), speed_power=(1, 1),
    c_values=("obs[k++] = s->error_integral[0];", "obs[k++] = s->error_integral[1];"),
    c_constants=lambda top: {"INTEGRAL_LIMIT": ERROR_INTEGRAL_LIMIT_METRE_SECONDS},
))  # fmt: skip
register_feature(ObservationFeature(
    "fine_error",
    (Feature("fine_x_e", "1: tanh(x_e / 5 mm)", "+-1", 1.0), Feature("fine_y_e", "1: tanh(y_e / 5 mm)", "+-1", 1.0)),
    _fine_error_values,
    travel=(("fine_x_e", -1.0), ("fine_y_e", -1.0)), speed_power=(0, 0),
    c_values=("obs[k++] = tanhf(obs[0] * INV_FINE_SCALE);", "obs[k++] = tanhf(obs[1] * INV_FINE_SCALE);"),
    c_comment="tanh(x_e / 5 mm), tanh(y_e / 5 mm)",
    c_constants=lambda top: {"INV_FINE_SCALE": 1.0 / FINE_ERROR_SCALE_M},
))  # fmt: skip
register_feature(ObservationFeature(
    "reference_ahead",
    (Feature("v_r_ahead", "m/s: v_r 0.2 s ahead", "+-max_linear_speed_m_per_s"),
     Feature("w_r_ahead", "rad/s: w_r 0.2 s ahead", "+-max_angular_speed_rad_per_s")),
    lambda inputs, ops: list(inputs.reference_ahead),
    travel=(("v_r_ahead", -1.0), ("w_r_ahead", 1.0)), speed_power=(-1, -1),  # as v_r and w_r
    # the last two of ref: WMR_REF_DIM is 7, or 11 after reference_preview's four, where the policy observes the
    # feature (elsewhere the branch never runs)
    c_values=("obs[k++] = ref[WMR_REF_DIM - 2];", "obs[k++] = ref[WMR_REF_DIM - 1];"),
    c_comment="v_r and w_r 0.2 s ahead: the last two of the caller's ref",
))  # fmt: skip
register_feature(ObservationFeature(
    "reference_preview",
    tuple(entry for lead in REFERENCE_PREVIEW_S for entry in (
        Feature(f"v_r_{lead:g}s", f"m/s: v_r {lead:g} s ahead", "+-max_linear_speed_m_per_s"),
        Feature(f"w_r_{lead:g}s", f"rad/s: w_r {lead:g} s ahead", "+-max_angular_speed_rad_per_s"))),
    lambda inputs, ops: list(inputs.reference_preview),
    travel=tuple(pair for lead in REFERENCE_PREVIEW_S for pair in ((f"v_r_{lead:g}s", -1.0), (f"w_r_{lead:g}s", 1.0))),
    speed_power=(-1,) * (2 * len(REFERENCE_PREVIEW_S)),  # as v_r and w_r
    # ref[5] to ref[8], before the reference_ahead entries (WMR_AHEAD_DIM, the last two of ref where observed);
    # written from the end of ref so that a policy without the feature indexes inside it where the branch never runs
    c_values=tuple(f"obs[k++] = ref[WMR_REF_DIM - WMR_AHEAD_DIM - {2 * len(REFERENCE_PREVIEW_S) - j}];"
                   for j in range(2 * len(REFERENCE_PREVIEW_S))),
    c_comment="v_r and w_r 0.5 s and 1 s ahead: the caller's ref[5] to ref[8]",
))  # fmt: skip
# 0.1's view: name -> its entries (for the shipped features)
EXTRA_OBSERVATIONS = {name: feature.entries for name, feature in _FEATURES.items()}


class InfoKey(NamedTuple):
    """One key of the step's info: its name, unit and shape for one robot (the vector env adds a leading N)."""

    name: str
    unit: str
    shape: tuple[int, ...]


INFO_KEYS = (
    InfoKey("pose", "m, m, rad: the axle midpoint (x, y, theta), the truth", (3,)),
    InfoKey("reference_pose", "m, m, rad: (x_r, y_r, theta_r)", (3,)),
    InfoKey("error", "m, m, rad: the true error state (10)", (3,)),
    InfoKey("position_error", "m: the distance to the reference", ()),
    InfoKey("command", "m/s, rad/s: (v, w) after the limiter", (2,)),
    InfoKey("wheel_setpoints", "rad/s: (right, left)", (2,)),
    InfoKey("wheel_speeds", "rad/s: (right, left), the truth", (2,)),
    InfoKey("voltages", "V: (right, left), the PI loops' outputs", (2,)),
    InfoKey("lateral_slip", "m/s: the axle's sideways speed", ()),
    InfoKey("in_domain", "bool: inside the domain (15) (c1 = 0.6)", ()),
    InfoKey("time", "s since reset", ()),
    InfoKey("reward_position", "1: the position cost in [0, 1]", ()),
    InfoKey("reward_heading", "1: the heading cost in [0, 1]", ()),
    InfoKey("reward_action_rate", "1: the action-rate cost in [0, 1]", ()),
)
INFO_NAMES = tuple(key.name for key in INFO_KEYS)
ODOMETRY_INFO_KEYS = (
    InfoKey("pose_estimate", "m, m, rad: the odometry's pose", (3,)),
    InfoKey("error_estimate", "m, m, rad: the error the robot believes (observed)", (3,)),
)  # with pose_source="odometry"
ODOMETRY_INFO_NAMES = tuple(key.name for key in ODOMETRY_INFO_KEYS)


def observation_high(
    lost_distance_m: float, max_linear_speed_m_per_s: float, max_angular_speed_rad_per_s: float, extras: tuple[str, ...]
) -> np.ndarray:
    """The observation space's upper bound (float32, the lower is its negative), features in the env's order."""
    bound = POSITION_BOUND_LOST_DISTANCES * lost_distance_m
    high = [bound, bound, math.pi, max_linear_speed_m_per_s, max_angular_speed_rad_per_s]
    configured = {"+-max_linear_speed_m_per_s": max_linear_speed_m_per_s,
                  "+-max_angular_speed_rad_per_s": max_angular_speed_rad_per_s}  # fmt: skip
    for name in extras:
        high += [float(configured[entry.bound] if entry.limit is None else entry.limit)
                 for entry in _FEATURES[name].entries]  # fmt: skip
    return np.array(high, dtype=np.float32)


def check_extra_observations(extras: Any) -> tuple[str, ...]:
    """The names as a tuple; ValueError unless they are distinct names of registered features."""
    known = sorted(_FEATURES)
    if isinstance(extras, str):
        raise ValueError(f"extra_observations must be a sequence of names, not one string: got {extras!r}")
    try:
        names = tuple(extras)
    except TypeError as exc:
        raise ValueError(f"extra_observations must be a sequence of names from {known}, got {extras!r}") from exc
    unknown = [name for name in names if not isinstance(name, str) or name not in _FEATURES]
    if unknown or len(set(names)) != len(names):
        close = [difflib.get_close_matches(str(n), known, n=1) for n in unknown]
        hints = [f"{n!r} (did you mean {c[0]!r}?)" for n, c in zip(unknown, close, strict=True) if c]
        hint = f"; {', '.join(hints)}" if hints else ""
        raise ValueError(f"extra_observations must be distinct names from {known}, got {extras!r}{hint}")
    return names


def feature_names(extras: tuple[str, ...]) -> tuple[str, ...]:
    """The name of every entry of the observation, in order (recorded with trained agents)."""
    return tuple(f.name for f in OBSERVATION_FEATURES) + tuple(e.name for n in extras for e in _FEATURES[n].entries)


def tracking_reward(distance_m: Any, heading_error_rad: Any, action_rate: Any, weights, ops: Any = ScalarOps):
    """The reward of the Rewards section and its position and heading costs; elementwise (ScalarOps or ArrayOps).

    ``action_rate`` is |a_t - a_(t-1)| / (2 sqrt 2), in [0, 1]. The position cost has two scales: a fine one
    (2 cm), steep where the last centimetres are won, and a coarse one (0.5 m) that still slopes when the robot is
    far off. With the fine one alone the cost saturates beyond 10 cm, and an agent far from the reference learns
    to reduce the heading error it can still change (drive parallel to the reference) instead of closing the gap.
    """
    fine, coarse = POSITION_SCALES_M
    position_cost = 0.5 * ops.tanh(distance_m / fine) + 0.5 * ops.tanh(distance_m / coarse)
    heading_cost = ops.tanh(ops.abs(heading_error_rad) / HEADING_SCALE_RAD)
    w_position, w_heading, w_rate = weights
    reward = 1.0 - (w_position * position_cost + w_heading * heading_cost + w_rate * action_rate)
    return reward, position_cost, heading_cost


def action_rate(change_v: Any, change_w: Any, ops: Any = ScalarOps) -> Any:
    """|a_t - a_(t-1)| / (2 sqrt 2), in [0, 1], from the change of each action component. Elementwise."""
    return ops.sqrt(change_v * change_v + change_w * change_w) / MAX_ACTION_CHANGE


def integrate_error(integral_x: Any, integral_y: Any, x_e: Any, y_e: Any, dt_s: float, ops: Any = ScalarOps):
    """One control period of the error integral (the ``error_integral`` feature), clipped to +-1 m s."""
    limit = ERROR_INTEGRAL_LIMIT_METRE_SECONDS
    return ops.clip(integral_x + dt_s * x_e, -limit, limit), ops.clip(integral_y + dt_s * y_e, -limit, limit)


def extra_feature_values(extras: tuple[str, ...], inputs: FeatureInputs, ops: Any = ScalarOps) -> list:
    """The optional features in the order of ``extras``, as a flat list of values (floats for one robot, (N,)
    arrays for a batch)."""
    values: list = []
    for name in extras:
        values += _FEATURES[name].values(inputs, ops)
    return values


# The travel frame: driving backwards (v_r < 0) along a reference is driving forwards with the robot's front and
# back exchanged, its heading turned by pi. There x_e, y_e and v_r change sign, theta_e and w_r do not, the right
# wheel is the left one turning the other way, and the command v changes sign (w does not). Each entry of the
# observation: (the feature whose value it takes there, the sign).
BASE_TRAVEL_FRAME = {"x_e": ("x_e", -1.0), "y_e": ("y_e", -1.0), "theta_e": ("theta_e", 1.0), "v_r": ("v_r", -1.0),
                     "w_r": ("w_r", 1.0)}  # fmt: skip


def _per_entry(name: str, base: dict[str, Any], attribute: str) -> Any:
    """The value ``attribute`` (a per-entry tuple of the features) gives the entry ``name``, or ``base[name]``."""
    if name in base:
        return base[name]
    for feature in _FEATURES.values():
        for entry, value in zip(feature.entries, getattr(feature, attribute), strict=True):
            if entry.name == name:
                return value
    raise KeyError(name)


def travel_frame_entry(name: str) -> tuple[str, float]:
    """(the entry whose value ``name`` takes in the travel frame, the sign)."""
    return _per_entry(name, BASE_TRAVEL_FRAME, "travel")


TRAVEL_FRAME = {name: travel_frame_entry(name) for name in feature_names(tuple(_FEATURES))}  # the shipped entries


def travel_frame_observation(observation: Any, features: tuple[str, ...]) -> np.ndarray:
    """The observation(s) (..., len(features)) in the travel frame: unchanged where v_r >= 0, the robot's front and
    back exchanged where v_r < 0 (``TRAVEL_FRAME``). Exact (sign changes and a permutation), float32."""
    obs = np.asarray(observation, dtype=np.float32)
    index = {name: k for k, name in enumerate(features)}
    source = [index[travel_frame_entry(name)[0]] for name in features]
    sign = np.array([travel_frame_entry(name)[1] for name in features], dtype=np.float32)
    return np.where(obs[..., 3:4] < 0.0, obs[..., source] * sign, obs)


def travel_frame_action(action: Any, observation: Any) -> np.ndarray:
    """An action (..., 2) chosen in the travel frame, as the env takes it: v's sign changed where v_r < 0."""
    act = np.asarray(action, dtype=np.float32)
    v_r = np.asarray(observation, dtype=np.float32)[..., 3]
    return np.stack([np.where(v_r < 0.0, -act[..., 0], act[..., 0]), act[..., 1]], axis=-1)


# The speed frame: the kinematics (7)-(8) look the same at any speed with time rescaled, t' = k t, k = |v_r| / V0:
# the path and the errors are unchanged, every speed is divided by k, a time integral multiplied by it. An agent in
# this frame always sees the reference at V0 (the training draws' mean speed) with its curvature, and its action is
# multiplied by k on the way back. The motors do not rescale (their time constants and limits are the robot's), so
# the symmetry is of the kinematics only. Each entry: the power of k it is multiplied by.
SPEED_FRAME_NOMINAL_M_PER_S = 0.2
SPEED_FRAME_FLOOR_M_PER_S = 0.05  # k stays above 0.25: a reference that stops or turns on the spot keeps a frame
BASE_SPEED_FRAME = {"x_e": 0, "y_e": 0, "theta_e": 0, "v_r": -1, "w_r": -1}


def speed_frame_power(name: str) -> int:
    """The power of k the entry ``name`` is multiplied by in the speed frame."""
    return _per_entry(name, BASE_SPEED_FRAME, "speed_power")


SPEED_FRAME = {name: speed_frame_power(name) for name in feature_names(tuple(_FEATURES))}  # the shipped entries


def speed_frame_factor(observation: Any) -> np.ndarray:
    """k = max(|v_r|, 5 cm/s) / 0.2 m/s of observation(s) (..., n), shape (..., 1), float32."""
    v_r = np.abs(np.asarray(observation, dtype=np.float32)[..., 3:4])
    return np.maximum(v_r, np.float32(SPEED_FRAME_FLOOR_M_PER_S)) / np.float32(SPEED_FRAME_NOMINAL_M_PER_S)


def speed_frame_observation(observation: Any, features: tuple[str, ...]) -> np.ndarray:
    """The observation(s) in the speed frame: each entry times k to the power ``SPEED_FRAME`` gives it."""
    obs = np.asarray(observation, dtype=np.float32)
    power = np.array([speed_frame_power(name) for name in features], dtype=np.float32)
    return (obs * speed_frame_factor(obs) ** power).astype(np.float32)


def speed_frame_action(action: Any, observation: Any) -> np.ndarray:
    """An action (..., 2) chosen in the speed frame, as the env takes it: times k (both components)."""
    return (np.asarray(action, dtype=np.float32) * speed_frame_factor(observation)).astype(np.float32)


__all__ = [
    "SPEED_FRAME",
    "speed_frame_action",
    "speed_frame_factor",
    "speed_frame_observation",
    "TRAVEL_FRAME",
    "travel_frame_action",
    "travel_frame_observation",
    "DEFAULT_REWARD_WEIGHTS",
    "DOMAIN_C1",
    "ERROR_INTEGRAL_LIMIT_METRE_SECONDS",
    "EXTRA_OBSERVATIONS",
    "FINE_ERROR_SCALE_M",
    "REFERENCE_AHEAD_S",
    "INFO_KEYS",
    "INFO_NAMES",
    "MAX_ACTION_CHANGE",
    "OBSERVATION_FEATURES",
    "ODOMETRY_INFO_NAMES",
    "action_rate",
    "check_extra_observations",
    "extra_feature_values",
    "feature_names",
    "integrate_error",
    "observation_high",
    "tracking_reward",
]

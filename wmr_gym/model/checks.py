"""Checks of the values a user passes in, with errors that name the argument, the value and what is allowed.

A wrong type raises TypeError, a value of the right type outside its range raises ValueError. Real numbers are
Python ints and floats and NumPy's integer and floating scalars (``np.float32(0.5)`` is accepted, ``True`` and
``"0.5"`` are not); they come back as Python floats, so the arithmetic downstream is the same whatever the input's
type. docs/usage.md, "Inputs", lists the ranges.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

REAL_TYPES = (int, float, np.integer, np.floating)


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str) -> str:
    unit = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{unit}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}{unit}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}{unit}"
    return "finite"


def real(
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a Python float, checked to be a finite real number within [low, high] (or open ends)."""
    allowed = _range_text(low, high, low_open, high_open, unit)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, REAL_TYPES):
        raise TypeError(f"{name} must be a real number {allowed}, got {value!r} of type {type(value).__name__}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number {allowed}, got {value!r}")
    if low is not None and (number < low or (low_open and number == low)):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    if high is not None and (number > high or (high_open and number == high)):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return number


def whole(name: str, value: Any, low: int, high: int | None = None) -> int:
    """``value`` as a Python int, checked to be a whole number in [low, high]: an int or NumPy integer, or a float
    with a whole value (3200.0); not a bool."""
    allowed = f"in [{low}, {high}]" if high is not None else f">= {low}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, REAL_TYPES):
        raise TypeError(f"{name} must be a whole number {allowed}, got {value!r} of type {type(value).__name__}")
    if isinstance(value, (float, np.floating)):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ValueError(f"{name} must be a whole number {allowed}, got {value!r}")
        value = int(value)
    if value < low or (high is not None and value > high):
        raise ValueError(f"{name} must be a whole number {allowed}, got {value!r}")
    return int(value)


def boolean(name: str, value: Any) -> bool:
    """``value`` checked to be True or False (a NumPy bool too); strings such as 'no' are refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r} of type {type(value).__name__}")
    return bool(value)


def pair(
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    unit: str = "",
    meaning: str = "(right, left)",
    scalar_for_both: bool = True,
) -> tuple[float, float]:
    """Two real numbers ``meaning`` as a tuple of floats; one number stands for both where ``scalar_for_both``."""
    if isinstance(value, REAL_TYPES) and not isinstance(value, (bool, np.bool_)):
        if not scalar_for_both:
            raise TypeError(f"{name} must be two numbers {meaning}, got the single number {value!r}")
        value = (value, value)
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise TypeError(f"{name} must be two numbers {meaning}, got {value!r}")
    items = tuple(value)
    if len(items) != 2:
        raise ValueError(f"{name} must be two numbers {meaning}, got {len(items)}: {value!r}")
    first, second = (real(f"{name}[{i}]", v, low, high, low_open=low_open, unit=unit) for i, v in enumerate(items))
    return first, second


def options_dict(name: str, options: Any, allowed: Iterable[str]) -> dict[str, Any]:
    """``options`` (None or a mapping) as a dict; TypeError if not a mapping, ValueError for unknown keys."""
    allowed = tuple(allowed)
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise TypeError(f"{name} must be a dict with keys from {allowed} (or None), got {options!r}")
    unknown = sorted(str(k) for k in options if k not in allowed)
    if unknown:
        raise ValueError(f"unknown key(s) {', '.join(map(repr, unknown))} in {name}; allowed: {', '.join(allowed)}")
    return dict(options)


def refuse_masked(name: str, value: Any) -> None:
    """A NumPy masked array is refused: its mask would be ignored by the arithmetic, silently. So is a complex
    array: converting it to float drops the imaginary part with no more than a warning."""
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(f"{name} must be a plain array, got a masked array (its mask would be ignored): pass "
                        f"{name}.filled(...) or the values you mean")  # fmt: skip
    try:
        complex_values = np.iscomplexobj(value)
    except ValueError:  # a ragged sequence: NumPy cannot make it one array
        raise TypeError(f"{name} must be a numeric array of one shape, got a ragged sequence {value!r}") from None
    if complex_values:
        raise TypeError(f"{name} must hold real numbers, got complex values {value!r}")


def check_predict(name: str, policy: Any) -> None:
    """``policy`` has SB3's ``predict(observation, state=None, episode_start=None, deterministic=True)``; ValueError
    naming ``name`` and the signature it has otherwise (a method that takes the observation alone would fail at the
    first step with Python's own message)."""
    import inspect

    predict = getattr(policy, "predict", None)
    if not callable(predict):
        raise ValueError(f"{name} must be a name or run folder load_policy takes, or an object with SB3's "
                         f"predict(observation) -> (action, state), got {policy!r}")  # fmt: skip
    try:
        signature = inspect.signature(predict)
    except (TypeError, ValueError):  # a builtin without a signature: its calls will tell
        return
    try:
        signature.bind(None, None, None, True)
        signature.bind(None, deterministic=True)
    except TypeError as exc:
        raise ValueError(f"{name}.predict must take SB3's arguments (observation, state=None, episode_start=None, "
                         f"deterministic=True), its signature is {signature}") from exc


def predicted_action(result: Any) -> Any:
    """The action of a ``predict`` result, which must be SB3's (action, state) pair; TypeError otherwise (an array
    returned alone would be unpacked into its two entries)."""
    if not (isinstance(result, tuple) and len(result) == 2):
        raise TypeError(f"policy.predict must return (action, state) as SB3's policies do, got {result!r}")
    return result[0]


def check_observation(observation: Any, min_features: int, position_limit_m: float = 1e3):
    """A controller's input: a finite float64 array (..., d >= min_features) whose first five entries (x_e, y_e,
    theta_e, v_r, w_r) lie within +-position_limit_m (m, rad, m/s, rad/s; the envs keep them far inside, and far
    beyond the laws' arithmetic overflows)."""
    refuse_masked("observation", observation)
    try:
        obs = np.asarray(observation, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"observation must be a numeric array, got {observation!r}") from exc
    if obs.ndim == 0 or obs.shape[-1] < min_features:
        raise ValueError(f"observation must have a last dimension of at least {min_features}, got shape {obs.shape}")
    if not np.all(np.isfinite(obs)):
        raise ValueError("observation must be finite (no NaN or inf entries)")
    if np.any(np.abs(obs[..., :5]) > position_limit_m):
        raise ValueError(
            f"observation's x_e, y_e, theta_e, v_r and w_r must lie within +-{position_limit_m:g} (m, rad, m/s, "
            f"rad/s), got up to {np.abs(obs[..., :5]).max():g}"
        )
    return obs


def check_run_name(name: Any) -> str | None:
    """A run's name, which becomes its folder under agents/runs/: None (the default name), or a non-empty string
    that is one path component (no separator, NUL, "." or "..")."""
    if name is None:
        return None
    if (not isinstance(name, str) or not name.strip() or name in (".", "..")
            or any(c in name for c in ("/", "\\", "\0"))):  # fmt: skip
        raise ValueError(f"name must be None or a run name (one folder name: no '/', '\\' or NUL, not empty), "
                         f"got {name!r}")  # fmt: skip
    return name


__all__ = ["REAL_TYPES", "boolean", "check_observation", "check_predict", "check_run_name", "options_dict", "pair",
           "predicted_action", "real", "refuse_masked", "whole"]

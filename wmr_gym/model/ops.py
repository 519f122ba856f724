"""Elementwise operations for code that runs on Python floats (the single env) and on NumPy arrays (the vector
env and batched controllers) alike.

The single env's step is a few dozen arithmetic operations on two wheels; as NumPy calls on arrays of length 2
each one costs about half a microsecond, as Python floats a few tens of nanoseconds. Functions written with
``+ - * /`` and the few operations below run unchanged, with the same IEEE arithmetic, on either.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class ScalarOps:
    """The operations on Python floats."""

    tanh = staticmethod(math.tanh)
    cos = staticmethod(math.cos)
    sin = staticmethod(math.sin)
    sqrt = staticmethod(math.sqrt)
    floor = staticmethod(math.floor)

    @staticmethod
    def clip(x: float, low: float, high: float) -> float:
        return low if x < low else high if x > high else x

    @staticmethod
    def where(condition: bool, a: Any, b: Any) -> Any:
        return a if condition else b

    @staticmethod
    def abs(x: float) -> float:
        return -x if x < 0.0 else x


class ArrayOps:
    """The same operations on NumPy arrays."""

    tanh = staticmethod(np.tanh)
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    sqrt = staticmethod(np.sqrt)
    floor = staticmethod(np.floor)
    where = staticmethod(np.where)
    abs = staticmethod(np.abs)

    @staticmethod
    def clip(x: np.ndarray, low: Any, high: Any) -> np.ndarray:
        # np.clip's values, without its argument handling (twice as fast on the vector env's arrays)
        return np.minimum(np.maximum(x, low), high)


def stack_columns(*columns: np.ndarray) -> np.ndarray:
    """``np.stack(columns, axis=-1)`` for 1-d arrays of one length, without its generality (a quarter of its time
    on the vector env's arrays)."""
    out = np.empty((len(columns[0]), len(columns)))
    for j, column in enumerate(columns):
        out[:, j] = column
    return out

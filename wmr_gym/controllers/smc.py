"""The sliding-mode controller of the paper: the surfaces (16) and (27), the law (21)-(23) with boundary layers."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wmr_gym.controllers.base import TrackingController
from wmr_gym.model.checks import real
from wmr_gym.model.kinematics import in_domain


def saturation(x: ArrayLike, width: float) -> NDArray[np.float64]:
    """sat(x / width), the boundary layer; width = 0 gives sgn(x) of (21)."""
    x = np.asarray(x, dtype=np.float64)
    if width == 0.0:
        return np.sign(x)
    return np.clip(x / width, -1.0, 1.0)


class SlidingModeController(TrackingController):
    """The paper's law, exactly, in the closed form of the notes (equal to (21) with E of (23) inverted).

    With s = +1 for v_r >= 0 (surface (16)) and s = -1 for v_r < 0 (surface (27)),
    ``sigma = (c1 theta_e + s atan(y_e), x_e)`` and

        w = [s v_r sin(te) + (1 + ye^2)(c1 w_r + eta1 sat(sigma1/delta1))] / [c1 (1 + ye^2) + s x_e]
        v = v_r cos(te) + ye w + eta2 sat(sigma2/delta2)

    v_r = 0 is treated as forward (16): the law stays defined, but (17)'s convergence of y_e needs v_r != 0.

    The denominator is -(1 + ye^2) det E. It vanishes on the singular set of E (Remark 4.2),
    x_e = -s c1 (1 + ye^2), the border of the domain (15), and is negative beyond it. Fallback: it is clamped to at
    least ``min_denominator`` (default 0.1 c1), so near and outside the border the law acts as if just inside it:
    finite, with the turn direction it has inside the domain. The command limits of the env then bound it.

    Args (Table 2): c1 in (0.5, 100] (the domain (15) needs c1 > 1/2), eta1 and eta2 in (0, 1000] (reaching gains,
    rad/s and m/s), delta1 and delta2 in [0, 100] (boundary layers; 0 is the pure sgn), min_denominator in
    (0, 1000].
    """

    def __init__(
        self,
        c1: float = 0.6,
        eta1: float = 1.2,
        eta2: float = 0.1,
        delta1: float = 0.05,
        delta2: float = 0.01,
        min_denominator: float | None = None,
    ) -> None:
        self.c1 = real("c1", c1, 0.5, 100.0, low_open=True)  # the domain (15) requires c1 > 1/2
        self.eta1 = real("eta1", eta1, 0.0, 1e3, low_open=True, unit="rad/s")
        self.eta2 = real("eta2", eta2, 0.0, 1e3, low_open=True, unit="m/s")
        self.delta1 = real("delta1", delta1, 0.0, 100.0)
        self.delta2 = real("delta2", delta2, 0.0, 100.0, unit="m")
        for name, width in (("delta1", self.delta1), ("delta2", self.delta2)):
            if 0.0 < width < 1e-9:
                raise ValueError(f"{name} must be 0 (the pure sgn) or a width of at least 1e-9, got {width!r}")
        self.min_denominator = (
            0.1 * self.c1
            if min_denominator is None
            else real("min_denominator", min_denominator, 0.0, 1e3, low_open=True)
        )

    @staticmethod
    def surface_sign(v_r: ArrayLike) -> NDArray[np.float64]:
        """+1 where the surface (16) applies (v_r >= 0), -1 where (27) does (v_r < 0)."""
        return np.where(np.asarray(v_r, dtype=np.float64) >= 0.0, 1.0, -1.0)

    def sliding_surface(self, error: ArrayLike, v_r: ArrayLike) -> NDArray[np.float64]:
        """sigma (..., 2): (16) for v_r >= 0, (27) for v_r < 0."""
        e = np.asarray(error, dtype=np.float64)
        s = self.surface_sign(v_r)
        return np.stack([self.c1 * e[..., 2] + s * np.arctan(e[..., 1]), e[..., 0]], axis=-1)

    def in_domain(self, error: ArrayLike, v_r: ArrayLike) -> NDArray[np.bool_]:
        """Whether the error lies in the domain (15) (mirrored for (27)), where E is invertible."""
        return np.asarray(in_domain(error, v_r, self.c1), dtype=bool)

    def _denominator(self, e: NDArray[np.float64], s: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.c1 * (1.0 + e[..., 1] ** 2) + s * e[..., 0]

    def command(self, error: ArrayLike, v_r: ArrayLike, w_r: ArrayLike) -> NDArray[np.float64]:
        e = np.asarray(error, dtype=np.float64)
        v_r = np.asarray(v_r, dtype=np.float64)
        w_r = np.asarray(w_r, dtype=np.float64)
        xe, ye, te = e[..., 0], e[..., 1], e[..., 2]
        s = self.surface_sign(v_r)
        sigma1 = self.c1 * te + s * np.arctan(ye)  # (16) / (27)
        sat1 = saturation(sigma1, self.delta1)
        sat2 = saturation(xe, self.delta2)
        one_plus_ye2 = 1.0 + ye * ye
        denominator = np.maximum(self._denominator(e, s), self.min_denominator)  # E's singular set (Remark 4.2)
        w = (s * v_r * np.sin(te) + one_plus_ye2 * (self.c1 * w_r + self.eta1 * sat1)) / denominator  # (21)
        v = v_r * np.cos(te) + ye * w + self.eta2 * sat2  # (21)
        return np.stack([v, w], axis=-1)

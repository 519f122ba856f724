"""Kanayama et al. (1990), the classical tracking law in the same error coordinates."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wmr_gym.controllers.base import TrackingController
from wmr_gym.model.checks import real


class KanayamaController(TrackingController):
    """``v = v_r cos(te) + kx xe``, ``w = w_r + v_r ky ye + |v_r| ktheta sin(te)``.

    For v_r > 0 this is Kanayama's law. Linearised about zero error it gives
    ``te'' + |v_r| ktheta te' + v_r^2 ky te = 0``; with the original ``v_r ktheta`` the damping would turn
    negative for v_r < 0, so the heading term takes |v_r| to drive backwards as well.
    The default gains (kx = 1 1/s, ky = 16 1/m^2, ktheta = 8 1/m; critically damped, ktheta^2 = 4 ky) suit this
    robot; the original ones (10, 64, 16) are far too aggressive for its motors (docs/paper.md).
    """

    def __init__(self, kx: float = 1.0, ky: float = 16.0, ktheta: float = 8.0) -> None:
        self.kx = real("kx", kx, 0.0, 1e4, low_open=True, unit="1/s")
        self.ky = real("ky", ky, 0.0, 1e4, low_open=True, unit="1/m^2")
        self.ktheta = real("ktheta", ktheta, 0.0, 1e4, low_open=True, unit="1/m")

    def command(self, error: ArrayLike, v_r: ArrayLike, w_r: ArrayLike) -> NDArray[np.float64]:
        e = np.asarray(error, dtype=np.float64)
        v_r = np.asarray(v_r, dtype=np.float64)
        xe, ye, te = e[..., 0], e[..., 1], e[..., 2]
        v = v_r * np.cos(te) + self.kx * xe
        w = np.asarray(w_r, dtype=np.float64) + v_r * self.ky * ye + np.abs(v_r) * self.ktheta * np.sin(te)
        return np.stack([v, w], axis=-1)

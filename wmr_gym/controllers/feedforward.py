"""The kinematic feedforward alone: the reference's own velocities carried into the robot's frame, no feedback."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wmr_gym.controllers.base import TrackingController


class FeedforwardController(TrackingController):
    """``v = v_r cos(theta_e)``, ``w = w_r``: the terms of the error dynamics (11)-(13) that the reference drives.

    With zero error it keeps the robot on the reference exactly (the kinematic model (7)-(8) then has the
    reference's velocities); it corrects no error. It is a base for an agent that learns the feedback
    (``ResidualControl(controller="feedforward")``): the agent's action then only has to close the error, a
    function of the error state, and not to reproduce the reference's speed, which a network extrapolates badly
    beyond the speeds it trained on.
    """

    def command(self, error: ArrayLike, v_r: ArrayLike, w_r: ArrayLike) -> NDArray[np.float64]:
        e = np.asarray(error, dtype=np.float64)
        v = np.asarray(v_r, dtype=np.float64) * np.cos(e[..., 2])
        return np.stack([v, np.broadcast_to(np.asarray(w_r, dtype=np.float64), v.shape)], axis=-1)

"""A safety supervisor for any policy (the Simplex architecture: Sha 2001; Seto et al. 1998).

    from wmr_gym.rl.supervisor import Supervised
    policy = Supervised("residual_ppo_tuned_frames")          # the tuned SMC takes over when the monitor trips
    action, _ = policy.predict(obs)                           # batched or single, like any policy of the suite
    policy.active, policy.interventions                       # per robot: under the fallback now, takeovers so far

A learned controller can leave the region it was trained in and lose the robot (the env terminates at 1 m of
position error); the tuned SMC, a verified simple law, does not on any episode of the test set. The supervisor runs
the learned policy and hands control to the fallback law while the ``Monitor`` says the robot is leaving the region
from which the fallback recovers, and back with hysteresis: once the position error is below the release bound and
the fallback has held control for a minimum time. Where it never trips, its actions are the policy's own, bit for
bit.

Why the fallback recovers where it takes over is shown by simulation rather than assumed: ``benchmarks/
supervisor.py`` drives the robot away from the reference with runaway commands (every combination of a grid of
speeds and turn rates, on every reference of the validation set) until the monitor trips, then lets the fallback
act, and records the worst position error after the takeover (docs/safety.md). The bounds were chosen there and on
the validation set's episodes, never on the test set.

The monitor's state is per robot and is reset by ``bind(env)`` (``evaluate`` and the suite's rollouts bind the policy
to each env) and, SB3's convention for stateful policies, for the robots whose ``episode_start`` is True.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wmr_gym.model.checks import check_observation, check_predict, real, whole

DEFAULT_FALLBACK = "smc_tuned"


WATCH_DEFAULT_M = 0.4  # the monitor's defaults (chosen on validation: docs/safety.md), named in its errors
RELEASE_DEFAULT_M = 0.05


@dataclass(frozen=True)
class Monitor:
    """When the fallback takes over and when it hands back. Trip on either condition:

    - the position error exceeds ``trip_position_m`` (m);
    - the position error exceeds ``watch_position_m`` (m) and has grown by more than ``trip_growth_m`` (m) over the
      last ``growth_window_steps`` control periods, or since the episode started if that is more recent (the robot
      is running away, not yet far);

    release once the position error is below ``release_position_m`` (m) and the fallback has held control for at
    least ``min_fallback_steps`` control periods. Every random and near start of the suite begins within 0.5 m.

    The defaults were chosen by ``benchmarks/supervisor.py`` on validation seeds (never the test set's): among the
    candidates that catch every validation episode an agent lost, the fewest robots lost to a runaway policy on its
    grid, then the fewest episodes altered that were not lost (benchmarks/results/supervisor/selection.json).
    """

    trip_position_m: float = 0.6
    watch_position_m: float = WATCH_DEFAULT_M
    trip_growth_m: float = 0.05
    growth_window_steps: int = 25
    release_position_m: float = RELEASE_DEFAULT_M
    min_fallback_steps: int = 200

    def __post_init__(self) -> None:
        real("trip_position_m", self.trip_position_m, 0.0, 10.0, low_open=True, unit="m")
        real("watch_position_m", self.watch_position_m, 0.0, self.trip_position_m,
             unit=f"m (at most trip_position_m; its default is {WATCH_DEFAULT_M} m)")  # fmt: skip
        real("trip_growth_m", self.trip_growth_m, 0.0, 10.0, low_open=True, unit="m")
        whole("growth_window_steps", self.growth_window_steps, 1, 10_000)
        real("release_position_m", self.release_position_m, 0.0, self.trip_position_m,
             unit=f"m (at most trip_position_m; its default is {RELEASE_DEFAULT_M} m)")  # fmt: skip
        whole("min_fallback_steps", self.min_fallback_steps, 0, 1_000_000)


class Supervised:
    """``policy`` (anything ``load_policy`` takes, or a policy object) under a ``Monitor``, with ``fallback`` (a
    classical controller's name) taking over when it trips.

    Attributes, per robot of the last batch (arrays of shape (N,); N = 1 for a single observation):
        active: whether the fallback acts now.
        interventions: how many times the fallback took over since the episode started.
        fallback_steps: how many control periods it has acted.
    """

    def __init__(self, policy: Any, fallback: str = DEFAULT_FALLBACK, monitor: Monitor | None = None) -> None:
        from wmr_gym.rl.policies import ClassicalPolicy, load_policy

        self.policy = load_policy(policy) if isinstance(policy, str) or hasattr(policy, "__fspath__") else policy
        check_predict("policy", self.policy)
        if isinstance(self.policy, Supervised):  # a second monitor would watch the first one's fallback too
            raise ValueError("policy is already Supervised: give its inner policy (policy.policy) a new monitor "
                             "instead of supervising the supervisor")
        fallback_policy = load_policy(fallback)
        if not isinstance(fallback_policy, ClassicalPolicy):
            raise ValueError(f"fallback must be a classical controller's name (a state-feedback law such as "
                             f"'smc_tuned'), got {fallback!r}")  # fmt: skip
        self.fallback = fallback_policy
        self.fallback_name = fallback
        self.monitor = monitor if monitor is not None else Monitor()
        if not isinstance(self.monitor, Monitor):
            raise ValueError(f"monitor must be a wmr_gym.rl.supervisor.Monitor, got {monitor!r}")
        self.name = f"{getattr(self.policy, 'name', 'policy')}+supervisor"
        self.env_kwargs = dict(getattr(self.policy, "env_kwargs", None) or {})
        self.observed = f"{getattr(self.policy, 'observed', '')} (supervised: {fallback_policy.name} as fallback)"
        self._reset(0)

    def _reset(self, n: int) -> None:
        self.active = np.zeros(n, dtype=bool)
        self.interventions = np.zeros(n, dtype=np.int64)
        self.fallback_steps = np.zeros(n, dtype=np.int64)
        self._held = np.zeros(n, dtype=np.int64)  # periods under the fallback since the last takeover
        self._history = np.zeros((self.monitor.growth_window_steps, n))  # past position errors, a ring
        self._seen = np.zeros(n, dtype=np.int64)  # periods observed this episode

    def bind(self, env: Any) -> Supervised:
        """Bind the policy and the fallback to ``env`` (its command limits) and start every robot's monitor
        afresh; returns self."""
        if hasattr(self.policy, "bind"):
            self.policy.bind(env)
        self.fallback.bind(env)
        self._reset(0)
        return self

    def monitor_step(self, position_error: np.ndarray) -> np.ndarray:
        """Advance every robot's monitor by one control period on its position error (m, shape (N,)); returns
        which robots the fallback drives this period."""
        m = self.monitor
        robots = np.arange(len(position_error))
        first = self._seen == 0
        self._history[:, first] = position_error[first]  # until the window fills, growth is counted from the start
        slot = self._seen % m.growth_window_steps
        oldest = self._history[slot, robots]
        growing = (position_error > m.watch_position_m) & (position_error - oldest > m.trip_growth_m)
        trip = ~self.active & ((position_error > m.trip_position_m) | growing)
        release = self.active & (self._held >= m.min_fallback_steps) & (position_error < m.release_position_m)
        self._history[slot, robots] = position_error
        self._seen += 1
        self.active = (self.active | trip) & ~release
        self.interventions += trip
        self._held = np.where(trip, 0, self._held + self.active)
        self.fallback_steps += self.active
        return self.active

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """SB3's protocol: the policy's actions, the fallback's for the robots the monitor hands to it."""
        obs = check_observation(observation, 5)
        batch = obs.reshape(-1, obs.shape[-1])
        if len(self.active) != len(batch):
            self._reset(len(batch))
        if episode_start is not None:
            starting = np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (len(batch),))
            for field in (self.active, self.interventions, self.fallback_steps, self._held, self._seen):
                field[starting] = 0
        action, state = self.policy.predict(observation, state, episode_start, deterministic)
        active = self.monitor_step(np.hypot(batch[:, 0], batch[:, 1]))
        if active.any():
            action = np.array(action, dtype=np.float32).reshape(len(batch), 2)
            fallback, _ = self.fallback.predict(batch[active])
            action[active] = fallback
            action = action.reshape(np.shape(observation)[:-1] + (2,))
        return action, state


__all__ = ["DEFAULT_FALLBACK", "Monitor", "Supervised"]

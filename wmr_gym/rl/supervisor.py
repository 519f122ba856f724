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

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from wmr_gym.model.checks import check_observation, check_predict, predicted_action, real, whole

DEFAULT_FALLBACK = "smc_tuned"


WATCH_DEFAULT_M = 0.4  # the monitor's defaults (chosen on validation: docs/safety.md), named in its errors
RELEASE_DEFAULT_M = 0.05
AGREEMENT_DEFAULT = 0.1
MAX_HOLD_STEPS = 1_000_000  # the longest hold (10^4 s): beyond any episode, and within C's int


@dataclass(frozen=True)
class Monitor:
    """When the fallback takes over and when it hands back. Trip on either condition:

    - the position error exceeds ``trip_position_m`` (m), or ``probation_position_m`` (m) once the fallback has
      taken over this episode (a policy handed the robot back is on probation: it may not drift as far again);
    - the position error exceeds ``watch_position_m`` (m) and has grown by more than ``trip_growth_m`` (m) over the
      last ``growth_window_steps`` control periods, or since the episode started if that is more recent (the robot
      is running away, not yet far);

    and on a malformed action: the policy's action non-finite, of the wrong shape or not numeric (``Supervised``
    checks every action, before it could reach the env).

    Release once all of these hold:

    - the position error is below ``release_position_m`` (m);
    - the fallback has held control for its hold: ``min_fallback_steps`` control periods after the episode's first
      takeover, ``hold_growth`` times as many after each further one (a policy that loses the reference again soon
      after a hand-back waits longer each time; at most ``MAX_HOLD_STEPS``);
    - the policy's shadow actions (computed every period while the fallback drives) have agreed with the
      fallback's, within ``agreement_tolerance`` on each normalised component, for the last ``agreement_steps``
      periods (0: no such condition): a policy is handed back a robot only once it would drive it as the fallback
      does, so one that keeps commanding a runaway is never;
    - fewer than ``lockout_takeovers`` takeovers this episode (0: no lock-out).

    The hand-back rule was chosen by ``studies/supervisor.py`` on validation seeds: six rules on the runaway grid
    (the first rule, hold doubling, lock-out at the second takeover, shadow agreement, probation with lock-out at
    0.15 and 0.1 m), four of them supervising every agent on the validation episodes. The shadow actions within 0.1
    for 0.5 s won: the fewest episodes lost (none for any), then the least RMS cost to the 31 shipped agents (their
    RMS where not lost falls by 16.3 mm on average, against 13.4 mm under the first rule), then the runaway grid's
    robots nearest the reference over the last 5 s (60 mm on average, against 307 mm). A
    policy that keeps commanding a runaway is never handed the robot back; the shipped residual and feedforward
    agents, whose actions under the fallback differ from the tuned SMC's by about 0.26 in steady state, keep the
    fallback after a takeover too. The other rules stay available: ``hold_growth``, ``probation_position_m`` and
    ``lockout_takeovers`` (docs/safety.md).

    A malformed action while the fallback drives starts its hold again. Every random and near start of the suite
    begins within 0.5 m.

    The defaults were chosen by ``studies/supervisor.py`` on validation seeds (never the test set's): among the
    candidates that catch every validation episode an agent lost, the fewest robots lost to a runaway policy on its
    grid, then the fewest episodes altered that were not lost (benchmarks/results/supervisor/selection.json).
    """

    trip_position_m: float = 0.6
    watch_position_m: float = WATCH_DEFAULT_M
    trip_growth_m: float = 0.05
    growth_window_steps: int = 25
    release_position_m: float = RELEASE_DEFAULT_M
    min_fallback_steps: int = 200
    hold_growth: int = 1
    probation_position_m: float = 10.0
    lockout_takeovers: int = 0
    agreement_tolerance: float = AGREEMENT_DEFAULT
    agreement_steps: int = 50

    def __post_init__(self) -> None:
        real("trip_position_m", self.trip_position_m, 0.0, 10.0, low_open=True, unit="m")
        real("watch_position_m", self.watch_position_m, 0.0, self.trip_position_m,
             unit=f"m (at most trip_position_m; its default is {WATCH_DEFAULT_M} m)")  # fmt: skip
        real("trip_growth_m", self.trip_growth_m, 0.0, 10.0, low_open=True, unit="m")
        whole("growth_window_steps", self.growth_window_steps, 1, 10_000)
        real("release_position_m", self.release_position_m, 0.0, self.trip_position_m,
             unit=f"m (at most trip_position_m; its default is {RELEASE_DEFAULT_M} m)")  # fmt: skip
        whole("min_fallback_steps", self.min_fallback_steps, 0, MAX_HOLD_STEPS)
        whole("hold_growth", self.hold_growth, 1, 16)
        real("agreement_tolerance", self.agreement_tolerance, 0.0, 2.0, unit="(normalised action units)")
        whole("agreement_steps", self.agreement_steps, 0, MAX_HOLD_STEPS)
        real("probation_position_m", self.probation_position_m, self.release_position_m, 10.0, low_open=True,
             unit="m (more than release_position_m: a robot handed back within it must not trip at once)")
        whole("lockout_takeovers", self.lockout_takeovers, 0, 1_000_000)

    def hold_steps(self, takeovers: np.ndarray) -> np.ndarray:
        """The control periods the fallback must hold control after the ``takeovers``-th takeover of an episode
        (shape (N,), >= 1): ``min_fallback_steps * hold_growth ** (takeovers - 1)``, at most ``MAX_HOLD_STEPS``."""
        doublings = np.clip(np.asarray(takeovers, dtype=np.int64) - 1, 0, 63)
        growth = np.minimum(float(self.hold_growth) ** doublings, float(MAX_HOLD_STEPS))
        return np.minimum(self.min_fallback_steps * growth, MAX_HOLD_STEPS).astype(np.int64)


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
        refused = "fallback must be a classical controller's name (a state-feedback law such as 'smc_tuned'), got "
        if not isinstance(fallback, str):
            raise ValueError(f"{refused}{fallback!r}")
        try:
            fallback_policy = load_policy(fallback)
        except (ValueError, FileNotFoundError) as exc:
            raise ValueError(f"{refused}{fallback!r}: {str(exc).splitlines()[0]}") from None
        if not isinstance(fallback_policy, ClassicalPolicy):
            raise ValueError(f"{refused}{fallback!r}")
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
        self._hold = np.zeros(n, dtype=np.int64)  # periods the current takeover must hold (Monitor.hold_steps)
        self._agreed = np.zeros(n, dtype=np.int64)  # consecutive periods the shadow actions agreed with the fallback
        self.malformed_actions = np.zeros(n, dtype=np.int64)  # periods whose policy action was malformed
        self._warned = np.zeros(n, dtype=bool)  # warned of a malformed action this episode

    def bind(self, env: Any) -> Supervised:
        """Bind the policy and the fallback to ``env`` (its command limits) and start every robot's monitor
        afresh; returns self."""
        if hasattr(self.policy, "bind"):
            self.policy.bind(env)
        self.fallback.bind(env)
        self._reset(0)
        return self

    def monitor_step(self, position_error: np.ndarray, malformed: np.ndarray | None = None,
                     agreeing: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """Advance every robot's monitor by one control period on its position error (m, shape (N,)), whether the
        policy's action was malformed (shape (N,), default none) and, for the robots the fallback drove, whether
        the policy's shadow action agreed with the fallback's (shape (N,), default all: the position error alone
        decides, as in ``studies/supervisor.py``'s replays); returns which robots the fallback drives this
        period."""
        m = self.monitor
        n = len(position_error)
        robots = np.arange(n)
        bad = np.zeros(n, dtype=bool) if malformed is None else np.asarray(malformed, dtype=bool)
        agree = np.ones(n, dtype=bool) if agreeing is None else np.asarray(agreeing, dtype=bool)
        self._agreed = np.where(self.active & agree & ~bad, self._agreed + 1, 0)
        first = self._seen == 0
        self._history[:, first] = position_error[first]  # until the window fills, growth is counted from the start
        slot = self._seen % m.growth_window_steps
        oldest = self._history[slot, robots]
        growing = (position_error > m.watch_position_m) & (position_error - oldest > m.trip_growth_m)
        bound = np.where(self.interventions > 0, min(m.probation_position_m, m.trip_position_m), m.trip_position_m)
        trip = ~self.active & ((position_error > bound) | growing | bad)
        locked = (m.lockout_takeovers > 0) & (self.interventions >= m.lockout_takeovers)
        release = (self.active & ~locked & (self._held >= self._hold) & (position_error < m.release_position_m)
                   & (self._agreed >= m.agreement_steps))  # fmt: skip
        self._history[slot, robots] = position_error
        self._seen += 1
        self.active = (self.active | trip) & ~release
        self.interventions += trip
        self._hold = np.where(trip, m.hold_steps(self.interventions), self._hold)
        self._held = np.where(trip | (self.active & bad), 0, self._held + self.active)
        self._agreed = np.where(trip, 0, self._agreed)
        self.fallback_steps += self.active
        return self.active

    def _checked_actions(self, action: Any, observation: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(the policy's actions as float32 of shape (n, 2), zero where malformed; which robots' are malformed):
        an action that is not numeric or not of the observation's batch shape + (2,) is malformed for every
        robot, a non-finite one for its own."""
        expected = np.shape(observation)[:-1] + (2,)
        try:
            values = np.asarray(action, dtype=np.float32) if not isinstance(action, (str, bytes)) else None
        except (TypeError, ValueError):
            values = None
        if values is None or values.shape != expected or np.iscomplexobj(action):
            what = f"{type(action).__name__} {action!r}"[:80] if values is None else f"shape {values.shape}"
            self._warn(np.ones(n, dtype=bool), f"not a numeric action of shape {expected}: {what}")
            return np.zeros((n, 2), np.float32), np.ones(n, dtype=bool)
        values = values.reshape(n, 2)
        bad: np.ndarray = np.asarray(~np.isfinite(values).all(axis=1))
        if bad.any():
            self._warn(bad, "a non-finite action")
            values = np.where(bad[:, None], np.float32(0.0), values)
        return values, bad

    def _warn(self, robots: np.ndarray, what: str) -> None:
        """Warn once per episode and robot that the policy returned a malformed action."""
        new = robots & ~self._warned
        if new.any():
            warnings.warn(f"Supervised: {getattr(self.policy, 'name', 'the policy')} returned {what} for robot(s) "
                          f"{np.flatnonzero(new).tolist()[:8]}; the fallback {self.fallback_name} takes over",
                          RuntimeWarning, stacklevel=3)  # fmt: skip
            self._warned |= new

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """SB3's protocol: the policy's actions, the fallback's for the robots the monitor hands to it (those whose
        position error trips it, and those whose action from the policy is malformed)."""
        obs = check_observation(observation, 5)
        batch = obs.reshape(-1, obs.shape[-1])
        if len(self.active) != len(batch):
            self._reset(len(batch))
        if episode_start is not None:
            starting = self._episode_starts(episode_start, len(batch))
            for field in (self.active, self.interventions, self.fallback_steps, self._held, self._seen, self._hold,
                          self._agreed, self.malformed_actions, self._warned):  # fmt: skip
                field[starting] = 0
        result = self.policy.predict(observation, state, episode_start, deterministic)
        action, state = predicted_action(result), result[1]
        values, malformed = self._checked_actions(action, observation, len(batch))
        self.malformed_actions += malformed
        fallback = np.zeros_like(values)
        driven = self.active.copy()  # the robots the fallback drove into this period: their shadow is compared
        if driven.any():
            fallback[driven] = self.fallback.predict(batch[driven])[0]
        agreeing = np.abs(values - fallback).max(axis=1) <= self.monitor.agreement_tolerance
        active = self.monitor_step(np.hypot(batch[:, 0], batch[:, 1]), malformed, agreeing)
        if not active.any():
            return action, state  # the policy's own actions, bit for bit
        tripped = active & ~driven
        if tripped.any():
            fallback[tripped] = self.fallback.predict(batch[tripped])[0]
        values[active] = fallback[active]
        return values.reshape(np.shape(observation)[:-1] + (2,)), state

    @staticmethod
    def _episode_starts(episode_start: Any, n: int) -> np.ndarray:
        """SB3's ``episode_start`` as booleans of shape (n,): booleans or 0/1, one or one per robot."""
        flags = np.asarray(episode_start)
        if flags.dtype.kind not in "biu" or flags.size not in (1, n) or not np.isin(flags, (0, 1)).all():
            raise ValueError(f"episode_start must be None or booleans, one or one per robot ({n}), got "
                             f"{episode_start!r}")  # fmt: skip
        return np.broadcast_to(flags.astype(bool).reshape(-1), (n,))

__all__ = ["DEFAULT_FALLBACK", "Monitor", "Supervised"]

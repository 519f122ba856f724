"""The registered environment ids of the suite."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

MAX_EPISODE_STEPS = 2000  # 20 s at 100 Hz
EPISODE_STEPS_LIMIT = 1_000_000  # the longest episode an env takes (10,000 s): its reference table is 40 MB a robot
NUM_ENVS_LIMIT = 65_536  # robots in one vector env
TABLE_ROWS_LIMIT = 50_000_000  # the vector env's reference tables, robots x (steps + 1) rows of 40 B: 2 GB

# id -> keyword arguments of WMRTrackEnv
ENV_IDS: dict[str, dict] = {
    "WMRTrack-v0": {},  # the paper's circle, nominal robot
    "WMRTrackLine-v0": {"reference": "line"},
    "WMRTrackFigure8-v0": {"reference": "figure8"},
    "WMRTrackSinusoid-v0": {"reference": "sinusoid"},
    "WMRTrackReverse-v0": {"reference": "circle_reverse"},  # v_r < 0: the surface (27)
    "WMRTrackHardware-v0": {"disturbance": "hardware"},  # the circle on a robot like the paper's
    "WMRTrackRandom-v0": {"reference": "random", "disturbance": "randomized"},  # the RL training env
}


def check_env_id(env_id: object) -> str:
    """``env_id`` if it is one of the suite's ids; ValueError listing them otherwise."""
    if not isinstance(env_id, str) or env_id not in ENV_IDS:
        raise ValueError(f"env_id must be a WMRTrack id, one of {list(ENV_IDS)}, got {env_id!r}")
    return env_id


def register_envs() -> None:
    """Register every id of ENV_IDS once (importing the package twice is harmless)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="wmr_gym.envs.track:WMRTrackEnv",
            vector_entry_point="wmr_gym.envs.vector:WMRTrackVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=dict(kwargs),
        )

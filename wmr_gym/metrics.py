"""Deprecated (0.2): an alias of ``wmr_gym.experiments.metrics``."""

from wmr_gym._moved import alias

alias(__name__, "wmr_gym.experiments.metrics")

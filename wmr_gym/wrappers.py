"""An alias of ``wmr_gym.rl.residual`` for good: the path the shipped manifests and rl-zoo3 configs record."""

from wmr_gym._moved import alias

alias(__name__, "wmr_gym.rl.residual", deprecated=False)

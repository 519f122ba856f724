"""Reinforcement-learning glue: residual control and its frames, the SB3 adapter, run folders and loading any
policy by name."""

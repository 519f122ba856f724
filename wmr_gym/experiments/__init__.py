"""Experiments on policies: rollouts and the data splits' evaluations, tracking metrics, seed statistics (rliable),
the comparison's test set, runner, report and plots."""

"""The ``wmr-gym`` command line: thin subcommands over the library (``python -m wmr_gym.commands`` too)."""

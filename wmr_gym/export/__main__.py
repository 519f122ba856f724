"""python -m wmr_gym.export: see wmr_gym.export.api."""

from wmr_gym.export.api import main

if __name__ == "__main__":
    main()

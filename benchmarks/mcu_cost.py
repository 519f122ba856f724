"""Cost of the exported controllers on an ARM Cortex-M3 without FPU: ``wmr-gym mcu-cost`` (wmr_gym.export.mcu_cost,
whose docstring says how it counts), run from the repository.

    python benchmarks/mcu_cost.py --policies smc smc:fixed --out out/mcu
"""

from wmr_gym.export.mcu_cost import main

if __name__ == "__main__":
    main(prog="mcu_cost.py")

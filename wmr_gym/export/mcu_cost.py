"""Cost of the exported controllers on the paper's class of processor: an ARM Cortex-M3 without FPU.

    wmr-gym mcu-cost                              # SMC, Kanayama, the shipped agents (python benchmarks/mcu_cost.py)
    wmr-gym mcu-cost --policies smc runs/my_run
    wmr-gym mcu-cost --policies smc smc:fixed                    # ":fixed": the fixed-point export
    wmr-gym mcu-cost --policies ppo:fixed ppo:supervised:fixed --out out/mcu   # with the supervisor
    wmr-gym mcu-cost --policies mpc mpc:5 --out out/mcu          # the MPC's real-time iteration, N = 15 and 5

For each controller: ``python -m wmr_gym.export``, then ``arm-none-eabi-gcc -mcpu=cortex-m3 -mthumb -O2`` (soft
float: the Arduino Due's SAM3X8E has no FPU) with newlib's libm and a bare-metal harness
(wmr_gym/export/mcu/harness.c, link.ld). The code and data size come from ``arm-none-eabi-size``. The instructions
executed per call come from running the harness on QEMU's lm3s6965evb board (a Cortex-M3) with one instruction per
translation block and an execution trace (``-singlestep -d exec,nochain``): every executed instruction is one line,
and the script counts the lines between two marker calls. The same count on a loop of known length (2,000
instructions) checks the method; the few instructions of the call itself (argument set-up, ``bl``, the marker's
return) are included, a constant of under 10. The step runs at eight headings around the circle (the trigonometry's
range reduction depends on the angle); the table gives the dearest, the JSON all eight.

Time at 84 MHz assumes a number of cycles per instruction: 1.0 (every instruction in one cycle, the Cortex-M3's
best case with the flash accelerator always hitting) and 1.5 (branches, loads and the flash's wait states: the
SAM3X8E needs 4 wait states at 84 MHz, partly hidden by its 128-bit prefetch buffer). The fraction is of the
10 ms control period. Writes OUT/mcu_cost.json and mcu_cost.md (benchmarks/results/ holds the recorded ones).
Needs Debian's gcc-arm-none-eabi, libnewlib-arm-none-eabi and qemu-system-arm; when one is missing it prints the
command that installs them and exits with status 2 (it never installs anything itself). A benchmark, not part of CI.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out

MCU = Path(__file__).resolve().parent / "mcu"  # the bare-metal harnesses and the linker script (package data)
CLOCK_HZ = 84e6  # the Arduino Due
PERIOD_S = 0.01
CPI = (1.0, 1.5)
PACKAGES = {"arm-none-eabi-gcc": "gcc-arm-none-eabi", "qemu-system-arm": "qemu-system-arm"}
FIXED = ":fixed"  # a spec's suffix for python -m wmr_gym.export --fixed-point
SUPERVISED = ":supervised"  # ... for --supervised (before :fixed: "name:supervised:fixed")
# the classical laws (paper and tuned gains) in float and fixed point, and the comparison's agents' seed 0 in float
# and fixed point: the headline agents, plain PPO, residual PPO on the SMC and on the tuned SMC, SAC, the distilled MPC
# and its PPO fine-tuning
CLASSICAL = ["smc", "smc_tuned", "kanayama", "kanayama_tuned"]
AGENTS = ["residual_ppo_tuned_frames", "ppo_feedforward_speed", "ppo", "residual_ppo", "sac", "mpc_student",
          "mpc_student_kanayama_ahead_envelope_top_faded"]


def default_policies() -> list[str]:
    """The classical laws and the shipped agents of ``AGENTS``, each in float and fixed point."""
    from wmr_gym.rl.policies import agent_folder

    names = [*CLASSICAL, *(name for name in AGENTS if agent_folder(name) is not None)]
    return [spec for name in names for spec in (name, name + FIXED)]


def missing_tools() -> list[str]:
    """The Debian packages of the tools this benchmark needs that are not on PATH (newlib comes with the compiler's
    package set, so it is named with it)."""
    missing = [package for tool, package in PACKAGES.items() if shutil.which(tool) is None]
    return [*missing, "libnewlib-arm-none-eabi"] if "gcc-arm-none-eabi" in missing else missing


def build(spec: str, folder: Path) -> Path:
    fixed = spec.endswith(FIXED)
    policy = spec.removesuffix(FIXED)
    supervised = policy.endswith(SUPERVISED)
    command = ["python", "-m", "wmr_gym.export", policy.removesuffix(SUPERVISED), "--out", str(folder)]
    command += (["--fixed-point"] if fixed else []) + (["--supervised"] if supervised else [])
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:  # the export's own one-line error (a policy it cannot export in this mode, say)
        raise SystemExit(f"mcu_cost.py: error: {spec}: {done.stderr.strip().splitlines()[-1]}")
    elf = folder / "controller.elf"
    subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m3", "-mthumb", "-O2", "-std=c99", "-Wall", "-Werror",
                    "-ffreestanding", "-nostartfiles", "-T", str(MCU / "link.ld"), "-I", str(folder), "-o", str(elf),
                    str(MCU / "harness.c"), str(folder / "wmr_policy.c"), "-lm", "-lc", "-lgcc"],
                   check=True, capture_output=True)  # fmt: skip
    return elf


MPC = "mpc"  # the spec of the MPC's real-time iteration (wmr_gym.export.c_mpc), measured by mcu/mpc_harness.c


def mpc_horizon(spec: str) -> int | None:
    """The horizon of an MPC spec: "mpc" is the comparison's 15 intervals, "mpc:N" N of them (1 to 200); None
    where N is not such a whole number."""
    text = spec.split(":", 1)[1] if ":" in spec else "15"
    return int(text) if text.isdigit() and 1 <= int(text) <= 200 else None
MPC_SAMPLE_STEP = 150  # the period of the paper's scenario whose plan, parameters and duals the harness starts from


def mpc_inputs(horizon_steps: int = 15, step: int = MPC_SAMPLE_STEP) -> tuple[object, str]:
    """(the MPC, mpc_inputs.h): the plan, parameters and duals its Python step met at period ``step`` of the paper's
    scenario, as float32 C arrays."""
    import gymnasium as gym
    import numpy as np

    import wmr_gym  # noqa: F401
    from wmr_gym.controllers.mpc import MPCController
    from wmr_gym.export.c_mpc import recorded_iterations
    from wmr_gym.export.common import float_array

    env = gym.make("WMRTrack-v0")
    controller = MPCController.for_env(env, horizon_steps=horizon_steps)
    # the iteration of period ``step``: the recording starts at period 1 (period 0 runs the initial iterations)
    plan, params, duals, _, _ = recorded_iterations(env, controller, step + 1)[step - 1]
    header = (f"#define WMR_MPC_N {len(plan)}\n" + float_array("WMR_MPC_PLAN", np.asarray(plan))
              + float_array("WMR_MPC_PARAMS", np.asarray(params)) + float_array("WMR_MPC_DUALS", np.asarray(duals)))
    return controller, header


def build_mpc(folder: Path, horizon_steps: int) -> Path:
    """The MPC harness with the generated real-time iteration in float32 (qrqp's tolerances 1e-5: float32 cannot
    reach its default 1e-8), compiled as the controllers are, at -Os (its flash)."""
    from wmr_gym.export.c_mpc import FLOAT_QP_TOLERANCES, generate_mpc_c

    controller, header = mpc_inputs(horizon_steps)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "wmr_mpc.c").write_text(generate_mpc_c(controller, "float", FLOAT_QP_TOLERANCES))  # type: ignore[arg-type]
    (folder / "mpc_inputs.h").write_text(header)
    elf = folder / "mpc.elf"
    subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m3", "-mthumb", "-Os", "-std=c99", "-ffreestanding",
                    "-nostartfiles", "-T", str(MCU / "link.ld"), "-I", str(folder), "-I", str(MCU), "-o", str(elf),
                    str(MCU / "mpc_harness.c"), str(folder / "wmr_mpc.c"), "-lm", "-lc", "-lgcc"],
                   check=True, capture_output=True)  # fmt: skip
    return elf


def mpc_entry(folder: Path, horizon_steps: int = 15) -> dict:
    """The JSON entry of the MPC (horizon N): one real-time iteration's instructions, the dearer of two periods."""
    elf = build_mpc(folder, horizon_steps)
    counts, breakdowns = instruction_counts(elf, folder)
    check, steps = counts[0], counts[1:]
    step = max(steps)
    entry = {"controller": f"mpc, N = {horizon_steps} (one real-time iteration, float32)", **sizes(elf),
             "loop_check_instructions": check,
             "policy_act_instructions": step, "controller_step_instructions": step,
             "controller_step_instructions_all": steps,
             "step_instructions_per_function": breakdowns[1 + steps.index(step)]}  # fmt: skip
    for cpi in CPI:
        entry[f"step_us_cpi_{cpi:g}"] = 1e6 * step * cpi / CLOCK_HZ
        entry[f"period_fraction_cpi_{cpi:g}"] = step * cpi / CLOCK_HZ / PERIOD_S
    return entry


def sizes(elf: Path) -> dict[str, int]:
    out = subprocess.run(["arm-none-eabi-size", str(elf)], check=True, capture_output=True, text=True).stdout
    text, data, bss = (int(x) for x in out.splitlines()[1].split()[:3])
    return {"text_bytes": text, "data_bytes": data, "bss_bytes": bss}


def instruction_counts(elf: Path, folder: Path) -> tuple[list[int], list[dict[str, int]]]:
    """Instructions executed between each wmr_mark_begin() and the following wmr_mark_end(), and for each such
    region the instructions per function (the trace names the symbol of every instruction's block)."""
    trace = folder / "trace.log"
    subprocess.run(["qemu-system-arm", "-M", "lm3s6965evb", "-nographic", "-semihosting-config",
                    "enable=on,target=native", "-singlestep", "-d", "exec,nochain", "-D", str(trace),
                    "-kernel", str(elf)], check=True, capture_output=True, timeout=600)  # fmt: skip
    counts, breakdowns, inside, count, previous = [], [], False, 0, ""
    per_function: dict[str, int] = {}
    pattern = re.compile(r"\] (\S+)\s*$")
    with open(trace) as lines:
        for line in lines:
            match = pattern.search(line)
            symbol = match.group(1) if match else ""
            if symbol == "wmr_mark_begin":
                inside, count, per_function = True, 0, {}
            elif symbol == "wmr_mark_end" and inside and previous != "wmr_mark_end":
                counts.append(count)
                breakdowns.append(dict(sorted(per_function.items(), key=lambda item: -item[1])))
                inside = False
            elif inside:
                count += 1
                per_function[symbol] = per_function.get(symbol, 0) + 1
            previous = symbol
    trace.unlink()
    return counts, breakdowns


def static_counts(elf: Path) -> list[int | None]:
    """The instructions each marked region of main executes, counted from ``arm-none-eabi-objdump -d`` alone:
    main's instructions between a ``bl wmr_mark_begin`` and the next ``bl wmr_mark_end`` (that call included), a
    ``subs``/``bne`` loop's body times the count its ``mov #N`` loads, and the whole listing of a called function
    without branches. None for a region whose path depends on data (a call into anything that branches)."""
    listing = subprocess.run(["arm-none-eabi-objdump", "-d", str(elf)], check=True, capture_output=True,
                             text=True).stdout  # fmt: skip
    functions: dict[str, list[tuple[int, str, str]]] = {}
    current = None
    for line in listing.splitlines():
        header = re.match(r"^[0-9a-f]+ <(\w+)>:$", line)
        if header:
            current = functions.setdefault(header.group(1), [])
            continue
        instruction = re.match(r"^\s*([0-9a-f]+):\s+(?:[0-9a-f]{4} ?){1,2}\s+(\S+)\s*(.*)$", line)
        if instruction and current is not None:
            current.append((int(instruction.group(1), 16), instruction.group(2), instruction.group(3)))

    def straight(name: str) -> int | None:
        body = functions.get(name, [])
        branches = [op for _, op, _ in body[:-1] if op.startswith("b") and not op.startswith("bic")]
        return len(body) if body and body[-1][1] == "bx" and not branches else None

    main = functions["main"]
    counts: list[int | None] = []
    region: int | None = None
    for k, (address, op, args) in enumerate(main):
        if op == "bl" and "<wmr_mark_begin>" in args:
            region = 0
        elif region is not None and op == "bl" and "<wmr_mark_end>" in args:
            counts.append(None if region is None else region + 1)
            region = None
        elif region is not None:
            target = re.match(r"([0-9a-f]+) <", args)
            if op == "bl":
                called = re.search(r"<(\w+)>", args)
                callee = straight(called.group(1)) if called else None
                region = None if callee is None else region + 1 + callee
                if region is None:
                    counts.append(None)
            elif op.startswith("bne") and target and int(target.group(1), 16) < address:
                start = int(target.group(1), 16)
                body = sum(1 for a, _, _ in main if start <= a <= address)
                trips = next(int(m.group(1)) for _, o, x in reversed(main[:k]) if o.startswith("mov")
                             for m in [re.search(r"#(\d+)", x)] if m)  # fmt: skip
                region += 1 + body * (trips - 1)  # the body ran `trips` times; one pass is counted line by line
            else:
                region += 1
    return counts


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--policies", nargs="+", default=None, help="anything wmr_gym.export takes (default: "
                        "the classical laws and the shipped agents, float and fixed point)")  # fmt: skip
    parser.add_argument("--out", type=folder_argument, default=None, help="folder for the table")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    args.policies = args.policies or default_policies()
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("mcu_cost")
    check_distinct(parser, "--policies", args.policies)
    missing = missing_tools()
    if missing:
        parser.exit(2, f"{parser.prog}: error: missing {', '.join(missing)}; install them with: "
                       f"sudo apt-get install {' '.join(missing)}\n")
    from wmr_gym.rl.policies import load_policy

    for spec in args.policies:  # every one checked before anything is built
        if spec == MPC or spec.startswith(MPC + ":"):
            if mpc_horizon(spec) is None:
                parser.error(f"--policies {spec!r}: the MPC's horizon after 'mpc:' must be a whole number in [1, 200]")
            continue
        try:
            load_policy(spec.removesuffix(FIXED).removesuffix(SUPERVISED))
        except ValueError as exc:
            parser.error(f"--policies {spec!r}: {exc}")
    from wmr_gym.experiments.progress import progress_bar

    results = []
    bar = progress_bar(len(args.policies), "mcu cost", enabled=not args.quiet, unit="policy")
    with tempfile.TemporaryDirectory() as tmp:
        for spec in args.policies:
            bar.update()
            if spec == MPC or spec.startswith(MPC + ":"):  # "mpc:10": a horizon of 10 intervals (0.1 s each)
                horizon = mpc_horizon(spec)
                assert horizon is not None  # checked above
                entry = mpc_entry(Path(tmp) / f"mpc{horizon}", horizon)
                results.append(entry)
                print(f"{entry['controller']}: {entry['controller_step_instructions']:,} instructions "
                      f"({100 * entry['period_fraction_cpi_1']:.1f} to {100 * entry['period_fraction_cpi_1.5']:.1f} % "
                      f"of the period); flash {entry['text_bytes'] + entry['data_bytes']:,} B, RAM "
                      f"{entry['data_bytes'] + entry['bss_bytes']:,} B; loop check {entry['loop_check_instructions']}",
                      flush=True)  # fmt: skip
                continue
            path = Path(spec.removesuffix(FIXED).removesuffix(SUPERVISED))
            name = f"{path.parent.name}/{path.name}" if path.name.startswith("seed_") else path.name  # a seed's run
            name += " + supervisor" if spec.removesuffix(FIXED).endswith(SUPERVISED) else ""
            name += " (fixed point)" if spec.endswith(FIXED) else ""
            folder = Path(tmp) / name.replace(" ", "_").replace("/", "_").replace("(", "").replace(")", "")
            elf = build(spec, folder)
            counts, breakdowns = instruction_counts(elf, folder)
            check, act, steps, reset = counts[0], counts[1], counts[2:-1], counts[-1]
            static = static_counts(elf)
            static_check = {"loop": (check, static[0]), "wmr_controller_reset": (reset, static[-1])}
            step = max(steps)  # the dearest of the eight headings: the table's figure
            step_functions = breakdowns[2 + steps.index(step)]
            entry = {"controller": name, **sizes(elf), "loop_check_instructions": check,
                     "policy_act_instructions": act, "controller_step_instructions": step,
                     "controller_step_instructions_mean": sum(steps) / len(steps),
                     "controller_step_instructions_all": steps,
                     "step_instructions_per_function": step_functions,
                     "trace_against_objdump": static_check}  # fmt: skip
            for cpi in CPI:
                entry[f"step_us_cpi_{cpi:g}"] = 1e6 * step * cpi / CLOCK_HZ
                entry[f"period_fraction_cpi_{cpi:g}"] = step * cpi / CLOCK_HZ / PERIOD_S
            results.append(entry)
            print(f"{entry['controller']:>20s}: policy {act:8d}, step {step:8d} instructions "  # fmt: skip
                  f"({100 * entry['period_fraction_cpi_1']:.2f} to {100 * entry['period_fraction_cpi_1.5']:.2f} % "
                  f"of the period); flash {entry['text_bytes'] + entry['data_bytes']} B; loop check {check}",
                  flush=True)  # fmt: skip
            print(f"{'':>16s}trace against objdump's static count: " + ", ".join(
                f"{name} {traced} / {counted}" for name, (traced, counted) in static_check.items()), flush=True)
            top = ", ".join(f"{name} {n}" for name, n in list(step_functions.items())[:6])
            print(f"{'':>16s}where the step's instructions go: {top}", flush=True)
    bar.close()
    lines = ["| controller | instructions, wmr_policy_act | instructions, wmr_controller_step | time per step at "
             "84 MHz (CPI 1 to 1.5) | share of the 10 ms period | flash (text + data) | RAM (data + bss) |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in results:
        lines.append(
            f"| {r['controller']} | {r['policy_act_instructions']:,} | {r['controller_step_instructions']:,} | "
            f"{r['step_us_cpi_1']:.0f} to {r['step_us_cpi_1.5']:.0f} us | {100 * r['period_fraction_cpi_1']:.2f} to "
            f"{100 * r['period_fraction_cpi_1.5']:.2f} % | {r['text_bytes'] + r['data_bytes']:,} B | "
            f"{r['data_bytes'] + r['bss_bytes']:,} B |"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "mcu_cost.json").write_text(json.dumps(results, indent=2))
    (args.out / "mcu_cost.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {args.out}/mcu_cost.json and mcu_cost.md")


if __name__ == "__main__":
    main()

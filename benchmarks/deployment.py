"""The deployment answer: every controller of the comparison with its test-set scores and its Cortex-M3 cost.

    python benchmarks/deployment.py            # reads the files below, writes docs/deployment/{table.md,deployment.png}
    python benchmarks/deployment.py --comparison docs/comparison out/student --mcu benchmarks/results/mcu_cost.json

Scores (RMS score IQM on the transient cells, steady-state score IQM on the near-start cells, lost episodes) come
from the ``aggregate.json`` and ``episodes.csv`` of each comparison folder (``benchmarks/compare.py``; a policy found
in several is taken from the last); a folder's scores are normalised by the paper-gain SMC of the same folder, so
each folder must hold the SMC's rows. The Cortex-M3 share of the 10 ms period (CPI 1 to 1.5, seed 0 of an agent)
comes from ``benchmarks/mcu_cost.py``'s JSON, in float32 and in fixed point. Nothing here runs a controller: it only
joins measured results. The figure plots the RMS score against the fixed-point share where there is one (else the
float32 share), on a log scale, with the 100 % line and a 20 % budget line.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out, path_argument
from wmr_gym.experiments.report import episodes_file, read_episodes

ROOT = Path(__file__).resolve().parents[1]
# the later folder wins for a policy in both: docs/comparison, the whole comparison, now holds the distilled agents too
DEFAULT_COMPARISONS = [ROOT / "benchmarks" / "results" / "deployment" / "comparison", ROOT / "docs" / "comparison",
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_kanayama",  # students on Kanayama
                       ROOT / "benchmarks" / "results" / "training_speed" / "comparison_ppo_3m",  # plain PPO, 3 M
                       ROOT / "benchmarks" / "results" / "training_speed" / "comparison_e3",  # 3 epochs, 1 M
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_ahead",  # the reference 0.2 s ahead
                       ROOT / "benchmarks" / "results" / "training_speed" / "comparison_sac_gs4",  # SAC, 4 x the ratio
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_envelope",  # the whole envelope
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_envelope_faded",
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_envelope_top",  # and its top speeds
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_envelope_top_faded",
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_preview_top",  # 1 s ahead
                       ROOT / "benchmarks" / "results" / "deployment" / "comparison_preview_top_faded"]
FIXED_SUFFIX = " (fixed point)"


def finite_number(value: object, where: str) -> float:
    """``value`` if it is a finite real number; ValueError naming ``where`` otherwise (a NaN would print as a
    score)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def scores(folders: list[Path]) -> dict[str, dict]:
    """policy -> rms, steady_state (IQM and 95 % interval), lost episodes and episodes, training seeds."""
    table: dict[str, dict] = {}
    for folder in folders:
        aggregate = json.loads((folder / "aggregate.json").read_text())
        lost: dict[str, list[int]] = {}
        for row in read_episodes(folder):
            counts = lost.setdefault(row["policy"], [0, 0])
            counts[0] += row["terminated"] == "True"
            counts[1] += 1
        for policy, rms in aggregate["rms"]["aggregate"].items():
            steady = aggregate["steady_state"]["aggregate"][policy]
            for metric, entry in (("rms", rms), ("steady_state", steady)):
                for field in ("iqm", "iqm_ci_low", "iqm_ci_high"):
                    finite_number(entry[field], f"{folder / 'aggregate.json'}: {policy}'s {metric} {field}")
            table[policy] = {"rms": [rms["iqm"], rms["iqm_ci_low"], rms["iqm_ci_high"]],
                             "steady_state": [steady["iqm"], steady["iqm_ci_low"], steady["iqm_ci_high"]],
                             "seeds": rms["runs"], "lost": lost[policy][0], "episodes": lost[policy][1],
                             "source": str(folder.relative_to(ROOT) if folder.is_relative_to(ROOT) else folder),
                             }  # fmt: skip
    return table


MPC_ENTRY = "mpc, N = 15 (one real-time iteration, float32)"  # mcu_cost.py's name for the comparison's MPC


def mcu_shares(paths: list[Path]) -> dict[str, dict[str, tuple[float, float]]]:
    """controller -> {"float": (share at CPI 1, at CPI 1.5), "fixed": ...} as fractions of the period, from
    mcu_cost.py's JSON files (the MPC's one real-time iteration at the comparison's horizon counts as its float)."""
    shares: dict[str, dict[str, tuple[float, float]]] = {}
    for entry in (e for path in paths for e in json.loads(path.read_text())):
        name = "mpc" if entry["controller"] == MPC_ENTRY else entry["controller"]
        kind = "fixed" if name.endswith(FIXED_SUFFIX) else "float"
        pair = tuple(finite_number(entry[key], f"{name}'s {key} in --mcu") for key in ("period_fraction_cpi_1",
                                                                                       "period_fraction_cpi_1.5"))
        shares.setdefault(name.removesuffix(FIXED_SUFFIX), {})[kind] = pair  # type: ignore[assignment]
    return shares


def share_text(share: tuple[float, float] | None) -> str:
    return "-" if share is None else f"{100 * share[0]:.2f} to {100 * share[1]:.2f} %"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--comparison", type=path_argument, nargs="+", default=DEFAULT_COMPARISONS)
    parser.add_argument("--mcu", type=path_argument, nargs="+",
                        default=[ROOT / "benchmarks" / "results" / "mcu_cost.json",
                                 ROOT / "benchmarks" / "results" / "mpc_mcu" / "mcu_cost.json",
                                 ROOT / "benchmarks" / "results" / "deployment" / "mcu" / "mcu_cost.json",
                                 ROOT / "benchmarks" / "results" / "deployment" / "mcu_ahead" / "mcu_cost.json",
                                 ROOT / "benchmarks" / "results" / "deployment" / "mcu_envelope" / "mcu_cost.json",
                                 ROOT / "benchmarks" / "results" / "deployment" / "mcu_envelope_top" / "mcu_cost.json",
                                 ROOT / "benchmarks" / "results" / "deployment" / "mcu_preview_top" / "mcu_cost.json",
                                 ])  # fmt: skip
    parser.add_argument("--out", type=folder_argument, default=None)
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("deployment", ROOT)
    check_distinct(parser, "--comparison", args.comparison)
    check_distinct(parser, "--mcu", args.mcu)
    missing = [str(p) for p in [*args.comparison, *args.mcu] if not p.exists()]
    missing += [f"{p}/aggregate.json or {p}/episodes.csv (a folder of benchmarks/compare.py --out)"
                for p in args.comparison if p.exists() and not ((p / "aggregate.json").is_file()
                                                                and episodes_file(p) is not None)]  # fmt: skip
    missing += [f"{p} (a file, mcu_cost.json)" for p in args.mcu if p.is_dir()]
    if missing:
        parser.error(f"missing {', '.join(missing)}: run benchmarks/compare.py and benchmarks/mcu_cost.py first")
    try:
        table, shares = scores(args.comparison), mcu_shares(args.mcu)
    except (ValueError, KeyError, TypeError) as exc:  # a file of another kind: name the inputs, not the line
        parser.error(f"--comparison or --mcu holds a file of another kind ({type(exc).__name__}: {exc}): give "
                     "folders of benchmarks/compare.py --out and mcu_cost.json files of benchmarks/mcu_cost.py")
    lines = ["| controller | seeds | RMS score IQM [95 % CI] | steady-state score IQM [95 % CI] | lost episodes | "
             "Cortex-M3, float32 | Cortex-M3, fixed point |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    rows = []
    for policy, entry in sorted(table.items(), key=lambda item: -item[1]["rms"][0]):
        share = shares.get(policy, {})
        rms, steady = entry["rms"], entry["steady_state"]
        lines.append(f"| {policy} | {entry['seeds']} | {rms[0]:.2f} [{rms[1]:.2f}, {rms[2]:.2f}] | {steady[0]:.2f} "
                     f"[{steady[1]:.2f}, {steady[2]:.2f}] | {entry['lost']}/{entry['episodes']} | "
                     f"{share_text(share.get('float'))} | {share_text(share.get('fixed'))} |")  # fmt: skip
        rows.append({"controller": policy, **entry, "mcu_float": share.get("float"), "mcu_fixed": share.get("fixed")})
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table.md").write_text("\n".join(lines) + "\n")
    (args.out / "deployment.json").write_text(json.dumps(rows, indent=2))
    plot(rows, args.out / "deployment.png")
    print("\n".join(lines))
    print(f"wrote table.md, deployment.json and deployment.png to {args.out}/")


FAMILIES = {  # a controller's family -> its colour (Okabe-Ito, colour-blind safe)
    "classical law": "#000000", "MPC": "#D55E00", "learned": "#56B4E9", "distilled MPC": "#009E73",
}


def family(controller: str) -> str:
    if controller == "mpc":
        return "MPC"
    if controller.startswith("mpc_student"):
        return "distilled MPC"
    return "learned" if any(k in controller for k in ("ppo", "sac")) else "classical law"


def plot(rows: list[dict], path: Path) -> None:
    """A dot plot, one row a controller (named on its row, sorted by RMS score): the RMS score with its interval
    beside the Cortex-M3 share of the period (fixed point where it has one, CPI 1 to 1.5); colour by family."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = sorted((r for r in rows if r["mcu_fixed"] or r["mcu_float"]), key=lambda r: r["rms"][0])
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 0.26 * len(shown) + 1.4), sharey=True,
                                      gridspec_kw={"width_ratios": (1.2, 1)})  # fmt: skip
    for k, row in enumerate(shown):
        colour = FAMILIES[family(row["controller"])]
        iqm, low, high = row["rms"]
        left.errorbar(iqm, k, xerr=[[iqm - low], [high - iqm]], fmt="o", color=colour, capsize=2, markersize=4)
        share = row["mcu_fixed"] or row["mcu_float"]
        right.plot([100 * share[0], 100 * share[1]], [k, k], color=colour, linewidth=3, solid_capstyle="butt")
        right.plot(100 * share[1], k, "o" if row["mcu_fixed"] else "s", color=colour, markersize=4)
    left.set_yticks(range(len(shown)), [r["controller"] + ("" if r["mcu_fixed"] else " (float32)") for r in shown],
                    fontsize=7)  # fmt: skip
    left.axvline(1.0, color="grey", linestyle=":", linewidth=1)
    left.set_xlabel("RMS score IQM on the test set (the paper's SMC = 1)", fontsize=8)
    right.axvline(100, color="#D55E00", linestyle="--", linewidth=1)
    right.axvline(20, color="#E69F00", linestyle=":", linewidth=1)
    right.text(100, len(shown) - 0.4, " the 10 ms period", fontsize=7, color="#D55E00")
    right.text(20, len(shown) - 0.4, " 20 %", fontsize=7, color="#E69F00")
    right.set_xscale("log")
    right.set_xlabel("Cortex-M3 share of the 10 ms period, % (CPI 1 to 1.5)", fontsize=8)
    handles = [plt.Line2D([], [], marker="o", linestyle="", color=c, label=f) for f, c in FAMILIES.items()]
    fig.legend(handles=handles, loc="upper center", ncol=4, fontsize=8, frameon=False, bbox_to_anchor=(0.55, 1.02))
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()

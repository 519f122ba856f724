"""How far torch's float32 kernel paths move a learned agent's comparison rows: the measurement behind the tolerance
that ``test_golden.py`` pins learned agents' rows to.

    python tests/kernel_spread.py          # ~3 min on 2 cores; writes tests/data/kernel_spread.json

The same CPU computes the pinned rows of every learned agent (``golden.comparison_specs``) along several kernel paths
that another x86-64 or ARM machine would take, each in a fresh process:

* ``ATEN_CPU_CAPABILITY`` = avx2 and default: ATen's vectorised kernels (activations, reductions) as on a CPU
  without AVX-512, or without AVX at all (the ARM path is NEON, a 128-bit width like ``default``'s);
* ``MKL_CBWR`` = AVX512, AVX2, AVX and COMPATIBLE: MKL's sgemm (the networks' matrix products) along the code path
  of an AVX-512, AVX2 or AVX CPU, and the SSE2 path of any x86-64 CPU (MKL picks its path by vendor too: an AMD CPU
  with AVX-512 does not take Intel's); ``MKL_ENABLE_INSTRUCTIONS`` = AVX2 beside ATen's avx2: an AVX2 machine;
* oneDNN off (``torch.backends.mkldnn.enabled = False``);
* two threads instead of the runner's one (``runner.one_thread`` pins one; a caller that forgot would get these).

Each path's rows are compared, metric by metric, with this machine's default path, and with the recordings of the
other platforms in golden.json (real CPUs). The tolerance is the worst difference seen, times ``SAFETY``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "data" / "kernel_spread.json"
SAFETY = 4.0  # the measured paths are a sample of the machines: the tolerance is 4 times the worst seen
DISCRETE = ("voltage_saturation_time_s", "time_outside_domain_s", "settling_time_2cm_s", "settling_time_1cm_s")
PATHS: dict[str, dict[str, str]] = {
    "default": {},
    "aten_avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
    "aten_default": {"ATEN_CPU_CAPABILITY": "default"},
    "mkl_avx2": {"MKL_CBWR": "AVX2"},
    "mkl_compatible": {"MKL_CBWR": "COMPATIBLE"},
    "mkl_avx": {"MKL_CBWR": "AVX"},
    "mkl_avx512": {"MKL_CBWR": "AVX512"},
    "avx2_machine": {"ATEN_CPU_CAPABILITY": "avx2", "MKL_ENABLE_INSTRUCTIONS": "AVX2"},
    "no_onednn": {"WMR_SPREAD_NO_ONEDNN": "1"},
    "two_threads": {"WMR_SPREAD_THREADS": "2"},
}


def _rows_on_this_path() -> list[dict]:
    """The learned agents' pinned rows, computed in this process along the path its environment names."""
    import torch

    sys.path.insert(0, str(ROOT))
    from tests.golden import CLASSICAL_LAWS, comparison_rows, comparison_specs
    from wmr_gym.experiments import runner

    if os.environ.get("WMR_SPREAD_NO_ONEDNN"):
        torch.backends.mkldnn.enabled = False
    threads = int(os.environ.get("WMR_SPREAD_THREADS", "1"))
    runner.one_thread = lambda: torch.set_num_threads(threads)  # type: ignore[assignment]
    learned = [spec for spec in comparison_specs() if spec not in CLASSICAL_LAWS]
    return json.loads(json.dumps(comparison_rows(learned), default=float))


def differences(reference: list[dict], other: list[dict]) -> dict[str, dict[str, float]]:
    """metric -> {"abs": worst |difference|, "rel": worst |difference| / max(|value|, 1e-3)} over the rows the two
    lists share (rows matched by ``golden.row_identity``)."""
    from tests.golden import row_identity

    by_id = {row_identity(row): row for row in other}
    worst: dict[str, dict[str, float]] = {}
    for row in reference:
        match = by_id.get(row_identity(row))
        if match is None:
            continue
        for key, value in row.items():
            if not isinstance(value, float) or not isinstance(match.get(key), float) or math.isnan(value):
                continue
            diff = abs(value - match[key])
            entry = worst.setdefault(key, {"abs": 0.0, "rel": 0.0})
            entry["abs"] = max(entry["abs"], diff)
            entry["rel"] = max(entry["rel"], diff / max(abs(value), 1e-3))
    return worst


def tolerance(spread: dict[str, dict[str, dict[str, float]]]) -> dict[str, dict[str, float]]:
    """metric -> {"rtol": ..., "atol": ...}: SAFETY times the worst relative difference of any path, and for the
    metrics counted in control periods (``DISCRETE``) an absolute allowance of SAFETY times the worst count seen,
    at least one period (0.01 s)."""
    metrics = sorted({key for paths in spread.values() for key in paths})
    out = {}
    for key in metrics:
        rel = max(paths.get(key, {}).get("rel", 0.0) for paths in spread.values())
        absolute = max(paths.get(key, {}).get("abs", 0.0) for paths in spread.values())
        if key in DISCRETE:
            out[key] = {"rtol": 0.0, "atol": max(0.01, SAFETY * absolute)}
        else:
            out[key] = {"rtol": max(SAFETY * rel, 1e-9), "atol": 0.0}
    return out


def main(argv: list[str] | None = None) -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rows", action="store_true", help=argparse.SUPPRESS)  # one kernel path, in this process
    args = parser.parse_args(argv)
    if args.rows:
        print(json.dumps(_rows_on_this_path()))
        return
    sys.path.insert(0, str(ROOT))
    from tests.golden import CLASSICAL_LAWS, GOLDEN, recorded_rows
    from tests.trajectory_pins import platform_fingerprint

    computed: dict[str, list[dict]] = {}
    for k, (name, env) in enumerate(PATHS.items(), 1):
        print(f"[{k}/{len(PATHS)}] kernel path {name} {env or ''}", flush=True)
        result = subprocess.run([sys.executable, __file__, "--rows"], env={**os.environ, **env}, cwd=ROOT,
                                capture_output=True, text=True, check=True)  # fmt: skip
        computed[name] = json.loads(result.stdout.splitlines()[-1])
    base = computed["default"]
    spread = {name: differences(base, rows) for name, rows in computed.items() if name != "default"}
    here = platform_fingerprint()
    for platform, rows in recorded_rows(json.loads(GOLDEN.read_text())).items():
        learned = [row for row in rows if row["policy"] not in CLASSICAL_LAWS]
        spread[f"recorded on {platform}" + (" (this platform)" if platform == here else "")] = differences(
            base, learned
        )
    data = {"platform": here, "safety": SAFETY, "spread": spread, "tolerance": tolerance(spread),
            "rows": len(base), "command": "python tests/kernel_spread.py"}  # fmt: skip
    OUT.write_text(json.dumps(data, indent=1) + "\n")
    worst = max(spread, key=lambda p: spread[p].get("rms_position_error_m", {}).get("rel", 0.0))
    print(f"wrote {OUT}: {len(base)} rows a path; the widest on rms_position_error_m: {worst} "
          f"({spread[worst]['rms_position_error_m']['rel']:.2e} relative)")


if __name__ == "__main__":
    main()

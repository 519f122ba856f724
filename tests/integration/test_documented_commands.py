"""Every command line that the README and docs/ document is one its script accepts, reads files that exist, and,
where it is cheap, runs as written (its outputs sent to a temporary folder).

The long jobs (training, sweeps, the comparison, the Cortex-M3 count) are parsed by their own parsers, not run:
tests/integration/test_agents.py and test_benchmarks.py run each of them on a tiny budget.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.docs_commands import ROOT, argv_of, documented_commands, read_paths

COMMANDS = documented_commands()
# run as written, each in seconds: the paper's reproduction, the exports, the run-folder check
CHEAP = ("baselines/smc.py", "-m wmr_gym.export", "-m wmr_gym.rl.convert")
BARE_NAMES = {"python -m wmr_gym.export"}  # the tool named in prose, with its arguments given beside it


def test_the_docs_document_commands():
    scripts = {argv_of(c)[0] if argv_of(c)[0] != "-m" else argv_of(c)[1] for c in COMMANDS}
    assert len(COMMANDS) >= 50 and len(scripts) >= 20, (len(COMMANDS), sorted(scripts))


def _harness(items: list, *options: str) -> list[dict]:
    done = subprocess.run([sys.executable, str(ROOT / "tests" / "docs_commands.py"), *options],
                          input=json.dumps(items), capture_output=True, text=True, timeout=600, cwd=ROOT,
                          env={**os.environ, "SDL_VIDEODRIVER": "dummy"})  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return [json.loads(line) for line in done.stdout.splitlines()]


@pytest.mark.slow
def test_every_documented_command_parses():
    checked = [c for c in COMMANDS if c not in BARE_NAMES]
    results = _harness(checked)
    assert [r["command"] for r in results] == checked
    failures = [f"{r['command']}\n    {r['message']}" for r in results if r["status"] != "parsed"]
    assert not failures, "\n".join(failures)


def test_every_file_a_documented_command_reads_exists():
    missing = [(c, p) for c in COMMANDS for p in read_paths(argv_of(c)) if not (ROOT / p).exists()]
    assert not missing, missing


def _with_outputs_in(argv: list[str], folder: Path) -> list[str]:
    out = list(argv)
    for option in ("--out", "--video"):
        if option in out:
            k = out.index(option) + 1
            out[k] = str(folder / Path(out[k]).name)
    return [word.replace("OUTPUT", str(folder / "output")) for word in out]


@pytest.mark.slow
def test_the_cheap_documented_commands_run_as_written(tmp_path):
    cheap = [c for c in COMMANDS if c not in BARE_NAMES and " ".join(argv_of(c)).startswith(CHEAP)]
    assert len(cheap) >= 6, cheap
    items = []
    for k, command in enumerate(cheap):
        argv = _with_outputs_in(argv_of(command), tmp_path / str(k))
        if argv[0] == "baselines/smc.py":
            if "--out" not in argv:
                argv += ["--out", str(tmp_path / str(k) / "smc")]  # its default, out/smc/, is the clone's
            argv += ["--seconds", "0.2"]  # the same command on 0.2 s of the scenario (a GIF of 20 s takes a minute)
        items.append([command, argv])
    results = _harness(items, "--run")  # one process: the imports once for all of them
    assert [r["command"] for r in results] == cheap
    failures = [f"{r['command']}\n    {r['message']}" for r in results if r["status"] != "ran"]
    assert not failures, "\n".join(failures)

"""The command lines that the README and docs/ document, and a harness that checks each one as written.

``documented_commands()`` reads every ``python ...`` command of README.md and docs/*.md: the lines of the
```bash blocks (with their ``\\`` continuations) and the inline code spans. Placeholders are given concrete values
(``PLACEHOLDERS``: RUN is a shipped run folder, DIR an output folder, <k> seed 0; a cluster's address is left out,
as no cluster answers here; a shell's brace expansion ``seed_{0,1}`` is expanded), and ``...`` (more of the same)
is dropped.

Run as a script (``python tests/docs_commands.py < commands.json``) it parses each command with the script's own
argparse parser, in one process: ``ArgumentParser.parse_args`` is wrapped so that it parses, then stops the script
before it does any work; a parser error (exit status 2) is reported with its message. With ``--run`` it runs each
to its end instead, in the same process (one import of torch and the package for them all). It prints one JSON
line per command: {"command", "status": "parsed" | "ran" | "error", "message"}.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import itertools
import json
import re
import runpy
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PLACEHOLDERS = {  # the documents' placeholders, and what the check puts in their place
    "RUN": "wmr_gym/agents/residual_ppo_tuned_frames/seed_0",
    "FOLDER": "wmr_gym/agents/ppo/seed_0",
    "path/to/run": "wmr_gym/agents/ppo/seed_0",
    "AGENT": "residual_ppo_tuned_frames",
    "<k>": "0",
    "DIR": "OUTPUT",
    "--address HEAD_IP:6379": "",  # a Ray cluster's head: checked (and reached) by the parser, so left out here
}
OUTPUT_OPTIONS = ("--out", "--out-dir", "--video", "-f", "--write-to")  # what follows them is written, not read
NOT_PYTHON = ("python3 -m venv", "SDL_VIDEODRIVER=dummy python -m pytest")  # the set-up and the test command


def _commands_in(text: str) -> list[str]:
    found = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("python"):
                found.append(line)
    for span in re.findall(r"`(python [^`]*)`", text):
        found.append(re.sub(r"\s+", " ", span).strip())
    return found


def _expand_braces(command: str) -> str:
    """A shell's brace expansion, ``seed_{0,1}`` -> ``seed_0 seed_1``, word by word."""
    words = []
    for word in command.split(" "):
        match = re.search(r"\{([^{}]*,[^{}]*)\}", word)
        if match is None:
            words.append(word)
            continue
        words.append(" ".join(word[: match.start()] + part + word[match.end():] for part in match.group(1).split(",")))
    return " ".join(words)


def documented_commands() -> list[str]:
    """Every documented ``python`` command line, placeholders filled in, each once."""
    commands: list[str] = []
    for path in DOCUMENTS:
        for command in _commands_in(path.read_text()):
            if command.startswith(NOT_PYTHON) or command.startswith("python import") or command.startswith(
                    "python from"):  # fmt: skip  (the python snippets: tests/integration/test_docs.py runs them)
                continue
            for name, value in PLACEHOLDERS.items():
                command = command.replace(name, value)
            command = _expand_braces(" ".join(word for word in command.split() if word != "..."))
            if command not in commands:
                commands.append(command)
    return commands


def argv_of(command: str) -> list[str]:
    """The command's words after ``python``."""
    words = shlex.split(command)
    if words[0] not in ("python", "python3"):
        raise ValueError(f"not a python command: {command!r}")
    return words[1:]


def read_paths(argv: list[str]) -> list[str]:
    """The words that name files or folders of the repository the command reads (not what it writes)."""
    paths = []
    for previous, word in itertools.pairwise(["", *argv]):
        if previous in OUTPUT_OPTIONS or word.startswith("-"):
            continue
        if re.match(r"(agents|benchmarks|baselines|scripts|docs|tests|wmr_gym)/", word):
            paths.append(word)
    return paths


class Parsed(Exception):
    """Raised right after a parser accepted the command line, so that the script does no work; ``namespace`` is
    what the parser made of it."""

    def __init__(self, namespace: argparse.Namespace) -> None:
        super().__init__("parsed")
        self.namespace = namespace


@contextlib.contextmanager
def stopping_after_parsing():
    """Within it, every ``ArgumentParser.parse_args`` parses (exiting with status 2 on an error, as always), then
    raises ``Parsed`` with the namespace instead of returning it."""
    original = argparse.ArgumentParser.parse_args

    def parse_then_stop(self, args=None, namespace=None):
        raise Parsed(original(self, args, namespace))

    argparse.ArgumentParser.parse_args = parse_then_stop  # type: ignore[method-assign]
    try:
        yield
    finally:
        argparse.ArgumentParser.parse_args = original  # type: ignore[method-assign]


def _check(argv: list[str], run: bool = False) -> dict:
    """Parse ``argv`` with its script's parser and stop ({"status": "parsed"}), or with ``run`` run the script to
    its end ({"status": "ran"}); {"status": "error", "message"} where it fails."""
    sys.argv = list(argv)
    errors = io.StringIO()
    try:
        with (contextlib.nullcontext() if run else stopping_after_parsing(), contextlib.redirect_stderr(errors),
              contextlib.redirect_stdout(io.StringIO())):  # fmt: skip
            if argv[0] == "-m":
                sys.argv = [argv[1], *argv[2:]]
                runpy.run_module(argv[1], run_name="__main__", alter_sys=True)
            else:
                script = ROOT / argv[0]
                sys.path.insert(0, str(script.parent))  # as ``python script.py`` puts it first
                try:
                    runpy.run_path(str(script), run_name="__main__")
                finally:
                    sys.path.remove(str(script.parent))
    except Parsed:
        return {"status": "parsed", "message": ""}
    except SystemExit as exc:
        if run and exc.code in (0, None):
            return {"status": "ran", "message": ""}
        return {"status": "error", "message": f"exit {exc.code}: {errors.getvalue().strip()[-400:]}"}
    except Exception as exc:  # noqa: BLE001 - reported, not hidden: the test fails on it
        return {"status": "error", "message": f"{type(exc).__name__}: {exc}"}
    if run:
        return {"status": "ran", "message": ""}
    return {"status": "error", "message": "the script ran to the end without parsing a command line"}


def main() -> int:
    """stdin: a JSON list of commands (to parse), or with ``--run`` of [command, argv] pairs (to run argv, the
    command with its outputs moved); one JSON line out for each."""
    sys.path.insert(0, str(ROOT))
    run = "--run" in sys.argv[1:]
    for item in json.load(sys.stdin):
        command, argv = (item[0], item[1]) if run else (item, argv_of(item))
        print(json.dumps({"command": command, **_check(argv, run)}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

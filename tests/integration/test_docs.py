"""Every python snippet of the README and docs/ runs as written, and every script answers --help."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SNIPPETS = [
    pytest.param(code, id=f"{path.name}:{n}")
    for path in DOCS
    for n, code in enumerate(re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S))
]
SCRIPTS = [
    *sorted((ROOT / "benchmarks").glob("*.py")),
    *sorted((ROOT / "studies").glob("*.py")),
    *sorted(p for p in (ROOT / "scripts").glob("*.py") if not p.name.startswith("_")),
    *sorted((ROOT / "baselines").glob("*.py")),
    ROOT / "agents" / "train.py",
    ROOT / "agents" / "sweep.py",
]


def test_the_docs_have_snippets():
    assert len(SNIPPETS) >= 5


@pytest.mark.parametrize("code", SNIPPETS)
def test_snippet_runs(code, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the snippets name paths from the repository's root
    exec(compile(code, "<snippet>", "exec"), {"__name__": "__snippet__"})


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_answers_help(script):
    done = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout


def test_the_generated_pages_are_up_to_date():
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "docs_pages.py"), "--check"], capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr


@pytest.mark.slow
def test_the_documentation_site_builds_with_warnings_as_errors(tmp_path):
    """Sphinx, furo and MyST as the README's one command builds it: a warning (a broken internal link or anchor, a
    missing image, a page outside every table of contents) fails the build."""
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(ROOT / "docs"),
                           str(tmp_path / "site"), "-d", str(tmp_path / "doctrees")],
                          capture_output=True, text=True, timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    for page in ("index.html", "envs/WMRTrack-v0.html", "api/rl_supervisor.html", "results-site.html", "agents.html"):
        assert (tmp_path / "site" / page).exists(), page

"""The documentation site's generated pages: one page per env id, the API reference and the results page.

    python scripts/docs_pages.py            # writes docs/envs/, docs/api/, docs/controllers.md, docs/results-site.md
    python scripts/docs_pages.py --check    # exits 1 if any is out of date (a test runs this)
    python -m sphinx -W --keep-going -b html docs out/site     # then build the site

Env pages follow Gymnasium's env-page form (Description, Action Space, Observation Space, Rewards, Starting State,
Episode End, Arguments, Version History): the class docstring of ``WMRTrackEnv``, with what the id sets (its
reference and disturbance preset) and its spaces read off a made env. The API reference is every public class and
function of the package's modules with its signature and docstring, verbatim (the docstrings are plain text: units
and equation numbers, not reStructuredText). The results page is read from docs/comparison/aggregate.json and
docs/deployment/deployment.json.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import re
import sys
import textwrap
from pathlib import Path

from _generated import write_or_check

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
API_MODULES = (
    "wmr_gym.envs.track", "wmr_gym.envs.vector", "wmr_gym.envs.observation", "wmr_gym.model.params",
    "wmr_gym.model.kinematics", "wmr_gym.model.actuators", "wmr_gym.model.references", "wmr_gym.model.disturbances",
    "wmr_gym.physics.robot", "wmr_gym.controllers.smc", "wmr_gym.controllers.kanayama", "wmr_gym.controllers.mpc",
    "wmr_gym.controllers.registry", "wmr_gym.rl.policies", "wmr_gym.rl.residual", "wmr_gym.rl.supervisor",
    "wmr_gym.rl.training", "wmr_gym.rl.distill", "wmr_gym.rl.run_files", "wmr_gym.experiments.rollouts",
    "wmr_gym.experiments.metrics", "wmr_gym.experiments.runner", "wmr_gym.export.api", "wmr_gym.export.quantize",
)  # fmt: skip
SECTION_ORDER = ("Description", "Action Space", "Observation Space", "Rewards", "Starting State", "Episode End",
                 "Arguments", "Version History")  # fmt: skip


def _signature(obj) -> str:
    """``inspect.signature`` as valid Python: class defaults by their name, not their repr."""
    try:
        text = str(inspect.signature(obj))
    except (TypeError, ValueError):
        return "(...)"
    return re.sub(r"<class '([\w.]+)'>", r"\1", text)


def env_page(env_id: str, kwargs: dict) -> str:
    import gymnasium as gym

    import wmr_gym  # noqa: F401
    from wmr_gym.envs.track import WMRTrackEnv

    env = gym.make(env_id)
    base = env.unwrapped
    doc = textwrap.dedent(WMRTrackEnv.__doc__ or "").strip()
    sets = ", ".join(f"`{k}={v!r}`" for k, v in kwargs.items()) or "nothing beyond the defaults"
    lines = [f"# {env_id}", "",
             f"`gym.make(\"{env_id}\")`: the suite's env with {sets}: reference `{base.reference.name}`, disturbance "
             f"preset `{base.disturbance_model.preset}`, at most {env.spec.max_episode_steps} steps "
             f"({env.spec.max_episode_steps * base.params.control_dt_s:g} s). Its vector env: "
             f"`gym.make_vec(\"{env_id}\", num_envs=N)`.", "",
             f"- Action space: `{env.action_space}`",
             f"- Observation space: `{env.observation_space}`", ""]  # fmt: skip
    env.close()
    lines += doc.splitlines()  # its sections, ## Description to ## Version History
    return "\n".join(lines) + "\n"


def envs_index(ids: list[str]) -> str:
    lines = ["# Environments", "", "Seven registered ids, one env class (`wmr_gym.envs.track.WMRTrackEnv`) and its "
             "native vector env; each id fixes a reference and a disturbance preset.", "", "```{toctree}",
             ":maxdepth: 1", "", *ids, "```", ""]  # fmt: skip
    return "\n".join(lines)


SECTION = re.compile(r"^(\S.{0,150}):$")  # "Attributes:", "Geometry (Table 2):", over indented items
ITEM = re.compile(r"^(\S[^:]{0,60}):\s+(.*)$")  # "name: what it is", the first line of a section's item


def docstring_markdown(doc: str) -> list[str]:
    """A docstring (plain text: paragraphs, ``Section:`` headers over indented ``name: text`` items, indented
    examples) as MyST Markdown lines: sections become a bold title over a list, examples fenced, double
    backticks single ones, and a docstring's own ``## Heading`` (the env's Gymnasium sections) a bold title."""
    lines = textwrap.dedent(doc).strip("\n").splitlines()
    out: list[str] = []
    k = 0
    while k < len(lines):
        line = lines[k].replace("``", "`")
        stripped = line.strip()
        if stripped.startswith("#"):
            out += ["", f"**{stripped.lstrip('#').strip()}**", ""]
        elif (SECTION.match(line) and k + 1 < len(lines) and lines[k + 1].startswith("    ")
              and ITEM.match(lines[k + 1].strip())):  # fmt: skip
            out += ["", f"**{SECTION.match(line).group(1)}**", ""]  # type: ignore[union-attr]
            k += 1
            while k < len(lines) and (lines[k].startswith("    ") or not lines[k].strip()):
                item = lines[k].strip().replace("``", "`")
                if item and ITEM.match(item) and not lines[k].startswith("      "):
                    name, text = ITEM.match(item).groups()  # type: ignore[union-attr]
                    out.append(f"- **{name}**: {text}")
                elif item and out and out[-1].startswith("- "):
                    out[-1] += " " + item
                elif item:
                    out.append(f"- {item}")
                k += 1
            out.append("")
            continue
        elif line.startswith("    ") and (not out or not out[-1].strip()):
            block = []
            while k < len(lines) and (lines[k].startswith("    ") or not lines[k].strip()):
                block.append(lines[k][4:])
                k += 1
            while block and not block[-1].strip():
                block.pop()
            out += ["```text", *block, "```", ""]
            continue
        else:
            out.append(line)
        k += 1
    return out


def _directive(kind: str, signature: str, module_name: str, doc: str | None) -> list[str]:
    body = docstring_markdown(doc) if doc else []
    return [f"````{{py:{kind}}} {signature}", f":module: {module_name}", "", *body, "````", ""]


def api_page(module_name: str) -> str:
    """A module's page: its docstring, then each public class (with its public methods and properties) and
    function as a Python-domain object of Sphinx, so that each has an anchor and an entry in the general index."""
    module = importlib.import_module(module_name)
    names = getattr(module, "__all__", None) or [n for n, v in vars(module).items() if not n.startswith("_")
                                                  and getattr(v, "__module__", None) == module_name
                                                  and (inspect.isclass(v) or inspect.isfunction(v))]  # fmt: skip
    lines = [f"# {module_name}", "", f"```{{py:module}} {module_name}", "```", "",
             *docstring_markdown(module.__doc__ or ""), ""]  # fmt: skip
    for name in names:
        obj = getattr(module, name, None)
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        kind = "class" if inspect.isclass(obj) else "function"
        lines += _directive(kind, f"{name}{_signature(obj)}", module_name, inspect.getdoc(obj))
        if inspect.isclass(obj):
            for member, value in vars(obj).items():
                documented = inspect.isfunction(value) or isinstance(value, (property, classmethod))
                if member.startswith("_") or not documented:
                    continue
                function = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
                own = inspect.cleandoc(function.__doc__) if function.__doc__ else None  # not Gymnasium's own docs
                if isinstance(value, property):
                    lines += _directive("property", f"{name}.{member}", module_name, own)
                else:
                    lines += _directive("method", f"{name}.{member}{_signature(function)}", module_name, own)
    return "\n".join(lines)


def api_index() -> str:
    pages = [m.removeprefix("wmr_gym.").replace(".", "_") for m in API_MODULES]
    return "\n".join(["# API reference", "", "Every public class and function, with its signature and docstring "
                      "(generated by `python scripts/docs_pages.py`).", "", "```{toctree}", ":maxdepth: 1", "",
                      *pages, "```", ""])  # fmt: skip


def results_page() -> str:
    aggregate = json.loads((DOCS / "comparison" / "aggregate.json").read_text())
    deployment = json.loads((DOCS / "deployment" / "deployment.json").read_text())
    lines = ["# Results at a glance", "",
             "Generated from `docs/comparison/aggregate.json` (`python benchmarks/compare.py --docs`) "
             "and `docs/deployment/deployment.json` (`python benchmarks/deployment.py`) by "
             "`python scripts/docs_pages.py`. Scores are normalised so that the paper's SMC scores 1 (higher is "
             "better): per (training seed, test cell), the SMC's mean error divided by the policy's; IQM over seeds "
             "and cells with 95 % stratified-bootstrap intervals (rliable). The detailed tables and figures: "
             "[the comparison](results.md), [the deployment on the robot](deployment.md).", "",
             "## The test set", "", "| policy | seeds | RMS score IQM [95 % CI] | steady-state score IQM [95 % CI] |",
             "|---|---|---|---|"]  # fmt: skip
    rms, steady = aggregate["rms"]["aggregate"], aggregate["steady_state"]["aggregate"]
    for policy in sorted(rms, key=lambda p: -rms[p]["iqm"]):
        r, s = rms[policy], steady[policy]
        lines.append(f"| {policy} | {r['runs']} | {r['iqm']:.2f} [{r['iqm_ci_low']:.2f}, {r['iqm_ci_high']:.2f}] | "
                     f"{s['iqm']:.2f} [{s['iqm_ci_low']:.2f}, {s['iqm_ci_high']:.2f}] |")  # fmt: skip
    lines += ["", "[![normalised scores](comparison/profiles.png)](comparison/profiles.png)", "",
              "## On the robot's processor (Cortex-M3, 84 MHz, no FPU)", "",
              "| controller | RMS score | lost episodes | share of the 10 ms period, fixed point (CPI 1 to 1.5) |",
              "|---|---|---|---|"]  # fmt: skip
    for row in deployment:
        share = row.get("mcu_fixed")
        text = "-" if not share else f"{100 * share[0]:.2f} to {100 * share[1]:.2f} %"
        lines.append(f"| {row['controller']} | {row['rms'][0]:.2f} | {row['lost']}/{row['episodes']} | {text} |")
    figure = "deployment/deployment.png"
    lines += ["", f"[![RMS score against the Cortex-M3 share]({figure})]({figure})", ""]
    return "\n".join(lines)


def controllers_page() -> str:
    from wmr_gym.controllers.registry import REGISTRY

    scores = {row["controller"]: row for row in json.loads((DOCS / "deployment" / "deployment.json").read_text())}
    lines = ["# Controllers", "", "The classical laws of the registry (`wmr_gym.controllers.registry`), by the name "
             "`load_policy` takes; the learned agents are in [the agents' table](agents.md). Scores: the test set's, "
             "normalised so that the paper's SMC scores 1.", "",
             "| name | what it is | gains | C export | RMS score | steady-state score | lost |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, entry in REGISTRY.items():
        row = scores.get(name)
        scored = (f"{row['rms'][0]:.2f} | {row['steady_state'][0]:.2f} | {row['lost']}/{row['episodes']}" if row
                  else "- | - | -")  # fmt: skip
        lines.append(f"| `{name}` | {entry.label} ({entry.cls.__name__}) | {entry.gains} | {entry.c_law or '-'} | "
                     f"{scored} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def pages() -> dict[Path, str]:
    from wmr_gym.registration import ENV_IDS

    out = {DOCS / "envs" / "index.md": envs_index(list(ENV_IDS))}
    out |= {DOCS / "envs" / f"{env_id}.md": env_page(env_id, kwargs) for env_id, kwargs in ENV_IDS.items()}
    out[DOCS / "api" / "index.md"] = api_index()
    out |= {DOCS / "api" / f"{m.removeprefix('wmr_gym.').replace('.', '_')}.md": api_page(m) for m in API_MODULES}
    out[DOCS / "results-site.md"] = results_page()
    out[DOCS / "controllers.md"] = controllers_page()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="exit 1 if a generated page is out of date")
    args = parser.parse_args(argv)
    expected = {path: text.encode() for path, text in pages().items()}
    status = write_or_check(expected, ROOT, "python scripts/docs_pages.py", args.check)
    if args.check:
        return status
    print(f"wrote {len(expected)} pages under docs/")
    return 0


if __name__ == "__main__":
    sys.exit(main())

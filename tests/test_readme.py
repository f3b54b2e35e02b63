"""The README is a newcomer's page: short, its commands first, its example code that runs, its
links live, its results written by the script from saved figures, and no timings of one day's
machine (those live in benchmarks/README.md, which the same script writes)."""

import datetime
import importlib.util
import re
import sys
from pathlib import Path

import pytest

import tabq

ROOT = Path(__file__).parents[1]
README = ROOT / "README.md"


def _results_table():
    """benchmarks/results_table.py, imported as a module."""
    spec = importlib.util.spec_from_file_location(
        "results_table", ROOT / "benchmarks" / "results_table.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(ROOT / "benchmarks"))  # where the script finds its neighbours
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return module


def _bash_blocks(text):
    return re.findall(r"^```bash\n(.*?)^```", text, flags=re.DOTALL | re.MULTILINE)


def test_the_readme_is_at_most_150_lines():
    assert len(README.read_text().splitlines()) <= 150


def test_the_install_main_job_and_test_commands_come_in_the_first_40_lines():
    """Each its own bash block, in the first 40 lines: the install, the main job (the first
    sphinx-build line of the README, which the book's test runs) and the test command (which
    .ci/run runs)."""
    first = "\n".join(README.read_text().splitlines()[:40]) + "\n"
    blocks = [block.strip() for block in _bash_blocks(first)]
    assert "python3 -m venv .venv && . .venv/bin/activate && pip install -r requirements.txt" in (
        blocks
    )
    main_job = re.search(r"^(sphinx-build .*)$", README.read_text(), re.M)[1]
    assert main_job in blocks and main_job.endswith(" . site")
    assert "pytest" in blocks
    ci_commands = (ROOT / ".ci" / "run").read_text().strip().splitlines()
    assert ci_commands[-1] == "pytest"


def test_the_start_page_ends_at_the_marker_after_the_commands_and_the_series():
    """index.md includes the README up to a marker: the README holds it once, after the
    series table, so the book's start page has the GIFs, the commands and the chapters."""
    marker = re.search(r":end-before: (.*)", (ROOT / "index.md").read_text())[1]
    readme = README.read_text()
    assert readme.count(marker) == 1
    start_page = readme.split(marker)[0]
    assert ".gif)" in start_page and "## The series" in start_page and "\npytest\n" in start_page


def test_the_own_env_example_runs_and_balances_every_fresh_episode(capsys):
    """The README's example on an env of one's own is code that runs, and its result is the
    one it states: CartPole-v1 balanced to the 500-step limit on all 100 fresh episodes."""
    section = README.read_text().split("## On your own env")[1]
    block = re.search(r"```python\n(.*?)```", section, flags=re.DOTALL)[1]
    namespace = {}
    exec(compile(block, "README.md", "exec"), namespace)
    returns = namespace["returns"]
    assert len(returns) == 100 and returns.min() == 500.0
    assert capsys.readouterr().out.strip().endswith("500.0")


def test_the_readme_shows_the_four_commands_of_the_command_line():
    commands = "\n".join(_bash_blocks(README.read_text().split("## The command line")[1]))
    assert [
        c for c in ("presets", "train", "evaluate", "record") if f"tabq {c}" not in commands
    ] == []


def test_the_readme_calls_tabq_only_through_its_public_names():
    """No `tabq.engine.*` and the like: every `tabq.X` the README names is in tabq.__all__."""
    names = set(re.findall(r"\btabq\.(\w+)", README.read_text()))
    assert names and sorted(names - set(tabq.__all__)) == []


def test_the_readme_quotes_no_timing_of_one_days_machine():
    """Seconds, steps per second and the like belong in benchmarks/README.md."""
    text = README.read_text()
    timings = re.findall(
        r"\b\d[\d,.]*\s?(?:ns|µs|ms|s|seconds?|minutes?)\b|[\d.]+M? steps/s|steps per second", text
    )
    assert timings == []


def test_every_relative_link_of_the_readme_names_a_file():
    links = re.findall(r"\]\(([^)#]+)\)", README.read_text())
    local = [link for link in links if "://" not in link]
    assert "docs/engine.md" in local and "benchmarks/README.md" in local
    assert [link for link in local if not (ROOT / link).is_file()] == []


def test_the_readme_results_and_benchmarks_page_are_what_the_script_writes_from_its_inputs():
    """README's results section and benchmarks/README.md, as committed, are exactly what
    results_table.py writes from the figures saved in benchmarks/results/ (nothing in them is
    typed by hand, and a re-measurement rewrites them, not the README's prose)."""
    script = _results_table()
    presets, throughput, compile_cost, lower_bound = script.saved_inputs()
    readme = README.read_text()
    assert script.with_results_section(readme, script.results_section(presets, lower_bound)) == (
        readme
    )
    page = script.benchmarks_page(presets, throughput, compile_cost)
    assert (ROOT / "benchmarks" / "README.md").read_text() == page


def test_the_results_have_a_row_for_every_preset_and_each_timing_its_date():
    script = _results_table()
    presets, throughput, compile_cost, _ = script.saved_inputs()
    assert list(presets["presets"]) == list(tabq.PRESETS)
    section = README.read_text().split(script.BEGIN)[1].split(script.END)[0]
    assert [name for name in tabq.PRESETS if f"| `{name}` |" not in section] == []
    page = (ROOT / "benchmarks" / "README.md").read_text()
    for measured in [presets, *throughput.values(), compile_cost]:
        datetime.date.fromisoformat(measured["measured"])
        assert f"{measured['measured']}" in page
    assert {"frozenlake8x8", "pendulum"} <= set(throughput) and "| pendulum | tabq compiled" in page


@pytest.mark.parametrize("changed", ["the throughput", "a preset's score"])
def test_a_changed_input_changes_what_the_script_writes(changed):
    """The pages follow the saved figures: the check above would catch a page left stale."""
    script = _results_table()
    presets, throughput, compile_cost, lower_bound = script.saved_inputs()
    before = script.benchmarks_page(presets, throughput, compile_cost) + script.results_section(
        presets, lower_bound
    )
    if changed == "the throughput":
        throughput["pendulum"]["medians"]["tabq compiled R=1"] *= 2
    else:
        presets["presets"]["taxi"]["scores"]["mean"] -= 0.01
    after = script.benchmarks_page(presets, throughput, compile_cost) + script.results_section(
        presets, lower_bound
    )
    assert after != before


def test_the_install_command_installs_each_dependency_of_the_package_with_its_bound():
    pyproject = (ROOT / "pyproject.toml").read_text()
    listed = re.search(r"^dependencies = \[(.*?)^\]", pyproject, re.DOTALL | re.MULTILINE)[1]
    dependencies = re.findall(r'"([^"]+)"', listed)
    requirements = (ROOT / "requirements.txt").read_text().splitlines()
    assert len(dependencies) == 6
    assert [d for d in dependencies if d not in requirements] == []

import re
from pathlib import Path

README = Path(__file__).parents[1] / "README.md"


def test_the_own_env_example_runs_and_balances_every_fresh_episode(capsys):
    """The README's example on an env of one's own is code that runs, and its result is the
    one it states: CartPole-v1 balanced to the 500-step limit on all 100 fresh episodes."""
    section = README.read_text().split("### On your own env")[1]
    block = re.search(r"```python\n(.*?)```", section, flags=re.DOTALL)[1]
    namespace = {}
    exec(compile(block, "README.md", "exec"), namespace)
    returns = namespace["returns"]
    assert len(returns) == 100 and returns.min() == 500.0
    assert capsys.readouterr().out.strip().endswith("500.0")


def test_the_install_command_installs_each_dependency_of_the_package_with_its_bound():
    root = README.parent
    pyproject = (root / "pyproject.toml").read_text()
    listed = re.search(r"^dependencies = \[(.*?)^\]", pyproject, re.DOTALL | re.MULTILINE)[1]
    dependencies = re.findall(r'"([^"]+)"', listed)
    requirements = (root / "requirements.txt").read_text().splitlines()
    assert len(dependencies) == 6
    assert [d for d in dependencies if d not in requirements] == []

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

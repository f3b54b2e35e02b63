"""The compiled engine's disk cache: only the first process on a cache compiles
(benchmarks/compile_cost.py measures what each pays)."""

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).parents[1] / "benchmarks" / "compile_cost.py"
spec = importlib.util.spec_from_file_location("compile_cost", SCRIPT)
compile_cost = importlib.util.module_from_spec(spec)
spec.loader.exec_module(compile_cost)


def test_a_second_process_loads_every_compiled_function_from_the_cache(tmp_path):
    first = compile_cost.first_calls("frozenlake8x8", str(tmp_path))
    second = compile_cost.first_calls("frozenlake8x8", str(tmp_path))
    assert first["compiled"] > 0  # the new cache held nothing: the first process compiled
    assert second["compiled"] == 0

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


def test_the_series_has_its_notebooks():
    assert [path.name[:2] for path in NOTEBOOKS][:2] == ["01", "02"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_notebooks_are_committed_without_outputs(path):
    cells = json.loads(path.read_text())["cells"]
    dirty = [
        index
        for index, cell in enumerate(cells)
        if cell["cell_type"] == "code" and (cell.get("outputs") or cell.get("execution_count"))
    ]
    assert dirty == [], f"{path.name}: cells {dirty} carry outputs; strip them"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_notebooks_import_tabq_rather_than_define_helpers(path):
    cells = json.loads(path.read_text())["cells"]
    code = "\n".join("".join(cell["source"]) for cell in cells if cell["cell_type"] == "code")
    assert "import tabq" in code or "from tabq" in code
    assert "sys.path" not in code


def test_the_readme_results_section_is_generated_by_the_script():
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    section = readme.split("<!-- results:begin -->")[1].split("<!-- results:end -->")[0]
    assert "Written by `python benchmarks/results_table.py`" in section
    assert "| `pendulum` |" in section and "| pendulum | tabq compiled" in section

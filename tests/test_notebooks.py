import json
import re
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


def test_the_series_has_its_notebooks():
    assert [path.name[:2] for path in NOTEBOOKS][:2] == ["01", "02"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_each_notebook_opens_with_its_numbered_title_as_the_readme_links_it(path):
    first_line = "".join(_cells(path)[0]["source"]).splitlines()[0]
    title = re.fullmatch(r"# (\d\d) · (\w.*)", first_line)
    assert title and title[1] == path.name[:2], f"{path.name} opens with {first_line!r}"
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    link = re.search(rf"\[{title[1]} · ([^]]+)\]\(notebooks/{re.escape(path.name)}\)", readme)
    assert link and title[2].startswith(link[1]), f"README links {path.name} as {link}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_notebooks_are_committed_without_outputs(path):
    dirty = [
        index
        for index, cell in enumerate(_cells(path))
        if cell["cell_type"] == "code" and (cell.get("outputs") or cell.get("execution_count"))
    ]
    assert dirty == [], f"{path.name}: cells {dirty} carry outputs; strip them"


def _cells(path):
    return json.loads(path.read_text())["cells"]


def _code_cells(path):
    return [cell for cell in _cells(path) if cell["cell_type"] == "code"]


def _defined_names(source):
    return set(re.findall(r"^(?:def|class) (\w+)", source, flags=re.M))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_notebooks_import_tabq_rather_than_define_helpers(path):
    code = "\n".join("".join(cell["source"]) for cell in _code_cells(path))
    assert "import tabq" in code or "from tabq" in code
    assert "sys.path" not in code


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_a_teaching_cell_proves_itself_equal_to_tabq(path):
    """The one kind of helper a notebook may write out for a later one to import from tabq: a
    cell tagged "teaching", which checks itself against tabq's version in the same cell."""
    for cell in _code_cells(path):
        if "teaching" in cell["metadata"].get("tags", []):
            source = "".join(cell["source"])
            assert _defined_names(source), f"{path.name}: a teaching cell that defines nothing"
            assert re.search(r"^assert .*tabq", source, flags=re.M), (
                f"{path.name}: teaching cell {sorted(_defined_names(source))} is never checked "
                "against tabq in its cell"
            )


def test_no_helper_is_defined_in_two_notebooks():
    """A function two notebooks need belongs in tabq, written once."""
    owners = {}
    for path in NOTEBOOKS:
        names = set().union(*(_defined_names("".join(c["source"])) for c in _code_cells(path)))
        for name in names:
            owners.setdefault(name, []).append(path.name)
    assert {name: paths for name, paths in owners.items() if len(paths) > 1} == {}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_every_notebook_ends_with_exercises_and_checked_solutions(path):
    cells = _cells(path)
    headings = [
        index
        for index, cell in enumerate(cells)
        if cell["cell_type"] == "markdown" and "".join(cell["source"]).startswith("## Try it")
    ]
    assert len(headings) == 1, f"{path.name}: one '## Try it' section"
    exercises = cells[headings[0] :]
    solutions = [
        index
        for index, cell in enumerate(exercises)
        if "solution" in cell["metadata"].get("tags", [])
    ]
    assert len(solutions) >= 3, f"{path.name}: {len(solutions)} solutions, at least 3 exercises"
    for index in solutions:
        cell = exercises[index]
        assert cell["metadata"].get("jupyter", {}).get("source_hidden"), "hidden until revealed"
        starter = exercises[index - 1]
        assert starter["cell_type"] == "code" and "solution" not in starter["metadata"].get(
            "tags", []
        ), f"{path.name}: a solution without a starting cell before it"
    checked = ["".join(exercises[i]["source"]) for i in solutions]
    assert any(re.search(r"^assert ", source, flags=re.M) for source in checked)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[path.name for path in NOTEBOOKS])
def test_every_notebook_records_a_rollout_as_a_gif_and_shows_it(path):
    """The series' promise: every notebook records its rollouts as GIFs (tabq.record_gif,
    imageio underneath) into media/, and shows one in its text."""
    code = "\n".join("".join(cell["source"]) for cell in _code_cells(path))
    text = "\n".join("".join(c["source"]) for c in _cells(path) if c["cell_type"] == "markdown")
    assert "tabq.record_gif(" in code, f"{path.name} records no GIF"
    assert re.search(r"!\[[^]]*\]\(\.\./media/[\w-]+\.gif\)", text), f"{path.name} shows no GIF"


@pytest.mark.parametrize("path", NOTEBOOKS[:-1], ids=[path.name for path in NOTEBOOKS[:-1]])
def test_every_next_is_a_link_to_the_next_notebook(path):
    last = "".join(_cells(path)[-1]["source"])
    following = NOTEBOOKS[NOTEBOOKS.index(path) + 1].name
    assert "**Next:** [" in last and f"]({following})" in last

import subprocess
import sys

import numpy as np
import pytest

from tabq.presets import PRESETS
from tabq.runs import load_run


def tabq(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "tabq", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def assert_one_line_error(result, message):
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert message in lines[0]


def test_presets_lists_every_preset_one_a_line():
    result = tabq("presets")
    assert result.returncode == 0
    lines = result.stdout.splitlines()
    assert [line.split()[0] for line in lines] == list(PRESETS)
    assert all(len(line.split()) > 3 for line in lines)


def test_train_evaluate_record_end_to_end(tmp_path):
    run_path, gif_path = tmp_path / "fl.npz", tmp_path / "fl.gif"
    trained = tabq("train", "frozenlake", "--seed", 1, "--steps", 10_000, "--out", run_path)
    assert trained.returncode == 0, trained.stderr
    assert "wrote" in trained.stdout and "success rate" in trained.stdout
    assert "Q-learning" in trained.stderr  # the tqdm bar
    run = load_run(run_path)
    assert run.q_table.shape == (16, 4)
    assert run.config["seed"] == 1 and run.config["learning"]["n_steps"] == 10_000

    evaluated = tabq("evaluate", run_path, "--episodes", 50, "--seed", 7)
    assert evaluated.returncode == 0, evaluated.stderr
    assert "over 50 episodes" in evaluated.stdout and "±" in evaluated.stdout
    assert "exact expected return within the 100-step limit" in evaluated.stdout

    recorded = tabq("record", run_path, "--gif", gif_path, "--episodes", 1)
    assert recorded.returncode == 0, recorded.stderr
    assert gif_path.stat().st_size > 0


def test_train_writes_runs_preset_seed_by_default(tmp_path):
    result = tabq("train", "frozenlake", "--steps", 1_000, "--seed", 2, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert np.all(np.isfinite(load_run(tmp_path / "runs" / "frozenlake-seed2.npz").q_table))


def test_an_unknown_preset_lists_the_known_ones():
    assert_one_line_error(
        tabq("train", "cartpole"),
        "unknown preset 'cartpole'; known presets: frozenlake, frozenlake8x8, "
        "pendulum-blog, pendulum",
    )


@pytest.mark.parametrize("flag", ["--episodes", "--steps"])
def test_non_positive_counts_are_refused(tmp_path, flag):
    command = ("train", "frozenlake") if flag == "--steps" else ("evaluate", tmp_path / "r.npz")
    assert_one_line_error(
        tabq(*command, flag, 0), f"argument {flag}: expected a positive integer, got 0"
    )


def test_a_missing_run_file_is_one_line(tmp_path):
    assert_one_line_error(tabq("evaluate", tmp_path / "missing.npz"), "run file not found")


def test_a_corrupt_run_file_is_one_line(tmp_path):
    path = tmp_path / "bad.npz"
    path.write_bytes(b"\x00" * 10)
    assert_one_line_error(
        tabq("record", path, "--gif", tmp_path / "x.gif"), "expected an .npz archive"
    )


def test_train_pendulum_on_the_batched_engine_end_to_end(tmp_path):
    run_path = tmp_path / "pendulum.npz"
    trained = tabq("train", "pendulum", "--steps", 102_400, "--out", run_path, "--episodes", 5)
    assert trained.returncode == 0, trained.stderr
    assert "greedy return over 5 episodes" in trained.stdout
    assert "success rate" not in trained.stdout  # Pendulum has no notion of success
    run = load_run(run_path)
    assert run.q_table.shape == (51 * 41, 9)
    assert run.make_env().observation_space.n == 51 * 41


def test_steps_that_do_not_fit_the_batched_engine_are_one_line():
    assert_one_line_error(
        tabq("train", "pendulum", "--steps", 1_000),
        "n_steps (1000) must be a multiple of the envs per run (1024)",
    )

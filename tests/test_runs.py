import json
import os

import gymnasium as gym
import numpy as np
import pytest

from tabq.presets import get_preset
from tabq.runs import RUN_FORMAT, load_run, save_run


@pytest.fixture
def config():
    preset = get_preset("frozenlake")
    return {**preset.to_dict(), "preset": preset.name, "seed": 0}


def write_npz(path, **arrays):
    with open(path, "wb") as file:
        np.savez(file, **arrays)
    return path


def test_a_run_file_round_trips(tmp_path, config):
    q_table = np.random.default_rng(0).random((16, 4))
    path = save_run(tmp_path / "run.npz", q_table, config)
    run = load_run(path)
    np.testing.assert_array_equal(run.q_table, q_table)
    assert run.config["seed"] == 0 and run.config["format"] == RUN_FORMAT
    env = run.make_env()
    assert env.observation_space == gym.spaces.Discrete(16)
    assert env.action_space == gym.spaces.Discrete(4)
    assert env.spec.id == "FrozenLake-v1"


def test_make_env_takes_a_render_mode(tmp_path, config):
    run = load_run(save_run(tmp_path / "run.npz", np.zeros((16, 4)), config))
    env = run.make_env(render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().ndim == 3


def test_a_missing_run_file_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="run file not found: .*nothing.npz"):
        load_run(tmp_path / "nothing.npz")


def test_a_file_that_is_not_an_npz_is_refused(tmp_path):
    path = tmp_path / "notes.npz"
    path.write_text("not a zip")
    with pytest.raises(ValueError, match="is not a run file: expected an .npz archive"):
        load_run(path)


@pytest.mark.parametrize("missing", ["q_table", "config"])
def test_a_run_file_lacking_an_array_is_refused(tmp_path, config, missing):
    arrays = {
        "q_table": np.zeros((16, 4)),
        "config": np.array(json.dumps({"format": RUN_FORMAT, **config})),
    }
    del arrays[missing]
    path = write_npz(tmp_path / "run.npz", **arrays)
    with pytest.raises(ValueError, match=f"it lacks {missing}"):
        load_run(path)


def test_an_object_array_is_refused_and_never_unpickled(tmp_path, config):
    class Boom:
        def __reduce__(self):
            return (os.system, ("echo pwned > " + str(tmp_path / "pwned"),))

    path = write_npz(
        tmp_path / "run.npz",
        q_table=np.array([Boom()], dtype=object),
        config=np.array(json.dumps({"format": RUN_FORMAT, **config})),
    )
    with pytest.raises(ValueError, match="holds an object array; refusing to unpickle"):
        load_run(path)
    assert not (tmp_path / "pwned").exists()


@pytest.mark.parametrize(
    "q_table, message",
    [
        (np.zeros((64, 4)), r"shape \(64, 4\) but its env FrozenLake-v1 needs .* \(16, 4\)"),
        (np.full((16, 4), np.nan), "holds NaN"),
        (np.zeros((16, 4), dtype=np.int64), "must be a 2-D float array, got int64"),
    ],
)
def test_a_q_table_that_does_not_fit_is_refused(tmp_path, config, q_table, message):
    path = write_npz(
        tmp_path / "run.npz",
        q_table=q_table,
        config=np.array(json.dumps({"format": RUN_FORMAT, **config})),
    )
    with pytest.raises(ValueError, match=message):
        load_run(path)


def test_a_config_that_is_not_json_is_refused(tmp_path):
    path = write_npz(tmp_path / "run.npz", q_table=np.zeros((16, 4)), config=np.array("{oops"))
    with pytest.raises(ValueError, match="config is not valid JSON"):
        load_run(path)


def test_an_interrupted_write_leaves_the_old_file_intact_and_no_half_file(
    tmp_path, config, monkeypatch
):
    path = save_run(tmp_path / "run.npz", np.zeros((16, 4)), config)
    before = path.read_bytes()

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save_run(path, np.ones((16, 4)), config)
    with pytest.raises(KeyboardInterrupt):
        save_run(tmp_path / "new.npz", np.ones((16, 4)), config)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]

import gymnasium as gym
import pytest

from tabq.planning import greedy_return, tabular_model
from tabq.presets import PRESETS, CheckpointTest, get_preset, train_preset


def test_frozenlake_keeps_the_blogs_learning_hyperparameters():
    preset = get_preset("frozenlake")
    assert preset.env.make().spec.id == "FrozenLake-v1"
    assert preset.env.make().unwrapped.desc.shape == (4, 4)
    assert preset.env.make().spec.kwargs["is_slippery"] is True
    learning = preset.learning
    assert (learning.alpha, learning.gamma, learning.n_steps) == (0.1, 0.99, 100_000)
    epsilon = learning.epsilon
    assert (epsilon.start, epsilon.factor, epsilon.floor) == (1.0, 0.99995, 0.1)
    assert learning.callback_freq == 5_000
    assert learning.truncation_is_terminal is False


def test_frozenlake8x8_has_the_registered_200_step_limit():
    env = get_preset("frozenlake8x8").env.make()
    assert env.spec.id == "FrozenLake8x8-v1"
    assert tabular_model(env).horizon == 200
    assert env.observation_space == gym.spaces.Discrete(64)


def test_every_preset_round_trips_through_its_dict():
    for preset in PRESETS.values():
        data = preset.to_dict()
        assert data["name"] == preset.name and data["env"]["id"] == preset.env.id


def test_an_unknown_test_kind_is_refused():
    with pytest.raises(ValueError, match="test kind must be one of"):
        CheckpointTest("lucky")


@pytest.mark.parametrize("seed", range(5))
def test_frozenlake_reaches_072_exact_success_for_every_seed(seed):
    # the target, checked on the exact success probability, not on samples
    preset = get_preset("frozenlake")
    result = train_preset(preset, seed=seed, progress=False)
    assert greedy_return(tabular_model(preset.env.make()), result.best_q_table) >= 0.72

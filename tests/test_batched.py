import gymnasium as gym
import numpy as np
import pytest

from tabq.batched import _mean_target_update, batched_q_learning
from tabq.learner import QLearningConfig, q_learning
from tabq.planning import exact_greedy_return, tabular_model
from tabq.presets import get_preset, train_runs
from tabq.vector_envs import PendulumVectorEnv, TabularVectorEnv


@pytest.mark.parametrize("seed", [0, 3])
def test_one_run_of_one_env_replays_the_scalar_loop_bit_for_bit(seed):
    env = gym.make("FrozenLake-v1", is_slippery=False)  # deterministic: only the agent draws
    config = QLearningConfig(n_steps=20_000, callback_freq=1_000)
    scalar = q_learning(env, config, seed=seed, progress=False)
    batched = batched_q_learning(TabularVectorEnv(env, 1), config, seeds=[seed], progress=False)
    assert batched.q_tables[0].tobytes() == scalar.q_table.tobytes()
    np.testing.assert_array_equal(batched.episode_returns[0], scalar.episode_returns)
    np.testing.assert_array_equal(batched.episode_lengths[0], scalar.episode_lengths)


def test_several_updates_of_one_pair_in_a_batch_step_move_it_towards_their_mean_target():
    q_tables = np.zeros((2, 3, 2))
    q_tables[0, 1, 0] = 1.0
    runs = np.array([0, 0, 0, 1])
    obs = np.array([1, 1, 2, 1])
    actions = np.array([0, 0, 1, 0])
    targets = np.array([2.0, 4.0, 8.0, 5.0])
    scratch = (np.zeros(q_tables.size), np.zeros(q_tables.size))
    _mean_target_update(q_tables, runs, obs, actions, targets, alpha=0.5, scratch=scratch)
    assert q_tables[0, 1, 0] == 1.0 + 0.5 * ((2.0 + 4.0) / 2 - 1.0)  # once, to the mean 3
    assert q_tables[0, 2, 1] == 0.5 * 8.0
    assert q_tables[1, 1, 0] == 0.5 * 5.0  # the same (s, a) of another run is its own
    assert np.count_nonzero(q_tables) == 3
    assert not scratch[0].any() and not scratch[1].any()  # left clean for the next step


def test_a_runs_table_depends_on_its_own_seed_only():
    env = gym.make("FrozenLake-v1")  # slippery: the envs draw too
    config = QLearningConfig(n_steps=8_000)
    first = batched_q_learning(TabularVectorEnv(env, 2 * 4), config, seeds=[5, 6], progress=False)
    second = batched_q_learning(
        TabularVectorEnv(env, 3 * 4), config, seeds=[7, 8, 5], progress=False
    )
    assert first.q_tables[0].tobytes() == second.q_tables[2].tobytes()
    assert first.q_tables[0].tobytes() != first.q_tables[1].tobytes()


def test_batched_training_is_reproducible_bit_for_bit():
    env = gym.make("FrozenLake8x8-v1")
    config = QLearningConfig(n_steps=16_000)
    tables = [
        batched_q_learning(
            TabularVectorEnv(env, 2 * 8), config, seeds=[1, 2], progress=False
        ).q_tables
        for _ in range(2)
    ]
    assert tables[0].tobytes() == tables[1].tobytes()


def test_the_callback_scores_every_run_and_each_keeps_its_best():
    env = gym.make("FrozenLake-v1")
    calls = []

    def callback(q_tables):
        calls.append(q_tables.copy())
        return np.array([[0.5, 0.1], [0.2, 0.9], [0.4, 0.3]][len(calls) - 1])

    config = QLearningConfig(n_steps=3_000, callback_freq=1_000)
    result = batched_q_learning(
        TabularVectorEnv(env, 2 * 2), config, seeds=[0, 1], callback=callback, progress=False
    )
    np.testing.assert_array_equal(result.test_steps, [1_000, 2_000, 3_000])
    assert result.test_scores.shape == (3, 2)
    np.testing.assert_array_equal(result.best_scores, [0.5, 0.9])
    np.testing.assert_array_equal(result.best_q_tables[0], calls[0][0])
    np.testing.assert_array_equal(result.best_q_tables[1], calls[1][1])


def test_episode_statistics_are_per_run_and_add_up():
    env = gym.make("FrozenLake-v1")
    result = batched_q_learning(
        TabularVectorEnv(env, 2 * 4), QLearningConfig(n_steps=4_000), seeds=[0, 1], progress=False
    )
    for run in range(2):
        lengths = result.episode_lengths[run]
        # 4,000 steps a run, less its 4 sub-envs' unfinished episodes (at most 100 steps each)
        assert 4_000 - 4 * 100 <= lengths.sum() <= 4_000
        assert np.all(np.diff(result.episode_end_steps[run]) >= 0)
        assert set(np.unique(result.episode_returns[run])) <= {0.0, 1.0}


def test_the_frozenlake8x8_preset_reaches_085_on_five_seeds_at_once():
    preset = get_preset("frozenlake8x8")
    result = train_runs(preset, seeds=list(range(5)), progress=False)
    success = exact_greedy_return(tabular_model(preset.env.make()), result.best_q_tables)
    assert success.shape == (5,)
    assert np.all(success >= 0.85), success


def test_no_runs_is_refused():
    with pytest.raises(ValueError, match="at least one run: seeds is empty"):
        batched_q_learning(
            TabularVectorEnv(gym.make("FrozenLake-v1"), 2),
            QLearningConfig(),
            seeds=[],
            progress=False,
        )


def test_sub_envs_that_do_not_split_into_runs_are_refused():
    with pytest.raises(ValueError, match="5 sub-envs do not split evenly into 2 runs"):
        batched_q_learning(
            TabularVectorEnv(gym.make("FrozenLake-v1"), 5),
            QLearningConfig(),
            seeds=[0, 1],
            progress=False,
        )


def test_n_steps_must_be_a_multiple_of_the_envs_per_run():
    with pytest.raises(
        ValueError,
        match=r"n_steps \(1001\) must be a multiple of the envs "
        r"per run \(4\)",
    ):
        batched_q_learning(
            TabularVectorEnv(gym.make("FrozenLake-v1"), 4),
            QLearningConfig(n_steps=1_001),
            seeds=[0],
            progress=False,
        )


def test_a_vector_env_with_box_spaces_is_refused():
    with pytest.raises(TypeError, match="Discrete single_observation_space starting at 0, got Box"):
        batched_q_learning(PendulumVectorEnv(2), QLearningConfig(), seeds=[0], progress=False)


def test_first_tie_breaking_also_replays_the_scalar_loop():
    env = gym.make("FrozenLake-v1", is_slippery=False)
    config = QLearningConfig(n_steps=5_000, random_ties=False)
    scalar = q_learning(env, config, seed=1, progress=False)
    batched = batched_q_learning(TabularVectorEnv(env, 1), config, seeds=[1], progress=False)
    assert batched.q_tables[0].tobytes() == scalar.q_table.tobytes()

import gymnasium as gym
import numpy as np
import pytest

from tabq.evaluation import (
    BlogTest,
    EpisodeTest,
    ExactTest,
    VectorEpisodeTest,
    bootstrap_ci,
    greedy_returns,
    keep_best,
    success_rate,
    vector_greedy_returns,
)
from tabq.planning import exact_greedy_return, tabular_model, value_iteration
from tabq.presets import get_preset
from tabq.vector_envs import TabularVectorEnv

from .conftest import ForeverEnv


def three_step_episodes():
    """Reward 1 every step, truncated after 3 steps: every episode returns 3."""
    return gym.wrappers.TimeLimit(ForeverEnv(), max_episode_steps=3)


def test_greedy_returns_gives_one_return_per_episode_reproducibly():
    env = gym.make("FrozenLake-v1")
    q_table = value_iteration(tabular_model(env), 0.99)
    first = greedy_returns(env, q_table, 50, seed=5)
    assert first.shape == (50,)
    assert set(np.unique(first)) <= {0.0, 1.0}
    np.testing.assert_array_equal(first, greedy_returns(env, q_table, 50, seed=5))


@pytest.mark.parametrize(
    "n_episodes, error, message",
    [
        (0, ValueError, r"n_episodes must be an integer in \[1, 1000000\], got 0"),
        (2.0, TypeError, "n_episodes must be an integer"),
    ],
)
def test_greedy_returns_refuses_bad_episode_counts(n_episodes, error, message):
    with pytest.raises(error, match=message):
        greedy_returns(gym.make("FrozenLake-v1"), np.zeros((16, 4)), n_episodes)


def test_greedy_returns_refuses_a_q_table_of_the_wrong_shape():
    with pytest.raises(
        ValueError, match=r"Q-table must have shape \(16, 4\) for this env, got \(64, 4\)"
    ):
        greedy_returns(gym.make("FrozenLake-v1"), np.zeros((64, 4)), 1)


def test_success_rate_counts_returns_reaching_the_threshold():
    assert success_rate(np.array([0.0, 1.0, 1.0, 0.0]), 1.0) == 0.5


def test_blog_test_scores_only_finished_episodes():
    # 7 steps of 3-step episodes: two finished (return 3 each) and one cut after 1 step.
    # The blog's formula gives (3 + 3 + 1) / 2 = 3.5; the right answer is 3.
    test = BlogTest(three_step_episodes(), n_steps=7)
    assert test(np.zeros((1, 1))) == 3.0


def test_blog_test_without_a_finished_episode_scores_nan():
    assert np.isnan(BlogTest(three_step_episodes(), n_steps=2)(np.zeros((1, 1))))


def test_episode_test_is_the_mean_greedy_return_on_new_episodes_each_time():
    env = gym.make("FrozenLake-v1")
    q_table = value_iteration(tabular_model(env), 0.99)
    test = EpisodeTest(env, n_episodes=200, seed=1)
    scores = [test(q_table) for _ in range(3)]
    assert all(0.0 <= score <= 1.0 for score in scores)
    assert len(set(scores)) > 1


def test_exact_test_is_the_exact_greedy_return():
    env = gym.make("FrozenLake-v1")
    q_table = value_iteration(tabular_model(env), 0.99)
    assert ExactTest(env)(q_table) == exact_greedy_return(tabular_model(env), q_table)


def test_keep_best_copies_only_an_improvement():
    best_q_table = np.zeros((2, 2))
    best = keep_best(best_q_table, 0.5, np.ones((2, 2)), 0.4)
    assert best == 0.5 and np.all(best_q_table == 0)
    best = keep_best(best_q_table, best, np.ones((2, 2)), 0.6)
    assert best == 0.6 and np.all(best_q_table == 1)
    best = keep_best(best_q_table, best, np.full((2, 2), 2.0), np.nan)
    assert best == 0.6 and np.all(best_q_table == 1)


def test_keep_best_works_per_run_on_stacked_tables():
    best_q_tables = np.zeros((3, 2, 2))
    scores = keep_best(
        best_q_tables, np.array([0.5, 0.5, 0.5]), np.ones((3, 2, 2)), np.array([0.4, 0.9, np.nan])
    )
    np.testing.assert_array_equal(scores, [0.5, 0.9, 0.5])
    np.testing.assert_array_equal(best_q_tables.sum(axis=(1, 2)), [0, 4, 0])


def test_vector_greedy_returns_plays_one_episode_per_sub_env():
    # non-slippery 4x4: the optimal table reaches the goal in 6 steps, every episode
    env = gym.make("FrozenLake-v1", is_slippery=False)
    q_table = value_iteration(tabular_model(env), 0.99)
    stacked = np.stack([q_table, np.zeros_like(q_table)])
    returns = vector_greedy_returns(TabularVectorEnv(env, 2 * 5), stacked)
    assert returns.shape == (2, 5)
    assert np.all(returns[0] == 1.0)
    assert vector_greedy_returns(TabularVectorEnv(env, 5), q_table).shape == (5,)


def test_vector_greedy_returns_on_pendulum_agree_with_gymnasium_in_distribution():
    preset = get_preset("pendulum-blog")
    q_table = np.random.default_rng(0).random((11**3, 11))
    vector = vector_greedy_returns(preset.env.make_vector(400), q_table, seed=5)
    scalar = greedy_returns(preset.env.make(), q_table, 400, seed=5)
    standard_error = np.sqrt(vector.var() / 400 + scalar.var() / 400)
    assert abs(vector.mean() - scalar.mean()) < 4 * standard_error


def test_vector_episode_test_scores_each_run_on_new_episodes():
    env = gym.make("FrozenLake-v1")
    q_table = value_iteration(tabular_model(env), 0.99) + 1e-9 * np.arange(4)  # no ties
    test = VectorEpisodeTest(TabularVectorEnv(env, 2 * 300), n_runs=2)
    first, second = test(np.stack([q_table, q_table])), test(np.stack([q_table, q_table]))
    assert first.shape == (2,) and first[0] == first[1]  # same episodes for both runs
    assert first[0] != second[0]
    assert abs(first[0] - 0.74) < 0.1


def test_bootstrap_ci_of_identical_seeds_is_that_value():
    low, high = bootstrap_ci(np.full(10, 0.7))
    assert low == high == 0.7


def test_bootstrap_ci_brackets_the_mean_and_narrows_with_more_seeds():
    rng = np.random.default_rng(0)
    few, many = rng.normal(size=10), rng.normal(size=1_000)
    few_low, few_high = bootstrap_ci(few)
    many_low, many_high = bootstrap_ci(many)
    assert few_low < few.mean() < few_high
    assert many_low < many.mean() < many_high
    assert many_high - many_low < (few_high - few_low) / 3
    # about 1.96 standard errors either side for a normal sample
    assert (many_high - many_low) / 2 == pytest.approx(1.96 * many.std() / np.sqrt(1_000), rel=0.1)


def test_bootstrap_ci_works_per_column_and_needs_two_seeds():
    low, high = bootstrap_ci(np.array([[0.0, 1.0], [1.0, 1.0], [2.0, 1.0]]))
    assert low.shape == (2,) and high[1] == low[1] == 1.0
    with pytest.raises(ValueError, match="at least 2 seeds, got 1"):
        bootstrap_ci(np.array([1.0]))

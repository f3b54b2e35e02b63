"""tabq's own toy-text env, Sutton and Barto's maximization-bias MDP (Example 6.7)."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from tabq.envs import EnvConfig
from tabq.planning import optimal_return, tabular_model, value_iteration
from tabq.toy_envs import MAXIMIZATION_BIAS_ID, MaximizationBiasEnv

A, B, TERMINAL = MaximizationBiasEnv.A, MaximizationBiasEnv.B, MaximizationBiasEnv.TERMINAL


def test_half_of_a_s_actions_go_left_to_b_and_half_end_the_episode():
    env = gym.make(MAXIMIZATION_BIAS_ID, n_actions=6)
    table = env.unwrapped.P
    assert [table[A][a] for a in range(3)] == [[(1.0, B, 0.0, False)]] * 3
    assert [table[A][a] for a in range(3, 6)] == [[(1.0, TERMINAL, 0.0, True)]] * 3


def test_b_s_rewards_have_the_book_s_mean_and_standard_deviation():
    model = tabular_model(gym.make(MAXIMIZATION_BIAS_ID))
    for outcomes in gym.make(MAXIMIZATION_BIAS_ID).unwrapped.P[B].values():
        probabilities = np.array([p for p, *_ in outcomes])
        rewards = np.array([r for _, _, r, _ in outcomes])
        mean = probabilities @ rewards
        assert mean == pytest.approx(-0.1)
        assert probabilities @ (rewards - mean) ** 2 == pytest.approx(1.0)
    np.testing.assert_allclose(model.expected_reward[B], -0.1)


def test_right_is_optimal_worth_0_and_left_is_worth_minus_0_1():
    model = tabular_model(gym.make(MAXIMIZATION_BIAS_ID))
    q_star = value_iteration(model, gamma=1.0)
    np.testing.assert_allclose(q_star[A], [-0.1, 0.0])
    assert optimal_return(model) == 0.0


def test_stepping_samples_p_as_gymnasium_s_toy_text_envs_do():
    """Reset draws one uniform and starts in A; B's step draws one and picks its outcome."""
    env = gym.make(MAXIMIZATION_BIAS_ID)
    obs, _ = env.reset(seed=3)
    twin = np.random.default_rng(3)
    twin.random()  # the reset's draw
    assert obs == A
    assert env.step(0)[:3] == (B, 0.0, False)
    twin.random()
    reward = env.step(1)[1]
    assert reward == (0.9 if twin.random() < 0.5 else -1.1)


def test_episodes_go_left_half_the_time_under_random_actions():
    env = gym.make(MAXIMIZATION_BIAS_ID, n_actions=4)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    lengths = []
    for _ in range(4_000):
        env.reset()
        length, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(int(rng.integers(4)))
            length, done = length + 1, terminated or truncated
        lengths.append(length)
    assert np.mean(np.array(lengths) == 2) == pytest.approx(0.5, abs=0.03)


BAD_N_ACTIONS = [
    (3, ValueError, "n_actions must be even"),
    (0, ValueError, r"n_actions must be an integer in \[2, 1000\], got 0"),
    (2.0, TypeError, "n_actions must be an integer, got float 2.0"),
]


@pytest.mark.parametrize(
    "kwargs, error, message",
    [({"n_actions": n}, error, message) for n, error, message in BAD_N_ACTIONS]
    + [({"reward": 1}, ValueError, "takes no argument 'reward'; it takes n_actions")],
)
def test_the_recipe_refuses_bad_arguments_by_name_before_anything_is_built(kwargs, error, message):
    with pytest.raises(error, match=message):
        EnvConfig(MAXIMIZATION_BIAS_ID, kwargs)


@pytest.mark.parametrize("n_actions, error, message", BAD_N_ACTIONS)
def test_the_env_itself_refuses_the_same_action_counts(n_actions, error, message):
    with pytest.raises(error, match=message):
        MaximizationBiasEnv(n_actions)


def test_it_renders_nothing_and_says_so():
    with pytest.raises(ValueError, match="renders nothing"):
        MaximizationBiasEnv(render_mode="rgb_array")


@pytest.mark.parametrize("n_actions", [2, 6])
def test_gymnasium_s_env_checker_passes_without_a_warning(n_actions):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(MaximizationBiasEnv(n_actions), skip_render_check=True)

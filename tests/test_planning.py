import gymnasium as gym
import numpy as np
import pytest

from tabq import planning
from tabq.evaluation import greedy_returns
from tabq.planning import (
    bellman_backup,
    exact_greedy_return,
    greedy_policy,
    optimal_return,
    policy_values,
    tabular_model,
    time_bucket_greedy_return,
    value_iteration,
)


@pytest.mark.parametrize(
    "env_id, kwargs, horizon, optimum",
    [
        ("FrozenLake-v1", {}, 100, 0.7442),
        ("FrozenLake8x8-v1", {}, 200, 0.9132),
    ],
)
def test_value_iteration_reaches_the_known_optimum_within_the_time_limit(
    env_id, kwargs, horizon, optimum
):
    model = tabular_model(gym.make(env_id, **kwargs))
    assert model.horizon == horizon
    assert optimal_return(model) == pytest.approx(optimum, abs=5e-5)


@pytest.mark.parametrize(
    "env_id, gamma, success",
    [
        ("FrozenLake-v1", 0.99, 0.7402),
        ("FrozenLake8x8-v1", 0.99, 0.8630),
        ("FrozenLake8x8-v1", 0.999, 0.8857),
    ],
)
def test_the_gamma_optimal_stationary_policy_falls_short_of_the_time_limited_optimum(
    env_id, gamma, success
):
    model = tabular_model(gym.make(env_id))
    q_table = value_iteration(model, gamma)
    assert exact_greedy_return(model, q_table) == pytest.approx(success, abs=5e-5)
    assert exact_greedy_return(model, q_table) < optimal_return(model)


def test_the_frozenlake_8x8_map_keeps_a_100_step_limit_under_frozenlake_v1():
    model = tabular_model(gym.make("FrozenLake-v1", map_name="8x8"))
    assert model.horizon == 100
    assert optimal_return(model) < 0.9132


def test_the_model_arrays_equal_the_transition_table():
    env = gym.make("FrozenLake-v1")
    model = tabular_model(env)
    table = env.unwrapped.P
    for state in range(16):
        for action in range(4):
            outcomes = table[state][action]
            assert model.expected_reward[state, action] == pytest.approx(
                sum(p * r for p, _, r, _ in outcomes)
            )
            continuing = sum(p for p, _, _, terminated in outcomes if not terminated)
            assert model.continue_prob[state, action].sum() == pytest.approx(continuing)


def test_greedy_policy_is_uniform_over_ties():
    q_table = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 3.0, 3.0, 2.0]])
    np.testing.assert_array_equal(
        greedy_policy(q_table), [[0.25, 0.25, 0.25, 0.25], [0.0, 0.5, 0.5, 0.0]]
    )


def test_finite_horizon_policy_evaluation_by_hand():
    # 4x4 non-slippery, always RIGHT from the start: 0 -> 1 -> 2 -> 3 -> 3 ... never the goal
    env = gym.make("FrozenLake-v1", is_slippery=False)
    model = tabular_model(env)
    always_down = np.zeros((16, 4))
    always_down[:, 1] = 1.0
    # DOWN from 0 goes 0 -> 4 -> 8 -> 12 and stays at 12 (row 3, col 0): no goal either
    assert policy_values(model, always_down, horizon=100)[0] == 0.0
    # the shortest path (6 steps) reaches the goal with probability 1 within 6 steps, not 5
    shortest = np.zeros((16, 4))
    for state, action in {0: 1, 4: 1, 8: 2, 9: 1, 13: 2, 14: 2}.items():
        shortest[state, action] = 1.0
    shortest[shortest.sum(axis=1) == 0, 0] = 1.0
    assert policy_values(model, shortest, horizon=6)[0] == 1.0
    assert policy_values(model, shortest, horizon=5)[0] == 0.0


def test_discounted_policy_evaluation_to_convergence_solves_the_linear_system():
    # V = r_pi + gamma P_pi V, so V = (I - gamma P_pi)^-1 r_pi: the uniform policy, gamma 0.9
    model = tabular_model(gym.make("FrozenLake-v1"))
    uniform = np.full((16, 4), 0.25)
    reward = (uniform * model.expected_reward).sum(axis=1)
    transition = np.einsum("sa,sat->st", uniform, model.continue_prob)
    solved = np.linalg.solve(np.eye(16) - 0.9 * transition, reward)
    np.testing.assert_allclose(policy_values(model, uniform, gamma=0.9), solved, atol=1e-11)
    assert solved.max() > 0.1  # (the goal's neighbours are worth something)


@pytest.mark.parametrize("n_tables", [2, 3, 5, 8])
def test_a_tables_exact_score_is_the_same_alone_or_in_a_stack(n_tables):
    model = tabular_model(gym.make("Taxi-v4"))  # (a 500-state start distribution to sum)
    tables = np.random.default_rng(0).random((n_tables, 500, 6))
    alone = [exact_greedy_return(model, table) for table in tables]
    np.testing.assert_array_equal(exact_greedy_return(model, tables), alone)


def test_one_table_gives_a_float_and_a_stack_an_array_of_its_shape():
    model = tabular_model(gym.make("FrozenLake-v1"))
    one = exact_greedy_return(model, np.zeros((16, 4)))
    stack = exact_greedy_return(model, np.zeros((2, 3, 16, 4)))
    assert type(one) is float and stack.shape == (2, 3) and np.all(stack == one)
    bucketed = time_bucket_greedy_return(model, np.zeros((2, 64, 4)), 4)
    assert type(time_bucket_greedy_return(model, np.zeros((64, 4)), 4)) is float
    assert bucketed.shape == (2,)


@pytest.mark.parametrize("q_table_kind", ["optimal", "all-zero (uniform random)"])
def test_exact_policy_evaluation_agrees_with_monte_carlo(q_table_kind):
    env = gym.make("FrozenLake-v1")
    model = tabular_model(env)
    q_table = value_iteration(model, 0.99) if q_table_kind == "optimal" else np.zeros((16, 4))
    exact = exact_greedy_return(model, q_table)
    n_episodes = 4_000
    returns = greedy_returns(env, q_table, n_episodes, seed=99)
    standard_error = np.sqrt(exact * (1 - exact) / n_episodes)
    assert abs(returns.mean() - exact) < 4 * standard_error


def test_an_env_without_a_transition_table_is_refused():
    with pytest.raises(
        ValueError,
        match=r"needs a toy-text env with a transition table env\."
        r"unwrapped\.P",
    ):
        tabular_model(gym.make("CartPole-v1"))


def test_an_env_without_a_start_distribution_is_refused():
    env = gym.make("FrozenLake-v1")
    del env.unwrapped.initial_state_distrib
    with pytest.raises(ValueError, match="has no initial_state_distrib to start planning from"):
        tabular_model(env)


def test_a_transition_table_that_does_not_sum_to_one_is_refused():
    env = gym.make("FrozenLake-v1")
    env.unwrapped.P[5] = {a: [(0.5, 5, 0.0, True)] for a in range(4)}
    with pytest.raises(ValueError, match="state 5, action 0 sum to 0.5, not 1"):
        tabular_model(env)


@pytest.mark.parametrize(
    "q_table, message",
    [
        (np.zeros((16, 3)), r"must have shape \(\.\.\., 16, 4\) for this model, got \(16, 3\)"),
        (np.full((16, 4), np.nan), "NaN"),
    ],
)
def test_greedy_return_refuses_a_q_table_that_does_not_fit(q_table, message):
    with pytest.raises(ValueError, match=message):
        exact_greedy_return(tabular_model(gym.make("FrozenLake-v1")), q_table)


def test_a_time_aware_table_with_a_bucket_per_step_reaches_the_time_dependent_optimum():
    # Q_h for h steps left, h = 200 - t, laid out as TimeBuckets does with 200 buckets
    model = tabular_model(gym.make("FrozenLake8x8-v1"))
    q_by_steps_left = [np.zeros((64, 4))]
    for _ in range(200):
        q_by_steps_left.append(bellman_backup(model, q_by_steps_left[-1].max(axis=1), 1.0))
    time_aware = np.stack([q_by_steps_left[200 - t] for t in range(200)], axis=1)  # (64, 200, 4)
    success = time_bucket_greedy_return(model, time_aware.reshape(64 * 200, 4), n_buckets=200)
    assert success == pytest.approx(optimal_return(model), abs=1e-12)
    assert success == pytest.approx(0.9132, abs=5e-5)


def test_one_time_bucket_is_the_stationary_greedy_return():
    model = tabular_model(gym.make("FrozenLake8x8-v1"))
    q_table = value_iteration(model, 0.999)
    assert time_bucket_greedy_return(model, q_table, 1) == pytest.approx(
        exact_greedy_return(model, q_table), abs=1e-12
    )


@pytest.mark.parametrize("horizon", [100, None])
def test_a_stack_of_policies_is_evaluated_in_blocks_each_as_if_alone(monkeypatch, horizon):
    """Blocks of at most CHAIN_BYTES of chains (here three 16-state chains), so that a large
    model's chains stay in the cache (a block of 20 Taxi chains, 40 MB, took three times as
    long as blocks of two). Each policy's values are those it has alone, bit for bit, within a
    horizon or iterated to its own convergence."""
    model = tabular_model(gym.make("FrozenLake-v1"))
    monkeypatch.setattr(planning, "CHAIN_BYTES", 3 * 8 * 16**2)
    block_sizes = []
    chain_values = planning._chain_values

    def recorded(model, policy, *arguments):
        block_sizes.append(len(policy))
        return chain_values(model, policy, *arguments)

    monkeypatch.setattr(planning, "_chain_values", recorded)
    policies = greedy_policy(np.random.default_rng(0).random((2, 5, 16, 4)))
    together = policy_values(model, policies, 0.99, horizon, tolerance=1e-9)
    assert block_sizes == [3, 3, 3, 1] and together.shape == (2, 5, 16)
    for index in np.ndindex(2, 5):
        alone = policy_values(model, policies[index], 0.99, horizon, tolerance=1e-9)
        np.testing.assert_array_equal(together[index], alone)


def test_exact_greedy_values_are_each_states_return_of_the_greedy_policy():
    # non-slippery 4x4, always right: from 13 and 14 the goal, two steps and one away; from
    # every other state a hole or the right-hand wall, for ever
    model = tabular_model(gym.make("FrozenLake-v1", is_slippery=False))
    always_right = np.zeros((16, 4))
    always_right[:, 2] = 1.0
    expected = np.zeros(16)
    expected[[13, 14]] = 1.0
    np.testing.assert_array_equal(planning.exact_greedy_values(model, always_right), expected)
    stack = np.stack([always_right, np.zeros((16, 4))])
    assert planning.exact_greedy_values(model, stack).shape == (2, 16)


def test_exact_greedy_values_start_weighted_are_exact_greedy_return():
    model = tabular_model(gym.make("Taxi-v4"))
    q_tables = np.random.default_rng(0).normal(size=(3, 500, 6))
    values = planning.exact_greedy_values(model, q_tables)
    np.testing.assert_allclose(
        values @ model.initial_distribution, exact_greedy_return(model, q_tables), rtol=1e-12
    )


def test_the_greedy_policy_of_the_optimal_q_table_has_the_optimal_values():
    model = tabular_model(gym.make("FrozenLake-v1").unwrapped)  # no time limit
    q_star = value_iteration(model, 0.9)
    np.testing.assert_allclose(
        planning.exact_greedy_values(model, q_star, 0.9), q_star.max(axis=1), atol=1e-10
    )


@pytest.mark.parametrize(
    "arguments, error, message",
    [
        (
            ("a model", np.zeros((16, 4))),
            TypeError,
            r"model must be a tabq.planning.TabularModel \(tabq.tabular_model\(env\) gives one\), "
            "got str",
        ),
        ((None, np.zeros((3, 4))), ValueError, r"must have shape \(\.\.\., 16, 4\) for this model"),
        ((None, np.zeros((16, 4)), 1.5), ValueError, r"gamma must be .* in \[0.0, 1.0\], got 1.5"),
    ],
)
def test_exact_greedy_values_refuses_bad_arguments(arguments, error, message):
    model = tabular_model(gym.make("FrozenLake-v1"))
    arguments = (model if arguments[0] is None else arguments[0], *arguments[1:])
    with pytest.raises(error, match=message):
        planning.exact_greedy_values(*arguments)

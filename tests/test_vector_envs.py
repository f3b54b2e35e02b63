import gymnasium as gym
import numpy as np
import pytest

from tabq.vector_envs import PendulumVectorEnv, TabularVectorEnv

TOY_TEXT = [
    ("FrozenLake-v1", {}),
    ("FrozenLake-v1", {"map_name": "8x8"}),
    ("FrozenLake8x8-v1", {}),
    ("CliffWalking-v1", {}),
    ("Taxi-v4", {}),
]


@pytest.mark.parametrize("env_id, kwargs", TOY_TEXT)
def test_tabular_arrays_equal_the_transition_table_exactly(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    envs = TabularVectorEnv(env, num_envs=2)
    table = env.unwrapped.P
    for state in table:
        for action, outcomes in table[state].items():
            n = len(outcomes)
            rebuilt = list(
                zip(
                    envs.probabilities[state, action, :n].tolist(),
                    envs.next_states[state, action, :n].tolist(),
                    envs.rewards[state, action, :n].tolist(),
                    envs.terminated[state, action, :n].tolist(),
                    strict=True,
                )
            )
            assert rebuilt == [(p, s, float(r), bool(t)) for p, s, r, t in outcomes]
            assert np.all(envs.probabilities[state, action, n:] == 0)


def test_tabular_next_state_frequencies_match_the_table():
    # FrozenLake slippery, state 6 (row 1, col 2), DOWN: to 5 (hole), 10 and 7 (hole), 1/3 each
    env = gym.make("FrozenLake-v1")
    n_samples = 30_000
    envs = TabularVectorEnv(env, num_envs=n_samples)
    envs.reset(seed=2024)
    envs.states[:] = 6
    _, _, _, _, infos = envs.step(np.full(n_samples, 1))
    outcomes = env.unwrapped.P[6][1]
    observed = np.array([np.sum(infos["final_obs"] == s) for _, s, _, _ in outcomes])
    expected = n_samples * np.array([p for p, _, _, _ in outcomes])
    chi_square = np.sum((observed - expected) ** 2 / expected)
    assert chi_square < 13.82  # the 0.999 quantile of chi-square with 2 degrees of freedom


def test_tabular_truncates_at_the_registered_time_limit():
    envs = TabularVectorEnv(gym.make("FrozenLake-v1", is_slippery=False), num_envs=3)
    envs.reset(seed=0)
    for step in range(1, 101):
        obs, _, terminated, truncated, infos = envs.step(np.zeros(3, dtype=int))  # LEFT: stays
        assert not terminated.any()
        assert truncated.all() == (step == 100)
    assert infos["_final_obs"].all() and np.all(infos["final_obs"] == 0)
    assert np.all(envs.elapsed_steps == 0)


def test_tabular_terminates_in_a_hole_and_resets_in_the_same_step():
    envs = TabularVectorEnv(gym.make("FrozenLake-v1", is_slippery=False), num_envs=1)
    envs.reset(seed=0)
    envs.step(np.array([2]))  # RIGHT to 1
    obs, reward, terminated, truncated, infos = envs.step(np.array([1]))  # DOWN into hole 5
    assert terminated[0] and not truncated[0] and reward[0] == 0.0
    assert infos["final_obs"][0] == 5 and obs[0] == 0


def test_tabular_is_a_gymnasium_vector_env_with_batched_spaces():
    envs = TabularVectorEnv(gym.make("Taxi-v4"), num_envs=5)
    assert isinstance(envs, gym.vector.VectorEnv)
    assert envs.single_observation_space == gym.spaces.Discrete(500)
    assert envs.observation_space == gym.spaces.MultiDiscrete([500] * 5)
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP


def test_tabular_reset_is_reproducible_and_follows_the_initial_distribution():
    envs = TabularVectorEnv(gym.make("Taxi-v4"), num_envs=4_000)
    first, _ = envs.reset(seed=1)
    again, _ = envs.reset(seed=1)
    np.testing.assert_array_equal(first, again)
    start_states = np.flatnonzero(gym.make("Taxi-v4").unwrapped.initial_state_distrib)
    assert set(first.tolist()) <= set(start_states.tolist())
    assert len(set(first.tolist())) > 0.9 * len(start_states)


def test_tabular_needs_a_transition_table():
    with pytest.raises(
        ValueError,
        match=r"needs a toy-text env with a transition table env\."
        r"unwrapped\.P",
    ):
        TabularVectorEnv(gym.make("CartPole-v1"), num_envs=2)


def test_tabular_refuses_a_table_that_does_not_sum_to_one():
    env = gym.make("FrozenLake-v1")
    env.unwrapped.P[3][2] = [(0.4, 3, 0.0, False), (0.4, 2, 0.0, False)]
    with pytest.raises(ValueError, match="state 3, action 2 sum to 0.8, not 1"):
        TabularVectorEnv(env, num_envs=2)


@pytest.mark.parametrize("num_envs, error", [(0, ValueError), (-3, ValueError), (2.0, TypeError)])
def test_num_envs_must_be_a_positive_integer(num_envs, error):
    with pytest.raises(error, match="num_envs must be"):
        PendulumVectorEnv(num_envs)
    with pytest.raises(error, match="num_envs must be"):
        TabularVectorEnv(gym.make("FrozenLake-v1"), num_envs)


def test_pendulum_matches_gymnasium_over_1000_steps_across_resets_and_truncation():
    n_envs = 3
    gym_envs = [gym.make("Pendulum-v1") for _ in range(n_envs)]
    gym_obs = np.stack([env.reset(seed=10 + i)[0] for i, env in enumerate(gym_envs)])
    envs = PendulumVectorEnv(n_envs)
    envs.reset(seed=0)
    envs.states[:] = [env.unwrapped.state for env in gym_envs]
    torques = np.random.default_rng(0).uniform(-2.5, 2.5, size=(1_000, n_envs, 1))
    torques = torques.astype(np.float32)  # out-of-bound torques check the clipping too
    n_truncations = 0
    for step in range(1_000):
        obs, rewards, terminated, truncated, infos = envs.step(torques[step])
        for i, env in enumerate(gym_envs):
            gym_obs, gym_reward, gym_terminated, gym_truncated, _ = env.step(torques[step, i])
            final = infos["final_obs"][i] if truncated[i] else obs[i]
            np.testing.assert_allclose(final, gym_obs, rtol=0, atol=2e-6)
            assert rewards[i] == pytest.approx(gym_reward, rel=1e-6, abs=1e-6)
            assert (terminated[i], truncated[i]) == (gym_terminated, gym_truncated)
            if gym_truncated:
                n_truncations += 1
                env.reset()
                envs.states[i] = env.unwrapped.state  # continue from gymnasium's new start
    assert n_truncations == n_envs * 5  # 1,000 steps hold five 200-step episodes


def test_pendulum_initial_states_are_uniform_in_gymnasiums_bounds():
    n = 50_000
    envs = PendulumVectorEnv(n)
    obs, _ = envs.reset(seed=3)
    theta, theta_dot = envs.states[:, 0], envs.states[:, 1]
    assert theta.min() >= -np.pi and theta.max() <= np.pi
    assert theta_dot.min() >= -1 and theta_dot.max() <= 1
    # uniform on [-b, b]: mean 0, variance b^2 / 3; tolerances are 5 standard errors
    assert abs(theta.mean()) < 5 * np.pi / np.sqrt(3 * n)
    assert theta.var() == pytest.approx(np.pi**2 / 3, rel=0.02)
    assert theta_dot.var() == pytest.approx(1 / 3, rel=0.02)
    np.testing.assert_allclose(obs[:, 0], np.cos(theta), atol=1e-6)
    gym_env = gym.make("Pendulum-v1")
    gym_states = np.array(
        [(gym_env.reset(seed=s), gym_env.unwrapped.state)[1] for s in range(2_000)]
    )
    assert abs(gym_states[:, 0].var() - theta.var()) < 0.15 * theta.var()


def test_pendulum_reset_options_set_the_bounds_like_gymnasium():
    envs = PendulumVectorEnv(1_000)
    envs.reset(seed=0, options={"x_init": 0.1, "y_init": 0.2})
    assert np.abs(envs.states[:, 0]).max() <= 0.1
    assert np.abs(envs.states[:, 1]).max() <= 0.2


def test_pendulum_sub_envs_are_seeded_seed_plus_index():
    together, _ = PendulumVectorEnv(3).reset(seed=7)
    alone, _ = PendulumVectorEnv(1).reset(seed=9)
    np.testing.assert_array_equal(together[2], alone[0])


def test_step_before_reset_says_so():
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before step\(\)"):
        PendulumVectorEnv(2).step(np.zeros((2, 1), np.float32))

"""The compiled engine is the tutorial's loop: bit for bit on gymnasium's own envs."""

import dataclasses
import json
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import numba
import numpy as np
import pytest
from gymnasium.envs.classic_control.pendulum import angle_normalize as gymnasium_angle_normalize

from tabq import engine, kernels
from tabq.config import UPDATE_RULES, CheckpointTest, QLearningConfig
from tabq.engine import (
    CACHE_LINE,
    BlogTestRuns,
    EpisodeTest,
    env_model,
    held_out_returns,
    on_threads,
    per_run_rows,
    run_blocks,
    train_runs,
)
from tabq.envs import EnvConfig
from tabq.evaluation import BlogTest, greedy_returns
from tabq.learner import double_q_value, expected_sarsa_value, q_learning, td_target, td_update
from tabq.pcg64 import (
    as_generator,
    generator_states,
    next_uniform,
    skip,
    skip_factors,
    skip_map,
    store_generator,
    store_generator_states,
)
from tabq.planning import exact_greedy_return, tabular_model
from tabq.policy import ExponentialDecay, LinearDecay, greedy_action
from tabq.presets import get_preset, train_preset, with_learning
from tabq.presets import train_preset_runs as train_runs_of_preset
from tabq.seeding import agent_generator, env_generators
from tabq.toy_envs import MAXIMIZATION_BIAS_ID
from tabq.wrappers import angle_features, bin_indices

from .conftest import RECIPES_WITH_EVERY_OPTION


@numba.njit
def skip_uniforms(states, factors):
    generator = as_generator(states[0])
    store_generator(states[0], skip(generator, skip_map(generator, factors)))


@numba.njit
def draw_uniform(states):
    uniform, generator = next_uniform(as_generator(states[0]))
    store_generator(states[0], generator)
    return uniform


@numba.njit
def compiled_squares(values, two):
    return np.array([kernels._square(x, two) for x in values])


@numba.njit
def compiled_normalized(thetas):
    return np.array([kernels._normalize(theta) for theta in thetas])


@numba.njit
def compiled_observations(model, thetas, theta_dots):
    state_real = np.zeros(kernels.PENDULUM_STATE_SIZE)
    observations = np.empty(thetas.size, dtype=np.int64)
    for k in range(thetas.size):
        state_real[0], state_real[1] = thetas[k], theta_dots[k]
        observations[k] = kernels._pendulum_obs(model, state_real, True)
    return observations


FAST_DECAY = ExponentialDecay(1.0, 0.9995, 0.1)

ENVS = {
    "FrozenLake 4x4": EnvConfig("FrozenLake-v1"),
    "FrozenLake 8x8": EnvConfig("FrozenLake8x8-v1"),
    "FrozenLake 4x4, time buckets": EnvConfig("FrozenLake-v1", time_buckets=5),
    "CliffWalking": EnvConfig("CliffWalking-v1", {"max_episode_steps": 50}),
    "Taxi, rainy": EnvConfig("Taxi-v4", {"is_rainy": True}),
    "Maximization bias, the book's: action sets, Gaussian rewards": EnvConfig(MAXIMIZATION_BIAS_ID),
    "Maximization bias, 3 actions in B, time buckets": EnvConfig(
        MAXIMIZATION_BIAS_ID, {"n_b_actions": 3}, time_buckets=4
    ),
    "Pendulum, angle bins": get_preset("pendulum").env,
    "Pendulum, the blog's bins": get_preset("pendulum-blog").env,
    "Pendulum, angle bins, time buckets": dataclasses.replace(
        get_preset("pendulum").env, time_buckets=4
    ),
}


@pytest.mark.parametrize("update_rule", UPDATE_RULES)
@pytest.mark.parametrize("name", list(ENVS))
@pytest.mark.parametrize(
    "random_ties, truncation_is_terminal", [(True, False), (False, False), (True, True)]
)
def test_one_env_per_run_is_the_scalar_loop_bit_for_bit(
    name, random_ties, truncation_is_terminal, update_rule
):
    env_config = ENVS[name]
    config = QLearningConfig(
        n_steps=3_000,
        epsilon=FAST_DECAY,
        random_ties=random_ties,
        truncation_is_terminal=truncation_is_terminal,
        update_rule=update_rule,
    )
    scalar = q_learning(env_config.make(), config, seed=7, progress=False)
    compiled = train_runs(env_config, config, seeds=[7], progress=False)
    np.testing.assert_array_equal(compiled.q_tables[0], scalar.q_table)
    np.testing.assert_array_equal(compiled.episode_returns[0], scalar.episode_returns)
    np.testing.assert_array_equal(compiled.episode_lengths[0], scalar.episode_lengths)


@pytest.mark.parametrize("update_rule", UPDATE_RULES)
@pytest.mark.parametrize("name", list(RECIPES_WITH_EVERY_OPTION))
def test_every_option_a_recipe_takes_is_stepped_as_gymnasium_steps_it(name, update_rule):
    """A run file may hold any keyword argument and wrapper option the recipe accepts; the
    engine's arrays are built from gymnasium's env, so its training and its held-out episodes
    follow each one, bit for bit."""
    env_config = RECIPES_WITH_EVERY_OPTION[name]
    config = QLearningConfig(n_steps=3_000, gamma=1.0, epsilon=FAST_DECAY, update_rule=update_rule)
    scalar = q_learning(env_config.make(), config, seed=3, progress=False)
    compiled = train_runs(env_config, config, seeds=[3], progress=False)
    np.testing.assert_array_equal(compiled.q_tables[0], scalar.q_table)
    np.testing.assert_array_equal(compiled.episode_returns[0], scalar.episode_returns)
    env = env_config.make()
    expected = [greedy_returns(env, scalar.q_table, 1, seed=40 + j)[0] for j in range(5)]
    np.testing.assert_array_equal(
        held_out_returns(env_config, scalar.q_table[None], n_episodes=5, seed=40)[0], expected
    )


@pytest.mark.parametrize("update_rule", UPDATE_RULES)
def test_a_linear_schedule_and_a_callback_are_the_scalar_loop_bit_for_bit(update_rule):
    """The callback sees, and the run keeps, the table the agent acts on (double-q's mean)."""
    env_config = ENVS["FrozenLake 8x8"]
    config = QLearningConfig(n_steps=20_000, epsilon=LinearDecay(1.0, 0.05, 7_777),
                             callback_freq=3_000, update_rule=update_rule)  # fmt: skip
    model = tabular_model(env_config.make())
    scalar = q_learning(
        env_config.make(), config, seed=2, callback=lambda q: exact_greedy_return(model, q),
        progress=False,
    )  # fmt: skip
    compiled = train_runs(
        env_config, config, seeds=[2], callback=lambda q: exact_greedy_return(model, q),
        progress=False,
    )  # fmt: skip
    np.testing.assert_array_equal(compiled.best_q_tables[0], scalar.best_q_table)
    np.testing.assert_array_equal(compiled.test_steps, scalar.test_steps)
    np.testing.assert_array_equal(compiled.test_scores[:, 0], scalar.test_scores)


@pytest.mark.parametrize("update_rule", UPDATE_RULES)
@pytest.mark.parametrize(
    "alpha", [LinearDecay(0.5, 0.02, 4_000), ExponentialDecay(0.5, 0.999, 0.01)], ids=repr
)
def test_a_scheduled_alpha_is_the_scalar_loop_bit_for_bit(alpha, update_rule):
    env_config = ENVS["FrozenLake 4x4"]
    config = QLearningConfig(alpha=alpha, n_steps=5_000, update_rule=update_rule)
    scalar = q_learning(env_config.make(), config, seed=4, progress=False)
    compiled = train_runs(env_config, config, seeds=[4], progress=False)
    np.testing.assert_array_equal(compiled.q_tables[0], scalar.q_table)
    constant = dataclasses.replace(config, alpha=0.5)
    constant = train_runs(env_config, constant, seeds=[4], progress=False)
    assert not np.array_equal(constant.q_tables[0], scalar.q_table)  # alpha(t) was used


@pytest.mark.parametrize("update_rule", UPDATE_RULES)
def test_a_constant_epsilon_is_the_scalar_loop_bit_for_bit(update_rule):
    """epsilon=0.1, as in Sutton and Barto's chapter 6, is the schedule that stays at 0.1."""
    env_config = ENVS["CliffWalking"]
    config = QLearningConfig(alpha=0.5, n_steps=5_000, epsilon=0.1, update_rule=update_rule)
    scalar = q_learning(env_config.make(), config, seed=5, progress=False)
    compiled = train_runs(env_config, config, seeds=[5], progress=False)
    np.testing.assert_array_equal(compiled.q_tables[0], scalar.q_table)
    schedule = dataclasses.replace(config, epsilon=ExponentialDecay(0.1, 1.0, 0.1))
    scheduled = q_learning(env_config.make(), schedule, seed=5, progress=False)
    np.testing.assert_array_equal(scheduled.q_table, scalar.q_table)
    other = train_runs(
        env_config, dataclasses.replace(config, epsilon=0.3), seeds=[5], progress=False
    )
    assert not np.array_equal(other.q_tables[0], scalar.q_table)  # epsilon was used


def test_the_presets_train_the_same_table_on_both_engines():
    preset = with_learning(get_preset("frozenlake"), n_steps=20_000)
    compiled = train_preset(preset, seed=1, progress=False)
    scalar = train_preset(dataclasses.replace(preset, engine="scalar"), seed=1, progress=False)
    np.testing.assert_array_equal(compiled.best_q_table, scalar.best_q_table)
    assert compiled.best_score == scalar.best_score


@pytest.mark.parametrize("kind", ["episodes", "blog"])
def test_each_run_is_tested_on_episodes_of_its_own_as_the_scalar_loop_tests_it(kind):
    """Run 1 of seeds [5, 6] keeps the table, and the scores, of seed 6 trained alone on the
    scalar loop (test seeded TEST_SEED + 6), whatever the seed beside it."""
    preset = dataclasses.replace(
        with_learning(get_preset("frozenlake"), n_steps=20_000),
        test=CheckpointTest(kind, length=20 if kind == "episodes" else 200),
    )
    beside_5 = train_runs_of_preset(preset, [5, 6], progress=False)
    beside_7 = train_runs_of_preset(preset, [7, 6], progress=False)
    alone = train_preset(dataclasses.replace(preset, engine="scalar"), seed=6, progress=False)
    for together in (beside_5, beside_7):
        np.testing.assert_array_equal(together.best_q_tables[1], alone.best_q_table)
        np.testing.assert_array_equal(together.test_scores[:, 1], alone.test_scores)
    assert not np.array_equal(beside_5.test_scores[:, 0], beside_5.test_scores[:, 1])


@pytest.mark.parametrize("update_rule", UPDATE_RULES)
def test_each_run_depends_on_its_own_seed_only(update_rule):
    env_config = ENVS["FrozenLake 8x8"]
    config = QLearningConfig(n_steps=5_000, update_rule=update_rule)
    together = train_runs(env_config, config, seeds=[5, 6, 7], n_envs=3, progress=False)
    alone = train_runs(env_config, config, seeds=[6], n_envs=3, progress=False)
    np.testing.assert_array_equal(together.q_tables[1], alone.q_tables[0])
    np.testing.assert_array_equal(together.episode_lengths[1], alone.episode_lengths[0])
    # and the seeds matter: the neighbours' episodes differ
    assert together.episode_lengths[0].tolist() != together.episode_lengths[1].tolist()


@pytest.mark.parametrize(
    ("shape", "dtype"), [((1,), np.int64), ((3, 4), np.uint64), ((2, 9), np.float64), ((5,), bool)]
)
def test_two_runs_rows_never_share_a_cache_line(shape, dtype):
    rows = per_run_rows(3, shape, dtype, fill=1)
    assert rows.flags.c_contiguous and rows.dtype == dtype and (rows == 1).all()
    used = rows[0, : shape[0]].nbytes
    gap = rows.strides[0] - used  # from the end of run r's part to the start of run r + 1's
    assert gap >= CACHE_LINE
    assert rows[0, : shape[0]].shape == shape


def test_the_runs_are_cut_into_one_block_per_thread(monkeypatch):
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 3)
    assert run_blocks(7) == [(0, 2), (2, 5), (5, 7)]  # 7/3 = 2.33: edges 0, 2.33, 4.67, 7
    assert run_blocks(2) == [(0, 1), (1, 2)]  # never a block without a run
    assert run_blocks(1) == [(0, 1)]


def test_every_block_runs_once_the_first_in_the_calling_thread(monkeypatch):
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 3)
    calls = []
    on_threads(7, lambda *block: calls.append((*block, threading.get_ident())))
    assert sorted(call[:3] for call in calls) == [(0, 0, 2), (1, 2, 5), (2, 5, 7)]
    threads = {block: thread for block, _, _, thread in calls}
    here = threading.get_ident()
    assert threads[0] == here and threads[1] != here and threads[2] != here

    def failing(block, first, last):
        if block == 2:
            raise ValueError(f"runs {first} to {last}")

    with pytest.raises(ValueError, match="runs 5 to 7"):
        on_threads(7, failing)


def test_runs_in_blocks_over_many_chunks_and_tests_are_each_the_run_alone(monkeypatch):
    """Three runs on two threads, in chunks of 1,000 steps, tested every 2,500 (so a test falls
    inside a chunk): run 1 is the run trained alone, in chunks of 2,500, table, episodes and
    tests alike."""
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 2)
    monkeypatch.setattr(engine, "CHUNK_ENTRIES", 3_000)
    env_config, config = (
        ENVS["FrozenLake 8x8"],
        QLearningConfig(n_steps=10_000, callback_freq=2_500),
    )

    def test(q_tables):
        return q_tables.sum(axis=(1, 2))

    together = train_runs(env_config, config, seeds=[5, 6, 7], callback=test, progress=False)
    alone = train_runs(env_config, config, seeds=[6], callback=test, progress=False)
    np.testing.assert_array_equal(together.q_tables[1], alone.q_tables[0])
    np.testing.assert_array_equal(together.best_q_tables[1], alone.best_q_tables[0])
    np.testing.assert_array_equal(together.test_scores[:, 1], alone.test_scores[:, 0])
    for field in ("episode_returns", "episode_lengths", "episode_end_steps"):
        np.testing.assert_array_equal(getattr(together, field)[1], getattr(alone, field)[0])
    assert together.test_steps.tolist() == [2_500, 5_000, 7_500, 10_000]


def counted_chunks(monkeypatch, config, before_chunk):
    """Chunks of 1,000 steps a run, on two threads, with ``before_chunk(first_run, chunks)``
    called before each compiled chunk; returns the chunks each block (by its first run) took."""
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 2)
    monkeypatch.setattr(engine, "CHUNK_ENTRIES", 2_000)
    compiled = kernels.TRAIN_STEPS[config.update_rule, "table"]
    chunks = {0: 0, 1: 0}

    def train_steps(model, first_run, *arguments):
        chunks[first_run] += 1
        before_chunk(first_run, chunks)
        compiled(model, first_run, *arguments)

    monkeypatch.setitem(kernels.TRAIN_STEPS, (config.update_rule, "table"), train_steps)
    return chunks


@pytest.mark.parametrize("callback_freq", [10_000, 1_000])
def test_between_two_tests_a_block_never_waits_for_the_other(monkeypatch, callback_freq):
    """Block 0 holds its first chunk until block 1 has taken all ten of its own: a wait for
    the other block at every chunk would leave block 1 at its first. Without a callback
    there is no test to meet at, whatever ``callback_freq`` says."""
    config = QLearningConfig(n_steps=10_000, callback_freq=callback_freq)
    block_1_started_its_last = threading.Event()
    waits = []

    def before_chunk(first_run, chunks):
        if first_run == 1 and chunks[1] == 10:
            block_1_started_its_last.set()
        if first_run == 0 and chunks[0] == 1:
            waits.append(block_1_started_its_last.wait(timeout=60))

    chunks = counted_chunks(monkeypatch, config, before_chunk)
    train_runs(ENVS["FrozenLake 4x4"], config, seeds=[0, 1], progress=False)
    assert waits == [True] and chunks == {0: 10, 1: 10}


def test_the_blocks_threads_start_once_for_all_the_tests(monkeypatch):
    """Ten tests, one pool of threads: its start and shutdown cost more than 10,000 steps."""
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 2)
    pools = []

    class CountedPool(engine.ThreadPoolExecutor):
        def __init__(self, *arguments, **keywords):
            pools.append(self)
            super().__init__(*arguments, **keywords)

    monkeypatch.setattr(engine, "ThreadPoolExecutor", CountedPool)
    config = QLearningConfig(n_steps=10_000, callback_freq=1_000)
    result = train_runs(
        ENVS["FrozenLake 4x4"], config, seeds=[0, 1], callback=lambda q: q.sum(axis=(1, 2)),
        progress=False,
    )  # fmt: skip
    assert len(result.test_steps) == 10 and len(pools) == 1


def test_when_the_calling_threads_block_fails_the_other_stops_at_its_next_chunk(monkeypatch):
    """Ctrl-C lands in the calling thread, block 0's: block 1 ends at the chunk after the
    one that saw the engine's stop event set, instead of training all 10,000. Block 1 holds
    its second chunk until the event is set, so that how the threads are scheduled (a busy
    machine once let block 1 take 118 chunks first) cannot change the count."""
    config = QLearningConfig(n_steps=10_000_000, callback_freq=10_000_000)
    stops = []
    original_on_threads = engine.on_threads

    def on_threads(n_items, call, stop=None, pool=None):
        stops.append(stop)
        original_on_threads(n_items, call, stop, pool)

    def before_chunk(first_run, chunks):
        if first_run == 0:
            raise KeyboardInterrupt
        if chunks[1] == 2:
            stops[0].wait(timeout=10)

    monkeypatch.setattr(engine, "on_threads", on_threads)
    chunks = counted_chunks(monkeypatch, config, before_chunk)
    with pytest.raises(KeyboardInterrupt):
        train_runs(ENVS["FrozenLake 4x4"], config, seeds=[0, 1], progress=False)
    assert len(stops) == 1 and chunks[0] == 1 and chunks[1] <= 2


def test_on_the_cliff_q_learning_walks_the_edge_and_sarsa_earns_more_on_the_way():
    """Sutton and Barto's Example 6.6: epsilon 0.1, alpha 0.5. Q-learning's greedy path is the
    optimal one along the cliff (-13), but exploring next to the cliff it falls off, so it
    earns less per episode while learning than SARSA, which learns a path away from the edge."""
    env_config = EnvConfig("CliffWalking-v1", {"max_episode_steps": 200})
    model = tabular_model(env_config.make())
    online = {}
    for rule in ("q-learning", "sarsa"):
        config = QLearningConfig(
            n_steps=30_000, alpha=0.5, gamma=1.0, epsilon=0.1,
            update_rule=rule,
        )  # fmt: skip
        result = train_runs(env_config, config, seeds=list(range(10)), progress=False)
        online[rule] = np.mean([returns[-100:].mean() for returns in result.episode_returns])
        greedy = exact_greedy_return(model, result.q_tables)
        if rule == "q-learning":
            np.testing.assert_array_equal(greedy, -13.0)
        else:
            assert np.median(greedy) == -17.0  # the safe path, two rows up
    assert online["q-learning"] < online["sarsa"] - 10


def test_envs_of_a_run_take_steps_in_turn():
    # np.argmax's LEFT for ever in the start corner: only the 100-step limit ends an episode
    env_config = EnvConfig("FrozenLake-v1", {"is_slippery": False})
    config = QLearningConfig(
        n_steps=800, epsilon=ExponentialDecay(0.0, 1.0, 0.0), random_ties=False
    )
    result = train_runs(env_config, config, seeds=[0], n_envs=4, progress=False)
    # four envs in turn: each reaches its 100th step within run steps 397 .. 400
    assert result.episode_end_steps[0].tolist() == [397, 398, 399, 400, 797, 798, 799, 800]
    assert result.episode_lengths[0].tolist() == [100] * 8


def q_learning_on_envs_in_turn(envs, config, seed):
    """The scalar loop over several gymnasium envs, step t taken by env t mod E and followed
    by its own update: the reference for a compiled run's ``n_envs``."""
    n_actions, rule, random_ties = envs[0].action_space.n, config.update_rule, config.random_ties
    rng = agent_generator(seed)
    q_table, other = np.zeros((2, envs[0].observation_space.n, n_actions))
    n_uniforms = 2 * n_actions + 3 if rule == "double-q" else n_actions + 2
    for env, generator in zip(envs, env_generators(seed, len(envs)), strict=True):
        env.unwrapped.np_random = generator  # env 0's: the one reset(seed=seed) seeds
    obs = [env.reset()[0] for env in envs]
    ahead = [None] * len(envs)  # sarsa: each env's next action, chosen at its last step

    def choose(row, uniforms, epsilon):
        if uniforms[0] < epsilon:
            return int(uniforms[1] * n_actions)
        return int(greedy_action(row, uniforms[2 : 2 + n_actions], random_ties))

    for step in range(config.n_steps):
        j, uniforms = step % len(envs), None
        if ahead[j] is None:
            uniforms = rng.random(n_uniforms)
            row = q_table[obs[j]] + other[obs[j]] if rule == "double-q" else q_table[obs[j]]
            action = choose(row, uniforms, config.epsilon_at(step))
        else:
            action, ahead[j] = ahead[j], None
        next_obs, reward, terminated, truncated, _ = envs[j].step(action)
        ends_bootstrap = terminated or (truncated and config.truncation_is_terminal)
        updated, value = q_table, 0.0
        if rule == "q-learning":
            value = q_table[next_obs].max()
        elif rule == "expected-sarsa":
            value = expected_sarsa_value(q_table[next_obs], config.epsilon_at(step + 1))
        elif rule == "sarsa" and not ends_bootstrap:
            chosen = choose(q_table[next_obs], rng.random(n_uniforms), config.epsilon_at(step + 1))
            value, ahead[j] = q_table[next_obs, chosen], None if truncated else chosen
        elif rule == "double-q":
            coin, keys = uniforms[2 + n_actions], uniforms[3 + n_actions :]
            updated, evaluating = (other, q_table) if coin >= 0.5 else (q_table, other)
            value = double_q_value(updated[next_obs], evaluating[next_obs], keys, random_ties)
        target = td_target(reward, value, ends_bootstrap, config.gamma)
        updated[obs[j], action] = td_update(updated[obs[j], action], target, config.alpha_at(step))
        obs[j] = envs[j].reset()[0] if terminated or truncated else next_obs
    return (q_table + other) / 2 if rule == "double-q" else q_table


@pytest.mark.parametrize("update_rule", UPDATE_RULES)
@pytest.mark.parametrize(
    "name, truncation_is_terminal",
    [("FrozenLake 4x4, time buckets", False), ("CliffWalking", True),
     ("Pendulum, angle bins", False)],
)  # fmt: skip
def test_envs_in_turn_are_exact_q_learning_on_the_merged_stream(
    name, truncation_is_terminal, update_rule
):
    """Several envs per run: each step updates the table at once, so a run is the scalar loop
    on the envs' interleaved experience, bit for bit."""
    env_config = ENVS[name]
    config = QLearningConfig(n_steps=4_000, epsilon=FAST_DECAY, update_rule=update_rule,
                             truncation_is_terminal=truncation_is_terminal)  # fmt: skip
    envs = [env_config.make() for _ in range(3)]
    expected = q_learning_on_envs_in_turn(envs, config, seed=5)
    compiled = train_runs(env_config, config, seeds=[5], n_envs=3, progress=False)
    np.testing.assert_array_equal(compiled.q_tables[0], expected)


def test_pcg64_skip_factors_are_the_multipliers_power_and_its_series():
    multiplier, word = 0x2360ED051FC65DA44385DF649FCCF645, 2**64

    def words(x):
        return [x // word, x % word]

    assert skip_factors(0).tolist() == [0, 1, 0, 0]  # the identity map
    assert skip_factors(1).tolist() == words(multiplier) + [0, 1]
    assert skip_factors(2).tolist() == words(multiplier**2 % word**2) + words(1 + multiplier)
    series = sum(multiplier**k for k in range(5)) % word**2
    assert skip_factors(5).tolist() == words(multiplier**5 % word**2) + words(series)
    with pytest.raises(ValueError, match=r"delta must be a count of uniforms \(>= 0\), got -1"):
        skip_factors(-1)


@pytest.mark.parametrize("delta", [0, 1, 2, 5, 11, 1000, 2**40 + 3])
def test_pcg64_skip_map_skips_as_numpys_advance(delta):
    states = generator_states([np.random.default_rng(3)])
    skip_uniforms(states, skip_factors(delta))
    expected = np.random.default_rng(3)
    expected.bit_generator.advance(delta)
    assert [draw_uniform(states) for _ in range(3)] == expected.random(3).tolist()


def test_the_compiled_square_is_numpys_scalar_square_bit_for_bit():
    generator = np.random.default_rng(0)
    values = np.concatenate(
        [generator.uniform(-np.pi, np.pi, 10**6), generator.uniform(-8, 8, 10**6), [0.0, -0.0]]
    )
    squares = compiled_squares(values, 2.0)  # 2.0 as data, as env_model holds it
    expected = np.array([np.float64(x) ** 2 for x in values])
    assert (values * values != expected).sum() > 100  # x * x alone would not do
    np.testing.assert_array_equal(squares, expected)


def test_the_compiled_angle_normalize_is_pendulums_own():
    generator = np.random.default_rng(1)
    multiples = np.arange(-9, 10) * np.pi
    thetas = np.concatenate(
        [
            generator.uniform(-40, 40, 10**5),
            multiples,
            np.nextafter(multiples, np.inf),
            np.nextafter(multiples, -np.inf),
        ]
    )
    expected = [gymnasium_angle_normalize(np.float64(theta)) for theta in thetas]
    np.testing.assert_array_equal(compiled_normalized(thetas), expected)


@pytest.mark.parametrize("angle_bins", [41, 71])
def test_the_compiled_pendulum_observation_is_the_wrappers_own_at_the_bin_edges(angle_bins):
    env_config = dataclasses.replace(get_preset("pendulum").env, bins=(angle_bins, 11))
    model = env_model(env_config)
    box_bins = env_config.make().get_wrapper_attr("box_bins")
    edges = box_bins.low[0] + np.arange(angle_bins + 1) / box_bins.scale[0]
    offsets = np.array([-1e-5, -1e-6, -1e-7, -1e-9, 0.0, 1e-9, 1e-7, 1e-6, 1e-5])
    near_edges = (edges[:, None] + offsets).ravel()
    generator = np.random.default_rng(2)
    angles = np.concatenate([near_edges, generator.uniform(-np.pi, np.pi, 10**5)])
    turns = generator.integers(-3, 4, angles.size)
    thetas = angles + 2 * np.pi * turns
    theta_dots = generator.uniform(-8, 8, thetas.size)
    gymnasium_obs = np.stack([np.cos(thetas), np.sin(thetas), theta_dots], axis=1).astype(
        np.float32
    )
    expected = bin_indices(angle_features(gymnasium_obs), box_bins)
    np.testing.assert_array_equal(compiled_observations(model, thetas, theta_dots), expected)


def test_pcg64_states_round_trip_through_the_generators():
    generators = [np.random.default_rng(seed) for seed in (0, 2**70)]
    generators[0].random(3)
    states = generator_states(generators)
    copies = [np.random.default_rng(0), np.random.default_rng(2**70)]
    copies[0].random(3)
    store_generator_states(copies, states)
    for generator, copy in zip(generators, copies, strict=True):
        assert generator.random() == copy.random()


def tables_with_and_without_ties(env_config, n_tables):
    """Random Q-tables for the env, table 1 all zeros (every step's choice is then the
    random tie keys')."""
    env = env_config.make()
    q_tables = np.random.default_rng(0).random(
        (n_tables, env.observation_space.n, env.action_space.n)
    )
    q_tables[1] = 0.0
    return q_tables


@pytest.mark.parametrize(
    "name",
    [
        "FrozenLake 8x8",
        "FrozenLake 4x4, time buckets",
        "Pendulum, angle bins",
        "Pendulum, angle bins, time buckets",
        "Taxi, rainy",
    ],
)
def test_held_out_returns_are_gymnasiums_own_episodes(name):
    env_config = ENVS[name]
    env, q_tables = env_config.make(), tables_with_and_without_ties(env_config, 2)
    compiled = held_out_returns(env_config, q_tables, n_episodes=6, seed=40)
    expected = [[greedy_returns(env, q, 1, seed=40 + j)[0] for j in range(6)] for q in q_tables]
    np.testing.assert_array_equal(compiled, expected)
    # episode j of one call is the episode of its own seed, 40 + j
    np.testing.assert_array_equal(compiled, [greedy_returns(env, q, 6, seed=40) for q in q_tables])


@pytest.mark.parametrize("name", ["Taxi, rainy", "Pendulum, angle bins"])
def test_held_out_returns_in_small_chunks_are_the_same_returns(monkeypatch, name):
    """The (table, episode) pairs are played in chunks (Ctrl-C lands between two); chunks of
    one, two or three pairs, across the tables' boundaries, play the same episodes."""
    env_config = ENVS[name]
    q_tables = tables_with_and_without_ties(env_config, 3)
    whole = held_out_returns(env_config, q_tables, n_episodes=7, seed=40)
    assert len(np.unique(whole)) > 7  # (so that a pair played twice, or not at all, shows)
    limit = int(env_config.make().spec.max_episode_steps)
    for pairs_per_chunk in (1, 2, 3):
        monkeypatch.setattr(engine, "CHUNK_ENTRIES", pairs_per_chunk * limit)
        chunked = held_out_returns(env_config, q_tables, n_episodes=7, seed=40)
        np.testing.assert_array_equal(chunked, whole)


@pytest.mark.parametrize(
    "name",
    ["FrozenLake 4x4", "FrozenLake 4x4, time buckets", "Taxi, rainy", "Pendulum, the blog's bins"],
)
def test_the_compiled_blog_test_scores_as_blog_test_on_gymnasiums_env(name):
    env_config = ENVS[name]
    q_tables = tables_with_and_without_ties(env_config, 3)
    seeds = [5, 6, 7]
    compiled = BlogTestRuns(env_config, n_steps=450, seeds=seeds)
    scalar = [BlogTest(env_config.make(), n_steps=450, seed=seed) for seed in seeds]
    for _ in range(3):  # each test continues the test env's random streams
        expected = [test(q) for test, q in zip(scalar, q_tables, strict=True)]
        np.testing.assert_array_equal(compiled(q_tables), expected)


def test_the_episode_test_plays_new_episodes_each_call():
    env_config = ENVS["FrozenLake 4x4"]
    test = EpisodeTest(env_config, n_episodes=50, seeds=[3, 1_000])
    q_tables = np.zeros((2, 16, 4))
    first, second = test(q_tables), test(q_tables)
    for run, seed in enumerate([3, 1_000]):  # each run's episodes from its own seed
        played = [held_out_returns(env_config, q_tables[run], 50, seed + k * 50) for k in (0, 1)]
        np.testing.assert_array_equal([first[run], second[run]], np.mean(played, axis=1))
    with pytest.raises(ValueError, match="one table per seed of the test, 2, got 3"):
        test(np.zeros((3, 16, 4)))


def test_taxis_fickle_passenger_is_refused():
    with pytest.raises(ValueError, match="does not step Taxi's fickle passenger"):
        train_runs(EnvConfig("Taxi-v4", {"fickle_passenger": True}), QLearningConfig(),
                   seeds=[0], progress=False)  # fmt: skip


def test_the_engine_with_numbas_jit_off_is_refused(monkeypatch):
    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)
    with pytest.raises(ValueError, match="needs numba.s JIT, and NUMBA_DISABLE_JIT is set"):
        held_out_returns(ENVS["FrozenLake 4x4"], np.zeros((16, 4)), n_episodes=1)


def test_no_seeds_are_refused():
    with pytest.raises(ValueError, match="at least one seed, got none"):
        train_runs(ENVS["FrozenLake 4x4"], QLearningConfig(), seeds=[], progress=False)


def test_the_frozenlake8x8_preset_reaches_085_on_five_seeds_at_once():
    from tabq.presets import train_preset_runs

    preset = get_preset("frozenlake8x8")
    result = train_preset_runs(preset, seeds=list(range(5)), progress=False)
    success = exact_greedy_return(tabular_model(preset.env.make()), result.best_q_tables)
    assert success.shape == (5,)
    assert np.all(success >= 0.85), success


CACHED_RUN = """
import json, sys
import numba
import tabq
from tabq import engine, kernels, pcg64

env = tabq.EnvConfig("FrozenLake-v1")
tables = {}
for rule in sys.argv[1:]:
    config = tabq.QLearningConfig(n_steps=3_000, update_rule=rule)
    tables[rule] = engine.train_runs(env, config, seeds=[3], progress=False).q_tables[0].tolist()
dispatchers = [
    *kernels.TRAIN_STEPS.values(),
    *kernels.GREEDY_EPISODES.values(),
    *kernels.BLOG_TEST_STEPS.values(),
    *vars(kernels).values(),
    *vars(pcg64).values(),
]
compiled = sum(
    sum(function.stats.cache_misses.values())
    for function in dispatchers
    if isinstance(function, numba.core.registry.CPUDispatcher)
)
print(json.dumps({"tables": tables, "compiled": compiled}))
"""


def test_a_second_process_compiles_nothing_and_loads_each_rules_own_loop(tmp_path):
    def run(*rules):
        child_env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
        done = subprocess.run(
            [sys.executable, "-c", CACHED_RUN, *rules],
            env=child_env, capture_output=True, text=True, check=True,
        )  # fmt: skip
        return json.loads(done.stdout)

    first = run("q-learning", "sarsa")
    second = run("sarsa", "q-learning")
    assert first["compiled"] > 2  # both loops, their helpers
    assert second["compiled"] == 0
    assert second["tables"] == first["tables"]
    assert first["tables"]["sarsa"] != first["tables"]["q-learning"]


EDITED_RUN = """
import json
import tabq

env, config = tabq.EnvConfig("FrozenLake-v1"), tabq.QLearningConfig(n_steps=3_000)
table = tabq.train_runs(env, config, seeds=[0], progress=False).q_tables[0].tolist()
print(json.dumps({"package": tabq.__file__, "table": table}))
"""


def test_an_edit_of_pcg64_alone_recompiles_the_loops_that_inline_its_generator(tmp_path):
    package = tmp_path / "tabq"  # a copy of tabq, imported in place of the installed one
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(Path(kernels.__file__).parent, package, ignore=ignore)
    child_env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def run():
        done = subprocess.run(
            [sys.executable, "-c", EDITED_RUN],
            cwd=tmp_path, env=child_env, capture_output=True, text=True, check=True,
        )  # fmt: skip
        return json.loads(done.stdout)

    before = run()
    assert before["package"] == str(package / "__init__.py")
    generator = package / "pcg64.py"
    source = generator.read_text()
    edited = source.replace("return uniform, (high, low", "return 1.0 - uniform, (high, low")
    assert edited != source
    generator.write_text(edited)  # kernels.py untouched: only its loops' closures can tell
    after = run()
    assert after["table"] != before["table"]


@pytest.mark.parametrize("engine_name", ["scalar", "compiled"])
@pytest.mark.parametrize("with_test", [False, True])
def test_the_progress_bar_shows_a_best_test_only_once_a_test_ran(capsys, engine_name, with_test):
    """Without a periodic test the bar says nothing of one (it said best_test=nan)."""
    config = QLearningConfig(n_steps=2_000, callback_freq=1_000)
    if engine_name == "scalar":  # a test scores one table, or every run's
        test = (lambda q_table: 0.0) if with_test else None
        q_learning(ENVS["FrozenLake 4x4"].make(), config, seed=0, callback=test)
    else:
        test = (lambda q_tables: np.zeros(len(q_tables))) if with_test else None
        train_runs(ENVS["FrozenLake 4x4"], config, seeds=[0], callback=test)
    bar = capsys.readouterr().err
    assert "epsilon=" in bar and ("best_test=0" in bar) == with_test and "nan" not in bar

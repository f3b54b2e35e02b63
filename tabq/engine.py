"""The fast engine: notebook 01's loop, compiled, for many envs and many runs at once.

:func:`train_runs` trains one Q-table per seed by exact Q-learning (see :mod:`tabq.kernels`
for the loop and its random streams), in chunks of compiled steps, a block of runs on each
core; the blocks meet at each periodic greedy test, where it keeps each run's best table.
:func:`held_out_returns` plays greedy episodes of many tables on many fresh episodes, compiled
too. With one env per run both reproduce gymnasium's own env bit for bit (see the tests).

>>> from tabq.config import QLearningConfig
>>> from tabq.envs import EnvConfig
>>> result = train_runs(EnvConfig("FrozenLake-v1"), QLearningConfig(n_steps=2_000),
...                     seeds=[0, 1], progress=False)
>>> result.q_tables.shape
(2, 16, 4)
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from functools import cached_property, partial

import gymnasium as gym
import numba
import numpy as np
from tqdm.auto import tqdm

from tabq import kernels
from tabq.bounds import MAX_ENVS, MAX_EVALUATION_EPISODES, MAX_EVALUATION_PLAYS, MAX_TEST_LENGTH
from tabq.checks import (
    check_bool,
    check_callback,
    check_discrete_env,
    check_instance,
    check_int,
    check_q_table,
    check_scores,
    check_seeds,
)
from tabq.config import UPDATE_RULES, QLearningConfig
from tabq.envs import EnvConfig
from tabq.evaluation import EVALUATION_SEED, keep_best
from tabq.pcg64 import generator_states, skip_factors
from tabq.planning import transition_arrays
from tabq.policy import compiled_rate
from tabq.results import RunsResult
from tabq.seeding import agent_generator, env_generators
from tabq.toy_envs import action_counts, reward_noise
from tabq.wrappers import DiscreteActions, DiscretizeBox, find_wrapper, time_limit

__all__ = [
    "BlogTestRuns",
    "EpisodeTest",
    "PreparedEnv",
    "env_model",
    "held_out_returns",
    "steps_env",
    "train_model_runs",
    "train_runs",
]

CHUNK_ENTRIES = 1 << 21
"""About how many steps one compiled chunk takes over all runs (the episode buffers hold
that many entries)."""
CACHE_LINE = 64
"""Bytes: what two cores must not both write, or the line moves between them at every write."""
MAX_CALL_ENTRIES = 100_000_000
"""The most Q-table entries one :func:`train_runs` call holds over its runs: 800 MB a copy
(it keeps the tables and the best ones, and double-q's second tables)."""
MAX_CALL_ENVS = 10_000_000
"""The most envs one :func:`train_runs` call steps over its runs (about 100 bytes each)."""


def per_run_rows(n_runs: int, shape: tuple[int, ...], dtype=np.float64, fill=0) -> np.ndarray:
    """An array of shape (n_runs, shape[0] + pad, *shape[1:]) filled with ``fill``: run ``r``
    uses ``[r, :shape[0]]``, and the ``pad`` rows after it, at least a cache line, are
    never used, so that threads stepping different runs never write one cache line."""
    row_bytes = np.dtype(dtype).itemsize * int(np.prod(shape[1:], dtype=np.int64))
    pad = -(-CACHE_LINE // row_bytes)
    return np.full((n_runs, shape[0] + pad, *shape[1:]), fill, dtype=dtype)


def run_blocks(n_runs: int) -> list[tuple[int, int]]:
    """Runs ``0 .. n_runs - 1`` cut into one contiguous block (first, last) per thread, as
    many threads as numba's (``NUMBA_NUM_THREADS``, by default the cores)."""
    n_blocks = min(n_runs, numba.config.NUMBA_NUM_THREADS)
    edges = [round(block * n_runs / n_blocks) for block in range(n_blocks + 1)]
    return list(zip(edges[:-1], edges[1:], strict=True))


def on_threads(
    n_items: int,
    call: Callable[[int, int, int], None],
    stop: threading.Event | None = None,
    pool: ThreadPoolExecutor | None = None,
) -> None:
    """``call(block, first, last)`` for each block of :func:`run_blocks` at once: block 0 in
    this thread, the others on threads of their own (the compiled calls hold no lock); returns
    when all are done, raising a block's error. One block needs no thread: a single run then
    trains in the calling thread, where Ctrl-C lands. If block 0 fails (Ctrl-C, say), ``stop``
    is set before the other blocks are waited for, so that a ``call`` that checks it between
    its compiled calls ends early. ``pool`` holds the threads, kept by a caller that calls
    again and again (one block a worker); without it the threads last this call only."""
    (first, last), *others = run_blocks(n_items)
    if not others:
        call(0, first, last)
        return
    with ThreadPoolExecutor(len(others)) if pool is None else nullcontext(pool) as threads:
        jobs = [threads.submit(call, block, *edges) for block, edges in enumerate(others, 1)]
        try:
            call(0, first, last)
        except BaseException:
            if stop is not None:
                stop.set()
            raise
        for job in jobs:
            job.result()


def _check_env_config(env_config) -> EnvConfig:
    return check_instance("env_config", env_config, EnvConfig, "a preset's .env is one")


def steps_env(env_config: EnvConfig) -> bool:
    """Whether the compiled engine steps the env ``env_config`` builds: every env tabq
    supports, but a Taxi with a fickle passenger (its extra random draws are not compiled)."""
    return _steps(_check_env_config(env_config))


def _steps(env_config: EnvConfig) -> bool:
    return not env_config.kwargs.get("fickle_passenger", False)


class PreparedEnv:
    """An env recipe made once, for a training call and its periodic test: the gymnasium
    env it builds, and the arrays the compiled loop steps, read off that env the first time
    they are asked for.

    Args:
        env_config: the env and its wrappers.

    Raises:
        TypeError: if ``env_config`` is not an :class:`EnvConfig`.
    """

    def __init__(self, env_config: EnvConfig):
        self.env_config = _check_env_config(env_config)
        self.env: gym.Env = env_config.make()
        """the env, built once: the model and the exact test read it, the scalar loop alone
        steps it."""

    @cached_property
    def model(self) -> kernels.TableModel | kernels.PendulumModel:
        """The arrays the compiled loop steps (:func:`env_model`)."""
        return _model_of(self.env_config, self.env)


def env_model(env_config: EnvConfig) -> kernels.TableModel | kernels.PendulumModel:
    """The arrays the compiled loop steps, read off the gymnasium env ``env_config`` builds
    (its transition table, its constants, its wrappers), so that both agree by construction.

    Raises:
        TypeError: if ``env_config`` is not an :class:`EnvConfig`.
        ValueError: for a Taxi with a fickle passenger (its extra random draws are not
            compiled), or if numba's JIT is off (``NUMBA_DISABLE_JIT``).
    """
    return PreparedEnv(env_config).model


def _model_of(env_config: EnvConfig, env: gym.Env) -> kernels.TableModel | kernels.PendulumModel:
    """:func:`env_model` of ``env``, the env ``env_config`` built."""
    if numba.config.DISABLE_JIT:  # the loop's 128-bit generator exists only compiled
        raise ValueError(
            "the compiled engine needs numba's JIT, and NUMBA_DISABLE_JIT is set: unset it, "
            "or train with tabq.q_learning on gymnasium's env"
        )
    n_states, n_actions = check_discrete_env(env)
    common = {
        "n_states": n_states,
        "n_actions": n_actions,
        "max_episode_steps": int(time_limit(env)),
        "time_buckets": int(env_config.time_buckets or 0),
    }
    if env_config.id == "Pendulum-v1":
        bins = find_wrapper(env, DiscretizeBox).box_bins
        unwrapped = env.unwrapped
        # each torque's terms of PendulumEnv.step, in its own numpy operations (float32)
        torques = find_wrapper(env, DiscreteActions).action_table[:, :1]
        clipped = [np.clip(u, -unwrapped.max_torque, unwrapped.max_torque)[0] for u in torques]
        return kernels.PendulumModel(
            **common,
            gravity_term=float(3 * unwrapped.g / (2 * unwrapped.l)),
            angle_features=env_config.angle_features,
            bins_low=bins.low,
            bins_high=bins.high,
            bins_scale=bins.scale,
            bins_last=bins.last,
            bins_strides=bins.strides,
            torque_costs=np.array([0.001 * (u**2) for u in clipped], dtype=np.float64),
            torque_accelerations=np.array(
                [3.0 / (unwrapped.m * unwrapped.l**2) * u for u in clipped], dtype=np.float64
            ),
            two=2.0,
        )
    if not _steps(env_config):
        raise ValueError("the compiled engine does not step Taxi's fickle passenger")
    arrays = transition_arrays(env)
    counts, noise = action_counts(env), reward_noise(env)  # None where the env has none
    return kernels.TableModel(
        **common,
        cumulative=np.cumsum(arrays.probabilities, axis=-1),
        n_outcomes=arrays.n_outcomes,
        next_states=arrays.next_states,
        rewards=arrays.rewards,
        terminated=arrays.terminated,
        initial_cumulative=np.cumsum(env.unwrapped.initial_state_distrib),
        n_valid_actions=np.full(n_states, n_actions, np.int64) if counts is None else counts,
        reward_noise=np.zeros(arrays.n_outcomes.shape) if noise is None else noise,
    )


def _check_call_size(n_runs: int, n_envs: int, table_shape: tuple[int, int]) -> None:
    """Refuse, before anything is allocated, a call whose runs' tables or envs together
    exceed :data:`MAX_CALL_ENTRIES` or :data:`MAX_CALL_ENVS`."""
    n_entries = n_runs * table_shape[0] * table_shape[1]
    if n_entries > MAX_CALL_ENTRIES:
        raise ValueError(
            f"{n_runs:,} runs of a {table_shape} Q-table hold {n_entries:,} entries, more "
            f"than one call takes ({MAX_CALL_ENTRIES:,}); train fewer seeds per call"
        )
    if n_runs * n_envs > MAX_CALL_ENVS:
        raise ValueError(
            f"{n_runs:,} runs of {n_envs:,} envs step {n_runs * n_envs:,} envs, more than one "
            f"call takes ({MAX_CALL_ENVS:,}); train fewer seeds per call"
        )


def train_runs(
    env_config: EnvConfig,
    config: QLearningConfig,
    *,
    seeds: Sequence[int],
    n_envs: int = 1,
    callback: Callable[[np.ndarray], np.ndarray] | None = None,
    progress: bool = True,
) -> RunsResult:
    """Train one Q-table per seed on the env ``env_config`` builds, compiled.

    Args:
        env_config: the env and its wrappers.
        config: the hyperparameters; ``n_steps`` counts the environment steps of one run.
        seeds: one seed per run; the same seed gives the same table, bit for bit, and with
            ``n_envs=1`` the table :func:`tabq.q_learning` gives on gymnasium's env.
        n_envs: envs per run, stepped in turn (step t by env t mod n_envs).
        callback: called as ``callback(q_tables)`` every ``config.callback_freq`` steps; it
            returns one score per run, and each run keeps its best-scoring table.
        progress: show a tqdm bar (environment steps of one run).

    Raises:
        TypeError, ValueError: for a bad argument, or a call whose runs together hold more
            than :data:`MAX_CALL_ENTRIES` table entries or :data:`MAX_CALL_ENVS` envs.
    """
    check_instance("config", config, QLearningConfig)
    seeds = check_seeds(seeds)
    n_envs = check_int("n_envs", n_envs, 1, MAX_ENVS)
    check_callback(callback)
    check_bool("progress", progress)
    return train_model_runs(env_model(env_config), config, seeds, n_envs, callback, progress)


def train_model_runs(
    model: kernels.TableModel | kernels.PendulumModel,
    config: QLearningConfig,
    seeds: list[int],
    n_envs: int,
    callback: Callable[[np.ndarray], np.ndarray] | None,
    progress: bool,
) -> RunsResult:
    """:func:`train_runs` on an env model already built (:class:`PreparedEnv`), its
    arguments already checked (by :func:`train_runs`, or :func:`tabq.train_preset_runs`):
    the loop itself, on plain data.

    Raises:
        ValueError: for a call whose runs together hold more than :data:`MAX_CALL_ENTRIES`
            table entries or :data:`MAX_CALL_ENVS` envs (before anything is allocated).
    """
    n_runs, n_steps = len(seeds), config.n_steps

    double_q = config.update_rule == "double-q"
    table_shape = (model.n_states, model.n_actions)
    _check_call_size(n_runs, n_envs, table_shape)
    # the loop steps each run's table in rows padded from the next run's (no cache line holds
    # two runs' entries); q_tables[r] is the table itself. double-q's second tables (for the
    # other rules a placeholder): it acts on the mean of both
    padded_tables = per_run_rows(n_runs, table_shape)
    padded_second = per_run_rows(n_runs, table_shape) if double_q else np.zeros((n_runs, 1, 1))
    q_tables, second_tables = padded_tables[:, : model.n_states], padded_second[:, : model.n_states]

    def acting_tables():
        return (q_tables + second_tables) / 2 if double_q else q_tables

    best_q_tables, best_scores = q_tables.copy(), np.full(n_runs, -np.inf)
    run_rngs = per_run_rows(n_runs, (1, 4), np.uint64)
    run_rngs[:, 0] = generator_states([agent_generator(seed) for seed in seeds])
    scratch = per_run_rows(n_runs, (1, model.n_actions))  # double-q's acting row
    skips = np.stack([skip_factors(model.n_actions), skip_factors(model.n_actions + 1)])
    envs = kernels.EnvStates(
        obs=per_run_rows(n_runs, (n_envs,), np.int64, -1),  # -1: its next step starts an episode
        raw_obs=per_run_rows(n_runs, (n_envs,), np.int64),
        real=per_run_rows(n_runs, (n_envs, kernels.PENDULUM_STATE_SIZE)),
        elapsed=per_run_rows(n_runs, (n_envs,), np.int64),
        returns=per_run_rows(n_runs, (n_envs,)),
        next_actions=per_run_rows(n_runs, (n_envs,), np.int64, -1),
        rngs=per_run_rows(n_runs, (n_envs, 4), np.uint64),
    )
    for run, seed in enumerate(seeds):
        envs.rngs[run, :n_envs] = generator_states(env_generators(seed, n_envs))

    alpha, epsilon = compiled_rate(config.alpha), compiled_rate(config.epsilon)
    # the runs meet at each test; without one, only at the end (meeting every callback_freq
    # steps for nothing, two runs of FrozenLake8x8 made 37.3M steps/s, one 40.0M, as
    # callback_freq 10,000 then cut them into 0.25 ms segments, each a thread's start and join)
    test_every = config.callback_freq if callback is not None else n_steps
    chunk = max(1, min(CHUNK_ENTRIES // n_runs, test_every, n_steps))
    # room for an episode ending at every step of a chunk; only the first n_ended[r] entries
    # are ever read, so they need no zeros (zeros made two runs of FrozenLake8x8's 1M steps
    # take a median 31.8 ms against 26.4, over 40 calls: 48 MB of them written)
    ended_returns = np.empty((n_runs, chunk))
    ended_lengths = np.empty((n_runs, chunk), dtype=np.int64)
    ended_steps = np.empty((n_runs, chunk), dtype=np.int64)
    n_ended = np.zeros(n_runs, dtype=np.int64)
    ended_buffers = (ended_returns, ended_lengths, ended_steps)
    ended = [([], [], []) for _ in range(n_runs)]  # per run: returns, lengths, end steps
    test_steps, test_scores = [], []

    train_steps = kernels.TRAIN_STEPS[config.update_rule, kernels.env_kind(model)]
    stop = threading.Event()  # set if the calling thread's block fails: the others end too

    def train_segment(block, first_run, last_run, start, end):
        """Steps ``start .. end - 1`` of runs ``first_run .. last_run - 1``, chunk by chunk,
        without waiting for the other blocks between chunks (they meet at ``end``, where the
        test needs every table: with a wait at every chunk two runs of FrozenLake8x8 on two
        cores made 77.1M steps/s, without it 82.6M); block 0, in the calling thread, draws the
        bar."""
        step = start
        while step < end and not stop.is_set():
            length = min(chunk, end - step)
            train_steps(
                model, first_run, last_run, n_envs, padded_tables, padded_second, envs,
                run_rngs, scratch, skips, step, length, alpha, config.gamma, epsilon,
                config.random_ties, config.truncation_is_terminal, ended_returns,
                ended_lengths, ended_steps, n_ended,
            )  # fmt: skip
            for run in range(first_run, last_run):
                for kept, buffer in zip(ended[run], ended_buffers, strict=True):
                    kept.append(buffer[run, : n_ended[run]].copy())
                n_ended[run] = 0
            step += length
            if block == 0:
                show_progress(step, length)

    def show_progress(step, length):
        bar.update(length)
        if progress:
            tested = {"best_test": np.max(best_scores)} if test_scores else {}  # once a test ran
            bar.set_postfix(epsilon=config.epsilon_at(step), **tested, refresh=False)

    step = 0
    with (
        tqdm(
            total=n_steps, disable=not progress, desc=UPDATE_RULES[config.update_rule], unit="step"
        ) as bar,
        # the blocks' threads, started once: started at every test, they cost two runs of
        # FrozenLake8x8 tested every 10,000 steps 28.6M steps/s against 49.7M
        ThreadPoolExecutor(max(1, len(run_blocks(n_runs)) - 1)) as pool,
    ):
        while step < n_steps:
            end = min(n_steps, (step // test_every + 1) * test_every)
            on_threads(n_runs, partial(train_segment, start=step, end=end), stop, pool)
            step = end
            if callback is not None and step % test_every == 0:
                tables = acting_tables()
                scores = check_scores(callback(tables), n_runs)
                test_steps.append(step)
                test_scores.append(scores)
                best_scores = keep_best(best_q_tables, best_scores, tables, scores)
                show_progress(step, 0)

    q_tables_of_both = q_tables
    q_tables = np.ascontiguousarray(acting_tables())
    return RunsResult(
        q_tables=q_tables,
        best_q_tables=best_q_tables if test_scores else q_tables.copy(),
        best_scores=best_scores if test_scores else np.full(n_runs, np.nan),
        episode_returns=[np.concatenate(returns) for returns, _, _ in ended],
        episode_lengths=[np.concatenate(lengths) for _, lengths, _ in ended],
        episode_end_steps=[np.concatenate(end_steps) for _, _, end_steps in ended],
        test_steps=np.array(test_steps, dtype=np.int64),
        test_scores=np.array(test_scores, dtype=float).reshape(len(test_steps), n_runs),
        double_q_tables=np.stack([q_tables_of_both, second_tables]) if double_q else None,
    )


def held_out_returns(
    env_config: EnvConfig,
    q_tables: np.ndarray,
    n_episodes: int = 500,
    seed: int = EVALUATION_SEED,
) -> np.ndarray:
    """Greedy returns of each Q-table on ``n_episodes`` fresh episodes, compiled.

    Episode ``j`` of every table is episode ``j`` of ``tabq.greedy_returns(env, q_table,
    n_episodes, seed)`` on gymnasium's own env (``env.reset(seed=seed + j)``, its ties from
    the agent's stream of ``seed + j``: :mod:`tabq.seeding`), so all tables are measured on
    the same episodes.

    Args:
        env_config: the env and its wrappers.
        q_tables: shape (R, n_states, n_actions), or (n_states, n_actions) for one table.

    Returns:
        Shape (R, n_episodes), or (n_episodes,) for one table.

    Raises:
        TypeError, ValueError: for tables that do not fit the env, or more than
            :data:`tabq.bounds.MAX_EVALUATION_PLAYS` (table, episode) pairs.
    """
    seed = check_int("seed", seed, 0)
    return _held_out_returns(env_model(env_config), q_tables, n_episodes, seed)


def _check_plays(n_tables: int, n_episodes: int) -> None:
    if n_tables * n_episodes > MAX_EVALUATION_PLAYS:
        raise ValueError(
            f"one evaluation plays at most {MAX_EVALUATION_PLAYS:,} (table, episode) pairs, "
            f"got {n_tables:,} tables x {n_episodes:,} episodes"
        )


def _held_out_returns(model, q_tables, n_episodes: int, seeds: int | list[int]) -> np.ndarray:
    """:func:`held_out_returns` on an env model already built: table ``r`` on the episodes
    seeded ``seeds[r] + j``, or, for one int ``seeds``, every table on ``seeds + j``."""
    n_episodes = check_int("n_episodes", n_episodes, 1, MAX_EVALUATION_EPISODES)
    q_tables = np.asarray(q_tables)
    stacked = q_tables if q_tables.ndim == 3 else q_tables[None]
    shape = (model.n_states, model.n_actions)
    if not (stacked.ndim == 3 and stacked.shape[1:] == shape):
        raise ValueError(
            f"q_tables must have shape (n_runs, {shape[0]}, {shape[1]}) or "
            f"({shape[0]}, {shape[1]}) for this env, got {q_tables.shape}"
        )
    check_q_table(stacked, shape, stacked=True, fits="this env")
    _check_plays(len(stacked), n_episodes)
    seeds = [seeds] * len(stacked) if isinstance(seeds, int) else seeds
    if len(seeds) != len(stacked):
        raise ValueError(
            f"q_tables must hold one table per seed of the test, {len(seeds)}, got {len(stacked)}"
        )
    episode_states = {  # each first seed's episodes, once: (env, ties) split (tabq.seeding)
        seed: (
            generator_states([np.random.default_rng(seed + j) for j in range(n_episodes)]),
            generator_states([agent_generator(seed + j) for j in range(n_episodes)]),
        )
        for seed in set(seeds)
    }
    env_rngs = np.stack([episode_states[seed][0] for seed in seeds])
    tie_rngs = np.stack([episode_states[seed][1] for seed in seeds])
    returns = np.zeros((len(stacked), n_episodes))
    tables = np.ascontiguousarray(stacked, dtype=np.float64)
    n_blocks = len(run_blocks(returns.size))  # each block's scratch: its env's state
    state_real = per_run_rows(n_blocks, (1, kernels.PENDULUM_STATE_SIZE))
    tie_skip = skip_factors(model.n_actions)  # a greedy step's tie keys, when unread
    greedy_episodes = kernels.GREEDY_EPISODES[kernels.env_kind(model)]

    def play(block, first, last, offset):
        greedy_episodes(
            model, tables, env_rngs, tie_rngs, tie_skip, returns, offset + first,
            offset + last, state_real[block, 0],
        )  # fmt: skip

    # (table, episode) pairs in chunks of at most about CHUNK_ENTRIES steps (every episode at
    # its time limit), so that Ctrl-C lands between two chunks, as it does in training
    chunk = max(1, CHUNK_ENTRIES // model.max_episode_steps)
    for offset in range(0, returns.size, chunk):
        on_threads(min(chunk, returns.size - offset), partial(play, offset=offset))
    return returns if q_tables.ndim == 3 else returns[0]


class EpisodeTest:
    """The periodic test of :func:`train_runs`: each run's mean greedy return over
    ``n_episodes`` fresh episodes of its own, new ones every call: call ``k`` plays run
    ``r``'s table on the episodes :func:`held_out_returns` plays from seed
    ``seeds[r] + k * n_episodes``. So each run's scores depend on its own seed only, and the
    runs' test noise is independent.

    Args:
        env_config: the env and its wrappers.
        n_episodes: episodes per test.
        seeds: one first-episode seed per run (the scalar loop's test of training seed ``s``
            starts at ``TEST_SEED + s``).
    """

    def __init__(self, env_config: EnvConfig, n_episodes: int, seeds: Sequence[int]):
        n_episodes = check_int("n_episodes", n_episodes, 1, MAX_TEST_LENGTH)
        seeds = check_seeds(seeds)
        _check_plays(len(seeds), n_episodes)  # before training, not at a test
        self._start(env_model(env_config), n_episodes, seeds)

    @classmethod
    def on_model(cls, model, n_episodes: int, seeds: list[int]) -> EpisodeTest:
        """The test on an env model already built (:class:`PreparedEnv`), its arguments
        already checked (as :class:`tabq.CheckpointTest` and :func:`tabq.checks.check_seeds`
        check them), but for the number of plays a test takes."""
        _check_plays(len(seeds), n_episodes)
        test = cls.__new__(cls)
        test._start(model, n_episodes, seeds)
        return test

    def _start(self, model, n_episodes: int, seeds: list[int]) -> None:
        self._model, self.n_episodes, self._next_seeds = model, n_episodes, seeds

    def __call__(self, q_tables: np.ndarray) -> np.ndarray:
        returns = _held_out_returns(self._model, q_tables, self.n_episodes, self._next_seeds)
        self._next_seeds = [seed + self.n_episodes for seed in self._next_seeds]
        return returns.mean(axis=-1)


class BlogTestRuns:
    """The blog's periodic test (:class:`tabq.BlogTest`) of R runs at once, compiled: run
    ``r``'s table on its own test env, seeded ``seeds[r]`` (its first reset, and apart from it,
    its tie-breaking generator: :mod:`tabq.seeding`), continuing from one test to the next. Each
    call returns the scores ``BlogTest(env_config.make(), n_steps, seeds[r])`` returns on
    gymnasium's env, call for call and bit for bit (see the tests).

    Args:
        env_config: the env and its wrappers.
        n_steps: greedy steps per test.
        seeds: one test seed per run.
    """

    def __init__(self, env_config: EnvConfig, n_steps: int, seeds: Sequence[int]):
        n_steps = check_int("n_steps", n_steps, 1, MAX_TEST_LENGTH)
        seeds = check_seeds(seeds)
        self._start(env_model(env_config), n_steps, seeds)

    @classmethod
    def on_model(cls, model, n_steps: int, seeds: list[int]) -> BlogTestRuns:
        """The test on an env model already built (:class:`PreparedEnv`), its arguments
        already checked (as :class:`tabq.CheckpointTest` and :func:`tabq.checks.check_seeds`
        check them)."""
        test = cls.__new__(cls)
        test._start(model, n_steps, seeds)
        return test

    def _start(self, model, n_steps: int, seeds: list[int]) -> None:
        self.n_steps, self._model = n_steps, model
        n_runs, n_real = len(seeds), kernels.PENDULUM_STATE_SIZE
        # each run's test env, at [r, 0]: its generators and state
        self._env_rngs = per_run_rows(n_runs, (1, 4), np.uint64)
        self._env_rngs[:, 0] = generator_states([np.random.default_rng(seed) for seed in seeds])
        self._tie_rngs = self._env_rngs.copy()
        self._tie_rngs[:, 0] = generator_states([agent_generator(seed) for seed in seeds])
        self._state_real = per_run_rows(n_runs, (1, n_real))
        self._tie_skip = skip_factors(self._model.n_actions)
        self.n_runs = n_runs

    def __call__(self, q_tables: np.ndarray) -> np.ndarray:
        shape = (self.n_runs, self._model.n_states, self._model.n_actions)
        check_q_table(q_tables, shape[1:], stacked=True, fits="this env")
        if q_tables.shape != shape:
            raise ValueError(f"q_tables must have shape {shape}, got {q_tables.shape}")
        tables = np.ascontiguousarray(q_tables, dtype=np.float64)
        blog_test_steps = kernels.BLOG_TEST_STEPS[kernels.env_kind(self._model)]
        finished = np.zeros((self.n_runs, self.n_steps))
        n_finished = np.zeros(self.n_runs, dtype=np.int64)
        on_threads(
            self.n_runs,
            lambda _, first, last: blog_test_steps(
                self._model, tables, self._env_rngs, self._tie_rngs, self._tie_skip,
                self._state_real, self.n_steps, finished, n_finished, first, last,
            ),
        )  # fmt: skip
        # as BlogTest: the mean of the finished episodes' returns, NaN if none finished
        rows = zip(finished, n_finished, strict=True)
        return np.array([np.mean(row[:count]) if count else np.nan for row, count in rows])

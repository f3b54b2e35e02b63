"""Greedy evaluation on fresh seeds, the periodic tests, and best-checkpoint keeping.

The blog tests its agent every 5,000 steps by running the greedy policy for 1,000 steps and
keeps the best-scoring Q-table, because Q-learning can "forget" a good policy late in
training. Picking the best of many noisy tests is optimistic: the kept Q-table's test score
overstates what it does on fresh episodes. The tests here make that choice explicit:

- :class:`BlogTest`: the blog's protocol, done right (it counts only finished episodes);
- :class:`tabq.EpisodeTest`: the mean greedy return over a fixed number of whole
  episodes, compiled;
- :class:`ExactTest`: the exact expected return from the env's transition table (no noise).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from tabq.bounds import MAX_EVALUATION_EPISODES, MAX_TEST_LENGTH
from tabq.checks import check_discrete_env, check_int, check_q_table, check_real, check_real_array
from tabq.planning import exact_greedy_return, tabular_model, time_bucket_greedy_return
from tabq.policy import greedy_action
from tabq.seeding import agent_generator
from tabq.toy_envs import action_counts
from tabq.wrappers import TimeBuckets, check_time_limit, find_wrapper

__all__ = [
    "EVALUATION_SEED",
    "TEST_SEED",
    "bootstrap_ci",
    "BlogTest",
    "ExactTest",
    "greedy_episode",
    "greedy_returns",
    "keep_best",
    "success_rate",
]

EVALUATION_SEED = 1_000_003
"""The default first seed of held-out evaluations: far from the small training seeds."""
TEST_SEED = 2_000_003
"""Periodic tests during training of seed ``s`` use ``TEST_SEED + s``: apart from both."""
MAX_BOOTSTRAP_NUMBERS = 20_000_000
"""The most numbers one bootstrap holds, n_resamples x (n_seeds + the values of one seed): its
resampled seeds and counts take 16 bytes each, 320 MB at most."""


def greedy_returns(
    env: gym.Env, q_table: np.ndarray, n_episodes: int, seed: int = EVALUATION_SEED
) -> np.ndarray:
    """Undiscounted returns of ``n_episodes`` greedy episodes (random tie-breaking).

    Episode ``j`` is seeded ``seed + j``, split into two independent streams
    (:mod:`tabq.seeding`): ``env.reset(seed=seed + j)`` starts it, and the agent's generator
    of ``seed + j`` breaks its ties. So each episode depends on its own seed alone, and
    :func:`tabq.held_out_returns` plays the same episodes, compiled.

    >>> env = gym.make("FrozenLake-v1", is_slippery=False)
    >>> greedy_returns(env, np.zeros((16, 4)), n_episodes=3).shape
    (3,)

    Raises:
        ValueError: if ``n_episodes < 1``, the seed is negative, the Q-table does not fit
            the env, or the env has no time limit (a greedy episode might never end).
    """
    n_episodes = check_int("n_episodes", n_episodes, 1, MAX_EVALUATION_EPISODES)
    seed = check_int("seed", seed, 0)
    check_q_table(q_table, check_discrete_env(env), fits="this env")
    check_time_limit(env, "greedy evaluation")
    returns = np.zeros(n_episodes)
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed + episode)
        returns[episode] = greedy_episode(env, q_table, obs, agent_generator(seed + episode))
    return returns


def greedy_episode(
    env: gym.Env,
    q_table: np.ndarray,
    obs: int,
    rng: np.random.Generator,
    frames: list[np.ndarray] | None = None,
) -> float:
    """Play one greedy episode from ``obs`` (the env just reset) and return its return.

    If ``frames`` is a list, ``env.render()`` is appended to it before the first step and
    after every step (the env must have been made with ``render_mode="rgb_array"``).
    """
    if frames is not None:
        frames.append(env.render())
    counts = action_counts(env)  # each state's action set (None: all actions)
    episode_return, done = 0.0, False
    while not done:
        action = valid_greedy_action(q_table, obs, rng, counts)
        obs, reward, terminated, truncated, _ = env.step(action)
        episode_return += reward
        done = terminated or truncated
        if frames is not None:
            frames.append(env.render())
    return episode_return


def valid_greedy_action(q_table: np.ndarray, obs: int, rng: np.random.Generator, counts) -> int:
    """The greedy action in ``obs`` among the actions it allows (``counts``, from
    :func:`tabq.toy_envs.action_counts`, or None for all), its ties broken by ``n_actions`` keys
    of ``rng`` (one per action, as the compiled evaluation draws them)."""
    if counts is None:
        return int(greedy_action(q_table[obs], rng))
    return int(greedy_action(q_table[obs], rng.random(q_table.shape[1]), n_valid=counts[obs]))


def bootstrap_ci(
    values: np.ndarray, confidence: float = 0.95, n_resamples: int = 10_000, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """A percentile-bootstrap confidence interval of the mean over seeds (axis 0).

    Resamples the seeds with replacement ``n_resamples`` times and takes the
    ``(1 - confidence) / 2`` and ``(1 + confidence) / 2`` quantiles of the resampled means::

        mean*_b = mean over i of values[I_b,i],   I_b,i uniform in {0 .. n_seeds - 1}

    >>> low, high = bootstrap_ci(np.array([1.0, 2.0, 3.0, 4.0]))
    >>> bool(1.0 < low < 2.5 < high < 4.0)
    True

    Args:
        values: one row per seed, shape (n_seeds, ...).

    Returns:
        ``(low, high)``, each of shape ``values.shape[1:]``.

    Raises:
        TypeError, ValueError: for values that are not finite real numbers of at least 2
            seeds, or a bootstrap that would hold more than :data:`MAX_BOOTSTRAP_NUMBERS`
            (checked before anything is drawn).
    """
    check_real("confidence", confidence, 0.0, 1.0, low_open=True, high_open=True)
    check_int("n_resamples", n_resamples, 1, 1_000_000)
    seed = check_int("seed", seed, 0)
    values = check_real_array("values", values).astype(float)
    if values.ndim < 1 or len(values) < 2:
        n_seeds = len(values) if values.ndim else "a single number"
        raise ValueError(f"a bootstrap over seeds needs at least 2 seeds, got {n_seeds}")
    if not np.all(np.isfinite(values)):
        raise ValueError("a bootstrap over seeds needs finite values, got NaN or infinite ones")
    n_seeds = len(values)
    n_numbers = n_resamples * (n_seeds + values[0].size)
    if n_numbers > MAX_BOOTSTRAP_NUMBERS:
        raise ValueError(
            f"{n_resamples:,} resamples of {n_seeds:,} seeds hold {n_numbers:,} numbers, more "
            f"than one bootstrap takes ({MAX_BOOTSTRAP_NUMBERS:,}); ask for fewer resamples"
        )
    rng = np.random.default_rng(seed)
    resampled = rng.integers(n_seeds, size=(n_resamples, n_seeds))
    # each resample as how often it drew each seed: its mean is then one matrix product,
    # without a (n_resamples, n_seeds, ...) copy of the values
    counts = np.zeros((n_resamples, n_seeds))
    np.add.at(counts, (np.arange(n_resamples)[:, None], resampled), 1.0)
    means = (counts @ values.reshape(n_seeds, -1) / n_seeds).reshape(-1, *values.shape[1:])
    tail = (1.0 - confidence) / 2
    return np.quantile(means, tail, axis=0), np.quantile(means, 1.0 - tail, axis=0)


def success_rate(returns: np.ndarray, success_return: float) -> float:
    """The fraction of episodes whose return reached ``success_return`` (1.0 on FrozenLake)."""
    return float(np.mean(np.asarray(returns) >= success_return))


def keep_best(best_q_table: np.ndarray, best_score, q_table: np.ndarray, score):
    """Copy ``q_table`` into ``best_q_table`` where ``score`` beats ``best_score``.

    Works for one run (tables of shape (n_states, n_actions), scalar scores) and for many
    at once (tables (n_runs, n_states, n_actions), scores (n_runs,)). A NaN score (a test
    that saw no finished episode) never wins: it loses to any number, a NaN best score too.

    Returns:
        The new best score(s): ``max(best_score, score)``, NaN ignored.

    Raises:
        TypeError, ValueError: if the tables are not float arrays of one shape, or the
            scores not real numbers, one per table.
    """
    if not (isinstance(best_q_table, np.ndarray) and best_q_table.dtype.kind == "f"):
        raise TypeError(
            f"best_q_table must be a float numpy array, got {type(best_q_table).__name__}"
        )
    runs_shape = best_q_table.shape[:-2]
    if np.shape(q_table) != best_q_table.shape:
        raise ValueError(
            f"q_table must have best_q_table's shape {best_q_table.shape}, got {np.shape(q_table)}"
        )
    for name, value in (("best_score", best_score), ("score", score)):
        if check_real_array(name, value).shape != runs_shape:
            raise ValueError(
                f"{name} must have shape {runs_shape}, one per table, got {np.shape(value)}"
            )
    improved = np.asarray((score > best_score) | (np.isnan(best_score) & ~np.isnan(score)))
    np.copyto(best_q_table, q_table, where=improved[..., None, None])
    return np.where(improved, score, best_score)


class BlogTest:
    """The blog's periodic test, done right: the greedy policy for ``n_steps`` steps.

    The score is the mean return of the episodes that *finished* within those steps. The
    blog's version divided by the number of episodes (zero if none finished) and added the
    unfinished episode's partial return. Here an unfinished episode is dropped, and a test
    with no finished episode scores NaN (it never becomes the best checkpoint).

    Its env is its own: it continues from where the previous test left off, as the blog's
    did, and is seeded once, at the first test.

    Args:
        env: a separate instance of the training env (never the one being trained on).
        n_steps: greedy steps per test (the blog: 1,000).
        seed: split as :mod:`tabq.seeding` splits it: the first reset, ``reset(seed=seed)``,
            and the tie-breaking generator, ``agent_generator(seed)``.
    """

    def __init__(self, env: gym.Env, n_steps: int = 1_000, seed: int = EVALUATION_SEED):
        self._table_shape = check_discrete_env(env)
        check_int("n_steps", n_steps, 1, MAX_TEST_LENGTH)
        check_int("seed", seed, 0)
        self.env, self.n_steps, self.seed = env, n_steps, seed
        self._rng = agent_generator(seed)
        self._obs = None
        self._counts = action_counts(env)

    def __call__(self, q_table: np.ndarray) -> float:
        check_q_table(q_table, self._table_shape, fits="this env")
        if self._obs is None:
            self._obs, _ = self.env.reset(seed=self.seed)
        finished_returns, episode_return = [], 0.0
        for _ in range(self.n_steps):
            action = valid_greedy_action(q_table, self._obs, self._rng, self._counts)
            self._obs, reward, terminated, truncated, _ = self.env.step(action)
            episode_return += reward
            if terminated or truncated:
                finished_returns.append(episode_return)
                episode_return = 0.0
                self._obs, _ = self.env.reset()
        # A new test starts a new episode: the unfinished one is not scored.
        self._obs, _ = self.env.reset()
        return float(np.mean(finished_returns)) if finished_returns else np.nan


class ExactTest:
    """The exact expected greedy return, by policy evaluation on the env's ``P``.

    No sampling, so no selection bias: the best checkpoint is truly the best. Needs a
    toy-text env (see :func:`tabq.planning.tabular_model`). Scores one Q-table, or a stack
    of them (the compiled engine's runs) at once. On an env with time in its state
    (:class:`tabq.wrappers.TimeBuckets`) the greedy policy is time-aware, and it is scored
    by :func:`tabq.planning.time_bucket_greedy_return`.
    """

    def __init__(self, env: gym.Env, gamma: float = 1.0):
        self.model = tabular_model(env)
        self.gamma = check_real("gamma", gamma, 0.0, 1.0)
        time_buckets = find_wrapper(env, TimeBuckets)
        self.n_buckets = None if time_buckets is None else time_buckets.n_buckets

    def __call__(self, q_table: np.ndarray) -> float:
        if self.n_buckets is None:
            return exact_greedy_return(self.model, q_table, self.gamma)
        return time_bucket_greedy_return(self.model, q_table, self.n_buckets, self.gamma)

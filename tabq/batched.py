"""The same Q-learning, over a ``VectorEnv``: many envs and many independent runs at once.

``R`` runs train ``R`` separate Q-tables, stacked as ``q_tables`` of shape
``(R, n_states, n_actions)``. The vector env has ``R * E`` sub-envs; sub-env ``i`` belongs to
run ``i // E`` and feeds that run's table only. Every batch step, each of the ``R * E``
sub-envs takes one epsilon-greedy step and contributes one update, computed by the same
primitives as the scalar loop (:func:`tabq.td_target`, :func:`tabq.td_update`,
:func:`tabq.epsilon_greedy_action`)::

    a_i      = epsilon-greedy in Q_run(i)(s_i, .)
    y_i      = r_i                                     if terminated_i
               r_i + gamma * max_a' Q_run(i)(s'_i, a')  otherwise

**Several sub-envs updating the same (s, a) in one batch step.** All targets are computed
from the Q-table as it was before the batch step, and the pair moves once, towards the
mean of its targets::

    Q(s, a) <- Q(s, a) + alpha * (mean of the y_i of that pair - Q(s, a))

So a pair visited k times in one batch step moves as far as one update would, never k
times alpha (which could overshoot for alpha * k > 1); with one sub-env per run (E = 1) this
is exactly the scalar loop.

**Steps and epsilon.** ``config.n_steps`` counts the environment steps of *one run*: the
run takes ``n_steps / E`` batch steps. Epsilon follows the run's environment step count, so
the schedule means the same as in the scalar loop.

**Randomness.** Run ``r``'s exploration and tie-breaking come from
``np.random.default_rng(seeds[r])`` (the scalar loop's generator for that seed), drawn
``n_actions + 2`` uniforms per sub-env and step; its sub-envs are seeded from
``np.random.SeedSequence(seeds[r])``. Run r's Q-table depends on its seed alone, and with
R = E = 1 the batched engine replays the scalar loop's random stream.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from tabq.evaluation import keep_best
from tabq.learner import PROGRESS_EVERY, QLearningConfig, TrainResult, td_target, td_update
from tabq.policy import epsilon_greedy_action
from tabq.streams import UniformBlocks

__all__ = ["BatchedResult", "batched_q_learning", "check_discrete_vector_env", "sub_env_seeds"]


@dataclass
class BatchedResult:
    """What R batched runs produced; index ``[r]`` is run r."""

    q_tables: np.ndarray
    """the final Q-tables, shape (R, n_states, n_actions)."""
    best_q_tables: np.ndarray
    """per run, the Q-table that scored best in the periodic tests (the final if none ran)."""
    best_scores: np.ndarray
    """their test scores, shape (R,) (NaN if no test ran)."""
    episode_returns: list[np.ndarray]
    """per run, the undiscounted return of each finished training episode, by end step."""
    episode_lengths: list[np.ndarray]
    """per run, the length of each finished training episode."""
    episode_end_steps: list[np.ndarray]
    """per run, the run's environment step at which each episode ended."""
    test_steps: np.ndarray
    """the run's environment steps at which the callback ran, shape (T,)."""
    test_scores: np.ndarray
    """the scores it returned, shape (T, R)."""

    def run(self, index: int) -> TrainResult:
        """Run ``index`` alone, as the scalar loop's :class:`~tabq.learner.TrainResult`."""
        return TrainResult(
            q_table=self.q_tables[index],
            best_q_table=self.best_q_tables[index],
            best_score=float(self.best_scores[index]),
            episode_returns=self.episode_returns[index],
            episode_lengths=self.episode_lengths[index],
            test_steps=self.test_steps,
            test_scores=self.test_scores[:, index],
        )


def check_discrete_vector_env(vector_env: gym.vector.VectorEnv) -> tuple[int, int]:
    """Check a vector env's single spaces are Discrete; return ``(n_states, n_actions)``."""
    for kind in ("observation", "action"):
        space = getattr(vector_env, f"single_{kind}_space")
        if not isinstance(space, gym.spaces.Discrete) or space.start != 0:
            raise TypeError(
                f"batched Q-learning needs a Discrete single_{kind}_space starting at 0, "
                f"got {space}; wrap the vector env in a discretizing vector wrapper"
            )
    return int(vector_env.single_observation_space.n), int(vector_env.single_action_space.n)


def sub_env_seeds(seeds: Sequence[int], envs_per_run: int) -> list[int]:
    """The seeds of the sub-envs: ``envs_per_run`` per run, spawned from the run's seed."""
    return [
        int(child.generate_state(1)[0])
        for seed in seeds
        for child in np.random.SeedSequence(seed).spawn(envs_per_run)
    ]


def _mean_target_update(q_tables, runs, obs, actions, targets, alpha, scratch) -> None:
    """Apply one batch of updates in place, each visited (run, s, a) towards its mean target.

    ``scratch`` is a pair of zero arrays shaped like ``q_tables.ravel()`` (target sums and
    counts); they are used without sorting and left zero again.
    """
    _, n_states, n_actions = q_tables.shape
    target_sums, counts = scratch
    pairs = (runs * n_states + obs) * n_actions + actions
    np.add.at(target_sums, pairs, targets)
    np.add.at(counts, pairs, 1.0)
    flat_q = q_tables.reshape(-1)
    # a pair listed k times gets the same value k times: one move, to the mean target
    flat_q[pairs] = td_update(flat_q[pairs], target_sums[pairs] / counts[pairs], alpha)
    target_sums[pairs] = 0.0
    counts[pairs] = 0.0


def batched_q_learning(
    vector_env: gym.vector.VectorEnv,
    config: QLearningConfig,
    *,
    seeds: Sequence[int],
    callback: Callable[[np.ndarray], np.ndarray] | None = None,
    progress: bool = True,
) -> BatchedResult:
    """Train ``len(seeds)`` independent Q-tables on one vector env (see the module docstring).

    >>> from tabq.vector_envs import TabularVectorEnv
    >>> envs = TabularVectorEnv(gym.make("FrozenLake-v1"), num_envs=2 * 4)
    >>> result = batched_q_learning(envs, QLearningConfig(n_steps=2_000), seeds=[0, 1],
    ...                             progress=False)
    >>> result.q_tables.shape
    (2, 16, 4)

    Args:
        vector_env: a vector env with Discrete single spaces, same-step autoreset (the
            terminal observation in ``info["final_obs"]``) and ``R * E`` sub-envs.
        config: the hyperparameters; ``n_steps`` is per run and a multiple of E.
        seeds: one seed per run.
        callback: called as ``callback(q_tables)`` each time every run has taken another
            ``config.callback_freq`` steps; returns one score per run, and each run keeps its
            best-scoring table.
        progress: show a tqdm bar (environment steps of one run).
    """
    n_states, n_actions = check_discrete_vector_env(vector_env)
    n_runs = len(seeds)
    if n_runs < 1:
        raise ValueError("batched Q-learning needs at least one run: seeds is empty")
    n_envs = vector_env.num_envs
    if n_envs % n_runs:
        raise ValueError(
            f"the vector env's {n_envs} sub-envs do not split evenly into {n_runs} runs"
        )
    envs_per_run = n_envs // n_runs
    if config.n_steps % envs_per_run:
        raise ValueError(
            f"n_steps ({config.n_steps}) must be a multiple of the envs per run ({envs_per_run})"
        )
    autoreset = vector_env.metadata.get("autoreset_mode")
    if autoreset is not None and getattr(autoreset, "value", autoreset) != "SameStep":
        raise ValueError(f"batched Q-learning needs same-step autoreset, got {autoreset}")

    runs = np.repeat(np.arange(n_runs), envs_per_run)
    q_tables = np.zeros((n_runs, n_states, n_actions))
    best_q_tables, best_scores = q_tables.copy(), np.full(n_runs, -np.inf)
    scratch = (np.zeros(q_tables.size), np.zeros(q_tables.size))
    exploration = UniformBlocks(
        [np.random.default_rng(seed) for seed in seeds], (envs_per_run, n_actions + 2)
    )
    alpha, gamma = config.alpha, config.gamma
    episode_return, episode_length = np.zeros(n_envs), np.zeros(n_envs, dtype=np.int64)
    ended_runs, ended_returns, ended_lengths, ended_steps = [], [], [], []
    test_steps, test_scores = [], []

    obs, _ = vector_env.reset(seed=sub_env_seeds(seeds, envs_per_run))
    with tqdm(
        total=config.n_steps, disable=not progress, desc="batched Q-learning", unit="step"
    ) as bar:
        for batch_step in range(config.n_steps // envs_per_run):
            step = batch_step * envs_per_run  # environment steps each run has taken so far
            epsilon = config.epsilon(step)
            uniforms = exploration.next().reshape(n_envs, n_actions + 2)
            actions = epsilon_greedy_action(
                q_tables[runs, obs], epsilon, uniforms, config.random_ties
            )

            next_obs, rewards, terminated, truncated, infos = vector_env.step(actions)

            done = terminated | truncated
            any_done = done.any()
            last_obs = np.where(done, infos["final_obs"], next_obs) if any_done else next_obs
            ends_bootstrap = done if config.truncation_is_terminal else terminated
            targets = td_target(
                rewards, q_tables[runs, last_obs].max(axis=1), ends_bootstrap, gamma
            )
            _mean_target_update(q_tables, runs, obs, actions, targets, alpha, scratch)

            episode_return += rewards
            episode_length += 1
            if any_done:
                ended = np.flatnonzero(done)
                ended_runs.append(runs[ended])
                ended_returns.append(episode_return[ended])
                ended_lengths.append(episode_length[ended])
                ended_steps.append(np.full(len(ended), step + envs_per_run))
                episode_return[ended], episode_length[ended] = 0.0, 0
            obs = next_obs

            steps_done = step + envs_per_run
            if (
                callback is not None
                and steps_done // config.callback_freq > step // config.callback_freq
            ):
                scores = np.asarray(callback(q_tables), dtype=float)
                if scores.shape != (n_runs,):
                    raise ValueError(
                        f"callback must return {n_runs} scores, got shape {scores.shape}"
                    )
                test_steps.append(steps_done)
                test_scores.append(scores)
                best_scores = keep_best(best_q_tables, best_scores, q_tables, scores)
            if progress and steps_done // PROGRESS_EVERY > step // PROGRESS_EVERY:
                bar.update(steps_done - bar.n)
                bar.set_postfix(
                    epsilon=epsilon,
                    best_test=np.max(best_scores) if test_scores else np.nan,
                    refresh=False,
                )
        bar.update(config.n_steps - bar.n)

    ended_runs = np.concatenate(ended_runs) if ended_runs else np.zeros(0, dtype=np.int64)
    per_run = [ended_runs == run for run in range(n_runs)]

    def split(chunks, dtype):
        values = np.concatenate(chunks) if chunks else np.zeros(0, dtype=dtype)
        return [values[mask] for mask in per_run]

    return BatchedResult(
        q_tables=q_tables,
        best_q_tables=best_q_tables if test_scores else q_tables.copy(),
        best_scores=best_scores if test_scores else np.full(n_runs, np.nan),
        episode_returns=split(ended_returns, float),
        episode_lengths=split(ended_lengths, np.int64),
        episode_end_steps=split(ended_steps, np.int64),
        test_steps=np.array(test_steps, dtype=np.int64),
        test_scores=np.array(test_scores, dtype=float).reshape(len(test_steps), n_runs),
    )

"""The tutorial's Q-learning loop on one gymnasium ``Env``: readable first.

The loop mirrors the series' pseudocode line for line::

    initialise Q(s, a) = 0, epsilon, alpha, gamma, the step budget
    s = reset(seed)
    for t in 0 .. n_steps - 1:
        a = random action with probability epsilon(t), else argmax_a Q(s, a) (random ties)
        s', r, terminated, truncated = step(a)
        target = r                                if terminated
                 r + gamma * max_a' Q(s', a')     otherwise (a time limit is not a terminal state)
        Q(s, a) <- Q(s, a) + alpha * (target - Q(s, a))
        s = reset() if the episode ended, else s'

The TD target and the update are written once, on numpy arrays, in :func:`td_target` and
:func:`td_update`; the compiled engine (:mod:`tabq.engine`) runs this same loop as machine
code, and a test holds the two equal bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from tabq.checks import check_discrete_env, check_int
from tabq.config import QLearningConfig
from tabq.evaluation import keep_best
from tabq.policy import greedy_action

__all__ = [
    "TrainResult",
    "q_learning",
    "td_target",
    "td_update",
]

PROGRESS_EVERY = 1_000
"""How often, in steps, the progress bar is redrawn (drawing every step would cost more
than the learning)."""


def td_target(reward, next_max_q, ends_bootstrap, gamma: float):
    """The one-step Q-learning target::

        target = r                                if the episode terminated
        target = r + gamma * max_a' Q(s', a')     otherwise

    Works on Python scalars and on numpy arrays of any matching shape.

    >>> td_target(1.0, 0.5, False, 0.9), td_target(1.0, 0.5, True, 0.9)
    (1.45, 1.0)

    Args:
        reward: the reward r of the transition.
        next_max_q: max over actions of Q(s', .).
        ends_bootstrap: True where s' is terminal (no future return to bootstrap from).
        gamma: the discount factor.
    """
    return reward + gamma * next_max_q * (1.0 - ends_bootstrap)


def td_update(q_value, target, alpha: float):
    """Move Q(s, a) a fraction alpha of the way to the target::

        Q(s, a) <- Q(s, a) + alpha * (target - Q(s, a))

    >>> td_update(0.5, 1.0, 0.1)
    0.55
    """
    return q_value + alpha * (target - q_value)


@dataclass
class TrainResult:
    """What a training run produced."""

    q_table: np.ndarray
    """the final Q-table, shape (n_states, n_actions)."""
    best_q_table: np.ndarray
    """the Q-table that scored best in the periodic tests (the final one if none ran)."""
    best_score: float
    """its test score (NaN if no test ran)."""
    episode_returns: np.ndarray
    """undiscounted return of each finished training episode, in order."""
    episode_lengths: np.ndarray
    """length in steps of each finished training episode."""
    test_steps: np.ndarray
    """the steps at which the callback ran."""
    test_scores: np.ndarray
    """the score it returned at each of them."""


def q_learning(
    env: gym.Env,
    config: QLearningConfig,
    *,
    seed: int,
    callback: Callable[[np.ndarray], float] | None = None,
    progress: bool = True,
) -> TrainResult:
    """Train a Q-table on one env by tabular Q-learning (see the module docstring).

    >>> env = gym.make("FrozenLake-v1", is_slippery=False)
    >>> result = q_learning(env, QLearningConfig(n_steps=2_000), seed=0, progress=False)
    >>> result.q_table.shape
    (16, 4)

    Args:
        env: an env with Discrete observation and action spaces.
        config: the hyperparameters.
        seed: seeds ``env.reset`` once, at the start, and the generator for exploration
            and tie-breaking. The same seed gives the same Q-table, bit for bit.
        callback: called as ``callback(q_table)`` every ``config.callback_freq`` steps; it
            returns a test score, and the best-scoring Q-table is kept (the blog's
            best-checkpoint trick). It must not step ``env``.
        progress: show a tqdm bar with the mean return, epsilon and the best test score.
    """
    n_states, n_actions = check_discrete_env(env)
    if not isinstance(config, QLearningConfig):
        raise TypeError(f"config must be a QLearningConfig, got {type(config).__name__}")
    seed = check_int("seed", seed, 0)
    rng = np.random.default_rng(seed)
    q_table = np.zeros((n_states, n_actions))
    best_q_table, best_score = q_table.copy(), -np.inf
    episode_returns, episode_lengths, test_steps, test_scores = [], [], [], []
    alpha, gamma = config.alpha, config.gamma

    obs, _ = env.reset(seed=seed)
    episode_return, episode_length = 0.0, 0
    with tqdm(total=config.n_steps, disable=not progress, desc="Q-learning", unit="step") as bar:
        for step in range(config.n_steps):
            epsilon = config.epsilon(step)
            # one draw a step, always n_actions + 2 numbers: explore?, which random action,
            # the tie keys; so the compiled engine can replay the same stream
            uniforms = rng.random(n_actions + 2)
            if uniforms[0] < epsilon:
                action = int(uniforms[1] * n_actions)
            else:
                action = int(greedy_action(q_table[obs], uniforms[2:], config.random_ties))

            next_obs, reward, terminated, truncated, _ = env.step(action)

            ends_bootstrap = terminated or (truncated and config.truncation_is_terminal)
            target = td_target(reward, q_table[next_obs].max(), ends_bootstrap, gamma)
            q_table[obs, action] = td_update(q_table[obs, action], target, alpha)

            episode_return += reward
            episode_length += 1
            if terminated or truncated:
                episode_returns.append(episode_return)
                episode_lengths.append(episode_length)
                episode_return, episode_length = 0.0, 0
                obs, _ = env.reset()
            else:
                obs = next_obs

            if callback is not None and (step + 1) % config.callback_freq == 0:
                score = float(callback(q_table))
                test_steps.append(step + 1)
                test_scores.append(score)
                best_score = float(keep_best(best_q_table, best_score, q_table, score))
            if progress and (step + 1) % PROGRESS_EVERY == 0:
                bar.update(PROGRESS_EVERY)
                bar.set_postfix(
                    mean_return=np.mean(episode_returns[-100:]) if episode_returns else np.nan,
                    epsilon=epsilon,
                    best_test=best_score if test_scores else np.nan,
                    refresh=False,
                )
        bar.update(config.n_steps - bar.n)

    return TrainResult(
        q_table=q_table,
        best_q_table=best_q_table if test_scores else q_table.copy(),
        best_score=best_score if test_scores else np.nan,
        episode_returns=np.array(episode_returns, dtype=float),
        episode_lengths=np.array(episode_lengths, dtype=int),
        test_steps=np.array(test_steps, dtype=int),
        test_scores=np.array(test_scores, dtype=float),
    )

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
:func:`td_update`; the batched engine calls the same two functions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from tabq.evaluation import keep_best
from tabq.policy import ExponentialDecay, LinearDecay, greedy_action

__all__ = [
    "QLearningConfig",
    "TrainResult",
    "check_discrete_env",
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


def _require_number(name: str, value, low: float, high: float, low_open: bool) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    above_low = value > low if low_open else value >= low
    if not (above_low and value <= high):
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be in {bracket}{low}, {high}], got {value!r}")


def _require_positive_int(name: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be >= 1, got {value}")


@dataclass(frozen=True)
class QLearningConfig:
    """The hyperparameters of tabular Q-learning. Defaults are the blog's FrozenLake run."""

    alpha: float = 0.1
    """learning rate, in (0, 1]."""
    gamma: float = 0.99
    """discount factor, in [0, 1]."""
    n_steps: int = 100_000
    """environment steps to train for (all episodes together)."""
    epsilon: ExponentialDecay | LinearDecay = field(default_factory=ExponentialDecay)
    """exploration rate as a function of the step."""
    random_ties: bool = True
    """break ties among greedy actions uniformly at random; False takes ``np.argmax``'s
    first tied action (to measure what random tie-breaking is worth)."""
    truncation_is_terminal: bool = False
    """the blog's choice: a time-limit truncation ends the bootstrap like a terminal state.
    False (correct) bootstraps from the state reached when time ran out."""
    callback_freq: int = 5_000
    """steps between two calls of the callback (the periodic greedy test)."""

    def __post_init__(self) -> None:
        _require_number("alpha", self.alpha, 0.0, 1.0, low_open=True)
        _require_number("gamma", self.gamma, 0.0, 1.0, low_open=False)
        _require_positive_int("n_steps", self.n_steps)
        _require_positive_int("callback_freq", self.callback_freq)
        if not isinstance(self.epsilon, (ExponentialDecay, LinearDecay)):
            raise TypeError(
                "epsilon must be an ExponentialDecay or a LinearDecay, "
                f"got {type(self.epsilon).__name__}"
            )
        if not isinstance(self.random_ties, bool):
            raise TypeError(f"random_ties must be a bool, got {self.random_ties!r}")
        if not isinstance(self.truncation_is_terminal, bool):
            raise TypeError(
                f"truncation_is_terminal must be a bool, got {self.truncation_is_terminal!r}"
            )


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


def check_discrete_env(env: gym.Env) -> tuple[int, int]:
    """Check that an env is tabular and return ``(n_states, n_actions)``.

    Raises:
        TypeError: if the observation or action space is not ``gymnasium.spaces.Discrete``,
            naming the wrapper that would make it so.
    """
    fixes = {
        "observation": "gymnasium.wrappers.DiscretizeObservation",
        "action": "gymnasium.wrappers.DiscretizeAction",
    }
    for kind, space in (("observation", env.observation_space), ("action", env.action_space)):
        if not isinstance(space, gym.spaces.Discrete):
            raise TypeError(
                f"tabular Q-learning needs a Discrete {kind} space, got {space}; "
                f"wrap the env in a discretizing wrapper such as {fixes[kind]}"
            )
        if space.start != 0:
            raise ValueError(f"the {kind} space must start at 0, got {space}")
    return int(env.observation_space.n), int(env.action_space.n)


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
    rng = np.random.default_rng(seed)
    q_table = np.zeros((n_states, n_actions))
    best_q_table, best_score = q_table.copy(), -np.inf
    episode_returns, episode_lengths, test_steps, test_scores = [], [], [], []
    alpha, gamma = config.alpha, config.gamma

    obs, _ = env.reset(seed=seed)
    episode_return, episode_length = 0.0, 0
    bar = tqdm(total=config.n_steps, disable=not progress, desc="Q-learning", unit="step")
    for step in range(config.n_steps):
        epsilon = config.epsilon(step)
        # one draw a step, used as tabq.epsilon_greedy_action documents (explore?, which
        # random action, tie keys), so the batched engine can replay the same stream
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
    bar.close()

    return TrainResult(
        q_table=q_table,
        best_q_table=best_q_table if test_scores else q_table.copy(),
        best_score=best_score if test_scores else np.nan,
        episode_returns=np.array(episode_returns, dtype=float),
        episode_lengths=np.array(episode_lengths, dtype=int),
        test_steps=np.array(test_steps, dtype=int),
        test_scores=np.array(test_scores, dtype=float),
    )

"""The tutorial's Q-learning loop on one gymnasium ``Env``: readable first.

The loop mirrors the series' pseudocode line for line::

    initialise Q(s, a) = 0, epsilon, alpha, gamma, the step budget
    s = reset(seed)
    for t in 0 .. n_steps - 1:
        a = random action with probability epsilon(t), else argmax_a Q(s, a) (random ties)
        s', r, terminated, truncated = step(a)
        target = r                                if terminated
                 r + gamma * max_a' Q(s', a')     otherwise (a time limit is not a terminal state)
        Q(s, a) <- Q(s, a) + alpha(t) * (target - Q(s, a))    (alpha, or its schedule)
        s = reset() if the episode ended, else s'

The TD target and the update are written once, on numpy arrays, in :func:`td_target` and
:func:`td_update`; the compiled engine (:mod:`tabq.engine`) runs this same loop as machine
code, and a test holds the two equal bit for bit.

**Q-learning's relatives** (``config.update_rule``) change one thing, the value of the next
state that the target bootstraps from (Sutton and Barto, chapter 6)::

    q-learning       max_a' Q(s', a')
    sarsa            Q(s', a'), a' the action taken next (chosen now, with epsilon(t + 1))
    expected-sarsa   sum_a' pi(a' | s') Q(s', a')
                     = (1 - eps) max_a' Q(s', a') + eps mean_a' Q(s', a'), eps = epsilon(t + 1)
    double-q         Q_B(s', argmax_a' Q_A(s', a')), A and B two tables, a coin picking which
                     one is updated (A) and which evaluates (B); the agent acts on Q_A + Q_B

**Per-state action sets.** Where the env says that state s allows only actions ``0 .. n(s) -
1`` (:func:`tabq.toy_envs.action_counts`), exploration draws its random action among those,
and the greedy action, the max and the expectation of the targets range over them only; the
uniforms drawn each step stay the same (the tie keys of the actions beyond n(s) are drawn and
not read), and the invalid actions' entries stay 0.

**Random numbers.** One seed is split into two independent streams (:mod:`tabq.seeding`): the
env's, ``env.reset(seed=seed)``, and the agent's. Each step the agent's generator draws
``n_actions + 2`` uniforms (explore?, which random action, one tie key per action); double-q
draws ``2 n_actions + 3`` (then the coin, then the tie keys of the target's argmax). SARSA draws
its next action's uniforms at the step that bootstraps from it, unless that step ends the
bootstrap.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from tabq.checks import (
    check_bool,
    check_callback,
    check_discrete_env,
    check_instance,
    check_int,
    check_real,
    check_scores,
    check_table_entries,
)
from tabq.config import UPDATE_RULES, QLearningConfig
from tabq.evaluation import keep_best
from tabq.policy import greedy_action
from tabq.results import TrainResult
from tabq.seeding import agent_generator
from tabq.toy_envs import action_counts

__all__ = [
    "double_q_value",
    "expected_sarsa_value",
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

    Every update rule shares it; they differ in the value of s' they pass as ``next_max_q``
    (see the module docstring). Works on Python scalars and on numpy arrays of any matching
    shape. It checks nothing: it is the arithmetic of every step, and :class:`QLearningConfig`
    checks ``gamma`` once, when it is made.

    >>> td_target(1.0, 0.5, False, 0.9), td_target(1.0, 0.5, True, 0.9)
    (1.45, 1.0)

    Args:
        reward: the reward r of the transition.
        next_max_q: max over actions of Q(s', .) (or the rule's value of s').
        ends_bootstrap: True where s' is terminal (no future return to bootstrap from).
        gamma: the discount factor.
    """
    return reward + gamma * next_max_q * (1.0 - ends_bootstrap)


def expected_sarsa_value(q_row: np.ndarray, epsilon: float) -> float:
    """The value of s' under the epsilon-greedy policy of its Q-values::

        sum_a pi(a | s') Q(s', a) = (1 - epsilon) max_a Q(s', a) + epsilon mean_a Q(s', a)

    (the greedy share goes to the tied maximizers, which all have the max value). The mean
    is summed left to right, as the compiled engine sums it. It checks nothing: it runs
    every step of the scalar loop, whose public boundary checks what feeds it once, or at
    each step for what an env returns (:func:`q_learning` refuses a reward that is not a
    finite real number).

    >>> expected_sarsa_value(np.array([1.0, 0.0, 0.0, 3.0]), 0.5)  # 0.5 * 3 + 0.5 * 1
    2.0
    """
    total = 0.0
    for value in q_row:
        total += float(value)
    return (1.0 - epsilon) * float(q_row.max()) + epsilon * (total / len(q_row))


def double_q_value(q_update_row, q_evaluate_row, keys: np.ndarray, random_ties: bool = True):
    """Double Q-learning's value of s': the updated table picks the action, the other one
    values it::

        Q_B(s', argmax_a Q_A(s', a))      (ties broken by ``keys``, as :func:`greedy_action`)

    With B's noise independent of A's pick, this is an unbiased estimate of the *picked*
    action's value, ``q(s', argmax_a Q_A)``, which is at most ``max_a q(s', a)``: where the
    max of the estimates overestimates the max, this underestimates it (van Hasselt, 2010).

    >>> double_q_value(np.array([0.0, 2.0]), np.array([5.0, -1.0]), np.zeros(2))
    -1.0

    Raises:
        ValueError: if the two rows differ in length (one value per action each).
    """
    if len(q_update_row) != len(q_evaluate_row):
        raise ValueError(
            "the two tables' rows must hold one value per action each, got "
            f"{len(q_update_row)} and {len(q_evaluate_row)}"
        )
    return float(q_evaluate_row[greedy_action(q_update_row, keys, random_ties)])


def td_update(q_value, target, alpha: float):
    """Move Q(s, a) a fraction alpha of the way to the target::

        Q(s, a) <- Q(s, a) + alpha * (target - Q(s, a))

    Like :func:`td_target` it checks nothing (``QLearningConfig`` checks alpha).

    >>> td_update(0.5, 1.0, 0.1)
    0.55
    """
    return q_value + alpha * (target - q_value)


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
        seed: split into two independent streams (:mod:`tabq.seeding`): ``env.reset(seed=seed)``
            once, at the start, and the agent's generator for exploration and tie-breaking.
            The same seed gives the same Q-table, bit for bit.
        callback: called as ``callback(q_table)`` every ``config.callback_freq`` steps; it
            returns a test score (a real number, NaN for none), and the best-scoring Q-table
            is kept (the blog's best-checkpoint trick). It must not step ``env``.
        progress: show a tqdm bar with the mean return, epsilon and the best test score.

    Raises:
        TypeError, ValueError: for a bad argument, a Q-table of more than
            :data:`tabq.bounds.MAX_TABLE_ENTRIES` (before it is allocated), a reward from the
            env that is not a finite real number, or a callback that returns no score.
    """
    n_states, n_actions = check_discrete_env(env)
    check_table_entries(n_states * n_actions)
    check_instance("config", config, QLearningConfig)
    seed = check_int("seed", seed, 0)
    check_callback(callback)
    check_bool("progress", progress)
    rng = agent_generator(seed)  # the env's stream is reset(seed=seed)'s: apart (tabq.seeding)
    rule = config.update_rule
    q_table = np.zeros((n_states, n_actions))
    # double-q's second table; the agent acts on, and reports, the mean of the two
    other_table = np.zeros((n_states, n_actions)) if rule == "double-q" else None
    best_q_table, best_score = q_table.copy(), -np.inf
    episode_returns, episode_lengths, test_steps, test_scores = [], [], [], []
    gamma, random_ties = config.gamma, config.random_ties
    n_uniforms = 2 * n_actions + 3 if rule == "double-q" else n_actions + 2

    def acting_table():
        return q_table if other_table is None else (q_table + other_table) / 2

    counts = action_counts(env)  # each state's action set; None: every action everywhere

    def valid(state):  # the actions state allows: 0 .. valid(state) - 1
        return n_actions if counts is None else int(counts[state])

    def epsilon_greedy(state, q_row, uniforms, epsilon):
        n_valid = valid(state)
        if uniforms[0] < epsilon:
            return int(uniforms[1] * n_valid)
        keys = uniforms[2 : 2 + n_actions]
        return int(greedy_action(q_row[:n_valid], keys[:n_valid], random_ties))

    obs, _ = env.reset(seed=seed)
    next_action = None  # sarsa: the action chosen for this step at the step before
    episode_return, episode_length = 0.0, 0
    with tqdm(
        total=config.n_steps, disable=not progress, desc=UPDATE_RULES[rule], unit="step"
    ) as bar:
        for step in range(config.n_steps):
            epsilon = config.epsilon_at(step)
            # the same uniforms in the same order as the compiled engine draws them
            uniforms = None
            if next_action is None:
                uniforms = rng.random(n_uniforms)
                row = q_table[obs] if other_table is None else q_table[obs] + other_table[obs]
                action = epsilon_greedy(obs, row, uniforms, epsilon)
            else:
                action, next_action = next_action, None

            next_obs, reward, terminated, truncated, _ = env.step(action)
            if not (type(reward) is float and math.isfinite(reward)):  # the fast path first
                reward = check_real(f"the env's reward at step {step}", reward)

            ends_bootstrap = terminated or (truncated and config.truncation_is_terminal)
            updated, n_next = q_table, valid(next_obs)  # the actions s' allows
            if rule == "q-learning":
                next_value = q_table[next_obs, :n_next].max()
            elif rule == "expected-sarsa":
                next_value = expected_sarsa_value(
                    q_table[next_obs, :n_next], config.epsilon_at(step + 1)
                )
            elif rule == "sarsa":
                next_value = 0.0
                if not ends_bootstrap:
                    chosen = epsilon_greedy(
                        next_obs, q_table[next_obs], rng.random(n_uniforms),
                        config.epsilon_at(step + 1),
                    )  # fmt: skip
                    next_value = q_table[next_obs, chosen]
                    next_action = None if truncated else chosen
            else:  # double-q: the coin picks the table to update, the other evaluates
                if uniforms[2 + n_actions] >= 0.5:
                    updated, evaluating = other_table, q_table
                else:
                    evaluating = other_table
                keys = uniforms[3 + n_actions : 3 + n_actions + n_next]
                next_value = double_q_value(
                    updated[next_obs, :n_next], evaluating[next_obs, :n_next], keys, random_ties
                )
            target = td_target(reward, next_value, ends_bootstrap, gamma)
            updated[obs, action] = td_update(updated[obs, action], target, config.alpha_at(step))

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
                table = acting_table()
                score = float(check_scores(callback(table)))
                test_steps.append(step + 1)
                test_scores.append(score)
                best_score = float(keep_best(best_q_table, best_score, table, score))
            if progress and (step + 1) % PROGRESS_EVERY == 0:
                bar.update(PROGRESS_EVERY)
                tested = {"best_test": best_score} if test_scores else {}  # once a test ran
                bar.set_postfix(
                    mean_return=np.mean(episode_returns[-100:]) if episode_returns else np.nan,
                    epsilon=epsilon,
                    **tested,
                    refresh=False,
                )
        bar.update(config.n_steps - bar.n)

    q_table = acting_table()
    return TrainResult(
        q_table=q_table,
        best_q_table=best_q_table if test_scores else q_table.copy(),
        best_score=best_score if test_scores else np.nan,
        episode_returns=np.array(episode_returns, dtype=float),
        episode_lengths=np.array(episode_lengths, dtype=int),
        test_steps=np.array(test_steps, dtype=int),
        test_scores=np.array(test_scores, dtype=float),
    )

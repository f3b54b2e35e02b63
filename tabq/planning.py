"""Exact planning on a toy-text env's transition table ``env.unwrapped.P``.

Value iteration gives the true optimum; exact policy evaluation gives the exact expected
return (for FrozenLake: the success probability) of a Q-table's greedy policy, both within
the env's time limit. They are the ground truth that learned Q-tables are measured against.

A toy-text ``P`` maps ``P[s][a]`` to a list of outcomes ``(probability, next_state, reward,
terminated)``. :func:`tabular_model` turns it into two arrays::

    expected_reward[s, a]   = sum over outcomes of  p * r
    continue_prob[s, a, s'] = sum over outcomes that reach s' and do not terminate of  p

so that one Bellman backup is ``Q = expected_reward + gamma * continue_prob @ V``.

Where the env allows each state only some actions (``n_valid_actions``,
:func:`tabq.toy_envs.action_counts`), ``P[s]`` holds those only, every max and greedy policy
ranges over them, and value iteration gives the others the value -inf. Where it adds Gaussian
noise to a reward (``reward_noise``), ``P`` holds the mean reward, which is all that planning
needs.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from tabq.checks import check_env, check_instance, check_int, check_q_table, check_real
from tabq.toy_envs import action_counts
from tabq.wrappers import time_bucket, time_limit

__all__ = [
    "TabularModel",
    "TransitionArrays",
    "bellman_backup",
    "greedy_policy",
    "exact_greedy_return",
    "exact_greedy_values",
    "optimal_return",
    "policy_values",
    "tabular_model",
    "time_bucket_greedy_return",
    "transition_arrays",
    "value_iteration",
]

PROBABILITY_TOLERANCE = 1e-9
"""How far from 1 the outcome probabilities of one (state, action) may sum."""
CHAIN_BYTES = 4 * 2**20
"""The most bytes of policy chains ``P_pi`` that :func:`policy_values` holds at once: a stack
of policies is evaluated in blocks of at most this much, so that a block's chains stay in the
cache through the horizon's backups (20 Taxi policies at once, 40 MB of chains, took 382 ms;
in blocks of two, 119 ms)."""


@dataclass(frozen=True)
class TabularModel:
    """A finite MDP as arrays (see the module docstring)."""

    expected_reward: np.ndarray
    """r(s, a), shape (n_states, n_actions)."""
    continue_prob: np.ndarray
    """probability of reaching s' without terminating, shape (n_states, n_actions, n_states)."""
    initial_distribution: np.ndarray
    """the distribution of the first state, shape (n_states,)."""
    horizon: int | None
    """the env's time limit in steps, or None for none."""
    n_valid_actions: np.ndarray | None = None
    """state s allows actions 0 .. n_valid_actions[s] - 1, shape (n_states,); None: all."""

    @property
    def action_mask(self) -> np.ndarray | None:
        """Which actions each state allows, bool, shape (n_states, n_actions); None: all."""
        if self.n_valid_actions is None:
            return None
        return np.arange(self.n_actions) < self.n_valid_actions[:, None]

    @property
    def n_states(self) -> int:
        return self.expected_reward.shape[0]

    @property
    def n_actions(self) -> int:
        return self.expected_reward.shape[1]


@dataclass(frozen=True)
class TransitionArrays:
    """An env's transition table ``P`` as arrays, each of shape (n_states, n_actions,
    max_outcomes): outcome ``k`` of ``P[s][a]`` is ``(probabilities[s, a, k],
    next_states[s, a, k], rewards[s, a, k], terminated[s, a, k])``, padded with zero
    probability after the last of its ``n_outcomes[s, a]`` outcomes."""

    probabilities: np.ndarray
    next_states: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    n_outcomes: np.ndarray


def transition_arrays(env: gym.Env) -> TransitionArrays:
    """Read ``env.unwrapped.P`` into :class:`TransitionArrays`, checking it on the way.

    Raises:
        TypeError: if ``env`` is not a gymnasium env.
        ValueError: if the env has no ``P``, or some (state, action)'s outcome
            probabilities do not sum to 1.
    """
    table = getattr(check_env(env).unwrapped, "P", None)
    if not isinstance(table, dict):
        raise ValueError(
            "this needs a toy-text env with a transition table env.unwrapped.P "
            f"(FrozenLake, CliffWalking, Taxi), got {env.unwrapped} without one"
        )
    # the unwrapped env's spaces: a wrapper (time buckets) may enlarge the observed one
    n_states = int(env.unwrapped.observation_space.n)
    n_actions = int(env.unwrapped.action_space.n)
    counts = action_counts(env.unwrapped)  # P[s] holds the actions s allows
    counts = np.full(n_states, n_actions) if counts is None else counts
    n_outcomes = np.array(
        [[len(table[s][a]) if a < counts[s] else 0 for a in range(n_actions)]
         for s in range(n_states)],
        dtype=np.int64,
    )  # fmt: skip
    shape = (n_states, n_actions, int(n_outcomes.max()))
    arrays = TransitionArrays(
        np.zeros(shape),
        np.zeros(shape, dtype=np.int64),
        np.zeros(shape),
        np.zeros(shape, dtype=bool),
        n_outcomes,
    )
    for state in range(n_states):
        for action in range(counts[state]):
            outcomes = table[state][action]
            total = sum(probability for probability, *_ in outcomes)
            if abs(total - 1.0) > PROBABILITY_TOLERANCE:
                raise ValueError(
                    f"transition probabilities of state {state}, action {action} sum to "
                    f"{total}, not 1"
                )
            for k, (probability, next_state, reward, terminated) in enumerate(outcomes):
                arrays.probabilities[state, action, k] = probability
                arrays.next_states[state, action, k] = next_state
                arrays.rewards[state, action, k] = reward
                arrays.terminated[state, action, k] = terminated
    return arrays


def tabular_model(env: gym.Env) -> TabularModel:
    """Read an env's transition table ``env.unwrapped.P`` into a :class:`TabularModel`.

    >>> model = tabular_model(gym.make("FrozenLake-v1"))
    >>> model.continue_prob.shape, model.horizon
    ((16, 4, 16), 100)

    Raises:
        ValueError: if the env has no ``P`` or no initial-state distribution, or some
            (state, action)'s outcome probabilities do not sum to 1.
    """
    arrays = transition_arrays(env)
    n_states, n_actions, _ = arrays.probabilities.shape
    expected_reward = np.sum(arrays.probabilities * arrays.rewards, axis=-1)
    continue_prob = np.zeros((n_states, n_actions, n_states))
    states, actions, _ = np.indices(arrays.probabilities.shape)
    continuing = arrays.probabilities * ~arrays.terminated
    np.add.at(continue_prob, (states, actions, arrays.next_states), continuing)
    initial = getattr(env.unwrapped, "initial_state_distrib", None)
    if initial is None:
        raise ValueError(f"{env.unwrapped} has no initial_state_distrib to start planning from")
    return TabularModel(
        expected_reward=expected_reward,
        continue_prob=continue_prob,
        initial_distribution=np.asarray(initial, dtype=float),
        horizon=time_limit(env),
        n_valid_actions=action_counts(env.unwrapped),
    )


def _check_model(model) -> None:
    check_instance("model", model, TabularModel, "tabq.tabular_model(env) gives one")


def _check_iterations(horizon, tolerance, max_iterations) -> None:
    """At most ``max_iterations`` backups, a horizon's included; a tolerance of at least 0."""
    check_int("max_iterations", max_iterations, 1)
    if horizon is not None:
        check_int("horizon", horizon, 1, max_iterations)
    check_real("tolerance", tolerance, 0.0)


def _masked(model: TabularModel, q_table: np.ndarray) -> np.ndarray:
    """``q_table`` with -inf for the actions the model's states do not allow."""
    mask = model.action_mask
    return q_table if mask is None else np.where(mask, q_table, -np.inf)


def bellman_backup(model: TabularModel, values: np.ndarray, gamma: float) -> np.ndarray:
    """One backup: ``Q(s, a) = r(s, a) + gamma * sum_s' continue_prob(s, a, s') V(s')``.

    ``values`` has shape (n_states,) or, for several value functions at once, (..., n_states);
    the result has shape (..., n_states, n_actions).
    """
    return model.expected_reward + gamma * np.tensordot(
        values, model.continue_prob, axes=([-1], [2])
    )


def value_iteration(
    model: TabularModel,
    gamma: float,
    horizon: int | None = None,
    tolerance: float = 1e-12,
    max_iterations: int = 1_000_000,
) -> np.ndarray:
    """Optimal action values by value iteration, ``V_k(s) = max_a Q_k(s, a)``::

        Q_0 = 0,   Q_k = r + gamma * continue_prob @ max_a Q_{k-1}

    Args:
        model: the MDP.
        gamma: the discount factor, in [0, 1].
        horizon: if given, run exactly this many backups: ``Q_horizon`` is then the optimal
            value with ``horizon`` steps left (the optimum may depend on the time left). If
            None, iterate until no value moves by more than ``tolerance``.
        max_iterations: the most backups, a horizon's included.

    Returns:
        The Q-table, shape (n_states, n_actions), -inf for an action its state does not allow
        (the max ranges over the allowed ones).
    """
    _check_model(model)
    check_real("gamma", gamma, 0.0, 1.0)
    _check_iterations(horizon, tolerance, max_iterations)
    q_table = _masked(model, np.zeros_like(model.expected_reward))
    if horizon is not None:
        for _ in range(horizon):
            q_table = _masked(model, bellman_backup(model, q_table.max(axis=1), gamma))
        return q_table
    for _ in range(max_iterations):
        new_q_table = _masked(model, bellman_backup(model, q_table.max(axis=1), gamma))
        allowed = ... if model.action_mask is None else model.action_mask
        if np.max(np.abs(new_q_table[allowed] - q_table[allowed])) <= tolerance:
            return new_q_table
        q_table = new_q_table
    raise ValueError(f"value iteration did not converge in {max_iterations} iterations")


def optimal_return(model: TabularModel, gamma: float = 1.0) -> float:
    """The best expected return from the initial state within the model's time limit.

    With the time limit as a horizon, the optimum is over all (time-dependent) policies.

    >>> round(optimal_return(tabular_model(gym.make("FrozenLake-v1"))), 4)
    0.7442
    """
    _check_model(model)
    q_table = value_iteration(model, gamma, horizon=model.horizon)
    return float(model.initial_distribution @ q_table.max(axis=1))


def greedy_policy(q_table: np.ndarray) -> np.ndarray:
    """The greedy policy of a Q-table as action probabilities, uniform over tied actions::

        pi(a | s) = 1 / |argmax_b Q(s, b)|  if a is a maximizer, else 0

    This is exactly the policy that :func:`tabq.policy.greedy_action` samples from. Works on
    one table (n_states, n_actions) and on a stack (..., n_states, n_actions).

    Raises:
        TypeError, ValueError: if ``q_table`` is not a finite table or stack of them.
    """
    check_q_table(q_table, stacked=None)
    return _greedy_policy(q_table)


def _greedy_policy(q_table: np.ndarray) -> np.ndarray:
    """:func:`greedy_policy` of a Q-table its caller has checked."""
    is_best = q_table == q_table.max(axis=-1, keepdims=True)
    return is_best / is_best.sum(axis=-1, keepdims=True)


def policy_values(
    model: TabularModel,
    policy: np.ndarray,
    gamma: float = 1.0,
    horizon: int | None = None,
    tolerance: float = 1e-12,
    max_iterations: int = 1_000_000,
) -> np.ndarray:
    """Exact state values of a stationary policy, ``V(s) = sum_a pi(a|s) Q(s, a)``, on the
    policy's own chain (its rewards and transitions averaged over its actions once)::

        r_pi(s) = sum_a pi(a|s) r(s, a),   P_pi(s, s') = sum_a pi(a|s) continue_prob(s, a, s')
        V_0 = 0,   V_k = r_pi + gamma * P_pi @ V_{k-1}

    Args:
        model: the MDP.
        policy: action probabilities, shape (n_states, n_actions) with rows summing to 1, or
            a stack of policies (..., n_states, n_actions), evaluated together in blocks of
            at most :data:`CHAIN_BYTES` of chains, each policy to its own convergence: its
            values are those it has alone, bit for bit.
        gamma: the discount factor.
        horizon: if given, exactly this many steps (``V_horizon``: the expected return of an
            episode cut off after ``horizon`` steps). If None, iterate to convergence.

    Returns:
        The values, shape (..., n_states).
    """
    check_real("gamma", gamma, 0.0, 1.0)
    _check_iterations(horizon, tolerance, max_iterations)
    policies = policy.reshape(-1, *policy.shape[-2:])
    per_block = max(1, CHAIN_BYTES // (8 * model.n_states**2))
    blocks = [
        _chain_values(model, policies[first : first + per_block], gamma, horizon, tolerance,
                      max_iterations)
        for first in range(0, len(policies), per_block)
    ]  # fmt: skip
    return np.concatenate(blocks).reshape(policy.shape[:-1])


def _chain_values(model, policy, gamma, horizon, tolerance, max_iterations) -> np.ndarray:
    """:func:`policy_values` of a stack of policies (n, n_states, n_actions), all at once."""
    reward = np.sum(policy * model.expected_reward, axis=-1)
    transition = np.einsum("...sa,sat->...st", policy, model.continue_prob)
    values = np.zeros(policy.shape[:-1])
    if horizon is not None:
        for _ in range(horizon):
            values = reward + gamma * (transition @ values[..., None])[..., 0]
        return values
    active = np.arange(len(values))  # the policies still iterating; each stops on its own
    for _ in range(max_iterations):
        new_values = reward[active] + gamma * (transition[active] @ values[active, :, None])[..., 0]
        converged = np.max(np.abs(new_values - values[active]), axis=-1) <= tolerance
        values[active] = new_values
        active = active[~converged]
        if active.size == 0:
            return values
    raise ValueError(f"policy evaluation did not converge in {max_iterations} iterations")


def start_value(model: TabularModel, values: np.ndarray):
    """The expected value at the start, ``sum_s initial(s) V(s)``, of each set of values in a
    stack (..., n_states). Summed row by row (not a matrix product, whose summation order
    depends on the rows beside it), so each table's score is the same alone or in a stack."""
    return np.sum(values * model.initial_distribution, axis=-1)


def exact_greedy_values(model: TabularModel, q_table: np.ndarray, gamma: float = 1.0):
    """The exact expected return of a Q-table's greedy policy from each state, within the
    model's time limit H (the episode starting there)::

        V_0 = 0,   V_k(s) = sum_a pi(a|s) [r(s, a) + gamma sum_s' p(s, a, s') V_{k-1}(s')]

    (``p`` the model's ``continue_prob``), with pi the greedy policy, uniform over tied
    actions (:func:`greedy_policy`), over the actions each state allows; ``V_H`` is returned,
    or the converged values if the model has no time limit. Beside the optimum from each
    state, ``value_iteration(model, gamma, horizon=H).max(axis=1)``, it shows from which
    states a greedy policy falls short.

    >>> model = tabular_model(gym.make("FrozenLake-v1", is_slippery=False))
    >>> q_table = np.zeros((16, 4))
    >>> q_table[14, 2] = 1.0  # right, from beside the goal into it; elsewhere all tied
    >>> float(exact_greedy_values(model, q_table)[14])
    1.0

    Given a stack of Q-tables (..., n_states, n_actions), evaluates them all at once and
    returns values of shape (..., n_states).

    Raises:
        TypeError: if ``model`` is not a :class:`TabularModel`.
        ValueError: if the Q-table's shape does not match the model, it holds NaN, or
            ``gamma`` is not in [0, 1].
    """
    _check_model(model)
    check_q_table(q_table, (model.n_states, model.n_actions), stacked=None, fits="this model")
    policy = _greedy_policy(_masked(model, q_table))  # among the actions each state allows
    return policy_values(model, policy, gamma, horizon=model.horizon)


def exact_greedy_return(model: TabularModel, q_table: np.ndarray, gamma: float = 1.0):
    """The exact expected return of a Q-table's greedy policy, from the initial state and
    within the model's time limit: :func:`exact_greedy_values` weighted by the initial
    distribution. On FrozenLake this is the success probability.

    Given a stack of Q-tables (..., n_states, n_actions), evaluates them all at once and
    returns an array of shape (...,); given one table, a float.

    Raises:
        ValueError: if the Q-table's shape does not match the model, or it holds NaN.
    """
    returns = start_value(model, exact_greedy_values(model, q_table, gamma))
    return float(returns) if q_table.ndim == 2 else returns


def time_bucket_greedy_return(
    model: TabularModel, q_table: np.ndarray, n_buckets: int, gamma: float = 1.0
):
    """The exact expected return of a time-aware Q-table's greedy policy (see
    :class:`tabq.wrappers.TimeBuckets`): at step t it acts greedily on the rows of its
    time bucket, ``Q[s * n_buckets + bucket(t)]``. By backward induction over the horizon H::

        V_H = 0,   V_t = sum_a pi_t(a | .) * (r + gamma * continue_prob @ V_{t+1})

    Works on one table (n_states * n_buckets, n_actions) or a stack of them.
    """
    _check_model(model)
    if model.horizon is None:
        raise ValueError("a time-aware policy needs a model with a time limit")
    check_int("n_buckets", n_buckets, 1, model.horizon)
    shape = (model.n_states * n_buckets, model.n_actions)
    check_q_table(q_table, shape, stacked=None, fits=f"{n_buckets} time buckets")
    check_real("gamma", gamma, 0.0, 1.0)
    stacked = q_table.reshape(*q_table.shape[:-2], model.n_states, n_buckets, model.n_actions)
    if model.action_mask is not None:  # each state's action set, in each of its buckets
        stacked = np.where(model.action_mask[:, None], stacked, -np.inf)
    policies = _greedy_policy(np.moveaxis(stacked, -2, 0))  # (n_buckets, ..., S, A)
    values = np.zeros(policies.shape[1:-1])
    for step in reversed(range(model.horizon)):
        bucket = int(time_bucket(step, model.horizon, n_buckets))
        values = np.sum(policies[bucket] * bellman_backup(model, values, gamma), axis=-1)
    returns = start_value(model, values)
    return float(returns) if q_table.ndim == 2 else returns

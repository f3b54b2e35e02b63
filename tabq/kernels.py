"""The compiled kernels of the engine (:mod:`tabq.engine`): the tutorial's Q-learning loop,
compiled with numba, over env dynamics held as arrays.

:func:`tabq.q_learning` steps a gymnasium env from Python. Here the same loop runs as
machine code: a toy-text env is its transition table ``P`` as arrays, Pendulum-v1 is its
equations, and the run's wrappers (angle features, bins, the torque set, time buckets) are
compiled functions. It is exact Q-learning, every env step followed by its own update::

    a      = random action with probability epsilon(t), else argmax_a Q(s, a) (random ties)
    s', r  = step(s, a)
    target = r                              if terminated (or truncated, with the blog's option)
             r + gamma * max_a' Q(s', a')   otherwise
    Q(s, a) <- Q(s, a) + alpha(t) * (target - Q(s, a))    (alpha, or its schedule)

**The update rules.** ``rule`` 0 is Q-learning; 1 SARSA, 2 Expected SARSA and 3 Double
Q-learning change only the value of s' the target bootstraps from (one function each below:
:func:`_max`, the next action's value, :func:`_expected_value`, :func:`_double_q_value`),
exactly as :func:`tabq.q_learning` does for ``config.update_rule``.

**The same random numbers.** A run's exploration and ties come from the agent's generator of its
seed (:func:`tabq.seeding.agent_generator`), ``n_actions + 2`` uniforms a step as in the scalar
loop; an env's transitions and resets from its own generator, seeded as ``env.reset(seed=...)``
seeds gymnasium's, a stream apart from the agent's. Both are numpy's PCG64, stepped in compiled
code (:mod:`tabq.pcg64`). So one env per run reproduces ``tabq.q_learning`` on gymnasium's own
env, bit for bit. The loop draws only the uniforms it reads (a state without tied actions needs
no tie keys) and skips the rest with PCG64's jump-ahead, so its generator stays in step with the
scalar loop's.

**Envs and runs.** With ``E`` envs per run, step ``t`` of a run is taken by its env ``t mod E``
and updates the table at once: exact Q-learning on the merged stream of experience. Env 0 is
seeded with the run's seed, env ``j >= 1`` with child ``j`` of ``SeedSequence(seed)`` (child 0
is the agent's, :func:`tabq.seeding.env_generators`). ``R`` runs (seeds) train in parallel on
the cores: Python threads, each stepping a block of runs in a compiled call that holds no lock;
each run's table depends on its own seed alone. (numba's ``prange`` ran as fast, but its
compiler passes took two thirds of a first call's 22 s.)

**One loop per rule and kind of env.** ``TRAIN_STEPS[rule, kind]`` is the loop compiled for
one update rule and one of ``ENV_KINDS``, both constants that numba resolves before it
compiles, so each loop holds its own code only, and the evaluation loops likewise. A first
call on a fresh cache compiles one loop; a later process loads it from the cache
(``benchmarks/compile_cost.py`` measures both).
"""

from __future__ import annotations

import hashlib
from collections import namedtuple
from pathlib import Path

import numpy as np
from numba import types
from numba.extending import intrinsic

from tabq import pcg64
from tabq.compiling import cached_njit
from tabq.pcg64 import as_generator, next_uniform, skip, skip_map, store_generator
from tabq.policy import ExponentialDecay
from tabq.toy_envs import standard_normal

__all__ = [
    "PENDULUM_STATE_SIZE",
    "RULE_CODES",
    "ENV_KINDS",
    "EnvStates",
    "PendulumModel",
    "TableModel",
    "BLOG_TEST_STEPS",
    "GREEDY_EPISODES",
    "TRAIN_STEPS",
    "env_kind",
]

RULE_CODES = {"q-learning": 0, "sarsa": 1, "expected-sarsa": 2, "double-q": 3}
"""The compiled loop's code for each ``QLearningConfig.update_rule``."""

_COMMON_FIELDS = [
    "n_states",  # int: the observed states, time buckets included
    "n_actions",  # int
    "max_episode_steps",  # int: the time limit
    "time_buckets",  # int: 0 for none, else obs * time_buckets + bucket
]

TableModel = namedtuple(
    "TableModel",
    [
        *_COMMON_FIELDS,
        # outcome k of (s, a), its cumulative probability; the first state's
        "cumulative",  # (S, A, K) float64
        "n_outcomes",  # (S, A) int64
        "next_states",  # (S, A, K) int64
        "rewards",  # (S, A, K) float64
        "terminated",  # (S, A, K) bool
        "initial_cumulative",  # (S,) float64
        # per-state action sets and reward noise (tabq.toy_envs): read only by the loops of
        # the kind "table, action sets and noise"
        "n_valid_actions",  # (S,) int64, time buckets included: state s allows 0 .. n - 1
        "reward_noise",  # (S, A) float64: the standard deviation of (s, a)'s Gaussian noise
    ],
)
"""A toy-text env as the compiled loop steps it: its transition table ``P`` as arrays, read
off the gymnasium env by :func:`tabq.engine.env_model`."""

PendulumModel = namedtuple(
    "PendulumModel",
    [
        *_COMMON_FIELDS,
        # gymnasium's constants, the wrappers
        "gravity_term",  # float64: 3 g / (2 l)
        "angle_features",  # bool
        "bins_low",  # (D,) float64
        "bins_high",  # (D,) float64
        "bins_scale",  # (D,) float64
        "bins_last",  # (D,) int64
        "bins_strides",  # (D,) int64
        "torque_costs",  # (A,) float64: each torque's 0.001 u^2, in gymnasium's float32
        "torque_accelerations",  # (A,) float64: its 3 / (m l^2) u, in float32 too
        "two",  # float64 2.0, held as data (see _square)
    ],
)
"""Pendulum-v1 and its wrappers as the compiled loop steps them, read off the gymnasium env
by :func:`tabq.engine.env_model`."""

_DT = 0.05  # Pendulum-v1's time step and maximal speed
_MAX_SPEED = 8.0

# Every compiled function here counts no references (``_nrt=False``, see :func:`train_steps`).
# Numba inlines (``inline="always"``) those that take the model, the loop's tuples or its
# state apart; the small ones on scalars and rows are calls, which numba compiles once and LLVM
# inlines into the loops (``_max``, ``_tied_argmax``, ``_bin_of``, ``_angle_velocity_bins``,
# and the generator's ``next_uniform``): on fresh caches Pendulum's loop compiled in 4.3 s
# with those five calls (benchmarks/compile_cost.py), in 4.7 s with the first two and
# ``next_uniform`` inlined by numba, and FrozenLake8x8's step took 30.2 ns against 31.7.
# Those a step does not run every time are calls (they compile once instead of at every site).


@cached_njit(_nrt=False)
def _max(q_row):
    """max_a Q(s, a), as a loop (no temporary array)."""
    best = q_row[0]
    for value in q_row[1:]:
        best = max(best, value)
    return best


@cached_njit(_nrt=False)  # a call: one rule reads it
def _expected_value(q_row, epsilon):
    """Expected SARSA's value of s', ``(1 - eps) max_a Q(s', a) + eps mean_a Q(s', a)``, the
    mean summed left to right (as :func:`tabq.learner.expected_sarsa_value`)."""
    total = 0.0
    for value in q_row:
        total += value
    return (1.0 - epsilon) * _max(q_row) + epsilon * (total / q_row.size)


@cached_njit(_nrt=False)  # a call: one rule reads it
def _double_q_value(q_update_row, q_evaluate_row, rng, random_ties, skip_keys):
    """(Double Q-learning's value of s', ``Q_B(s', argmax_a Q_A(s', a))``, its tie keys the
    next ``n_actions`` uniforms of ``rng``; ``rng`` stepped past them)."""
    action, rng = _greedy_drawing(q_update_row, rng, random_ties, skip_keys)
    return q_evaluate_row[action], rng


@cached_njit(_nrt=False)
def _tied_argmax(q_row, random_ties):
    """(the first maximizer of ``q_row``, np.argmax's choice; whether random ties have a tie
    to break)."""
    best, best_value, tied = 0, q_row[0], False
    for action in range(1, q_row.size):
        value = q_row[action]
        greater = value > best_value
        tied = (tied and not greater) or value == best_value
        best = action if greater else best
        best_value = value if greater else best_value
    return best, tied and random_ties


@cached_njit(_nrt=False)  # a call: it runs only on ties
def _drawn_ties(q_row, rng):
    """(argmax of ``q_row``, among ties the action with the largest of the next ``n_actions``
    uniforms of ``rng``, its tie keys (np.lexsort's choice, as :func:`tabq.greedy_action`);
    ``rng`` stepped past them)."""
    best, best_key = 0, 0.0
    for action in range(q_row.size):
        key, rng = next_uniform(rng)
        greater, tied = q_row[action] > q_row[best], q_row[action] == q_row[best]
        if action == 0 or greater or (tied and key >= best_key):
            best, best_key = action, key
    return best, rng


@cached_njit(_nrt=False)
def _greedy_drawing(q_row, rng, random_ties, skip_keys):
    """(:func:`_drawn_ties`'s action, ``rng`` stepped past its ``n_actions`` uniforms): they
    are drawn only if there is a tie to break, else skipped by ``skip_keys`` (their
    :func:`skip_map`); the generator ends in the same state either way."""
    best, tied = _tied_argmax(q_row, random_ties)
    if not tied:
        return best, skip(rng, skip_keys)
    return _drawn_ties(q_row, rng)


@cached_njit(inline="always")
def _epsilon_greedy(q_row, rng, explore, random_ties, skips):
    """(ε-greedy's action on ``n_actions + 2`` uniforms of ``rng``, as :func:`tabq.q_learning`
    reads its own; ``rng`` stepped past them): the caller drew the first and decided
    ``explore`` (it is below epsilon); a uniformly random action if so (the second uniform
    picks it), else :func:`_drawn_ties` with the rest as tie keys. Unread uniforms are skipped:
    ``skips`` holds the skip maps of ``n_actions`` and of ``n_actions + 1`` uniforms."""
    skip_keys, skip_all = skips
    if explore:
        u, rng = next_uniform(rng)
        return int(u * q_row.size), skip(rng, skip_keys)
    best, tied = _tied_argmax(q_row, random_ties)
    if not tied:
        return best, skip(rng, skip_all)
    _, rng = next_uniform(rng)  # the random action's uniform, unread
    return _drawn_ties(q_row, rng)


# Per-state action sets (the kind "table, action sets and noise"): state s allows actions
# 0 .. n - 1. A step draws the same uniforms as without them (n_actions tie keys, read or not),
# as tabq.q_learning does, and every choice and target reads the first n entries of a row.


@cached_njit(_nrt=False)
def _discard(rng, n):
    """``rng`` stepped past ``n`` uniforms."""
    for _ in range(n):
        _, rng = next_uniform(rng)
    return rng


@cached_njit(_nrt=False)
def _valid_greedy_drawing(q_row, n_valid, rng, random_ties, skip_keys):
    """:func:`_greedy_drawing` among the first ``n_valid`` actions, ``rng`` stepped past all
    ``n_actions`` tie keys."""
    best, tied = _tied_argmax(q_row[:n_valid], random_ties)
    if not tied:
        return best, skip(rng, skip_keys)
    best, rng = _drawn_ties(q_row[:n_valid], rng)
    return best, _discard(rng, q_row.size - n_valid)


@cached_njit(_nrt=False)
def _valid_epsilon_greedy(q_row, n_valid, rng, explore, random_ties, skips):
    """:func:`_epsilon_greedy` among the first ``n_valid`` actions: the random action is
    ``int(u * n_valid)``."""
    u, rng = next_uniform(rng)
    if explore:
        return int(u * n_valid), skip(rng, skips[0])
    return _valid_greedy_drawing(q_row, n_valid, rng, random_ties, skips[0])


@cached_njit(_nrt=False)
def _valid_sarsa_action(q_row, n_valid, rng, step, schedule, bracket, random_ties, skips):
    """:func:`_sarsa_action` among the first ``n_valid`` actions."""
    u, rng = next_uniform(rng)
    explore = _below_epsilon(u, step, schedule, bracket)
    return _valid_epsilon_greedy(q_row, n_valid, rng, explore, random_ties, skips)


_standard_normal = cached_njit(_nrt=False)(standard_normal)
""":func:`tabq.toy_envs.standard_normal` compiled: the same libm log and cos."""


@cached_njit(inline="always")
def _categorical(cumulative, n_outcomes, u):
    """gymnasium's ``categorical_sample``: the first outcome whose cumulative probability
    exceeds ``u`` (0 if none does)."""
    below = 0
    for k in range(n_outcomes):
        below += cumulative[k] <= u
    return below if below < n_outcomes else 0


PENDULUM_STATE_SIZE = 4
"""A pendulum's ``state_real``: theta, theta_dot, and of theta its float64 sine (the next
step's dynamics read it) and ``normalize(theta)`` (the next step's cost reads it)."""

_ANGLE_SLACK = 1e-5
"""A bound on ``|atan2f(float32 sin theta, float32 cos theta) - normalize(theta)|`` away from
+-pi (the float32 roundings and atan2f's error come to under 1e-6)."""


@intrinsic
def _fused_multiply_add(typing_context, x, y, z):
    """``x * y + z`` with a single rounding (LLVM's fma)."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return signature, codegen


@cached_njit(_nrt=False)
def _square(x, two):
    """``x ** 2`` as numpy computes it for a float64 scalar: libm's ``pow(x, 2)``, which is not
    always ``x * x``. glibc's pow is within 0.54 ulp of the exact square: before its final
    rounding within 0.04 ulp, so it returns the correctly rounded ``x * x`` unless the exact
    square lies within 0.04 ulp of a rounding midpoint. The residual ``x^2 - x * x`` is exact
    with an fma: when ``x * x + 1.15 residual`` rounds back to ``x * x``, the residual is under
    0.435 ulp, the square at least 0.065 ulp from a midpoint, and the answer ``x * x``; else
    (one square in eight) pow decides. ``two`` is 2.0 held as data, so that the compiler
    keeps the pow call instead of turning it into ``x * x``."""
    product = x * x
    residual = _fused_multiply_add(x, x, -product)
    if product > 1e-270 and product + 1.15 * residual == product:  # (a normal residual)
        return product
    return x**two


@cached_njit(_nrt=False)
def _normalize(theta):
    """Pendulum's ``angle_normalize``, ``((theta + pi) % (2 pi)) - pi`` with numpy's float
    ``%`` (fmod, then plus 2 pi for a negative remainder). For ``theta + pi`` in (-2 pi, 4 pi)
    (every step of an episode that has not spun round twice) fmod's exact remainder is one
    exact subtraction of 2 pi, or none, so the call is skipped."""
    shifted = theta + np.pi
    two_pi = 2 * np.pi
    if 0.0 <= shifted < two_pi:
        remainder = shifted
    elif two_pi <= shifted < 2 * two_pi:
        remainder = shifted - two_pi  # exact (Sterbenz), as fmod's
    elif -two_pi < shifted < 0.0:
        remainder = shifted + two_pi  # fmod gives shifted itself, then numpy adds 2 pi
    else:
        remainder = shifted % two_pi
    return remainder - np.pi


@cached_njit(_nrt=False)  # a call on scalars, which LLVM inlines: compiled once
def _bin_of(x, low, high, scale, last):
    """Bin of ``x`` in ``[low, high]`` cut in ``last + 1`` bins (``scale = bins / (high -
    low)``, as ``tabq.wrappers.bin_indices``): clip to the box, then ``floor((x - low) *
    scale)``, the top edge in the last bin. It never decreases as ``x`` grows."""
    position = np.floor((min(max(x, low), high) - low) * scale)
    return np.int64(min(position, last))


@cached_njit(inline="always")
def _bin(model, d, x):
    """Bin of ``x`` along dimension ``d`` of the model's box (a first call of the Pendulum
    loop: 0.4 s less than with the arithmetic inlined at its seven sites, the step's time the
    same)."""
    d_low, d_high, d_scale = model.bins_low[d], model.bins_high[d], model.bins_scale[d]
    return _bin_of(x, d_low, d_high, d_scale, model.bins_last[d])


@cached_njit(inline="always")
def _angle_bin(model, state_real):
    """Bin of the angle feature ``float32(atan2f(float32 sin, float32 cos))`` of the state's
    theta. That feature lies within ``_ANGLE_SLACK`` of ``normalize(theta)``, and the bin
    never decreases with its argument, so when the bins of both ends of that interval agree
    (away from +-pi) the bin is theirs; else (one step in thousands) atan2f decides."""
    normalized = state_real[3]
    if abs(normalized) < np.pi - _ANGLE_SLACK:
        low = _bin(model, 0, normalized - _ANGLE_SLACK)
        if low == _bin(model, 0, normalized + _ANGLE_SLACK):
            return low
    sin, cos = np.float32(state_real[2]), np.float32(np.cos(state_real[0]))
    return _bin(model, 0, np.float64(np.float32(np.arctan2(sin, cos))))


@cached_njit(_nrt=False)  # a call, which LLVM inlines: compiled once
def _angle_velocity_bins(model, state_real):
    """The flat bin index of the observation's (angle, velocity) features."""
    velocity = np.float64(np.float32(state_real[1]))
    return (
        _angle_bin(model, state_real) * model.bins_strides[0]
        + _bin(model, 1, velocity) * model.bins_strides[1]
    )


@cached_njit(_nrt=False)  # a call
def _cos_sin_velocity_bins(model, state_real):
    """The flat bin index of the observation itself, (cos theta, sin theta, velocity)."""
    cos, sin = np.float32(np.cos(state_real[0])), np.float32(state_real[2])
    velocity = np.float32(state_real[1])
    return (
        _bin(model, 0, np.float64(cos)) * model.bins_strides[0]
        + _bin(model, 1, np.float64(sin)) * model.bins_strides[1]
        + _bin(model, 2, np.float64(velocity)) * model.bins_strides[2]
    )


@cached_njit(inline="always")
def _pendulum_obs(model, state_real, angle_features):
    """Pendulum's float32 observation of ``state_real`` (see ``PENDULUM_STATE_SIZE``), through
    the wrappers, as a flat bin index; it first stores the sine and normalized angle of the
    state's theta, which the next step needs. ``angle_features``, a constant of the calling
    loop, picks the features at compile time (a first call of the angle features' loop: 0.5 s
    less than with both kinds of features in it)."""
    theta = state_real[0]
    state_real[2] = np.sin(theta)
    state_real[3] = _normalize(theta)
    if angle_features:
        return _angle_velocity_bins(model, state_real)
    return _cos_sin_velocity_bins(model, state_real)


@cached_njit(inline="always")
def _with_time(model, obs, elapsed):
    if model.time_buckets == 0:
        return obs
    bucket = min(model.time_buckets - 1, elapsed * model.time_buckets // model.max_episode_steps)
    return obs * model.time_buckets + bucket


ENV_KINDS = (
    "table",
    "table, action sets and noise",
    "pendulum, angle features",
    "pendulum, (cos, sin)",
)
"""The kinds of env each loop is compiled for: a :class:`TableModel` (with per-state action sets
or reward noise, the second kind), a :class:`PendulumModel` seen through its angle features,
or through its own observation."""


def env_kind(model) -> str:
    """The kind of env (of ``ENV_KINDS``) ``model`` is."""
    if isinstance(model, TableModel):
        plain = np.all(model.n_valid_actions == model.n_actions) and not model.reward_noise.any()
        return "table" if plain else "table, action sets and noise"
    return "pendulum, angle features" if model.angle_features else "pendulum, (cos, sin)"


# The env's reset and step, for each kind of env: the loops choose by constants of their
# closure (``pendulum``, ``angle_features``), which numba resolves before it compiles, so that
# a toy-text loop holds no pendulum code (with both in one loop the toy-text steps took 44%
# longer: 65.8 against 45.7 ns), and none compiles the others' (dispatching on the model's
# type instead cost the FrozenLake8x8 loop's first call 0.6 s more; a function holding the
# branch, inlined, 0.4 s). Each reset has one site in the training loop: an env whose episode
# ended starts the next one with its next step (with a reset at both ends of an episode, 0.4 s
# more).


@cached_njit(inline="always")
def _table_reset(model, rng):
    """A toy-text env's first state of an episode, on one uniform of ``rng``: (the state, which
    is its raw observation; ``rng`` stepped)."""
    u, rng = next_uniform(rng)
    return _categorical(model.initial_cumulative, model.initial_cumulative.size, u), rng


@cached_njit(inline="always")
def _pendulum_reset(model, rng, state_real, angle_features):
    """Pendulum-v1's reset on two uniforms of ``rng``, theta in [-pi, pi) and theta_dot in
    [-1, 1), into ``state_real``: (its raw observation, ``rng`` stepped)."""
    u_theta, rng = next_uniform(rng)
    u_theta_dot, rng = next_uniform(rng)
    state_real[0] = -np.pi + 2.0 * np.pi * u_theta
    state_real[1] = -1.0 + 2.0 * u_theta_dot
    return _pendulum_obs(model, state_real, angle_features), rng


@cached_njit(inline="always")
def _table_step(model, rng, state, action, noisy):
    """One step of a toy-text env from ``state``: (next state, reward, terminated, ``rng``
    stepped), outcome k of ``P[s][a]`` sampled with one uniform (see :func:`_categorical`);
    if ``noisy`` (a constant of the calling loop) and (s, a) has reward noise, two more
    uniforms draw it (:func:`tabq.toy_envs.standard_normal`), as the env does."""
    u, rng = next_uniform(rng)
    k = _categorical(model.cumulative[state, action], model.n_outcomes[state, action], u)
    outcome = (state, action, k)
    reward = model.rewards[outcome]
    if noisy:
        noise = model.reward_noise[state, action]
        if noise > 0:
            u1, rng = next_uniform(rng)
            u2, rng = next_uniform(rng)
            reward = reward + noise * _standard_normal(u1, u2)
    return model.next_states[outcome], reward, model.terminated[outcome], rng


@cached_njit(inline="always")
def _pendulum_step(model, state_real, action, angle_features):
    """One step of Pendulum-v1 in place, gymnasium's ``PendulumEnv.step``::

        u          = clip(torque, -2, 2)      (its terms in u are tabulated, see env_model)
        reward     = -(normalize(theta)^2 + 0.1 * theta_dot^2 + 0.001 * u^2)
        theta_dot' = clip(theta_dot + (3 g / (2 l) sin(theta) + 3 / (m l^2) u) dt, -8, 8)
        theta'     = theta + theta_dot' dt

    returns (raw next observation, reward, terminated (never)); it draws no random number."""
    theta, theta_dot = state_real[0], state_real[1]
    costs = (
        _square(state_real[3], model.two)  # normalize(theta)^2
        + 0.1 * _square(theta_dot, model.two)
        + model.torque_costs[action]
    )
    acceleration = model.gravity_term * state_real[2] + model.torque_accelerations[action]
    new_theta_dot = min(max(theta_dot + acceleration * _DT, -_MAX_SPEED), _MAX_SPEED)
    state_real[0] = theta + new_theta_dot * _DT
    state_real[1] = new_theta_dot
    return _pendulum_obs(model, state_real, angle_features), -costs, False


_EXPONENTIAL = ExponentialDecay.code
"""The compiled form's code of :class:`tabq.ExponentialDecay` (a constant to numba)."""


@cached_njit(_nrt=False)
def _scheduled(step, schedule):
    """A rate of :mod:`tabq.policy` (epsilon's, or alpha's) at ``step``, in its compiled form
    (:meth:`tabq.policy.Schedule.compiled`, :func:`tabq.policy.compiled_rate`): ``schedule =
    (code, start, parameter, floor, floor_step)``, ExponentialDecay's code (parameter: factor)
    or LinearDecay's (parameter: n_steps), in the same floating-point operations as theirs;
    from ``floor_step`` on (where the schedule has reached its floor) just the floor."""
    code, start, parameter, floor, floor_step = schedule
    if step >= floor_step:
        return floor
    if code == _EXPONENTIAL:
        return max(floor, start * parameter ** np.float64(step))
    return max(floor, start - (start - floor) * np.float64(step) / parameter)


_BRACKET_STEPS = 1024
"""The steps over which :func:`_epsilon_bracket` bounds epsilon."""


@cached_njit(inline="always")
def _epsilon_bracket(step, schedule):
    """Bounds on epsilon over steps ``step .. step + _BRACKET_STEPS``: a schedule never rises,
    so its values at the two ends, each widened by a relative 1e-12 against rounding."""
    low = _scheduled(step + _BRACKET_STEPS, schedule) * (1.0 - 1e-12)
    return low, _scheduled(step, schedule) * (1.0 + 1e-12)


@cached_njit(inline="always")
def _below_epsilon(u, step, schedule, bracket):
    """``u < epsilon(step)``, decided by the bracket when ``u`` falls outside it (an
    exponential schedule's ``factor ** step`` costs more than the rest of a step), else by
    epsilon itself."""
    low, high = bracket
    if u < low:
        return True
    if u >= high:
        return False
    return u < _scheduled(step, schedule)


@cached_njit(_nrt=False)  # a call: one rule reads it
def _sarsa_action(q_row, rng, step, schedule, bracket, random_ties, skips):
    """(SARSA's next action, ``rng`` stepped): the epsilon-greedy choice of step ``step`` in
    s', drawn now, as :func:`tabq.q_learning` draws it, for the target to read its value."""
    u, rng = next_uniform(rng)
    explore = _below_epsilon(u, step, schedule, bracket)
    return _epsilon_greedy(q_row, rng, explore, random_ties, skips)


EnvStates = namedtuple(
    "EnvStates",
    [
        # each env j of run r at [r, j]
        "obs",  # (R, E) int64: its observation, time bucket included; -1: to start an episode
        "raw_obs",  # (R, E) int64: without the time bucket (a toy-text env's state)
        "real",  # (R, E, PENDULUM_STATE_SIZE) float64: a pendulum's state
        "elapsed",  # (R, E) int64: the running episode's length
        "returns",  # (R, E) float64: its return so far
        "next_actions",  # (R, E) int64: SARSA's action chosen for the next step, -1 if none
        "rngs",  # (R, E, 4) uint64: its generator's state (transitions and resets)
    ],
)
"""The envs of the training runs, each the state of one gymnasium env between two steps."""


@cached_njit(inline="always")
def _env_variables(envs, run, env):
    """Env ``env`` of run ``run``: (obs, raw obs, real state row, elapsed, return, next action,
    generator)."""
    return (
        envs.obs[run, env],
        envs.raw_obs[run, env],
        envs.real[run, env],
        envs.elapsed[run, env],
        envs.returns[run, env],
        envs.next_actions[run, env],
        as_generator(envs.rngs[run, env]),
    )


@cached_njit(inline="always")
def _store_env(envs, run, env, obs, raw_obs, elapsed, episode_return, next_action, rng):
    """Write env ``env`` of run ``run``'s variables back (its real state is written in place)."""
    envs.obs[run, env], envs.raw_obs[run, env], envs.elapsed[run, env] = obs, raw_obs, elapsed
    envs.returns[run, env], envs.next_actions[run, env] = episode_return, next_action
    store_generator(envs.rngs[run, env], rng)


_LINKED_SOURCE = hashlib.sha256(Path(pcg64.__file__).read_bytes()).hexdigest()
"""The digest of :mod:`tabq.pcg64`'s source, whose generator the loops' machine code holds.
numba's cache tells a stale entry by the file that defines the cached function (this one) and
by the function's own code and closure, not by the files of the functions it calls (a
limitation its documentation states): each loop holds this digest in its closure, so that an
edit of pcg64.py alone recompiles the loops instead of loading the old machine code."""


def _train_steps_for(rule, kind):
    """The training loop compiled for one update rule (its code in ``RULE_CODES``) and one kind
    of env (one of ``ENV_KINDS``): both are constants of the closure, so numba drops the other
    rules' and the other envs' branches before it compiles (when the rule became a constant, a
    first call on a table compiled in 4.8 s instead of 7.2 s for all four rules) and numba's
    cache keeps each loop apart (its key hashes the closure's values)."""
    pendulum, angle_features = kind.startswith("pendulum"), kind == "pendulum, angle features"
    masked = kind == "table, action sets and noise"  # also its reward noise
    linked_source = _LINKED_SOURCE  # in the closure: numba's cache key holds it

    @cached_njit(nogil=True, _nrt=False)
    def train_steps(
        model,
        first_run,
        last_run,
        n_envs,
        q_tables,
        second_tables,
        envs,
        run_rngs,
        scratch,
        skip_factors,
        first_step,
        n_steps,
        alpha,
        gamma,
        schedule,
        random_ties,
        truncation_is_terminal,
        ended_returns,
        ended_lengths,
        ended_steps,
        n_ended,
    ):
        """Steps ``first_step .. first_step + n_steps - 1`` of runs ``first_run .. last_run - 1``,
        in place.

        Arrays are per run ``r``: ``q_tables[r]``, double-q's ``second_tables[r]``, its generator
        ``run_rngs[r, 0]``, ``scratch[r, 0]`` (double-q's acting row); ``envs`` (an
        :class:`EnvStates`) holds each env ``j`` of run ``r`` at ``[r, j]``, ``j < n_envs``.
        An env whose ``obs`` is -1 (not started, or its episode just ended) starts an episode
        with its next step (the first as ``env.reset(seed=...)`` does, its generator seeded
        so). Each finished episode of run ``r`` is appended to ``ended_*[r]`` at
        ``n_ended[r]``. ``skip_factors`` holds :func:`tabq.pcg64.skip_factors` of ``n_actions``
        and ``n_actions + 1`` uniforms; ``alpha`` and ``schedule`` (epsilon's) are schedules as
        :func:`_scheduled` takes them.

        The env taking the step and the run's generator are held in local variables, which
        the compiler keeps in registers; with several envs, each step hands over to the next
        (FrozenLake8x8's step, one env: 39.0 ns with the generators and the env's variables
        stepped in their arrays, 33.1 ns held as values). It allocates nothing and counts no
        references (``_nrt=False``: numba's reference counts are atomic operations: they took
        3.5 times the step itself), and it holds no lock (``nogil``), so that threads run
        blocks of runs on the cores at once (:func:`tabq.train_runs`); each run's rows
        end in a cache line of their own.
        """
        _ = linked_source  # read, so that the closure holds it (see _LINKED_SOURCE)
        for run in range(first_run, last_run):
            q_table, second, n_actions = q_tables[run], second_tables[run], q_tables.shape[2]
            acting_row = scratch[run, 0]
            run_rng = as_generator(run_rngs[run, 0])
            skips = (skip_map(run_rng, skip_factors[0]), skip_map(run_rng, skip_factors[1]))
            count = n_ended[run]
            env = first_step % n_envs  # step t is taken by env t mod E
            s, raw_obs, real, length, total, next_action, env_rng = _env_variables(envs, run, env)
            bracket, bracket_end = (0.0, 0.0), first_step  # epsilon's, from the first step on
            for step in range(first_step, first_step + n_steps):
                if step >= bracket_end:
                    bracket, bracket_end = _epsilon_bracket(step, schedule), step + _BRACKET_STEPS
                if s < 0:  # the env starts an episode (its first, or the last one ended)
                    if pendulum:
                        raw_obs, env_rng = _pendulum_reset(model, env_rng, real, angle_features)
                    else:
                        raw_obs, env_rng = _table_reset(model, env_rng)
                    s = _with_time(model, raw_obs, 0)
                if rule != 1 or next_action < 0:  # (only SARSA chooses its next action ahead)
                    u, run_rng = next_uniform(run_rng)
                    explore = _below_epsilon(u, step, schedule, bracket)
                    acting = q_table[s]
                    if rule == 3:
                        for a in range(n_actions):
                            acting_row[a] = q_table[s, a] + second[s, a]
                        acting = acting_row
                    if masked:
                        action, run_rng = _valid_epsilon_greedy(
                            acting, model.n_valid_actions[s], run_rng, explore, random_ties, skips
                        )
                    else:
                        action, run_rng = _epsilon_greedy(
                            acting, run_rng, explore, random_ties, skips
                        )
                else:
                    action, next_action = next_action, -1

                if pendulum:
                    raw_obs, reward, terminated = _pendulum_step(
                        model, real, action, angle_features
                    )
                else:
                    raw_obs, reward, terminated, env_rng = _table_step(
                        model, env_rng, raw_obs, action, masked
                    )
                length += 1
                truncated = length >= model.max_episode_steps
                next_obs = _with_time(model, raw_obs, length)

                ends_bootstrap = terminated or (truncated and truncation_is_terminal)
                update_second = False
                n_next = model.n_valid_actions[next_obs] if masked else n_actions
                if rule == 0:
                    next_value = _max(q_table[next_obs, :n_next] if masked else q_table[next_obs])
                elif rule == 3:  # a coin: update the second table, valued by the first (or reverse)
                    coin, run_rng = next_uniform(run_rng)
                    update_second = coin >= 0.5
                    updated, evaluating = q_table[next_obs], second[next_obs]
                    if update_second:
                        updated, evaluating = evaluating, updated
                    if masked:
                        pick, run_rng = _valid_greedy_drawing(
                            updated, n_next, run_rng, random_ties, skips[0]
                        )
                        next_value = evaluating[pick]
                    else:
                        next_value, run_rng = _double_q_value(
                            updated, evaluating, run_rng, random_ties, skips[0]
                        )
                elif rule == 2:  # expected-sarsa: the policy of the next step
                    next_row = q_table[next_obs, :n_next] if masked else q_table[next_obs]
                    next_value = _expected_value(next_row, _scheduled(step + 1, schedule))
                elif ends_bootstrap:  # sarsa: no next action; none is drawn
                    next_value = 0.0
                else:  # sarsa: the next step's action, drawn now
                    if masked:
                        chosen, run_rng = _valid_sarsa_action(
                            q_table[next_obs], n_next, run_rng, step + 1, schedule, bracket,
                            random_ties, skips,
                        )  # fmt: skip
                    else:
                        chosen, run_rng = _sarsa_action(
                            q_table[next_obs], run_rng, step + 1, schedule, bracket,
                            random_ties, skips,
                        )  # fmt: skip
                    next_value = q_table[next_obs, chosen]
                    if not truncated:
                        next_action = chosen
                # td_target's r + gamma next_value (1 - ends_bootstrap), bit for bit, as a branch
                target = reward if ends_bootstrap else reward + gamma * next_value
                # alpha(step): a constant alpha is its schedule's floor from step 0
                step_size = alpha[3] if step >= alpha[4] else _scheduled(step, alpha)
                updated = second if update_second else q_table
                updated[s, action] = updated[s, action] + step_size * (target - updated[s, action])

                total += reward
                if terminated or truncated:
                    ended_returns[run, count] = total
                    ended_lengths[run, count] = length
                    ended_steps[run, count] = step + 1
                    count += 1
                    s, length, total = -1, 0, 0.0  # the env's next step starts a new episode
                else:
                    s = next_obs

                if n_envs > 1:  # hand over to the next env
                    _store_env(envs, run, env, s, raw_obs, length, total, next_action, env_rng)
                    env = env + 1 if env + 1 < n_envs else 0
                    s, raw_obs, real, length, total, next_action, env_rng = _env_variables(
                        envs, run, env
                    )
            _store_env(envs, run, env, s, raw_obs, length, total, next_action, env_rng)
            store_generator(run_rngs[run, 0], run_rng)
            n_ended[run] = count

    return train_steps


TRAIN_STEPS = {
    (name, kind): _train_steps_for(code, kind)
    for name, code in RULE_CODES.items()
    for kind in ENV_KINDS
}
"""(``config.update_rule``, :func:`env_kind`) -> its compiled training loop, :func:`train_steps`
of that rule and env."""


def _greedy_episodes_for(kind):
    """:func:`greedy_episodes` compiled for one kind of env (as :func:`_train_steps_for`)."""
    pendulum, angle_features = kind.startswith("pendulum"), kind == "pendulum, angle features"
    masked = kind == "table, action sets and noise"  # also its reward noise
    linked_source = _LINKED_SOURCE  # in the closure: numba's cache key holds it

    @cached_njit(nogil=True, _nrt=False)
    def greedy_episodes(model, q_tables, env_rngs, tie_rngs, skip_factors, returns, first_pair,
                        last_pair, state_real):  # fmt: skip
        """Greedy episodes of (table, episode) pairs ``first_pair .. last_pair - 1`` (pair
        ``p`` is table ``p // n_episodes``, episode ``p % n_episodes``): ``returns[r, j]`` is
        the undiscounted return of table ``r`` on the episode of generators ``env_rngs[r, j]``
        (transitions and resets) and ``tie_rngs[r, j]`` (random ties; ``skip_factors`` those
        of its ``n_actions`` tie keys). ``state_real`` is the block's own scratch; like
        :func:`train_steps`, it allocates nothing and holds no lock."""
        _ = linked_source  # read, so that the closure holds it (see _LINKED_SOURCE)
        n_episodes = returns.shape[1]
        for pair in range(first_pair, last_pair):
            run, episode = pair // n_episodes, pair % n_episodes
            env_rng = as_generator(env_rngs[run, episode])
            tie_rng = as_generator(tie_rngs[run, episode])
            skip_keys = skip_map(tie_rng, skip_factors)
            if pendulum:
                raw_obs, env_rng = _pendulum_reset(model, env_rng, state_real, angle_features)
            else:
                raw_obs, env_rng = _table_reset(model, env_rng)
            obs, total, elapsed = _with_time(model, raw_obs, 0), 0.0, 0
            while True:
                if masked:
                    action, tie_rng = _valid_greedy_drawing(
                        q_tables[run, obs], model.n_valid_actions[obs], tie_rng, True, skip_keys
                    )
                else:
                    action, tie_rng = _greedy_drawing(q_tables[run, obs], tie_rng, True, skip_keys)
                if pendulum:
                    raw_obs, reward, terminated = _pendulum_step(
                        model, state_real, action, angle_features
                    )
                else:
                    raw_obs, reward, terminated, env_rng = _table_step(
                        model, env_rng, raw_obs, action, masked
                    )
                elapsed += 1
                total += reward
                if terminated or elapsed >= model.max_episode_steps:
                    break
                obs = _with_time(model, raw_obs, elapsed)
            returns[run, episode] = total

    return greedy_episodes


def _blog_test_steps_for(kind):
    """:func:`blog_test_steps` compiled for one kind of env (as :func:`_train_steps_for`)."""
    pendulum, angle_features = kind.startswith("pendulum"), kind == "pendulum, angle features"
    masked = kind == "table, action sets and noise"  # also its reward noise
    linked_source = _LINKED_SOURCE  # in the closure: numba's cache key holds it

    @cached_njit(nogil=True, _nrt=False)
    def blog_test_steps(model, q_tables, env_rngs, tie_rngs, skip_factors, state_real, n_steps,
                        finished_returns, n_finished, first_run, last_run):  # fmt: skip
        """The blog's test of tables ``first_run .. last_run - 1``, each ``r`` on its own test
        env (generators ``env_rngs[r, 0]``, ``tie_rngs[r, 0]``, stepped on from the last
        test, pendulum state ``state_real[r, 0]``, ``skip_factors`` those of ``n_actions`` tie
        keys): a new episode, then ``n_steps`` greedy steps, the return of each episode that
        finishes written to ``finished_returns[r]`` (their number to ``n_finished[r]``)."""
        _ = linked_source  # read, so that the closure holds it (see _LINKED_SOURCE)
        for run in range(first_run, last_run):
            env_rng, tie_rng = as_generator(env_rngs[run, 0]), as_generator(tie_rngs[run, 0])
            real = state_real[run, 0]
            skip_keys = skip_map(tie_rng, skip_factors)
            if pendulum:
                raw_obs, env_rng = _pendulum_reset(model, env_rng, real, angle_features)
            else:
                raw_obs, env_rng = _table_reset(model, env_rng)
            current, total, elapsed, count = _with_time(model, raw_obs, 0), 0.0, 0, 0
            for _ in range(n_steps):
                if masked:
                    action, tie_rng = _valid_greedy_drawing(
                        q_tables[run, current], model.n_valid_actions[current], tie_rng, True,
                        skip_keys,
                    )  # fmt: skip
                else:
                    action, tie_rng = _greedy_drawing(
                        q_tables[run, current], tie_rng, True, skip_keys
                    )
                if pendulum:
                    raw_obs, reward, terminated = _pendulum_step(
                        model, real, action, angle_features
                    )
                else:
                    raw_obs, reward, terminated, env_rng = _table_step(
                        model, env_rng, raw_obs, action, masked
                    )
                elapsed += 1
                total += reward
                if terminated or elapsed >= model.max_episode_steps:
                    finished_returns[run, count] = total
                    count += 1
                    total, elapsed = 0.0, 0
                    if pendulum:
                        raw_obs, env_rng = _pendulum_reset(model, env_rng, real, angle_features)
                    else:
                        raw_obs, env_rng = _table_reset(model, env_rng)
                current = _with_time(model, raw_obs, elapsed)
            n_finished[run] = count
            store_generator(env_rngs[run, 0], env_rng)
            store_generator(tie_rngs[run, 0], tie_rng)

    return blog_test_steps


GREEDY_EPISODES = {kind: _greedy_episodes_for(kind) for kind in ENV_KINDS}
""":func:`env_kind` -> :func:`greedy_episodes` compiled for it."""
BLOG_TEST_STEPS = {kind: _blog_test_steps_for(kind) for kind in ENV_KINDS}
""":func:`env_kind` -> :func:`blog_test_steps` compiled for it."""

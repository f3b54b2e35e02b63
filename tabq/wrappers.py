"""Discretization as gymnasium wrappers: Box observations into bins, a list of actions.

The binning is one vectorized function, :func:`bin_indices`, that works on one observation
and on a whole batch alike; the compiled engine reads its bounds and strides off the
wrapper, so it sees exactly the bins the tutorial's loop sees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from tabq.checks import (
    check_bool,
    check_env,
    check_instance,
    check_int,
    check_real,
    check_real_array,
)
from tabq.compiling import cached_njit

__all__ = [
    "AngleFeatures",
    "BoxBins",
    "DiscreteActions",
    "DiscretizeBox",
    "TimeBuckets",
    "angle_features",
    "bin_indices",
    "find_wrapper",
    "gaussian_kernel_torques",
    "time_bucket",
    "time_limit",
]


def find_wrapper(env: gym.Env, wrapper_class: type) -> gym.Wrapper | None:
    """The outermost wrapper of class ``wrapper_class`` around ``env``, or None."""
    while isinstance(env, gym.Wrapper):
        if isinstance(env, wrapper_class):
            return env
        env = env.env
    return None


def time_limit(env: gym.Env) -> int | None:
    """The ``max_episode_steps`` of the first ``TimeLimit`` wrapper around ``env``, if any."""
    limit = find_wrapper(env, gym.wrappers.TimeLimit)
    return None if limit is None else int(limit._max_episode_steps)


def check_time_limit(env: gym.Env, purpose: str) -> int:
    """``time_limit(env)``, which ``purpose`` (playing greedy episodes) needs: a greedy policy
    may never reach a terminal state (LEFT on the non-slippery lake's start), and without a
    time limit its episode never ends.

    Raises:
        ValueError: if no ``TimeLimit`` wraps ``env``.
    """
    limit = time_limit(env)
    if limit is None:
        raise ValueError(
            f"{purpose} needs an env with a time limit, as a greedy episode may never end; "
            "wrap it in gymnasium.wrappers.TimeLimit(env, max_episode_steps=...)"
        )
    return limit


class BoxBins:
    """Uniform bins over a box, per dimension ``n`` bins between ``low`` and ``high``::

        index_d = clip(floor((x_d - low_d) / (high_d - low_d) * n_d), 0, n_d - 1)
        flat    = ravel_multi_index(index, bins)        (the first dimension varies slowest)

    The clip maps everything below ``low`` to the first bin and everything from ``high`` up
    to the last, ``high`` itself included. The blog's formula has no clip and sends
    ``x = high`` to bin ``n``, one past the end: its Q-table grows an (n + 1)-th bin per
    dimension that only the exact upper bound reaches (a pendulum at full speed, 8, or at
    cos = 1). ``extra_top_bin=True`` reproduces that: ``n + 1`` bins per dimension, the last
    one for ``x >= high``.

    >>> bins = BoxBins(low=[-1.0, -8.0], high=[1.0, 8.0], bins=(10, 4))
    >>> bins.n_states
    40
    >>> int(bin_indices(np.array([1.0, -8.0]), bins)), bin_indices(np.array([[0.05, 0.0]]), bins)
    (36, array([22]))

    Args:
        low, high: finite bounds, one per dimension.
        bins: bins per dimension, positive integers (an int means the same for all).
        extra_top_bin: reproduce the blog's off-by-one (see above).

    Raises:
        TypeError: if the bounds do not hold real numbers or a bin count is not an integer.
        ValueError: if a bound is not finite, ``low >= high``, a bin count is below 1, the
            counts do not match the number of dimensions, or their product passes int64.
    """

    def __init__(self, low, high, bins: int | Sequence[int], extra_top_bin: bool = False):
        self.low = check_real_array("low", low).astype(np.float64).ravel()
        self.high = check_real_array("high", high).astype(np.float64).ravel()
        if self.low.shape != self.high.shape:
            raise ValueError(f"low and high differ in shape: {self.low.shape}, {self.high.shape}")
        if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high))):
            raise ValueError(
                f"bins need finite bounds, got low={self.low.tolist()}, high={self.high.tolist()}; "
                "override the infinite ones"
            )
        if np.any(self.low >= self.high):
            raise ValueError(f"low must be below high, got low={self.low}, high={self.high}")
        n_dims = self.low.size
        if isinstance(bins, (Sequence, np.ndarray)) and not isinstance(bins, str):
            bins_tuple = tuple(check_int("bins", n, 1) for n in bins)
        else:
            bins_tuple = (check_int("bins", bins, 1),) * n_dims
        if len(bins_tuple) != n_dims:
            raise ValueError(
                f"bins must give one count per observation dimension ({n_dims}), "
                f"got {len(bins_tuple)}: {bins_tuple}"
            )
        with np.errstate(over="ignore", divide="ignore"):  # the check below says it instead
            width = self.high - self.low
            scale = np.array(bins_tuple, dtype=np.float64) / width
        if not (np.all(np.isfinite(width)) and np.all(np.isfinite(scale))):
            raise ValueError(
                f"bins need a finite high - low and a finite bins / (high - low), got high - "
                f"low = {width.tolist()} for bins {bins_tuple}"
            )
        self.extra_top_bin = check_bool("extra_top_bin", extra_top_bin)
        self.bins = tuple(int(n) + self.extra_top_bin for n in bins_tuple)
        n_states = math.prod(self.bins)  # Python ints: the true product, before int64 wraps
        if n_states >= 2**63:
            raise ValueError(
                f"bins {self.bins} make {n_states:,} states, more than an int64 can count"
            )
        self.scale = scale
        """bins per unit of each dimension, ``n_d / (high_d - low_d)``, float64."""
        self.last = np.array(self.bins, dtype=np.int64) - 1
        """each dimension's last bin index, ``bins_d - 1``, int64."""
        self.strides = np.cumprod((self.bins[1:] + (1,))[::-1])[::-1].astype(np.int64)
        """``flat = sum_d index_d * strides_d``, the first dimension varying slowest, int64."""

    @property
    def n_states(self) -> int:
        return math.prod(self.bins)


def bin_indices(obs: np.ndarray, bins: BoxBins) -> np.ndarray:
    """The flat bin index of each observation (see :class:`BoxBins` for the formula).

    Args:
        obs: one observation, shape (n_dims,), or a batch, shape (batch, n_dims).

    Returns:
        Integer indices in ``[0, bins.n_states)``, shape ``obs.shape[:-1]``.

    Raises:
        TypeError: if ``bins`` is not a :class:`BoxBins`, or ``obs`` does not hold real
            numbers (strings, objects, complex or bools).
        ValueError: if an observation is not of the box's dimension, or holds NaN (it has
            no bin; it is not bin 0).
    """
    check_instance("bins", bins, BoxBins)
    obs = check_real_array("an observation", obs)
    if obs.ndim == 0 or obs.shape[-1] != bins.low.size:
        raise ValueError(
            f"expected an observation of shape ({bins.low.size},) or a batch of them, "
            f"got shape {obs.shape}"
        )
    # clip into the box first (no overflow for huge values), then the upper bound itself
    # into the last bin
    index = np.floor((np.clip(obs, bins.low, bins.high) - bins.low) * bins.scale)
    if np.isnan(index).any():
        raise ValueError(f"cannot bin an observation holding NaN: {obs}")
    return np.minimum(index, bins.last).astype(np.int64) @ bins.strides


def _box_bins(space: gym.Space, bins, low=None, high=None, extra_top_bin=False) -> BoxBins:
    """Bins over a Box space, its bounds overridden where ``low``/``high`` give a number."""
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"binning needs a Box observation space, got {space}")
    bounds = []
    for name, given, default in (("low", low, space.low), ("high", high, space.high)):
        bound = np.array(default, dtype=np.float64).ravel()
        if given is not None:
            override = np.array(given, dtype=object).ravel()
            if override.size != bound.size:
                raise ValueError(
                    f"{name} needs {bound.size} entries (None keeps the space's), "
                    f"got {override.size}"
                )
            for d, value in enumerate(override):
                if value is not None:
                    bound[d] = check_real(name, value)
        bounds.append(bound)
    return BoxBins(bounds[0], bounds[1], bins, extra_top_bin)


class DiscretizeBox(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Bin a Box observation into one ``Discrete(prod(bins))`` index (see :class:`BoxBins`).

    What it adds to gymnasium's ``DiscretizeObservation`` (which bins the same way): bounds
    can be overridden per dimension (Pendulum's velocity, an infinite bound), NaN is an
    error instead of a silent bin, and the same binning applies to a batch at once
    (:func:`bin_indices`).

    >>> env = gym.make("Pendulum-v1")
    >>> env.observation_space
    Box([-1. -1. -8.], [1. 1. 8.], (3,), float32)
    >>> env = DiscretizeBox(env, bins=10)
    >>> env.observation_space
    Discrete(1000)

    Args:
        env: an env with a Box observation space.
        bins: bins per dimension (an int: the same for every dimension).
        low, high: optional per-dimension bounds; None (or a None entry) keeps the space's.
        extra_top_bin: reproduce the blog's off-by-one bin (see :class:`BoxBins`).
    """

    def __init__(
        self,
        env: gym.Env,
        bins: int | Sequence[int],
        low=None,
        high=None,
        extra_top_bin: bool = False,
    ):
        self.box_bins = _box_bins(check_env(env).observation_space, bins, low, high, extra_top_bin)
        gym.utils.RecordConstructorArgs.__init__(
            self, bins=bins, low=low, high=high, extra_top_bin=extra_top_bin
        )
        gym.ObservationWrapper.__init__(self, env)
        self.observation_space = gym.spaces.Discrete(self.box_bins.n_states)

    def observation(self, observation) -> int:
        return int(bin_indices(observation, self.box_bins))


@cached_njit()
def _atan2f(y, x):
    """The C library's float32 ``atan2(y, x)``, element by element, on every CPU.

    Not numpy's ``np.arctan2``: numpy picks its float32 implementation by the CPU (on a
    machine with AVX-512, SVML's, which differs from the C library's in the last bit of
    about 40% of Pendulum's angles), so the same seed would put a few steps in another bin,
    and train another table, on two machines; and the compiled engine, which calls the C
    library's, would part from the tutorial's loop on one of them.
    """
    return np.arctan2(y, x)


def angle_features(obs: np.ndarray) -> np.ndarray:
    """Pendulum's (cos theta, sin theta, theta_dot) as (theta, theta_dot)::

        theta = atan2(sin theta, cos theta)  in [-pi, pi]

    by :func:`_atan2f`, the C library's float32 atan2, the one the compiled engine calls.

    Works on one observation (3,) and on a batch (..., 3).

    Raises:
        TypeError: if ``obs`` does not hold real numbers.
        ValueError: if the last axis does not hold the three of them.
    """
    obs = check_real_array("an observation", obs).astype(np.float32, copy=False)
    if obs.ndim == 0 or obs.shape[-1] != 3:
        raise ValueError(f"expected (cos, sin, velocity) on the last axis, got shape {obs.shape}")
    features = np.empty((*obs.shape[:-1], 2), dtype=np.float32)
    flat = obs.reshape(-1, 3)
    features[..., 0] = _atan2f(flat[:, 1], flat[:, 0]).reshape(obs.shape[:-1])
    features[..., 1] = obs[..., 2]
    return features


def _angle_space(space: gym.Space) -> gym.spaces.Box:
    if not (isinstance(space, gym.spaces.Box) and space.shape == (3,)):
        raise TypeError(
            f"angle features need Pendulum's (cos, sin, velocity) Box of shape (3,), got {space}"
        )
    high = np.array([np.pi, space.high[2]], dtype=np.float32)
    return gym.spaces.Box(-high, high, dtype=np.float32)


class AngleFeatures(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Pendulum's observation as (angle, velocity) instead of (cos, sin, velocity).

    Binning cos and sin separately spends most (cos, sin) bins on pairs no angle can produce
    (cos^2 + sin^2 = 1 is a circle, the bins cover a square); the angle itself has no such
    waste, and its bins are equally wide in angle.

    >>> env = gym.make("Pendulum-v1")
    >>> env.observation_space
    Box([-1. -1. -8.], [1. 1. 8.], (3,), float32)
    >>> AngleFeatures(env).observation_space
    Box([-3.1415927 -8.       ], [3.1415927 8.       ], (2,), float32)
    """

    def __init__(self, env: gym.Env):
        space = _angle_space(check_env(env).observation_space)
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        self.observation_space = space

    def observation(self, observation) -> np.ndarray:
        return angle_features(observation)


def _action_table(space: gym.Space, actions) -> np.ndarray:
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"a discrete action set needs a Box action space, got {space}")
    table = check_real_array("actions", actions).astype(space.dtype)
    if table.ndim == 1 and space.shape == (1,):  # one number per action: Pendulum's torques
        table = table[:, None]
    if table.ndim == 0 or table.shape[1:] != space.shape:
        action_shape = ", ".join(str(n) for n in space.shape)
        raise ValueError(
            f"actions must have shape (n, {action_shape}), one action a row, got {table.shape}"
        )
    if len(table) < 2:
        raise ValueError(f"a discrete action set needs at least 2 actions, got {len(table)}")
    outside = ~np.all(
        (table >= space.low) & (table <= space.high), axis=tuple(range(1, table.ndim))
    )
    if outside.any():
        raise ValueError(
            f"actions {table[outside].ravel().tolist()} lie outside the env's action bounds "
            f"[{space.low.ravel().tolist()}, {space.high.ravel().tolist()}]"
        )
    return table


class DiscreteActions(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """Replace a Box action space by ``Discrete(n)``: action ``i`` plays ``actions[i]``.

    >>> env = DiscreteActions(gym.make("Pendulum-v1"), [-2.0, 0.0, 2.0])
    >>> env.action_space, env.action(2)
    (Discrete(3), array([2.], dtype=float32))

    Args:
        env: an env with a Box action space.
        actions: the n actions, one a row (shape (n, *action shape)), each within the env's
            bounds; for a one-number action such as Pendulum's torque, n numbers will do.

    Raises:
        TypeError: for an env without a Box action space, or actions that are not numbers.
        ValueError: for rows of the wrong shape, fewer than 2 actions, or one out of bounds.
    """

    def __init__(self, env: gym.Env, actions):
        self.action_table = _action_table(check_env(env).action_space, actions)
        gym.utils.RecordConstructorArgs.__init__(self, actions=self.action_table.tolist())
        gym.ActionWrapper.__init__(self, env)
        self.action_space = gym.spaces.Discrete(len(self.action_table))

    def action(self, action) -> np.ndarray:
        return self.action_table[int(action)]


def gaussian_kernel_torques(
    n_torques: int = 11, sigma: float = 0.5, amplitude: float = 2.0, mu: float = 0.0
) -> np.ndarray:
    """The blog's torque set: a Gaussian kernel sampled on [0, 1] and mirrored about zero::

        k(x) = amplitude * exp(-0.5 * ((x - mu) / sigma)^2),   x = linspace(0, 1, m)

    The kernel falls from ``amplitude`` at x = 0, so the sampled torques run from the largest
    (for the swing-up) down to small ones (fine control upright). An odd ``n_torques = 2m + 1``
    gives ``-k(x), 0, +k(x)``: the blog's 11 are m = 5 and sigma 0.5. An even
    ``n_torques = 2m`` gives ``-k(x), +k(x)`` with no zero torque.

    >>> gaussian_kernel_torques(5, sigma=0.5).round(3)
    array([-2.   , -0.271,  0.   ,  0.271,  2.   ])

    Returns:
        The torques in increasing order, shape (n_torques,).

    Raises:
        ValueError: for a sigma (or mu) that makes torques coincide: a sigma so small that the
            kernel underflows to 0 past x = 0, or so large that it stays at ``amplitude``.
    """
    check_int("n_torques", n_torques, 2, 1_000)
    sigma = check_real("sigma", sigma, 0.0, low_open=True)
    amplitude = check_real("amplitude", amplitude, 0.0, low_open=True)
    mu = check_real("mu", mu)
    with np.errstate(over="ignore"):  # a sigma near 0: the check below says what that does
        exponents = -0.5 * ((np.linspace(0.0, 1.0, n_torques // 2) - mu) / sigma) ** 2
    # the C library's exp: numpy's np.exp depends on the CPU (as its arctan2, see _atan2f)
    sampled = amplitude * np.array([math.exp(exponent) for exponent in exponents])
    middle = [0.0] if n_torques % 2 else []
    torques = np.sort(np.concatenate([-sampled, middle, sampled]))
    n_distinct = len(np.unique(torques))
    if n_distinct < n_torques:
        raise ValueError(
            f"sigma {sigma} with mu {mu} makes the {n_torques} torques collapse into "
            f"{n_distinct} distinct ones; take a sigma nearer the samples' spacing, 1 / "
            f"{max(1, n_torques // 2 - 1)}"
        )
    return torques


def time_bucket(elapsed_steps, max_episode_steps: int, n_buckets: int):
    """Which of ``n_buckets`` equal slices of the time limit ``elapsed_steps`` falls in::

    bucket = min(n_buckets - 1, floor(elapsed_steps * n_buckets / max_episode_steps))
    """
    return np.minimum(n_buckets - 1, np.asarray(elapsed_steps) * n_buckets // max_episode_steps)


class TimeBuckets(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Add the elapsed time, in ``n_buckets`` slices of the time limit, to a Discrete state::

        obs' = obs * n_buckets + bucket(elapsed steps)

    With the time limit part of the state, running out of time is a real terminal event (no
    state after it to bootstrap from), and a policy can depend on the time left: on
    FrozenLake8x8 the time-dependent optimum is 0.913 where the best stationary policy
    reaches 0.886.

    >>> env = TimeBuckets(gym.make("FrozenLake8x8-v1"), n_buckets=4)
    >>> env.observation_space
    Discrete(256)
    """

    def __init__(self, env: gym.Env, n_buckets: int):
        self.max_episode_steps = time_limit(check_env(env))
        if self.max_episode_steps is None:
            raise ValueError("time buckets need an env with a time limit (max_episode_steps)")
        n_buckets = check_int("n_buckets", n_buckets, 1, self.max_episode_steps)
        if not isinstance(env.observation_space, gym.spaces.Discrete):
            raise TypeError(
                f"time buckets need a Discrete observation space, got {env.observation_space}"
            )
        gym.utils.RecordConstructorArgs.__init__(self, n_buckets=n_buckets)
        gym.ObservationWrapper.__init__(self, env)
        self.n_buckets = n_buckets
        self.elapsed_steps = 0
        self.observation_space = gym.spaces.Discrete(env.observation_space.n * self.n_buckets)

    def reset(self, *, seed=None, options=None):
        self.elapsed_steps = 0
        return super().reset(seed=seed, options=options)

    def step(self, action):
        self.elapsed_steps += 1
        return super().step(action)

    def observation(self, observation) -> int:
        bucket = time_bucket(self.elapsed_steps, self.max_episode_steps, self.n_buckets)
        return int(observation) * self.n_buckets + int(bucket)

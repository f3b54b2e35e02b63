"""Discretization as gymnasium wrappers: Box observations into bins, a list of actions.

The binning is one vectorized function, :func:`bin_indices`, that works on one observation
and on a whole batch alike; the single-env wrapper and the vector-env wrapper both call it,
so the batched engine sees exactly the bins the tutorial's loop sees.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

__all__ = [
    "BoxBins",
    "DiscreteActions",
    "DiscretizeBox",
    "VectorDiscreteActions",
    "VectorDiscretizeBox",
    "bin_indices",
    "gaussian_kernel_torques",
]


class BoxBins:
    """Uniform bins over a box, per dimension ``n`` bins between ``low`` and ``high``::

        index_d = clip(floor((x_d - low_d) / (high_d - low_d) * n_d), 0, n_d - 1)
        flat    = ravel_multi_index(index, bins)        (the first dimension varies slowest)

    The clip maps everything below ``low`` to the first bin and everything from ``high`` up
    to the last, ``high`` itself included (the blog's formula without the clip sends
    ``x = high`` to bin ``n``, one past the end).

    >>> bins = BoxBins(low=[-1.0, -8.0], high=[1.0, 8.0], bins=(10, 4))
    >>> bins.n_states
    40
    >>> int(bin_indices(np.array([1.0, -8.0]), bins)), bin_indices(np.array([[0.05, 0.0]]), bins)
    (36, array([22]))

    Args:
        low, high: finite bounds, one per dimension.
        bins: bins per dimension, positive integers (an int means the same for all).

    Raises:
        ValueError: if a bound is not finite, ``low >= high``, or the bins are not positive
            integers matching the number of dimensions.
    """

    def __init__(self, low, high, bins: int | Sequence[int]):
        self.low = np.asarray(low, dtype=np.float64).ravel()
        self.high = np.asarray(high, dtype=np.float64).ravel()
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
        if isinstance(bins, (int, np.integer)):
            bins_tuple = (bins,) * n_dims
        elif isinstance(bins, (Sequence, np.ndarray)):
            bins_tuple = tuple(bins)
        else:
            raise ValueError(f"bins must be positive integers, got {bins!r}")
        if any(
            isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1 for n in bins_tuple
        ):
            raise ValueError(f"bins must be positive integers, got {bins_tuple}")
        if len(bins_tuple) != n_dims:
            raise ValueError(
                f"bins must give one count per observation dimension ({n_dims}), "
                f"got {len(bins_tuple)}: {bins_tuple}"
            )
        self.bins = tuple(int(n) for n in bins_tuple)
        self._scale = np.array(self.bins) / (self.high - self.low)
        self._last = np.array(self.bins) - 1
        # flat = sum_d index_d * stride_d, the first dimension varying slowest
        self._strides = np.cumprod((self.bins[1:] + (1,))[::-1])[::-1].astype(np.int64)

    @property
    def n_states(self) -> int:
        return int(np.prod(self.bins))


def bin_indices(obs: np.ndarray, bins: BoxBins) -> np.ndarray:
    """The flat bin index of each observation (see :class:`BoxBins` for the formula).

    Args:
        obs: one observation, shape (n_dims,), or a batch, shape (batch, n_dims).

    Returns:
        Integer indices in ``[0, bins.n_states)``, shape ``obs.shape[:-1]``.

    Raises:
        ValueError: if an observation holds NaN (it has no bin; it is not bin 0).
    """
    # clip into the box first (no overflow for huge values), then the upper bound itself
    # into the last bin
    index = np.floor((np.clip(obs, bins.low, bins.high) - bins.low) * bins._scale)
    if np.isnan(index).any():
        raise ValueError(f"cannot bin an observation holding NaN: {obs}")
    return np.minimum(index, bins._last).astype(np.int64) @ bins._strides


def _box_bins(space: gym.Space, bins, low=None, high=None) -> BoxBins:
    """Bins over a Box space, its bounds overridden where ``low``/``high`` give a number."""
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"binning needs a Box observation space, got {space}")
    bounds = []
    for given, default in ((low, space.low), (high, space.high)):
        bound = np.array(default, dtype=np.float64).ravel()
        if given is not None:
            override = np.array(given, dtype=object).ravel()
            if override.size != bound.size:
                raise ValueError(f"bounds need {bound.size} entries (None keeps one), got {given}")
            for d, value in enumerate(override):
                if value is not None:
                    bound[d] = float(value)
        bounds.append(bound)
    return BoxBins(bounds[0], bounds[1], bins)


class DiscretizeBox(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Bin a Box observation into one ``Discrete(prod(bins))`` index (see :class:`BoxBins`).

    What it adds to gymnasium's ``DiscretizeObservation`` (which bins the same way): bounds
    can be overridden per dimension (Pendulum's velocity, an infinite bound), NaN is an
    error instead of a silent bin, and the same binning applies to a batch at once
    (:class:`VectorDiscretizeBox`).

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
    """

    def __init__(self, env: gym.Env, bins: int | Sequence[int], low=None, high=None):
        self.box_bins = _box_bins(env.observation_space, bins, low, high)
        gym.utils.RecordConstructorArgs.__init__(self, bins=bins, low=low, high=high)
        gym.ObservationWrapper.__init__(self, env)
        self.observation_space = gym.spaces.Discrete(self.box_bins.n_states)

    def observation(self, observation) -> int:
        return int(bin_indices(observation, self.box_bins))


class VectorDiscretizeBox(gym.vector.VectorWrapper):
    """:class:`DiscretizeBox` for a vector env: a whole batch binned in one call.

    With same-step autoreset the observations that ended an episode, ``info["final_obs"]``,
    are binned too. (gymnasium's ``VectorObservationWrapper`` refuses same-step autoreset,
    hence a plain ``VectorWrapper``.)
    """

    def __init__(self, env: gym.vector.VectorEnv, bins: int | Sequence[int], low=None, high=None):
        self.box_bins = _box_bins(env.single_observation_space, bins, low, high)
        super().__init__(env)
        self.single_observation_space = gym.spaces.Discrete(self.box_bins.n_states)
        self.observation_space = gym.vector.utils.batch_space(
            self.single_observation_space, env.num_envs
        )

    def reset(self, *, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed, options=options)
        return bin_indices(obs, self.box_bins), infos

    def step(self, actions):
        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        obs = bin_indices(obs, self.box_bins)
        if "final_obs" in infos:
            ended = infos["_final_obs"]
            final_obs = bin_indices(infos["final_obs"], self.box_bins) if ended.any() else obs
            infos = {**infos, "final_obs": final_obs}
        return obs, rewards, terminations, truncations, infos


def _action_table(space: gym.Space, actions) -> np.ndarray:
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"a discrete action set needs a Box action space, got {space}")
    table = np.asarray(actions, dtype=space.dtype).reshape(-1, *space.shape)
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
        actions: the n actions (for Pendulum, n torques), each within the env's bounds.
    """

    def __init__(self, env: gym.Env, actions):
        self.action_table = _action_table(env.action_space, actions)
        gym.utils.RecordConstructorArgs.__init__(self, actions=self.action_table.tolist())
        gym.ActionWrapper.__init__(self, env)
        self.action_space = gym.spaces.Discrete(len(self.action_table))

    def action(self, action) -> np.ndarray:
        return self.action_table[int(action)]


class VectorDiscreteActions(gym.vector.VectorActionWrapper):
    """:class:`DiscreteActions` for a vector env: a batch of indices to a batch of actions."""

    def __init__(self, env: gym.vector.VectorEnv, actions):
        self.action_table = _action_table(env.single_action_space, actions)
        super().__init__(env)
        self.single_action_space = gym.spaces.Discrete(len(self.action_table))
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, env.num_envs)

    def actions(self, actions: np.ndarray) -> np.ndarray:
        return self.action_table[np.asarray(actions)]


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
    """
    if isinstance(n_torques, bool) or not isinstance(n_torques, (int, np.integer)) or n_torques < 2:
        raise ValueError(f"a torque set needs at least 2 torques, got {n_torques!r}")
    if not (isinstance(sigma, (int, float)) and np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be a finite number > 0, got {sigma!r}")
    sampled = amplitude * np.exp(-0.5 * ((np.linspace(0.0, 1.0, n_torques // 2) - mu) / sigma) ** 2)
    middle = [0.0] if n_torques % 2 else []
    return np.sort(np.concatenate([-sampled, middle, sampled]))

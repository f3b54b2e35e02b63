"""numpy ``VectorEnv``s that reproduce gymnasium's own envs, many copies in one array step.

- :class:`TabularVectorEnv`: any toy-text env (FrozenLake of any map, CliffWalking, Taxi)
  from its transition table ``P``, sampling next states with numpy generators and truncating
  at the env's time limit;
- :class:`PendulumVectorEnv`: Pendulum-v1's dynamics, reward, initial states, clipping,
  observations and 200-step truncation.

Both autoreset in the **same step** (``AutoresetMode.SAME_STEP``): when a sub-env terminates or
is truncated, ``step`` returns the first observation of its next episode, and the last
observation of the one that ended in ``info["final_obs"]`` (an array like ``obs``, valid
where ``info["_final_obs"]`` is True). That is the observation a Q-learning target
bootstraps from.

Each sub-env has its own generator, seeded from ``reset(seed=...)``: an int seeds sub-env
``i`` with ``seed + i`` (gymnasium's convention), a list gives each its own.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from tabq.planning import transition_arrays
from tabq.streams import UniformBlocks
from tabq.wrappers import time_limit

__all__ = ["PendulumVectorEnv", "TabularVectorEnv"]


def _check_num_envs(num_envs) -> int:
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
        raise TypeError(f"num_envs must be an integer, got {num_envs!r}")
    if num_envs < 1:
        raise ValueError(f"num_envs must be >= 1, got {num_envs}")
    return int(num_envs)


def _sub_env_seeds(seed: int | Sequence[int] | None, num_envs: int) -> list:
    if seed is None:
        return [None] * num_envs
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + index for index in range(num_envs)]
    if len(seed) != num_envs:
        raise ValueError(f"reset needs one seed per sub-env ({num_envs}), got {len(seed)}")
    return list(seed)


class _SameStepVectorEnv(gym.vector.VectorEnv):
    """What both vector envs share: seeding, elapsed steps, the time limit, autoreset."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int, max_episode_steps: int | None, n_reset_uniforms: int):
        self.num_envs = _check_num_envs(num_envs)
        self.max_episode_steps = max_episode_steps
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.elapsed_steps = np.zeros(self.num_envs, dtype=np.int64)
        self._n_reset_uniforms = n_reset_uniforms
        self._generators = None
        self._uniforms = None

    def _seed(self, seed) -> None:
        if seed is not None or self._generators is None:
            self._generators = [
                np.random.default_rng(s) for s in _sub_env_seeds(seed, self.num_envs)
            ]
            # per sub-env and step: the numbers one step needs, then those a reset needs
            self._uniforms = UniformBlocks(
                self._generators, (self._n_step_uniforms + self._n_reset_uniforms,)
            )

    def _step_uniforms(self) -> tuple[np.ndarray, np.ndarray]:
        if self._uniforms is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        uniforms = self._uniforms.next()
        return uniforms[:, : self._n_step_uniforms], uniforms[:, self._n_step_uniforms :]

    def _reset_uniforms(self) -> np.ndarray:
        return np.stack([g.random(self._n_reset_uniforms) for g in self._generators])

    def _truncations(self, terminations: np.ndarray) -> np.ndarray:
        self.elapsed_steps += 1
        if self.max_episode_steps is None:
            return np.zeros(self.num_envs, dtype=bool)
        return (self.elapsed_steps >= self.max_episode_steps) & ~terminations


class TabularVectorEnv(_SameStepVectorEnv):
    """Many copies of a toy-text env, stepped by sampling its transition table ``P``.

    ``P[s][a]`` is a list of outcomes ``(probability, next_state, reward, terminated)``; here it
    is held as arrays padded to the longest list, ``probabilities``, ``next_states``,
    ``rewards`` and ``terminated``, each of shape (n_states, n_actions, max_outcomes). A step
    draws one uniform ``u`` per sub-env and takes outcome ``k`` where the cumulative
    probability first exceeds ``u``.

    >>> envs = TabularVectorEnv(gym.make("FrozenLake-v1"), num_envs=4)
    >>> obs, info = envs.reset(seed=0)
    >>> obs, envs.single_observation_space, envs.max_episode_steps
    (array([0, 0, 0, 0]), Discrete(16), 100)

    Args:
        env: a toy-text env (``env.unwrapped.P``); its time limit is kept.
        num_envs: the number of copies.
    """

    _n_step_uniforms = 1

    def __init__(self, env: gym.Env, num_envs: int):
        num_envs = _check_num_envs(num_envs)
        arrays = transition_arrays(env)
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.probabilities = arrays.probabilities
        self.next_states = arrays.next_states
        self.rewards = arrays.rewards
        self.terminated = arrays.terminated
        n_outcomes, max_outcomes = arrays.n_outcomes, arrays.probabilities.shape[-1]
        # The last real outcome takes everything above its predecessors' sum: rounding can
        # never pick a padding slot.
        self._cumulative = np.cumsum(self.probabilities, axis=-1)
        self._cumulative[np.arange(max_outcomes) >= n_outcomes[..., None] - 1] = np.inf
        initial = np.asarray(env.unwrapped.initial_state_distrib, dtype=float)
        self._initial_cumulative = np.cumsum(initial)
        self._initial_cumulative[-1] = np.inf
        self.states = np.zeros(num_envs, dtype=np.int64)
        super().__init__(num_envs, time_limit(env), n_reset_uniforms=1)

    def _initial_states(self, uniforms: np.ndarray) -> np.ndarray:
        return np.searchsorted(self._initial_cumulative, uniforms, side="right")

    def reset(self, *, seed=None, options=None):
        self._seed(seed)
        self.states = self._initial_states(self._reset_uniforms()[:, 0])
        self.elapsed_steps[:] = 0
        return self.states.copy(), {}

    def step(self, actions):
        actions = np.asarray(actions)
        step_uniforms, reset_uniforms = self._step_uniforms()
        cumulative = self._cumulative[self.states, actions]  # (num_envs, max_outcomes)
        outcome = np.sum(step_uniforms >= cumulative, axis=1)
        index = (self.states, actions, outcome)
        next_states = self.next_states[index]
        rewards = self.rewards[index]
        terminations = self.terminated[index]
        truncations = self._truncations(terminations)

        done = terminations | truncations
        infos = {"final_obs": next_states, "_final_obs": done}
        self.states = next_states.copy()
        if done.any():
            self.states[done] = self._initial_states(reset_uniforms[done, 0])
            self.elapsed_steps[done] = 0
        return self.states.copy(), rewards, terminations, truncations, infos


class PendulumVectorEnv(_SameStepVectorEnv):
    """Pendulum-v1 as numpy arrays: the dynamics of gymnasium's ``PendulumEnv``::

        u          = clip(torque, -2, 2)
        reward     = -(normalize(theta)^2 + 0.1 * theta_dot^2 + 0.001 * u^2)
        theta_dot' = clip(theta_dot + (3 g / (2 l) sin(theta) + 3 / (m l^2) u) dt, -8, 8)
        theta'     = theta + theta_dot' dt

    with g = 10, m = l = 1, dt = 0.05; observation (cos theta, sin theta, theta_dot) as
    float32; initial (theta, theta_dot) uniform in [-pi, pi] x [-1, 1]; truncated after 200
    steps. ``states`` holds (theta, theta_dot) per sub-env, float64 as in gymnasium.

    >>> envs = PendulumVectorEnv(num_envs=3)
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, obs.dtype, envs.single_action_space
    ((3, 3), dtype('float32'), Box(-2.0, 2.0, (1,), float32))

    Args:
        num_envs: the number of copies.
        max_episode_steps: the time limit (Pendulum-v1 registers 200).
        g: gravity (Pendulum-v1's default is 10).
    """

    _n_step_uniforms = 0
    max_speed, max_torque, dt, mass, length = 8.0, 2.0, 0.05, 1.0, 1.0

    def __init__(self, num_envs: int, max_episode_steps: int | None = 200, g: float = 10.0):
        num_envs = _check_num_envs(num_envs)
        self.g = g
        high = np.array([1.0, 1.0, self.max_speed], dtype=np.float32)
        self.single_observation_space = gym.spaces.Box(-high, high, dtype=np.float32)
        self.single_action_space = gym.spaces.Box(
            -self.max_torque, self.max_torque, shape=(1,), dtype=np.float32
        )
        self.states = np.zeros((num_envs, 2))
        self._init_high = np.array([np.pi, 1.0])
        super().__init__(num_envs, max_episode_steps, n_reset_uniforms=2)

    def _initial_states(self, uniforms: np.ndarray) -> np.ndarray:
        return -self._init_high + 2.0 * self._init_high * uniforms

    def _observations(self) -> np.ndarray:
        observations = np.empty((self.num_envs, 3), dtype=np.float32)
        observations[:, 0] = np.cos(self.states[:, 0])
        observations[:, 1] = np.sin(self.states[:, 0])
        observations[:, 2] = self.states[:, 1]
        return observations

    def reset(self, *, seed=None, options=None):
        """Options as gymnasium's: ``x_init`` (theta bound) and ``y_init`` (theta_dot bound)."""
        self._seed(seed)
        options = options or {}
        self._init_high = np.array(
            [float(options.get("x_init", np.pi)), float(options.get("y_init", 1.0))]
        )
        self.states = self._initial_states(self._reset_uniforms())
        self.elapsed_steps[:] = 0
        return self._observations(), {}

    def step(self, actions):
        torques = np.asarray(actions, dtype=np.float32).reshape(self.num_envs)
        _, reset_uniforms = self._step_uniforms()
        theta, theta_dot = self.states[:, 0], self.states[:, 1]
        u = np.clip(torques, -self.max_torque, self.max_torque)
        normalized_theta = ((theta + np.pi) % (2 * np.pi)) - np.pi
        costs = normalized_theta**2 + 0.1 * theta_dot**2 + 0.001 * u**2
        g, m, length, dt = self.g, self.mass, self.length, self.dt
        angular_acceleration = 3 * g / (2 * length) * np.sin(theta) + 3.0 / (m * length**2) * u
        new_theta_dot = theta_dot + angular_acceleration * dt
        new_theta_dot = np.clip(new_theta_dot, -self.max_speed, self.max_speed)
        self.states[:, 0] = theta + new_theta_dot * dt
        self.states[:, 1] = new_theta_dot

        terminations = np.zeros(self.num_envs, dtype=bool)
        truncations = self._truncations(terminations)
        observations = self._observations()
        infos = {"final_obs": observations, "_final_obs": truncations}
        if truncations.any():
            self.states[truncations] = self._initial_states(reset_uniforms[truncations])
            self.elapsed_steps[truncations] = 0
            observations = self._observations()
        return observations, -costs, terminations, truncations, infos

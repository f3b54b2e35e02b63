"""Named configurations: an env and its wrappers, the periodic test, the hyperparameters.

>>> list(PRESETS)
['frozenlake', 'frozenlake8x8', 'pendulum-blog', 'pendulum']
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from tabq.batched import BatchedResult, batched_q_learning
from tabq.evaluation import (
    EVALUATION_SEED,
    TEST_SEED,
    BlogTest,
    EpisodeTest,
    ExactTest,
    VectorEpisodeTest,
    vector_greedy_returns,
)
from tabq.learner import QLearningConfig, TrainResult, q_learning
from tabq.policy import ExponentialDecay, LinearDecay
from tabq.vector_envs import PendulumVectorEnv, TabularVectorEnv
from tabq.wrappers import (
    AngleFeatures,
    DiscreteActions,
    DiscretizeBox,
    TimeBuckets,
    VectorAngleFeatures,
    VectorDiscreteActions,
    VectorDiscretizeBox,
    VectorTimeBuckets,
    gaussian_kernel_torques,
)

__all__ = [
    "PRESETS",
    "CheckpointTest",
    "EnvConfig",
    "Preset",
    "get_preset",
    "held_out_returns",
    "train_preset",
    "train_runs",
]


@dataclass(frozen=True)
class EnvConfig:
    """How to build the env: ``gymnasium.make(id, **kwargs)``, then the wrappers, in order:
    angle features, observation bins, a discrete action set, time buckets."""

    id: str
    """the registered gymnasium id, e.g. "FrozenLake-v1"."""
    kwargs: dict = field(default_factory=dict)
    """keyword arguments of ``gymnasium.make`` (map_name, is_slippery, max_episode_steps)."""
    success_return: float | None = None
    """an episode whose return reaches this succeeded (1.0 on FrozenLake); None: no notion."""
    angle_features: bool = False
    """Pendulum: observe (angle, velocity) instead of (cos, sin, velocity)."""
    bins: tuple[int, ...] | None = None
    """bins per observation dimension (:class:`tabq.wrappers.DiscretizeBox`), or None."""
    bins_low: tuple[float | None, ...] | None = None
    """per-dimension lower bounds overriding the space's (None entries keep it)."""
    bins_high: tuple[float | None, ...] | None = None
    """per-dimension upper bounds overriding the space's."""
    extra_top_bin: bool = False
    """reproduce the blog's off-by-one: an extra bin per dimension for ``x = high``."""
    actions: tuple[float, ...] | None = None
    """a discrete action set (:class:`tabq.wrappers.DiscreteActions`): Pendulum's torques."""
    time_buckets: int | None = None
    """add the elapsed time in this many slices of the time limit to the state
    (:class:`tabq.wrappers.TimeBuckets`), or None."""

    def make(self, render_mode: str | None = None) -> gym.Env:
        """A new instance of the env, wrapped."""
        env = gym.make(self.id, render_mode=render_mode, **self.kwargs)
        if self.angle_features:
            env = AngleFeatures(env)
        if self.bins is not None:
            env = DiscretizeBox(env, self.bins, self.bins_low, self.bins_high, self.extra_top_bin)
        if self.actions is not None:
            env = DiscreteActions(env, self.actions)
        if self.time_buckets is not None:
            env = TimeBuckets(env, self.time_buckets)
        return env

    def make_vector(self, num_envs: int) -> gym.vector.VectorEnv:
        """``num_envs`` copies as one of tabq's numpy vector envs (same-step autoreset), with
        the same wrappers: a toy-text env from its transition table, Pendulum-v1 from its
        equations."""
        env = gym.make(self.id, **self.kwargs)
        if hasattr(env.unwrapped, "P"):
            vector_env = TabularVectorEnv(env, num_envs)
        elif self.id == "Pendulum-v1":
            vector_env = PendulumVectorEnv(
                num_envs, env.spec.max_episode_steps, g=self.kwargs.get("g", 10.0)
            )
        else:
            raise ValueError(
                f"no numpy vector env for {self.id}: the batched engine supports toy-text envs "
                "(with a transition table P) and Pendulum-v1"
            )
        if self.angle_features:
            vector_env = VectorAngleFeatures(vector_env)
        if self.bins is not None:
            vector_env = VectorDiscretizeBox(
                vector_env, self.bins, self.bins_low, self.bins_high, self.extra_top_bin
            )
        if self.actions is not None:
            vector_env = VectorDiscreteActions(vector_env, self.actions)
        if self.time_buckets is not None:
            vector_env = VectorTimeBuckets(vector_env, self.time_buckets)
        return vector_env

    @classmethod
    def from_dict(cls, data: dict) -> EnvConfig:
        """The inverse of ``dataclasses.asdict`` (JSON turns tuples into lists)."""
        tuples = ("bins", "bins_low", "bins_high", "actions")
        return cls(**{k: tuple(v) if k in tuples and v is not None else v for k, v in data.items()})


TEST_KINDS = ("exact", "episodes", "blog")
ENGINES = ("scalar", "batched")


@dataclass(frozen=True)
class CheckpointTest:
    """The periodic greedy test that picks the best checkpoint (see :mod:`tabq.evaluation`)."""

    kind: str | None = "exact"
    """"exact" (policy evaluation on P), "episodes" (whole greedy episodes), "blog" (greedy
    steps, the blog's protocol), or None for no test (the final Q-table is kept)."""
    length: int = 1_000
    """episodes per test for "episodes", steps per test for "blog"."""

    def __post_init__(self) -> None:
        if self.kind is not None and self.kind not in TEST_KINDS:
            raise ValueError(f"test kind must be one of {TEST_KINDS} or None, got {self.kind!r}")

    def make(self, env: EnvConfig, seed: int = TEST_SEED, n_runs: int | None = None):
        """The test as a callable ``q_table -> score``, on its own instance of the env.

        With ``n_runs`` (the batched engine), a callable ``q_tables -> scores`` instead.
        """
        if self.kind == "exact":
            return ExactTest(env.make())
        if self.kind == "episodes" and n_runs is not None:
            return VectorEpisodeTest(env.make_vector(n_runs * self.length), n_runs, seed)
        if self.kind == "episodes":
            return EpisodeTest(env.make(), n_episodes=self.length, seed=seed)
        if self.kind == "blog" and n_runs is None:
            return BlogTest(env.make(), n_steps=self.length, seed=seed)
        if self.kind == "blog":
            raise ValueError("the blog's test runs on the scalar engine only")
        return None


@dataclass(frozen=True)
class Preset:
    """A named, reproducible training configuration."""

    name: str
    description: str
    env: EnvConfig
    learning: QLearningConfig
    test: CheckpointTest = field(default_factory=CheckpointTest)
    engine: str = "scalar"
    """"scalar" (the tutorial's loop, one env) or "batched" (numpy vector envs)."""
    n_envs: int = 1
    """sub-envs per run on the batched engine."""

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {self.engine!r}")
        if self.engine == "scalar" and self.n_envs != 1:
            raise ValueError(f"the scalar engine runs one env, got n_envs={self.n_envs}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def learning_config_from_dict(data: dict) -> QLearningConfig:
    """The inverse of ``dataclasses.asdict`` for a :class:`QLearningConfig`."""
    schedule = LinearDecay if "n_steps" in data["epsilon"] else ExponentialDecay
    return QLearningConfig(**{**data, "epsilon": schedule(**data["epsilon"])})


BLOG_TORQUES = tuple(gaussian_kernel_torques(11, sigma=0.5).round(6).tolist())
"""The blog's 11 Gaussian-kernel torques (sigma 0.5), in [-2, 2]."""

PRESETS: dict[str, Preset] = {
    preset.name: preset
    for preset in (
        Preset(
            name="frozenlake",
            description="FrozenLake-v1 4x4 slippery, the blog's hyperparameters "
            "(alpha 0.1, gamma 0.99, 100k steps), best checkpoint by exact test",
            env=EnvConfig(
                "FrozenLake-v1", {"map_name": "4x4", "is_slippery": True}, success_return=1.0
            ),
            learning=QLearningConfig(
                alpha=0.1,
                gamma=0.99,
                n_steps=100_000,
                epsilon=ExponentialDecay(1.0, 0.99995, 0.1),
                callback_freq=5_000,
            ),
            test=CheckpointTest("exact"),
        ),
        Preset(
            name="frozenlake8x8",
            description="FrozenLake8x8-v1 slippery, 200-step limit: alpha 0.05, gamma 0.999, "
            "1M steps, epsilon x0.99999 a step to 0.1, best checkpoint by exact test, "
            "batched engine with 16 envs",
            env=EnvConfig("FrozenLake8x8-v1", {"is_slippery": True}, success_return=1.0),
            learning=QLearningConfig(
                alpha=0.05,
                gamma=0.999,
                n_steps=1_000_000,
                epsilon=ExponentialDecay(1.0, 0.99999, 0.1),
                callback_freq=10_000,
            ),
            test=CheckpointTest("exact"),
            engine="batched",
            n_envs=16,
        ),
        Preset(
            name="pendulum-blog",
            description="Pendulum-v1 as the blog published it: cos/sin/velocity in 10x10x10 "
            "bins (its off-by-one bin included), 11 kernel torques, alpha 0.2, gamma 0.99, "
            "1M steps, truncation as terminal, its 1,000-step test",
            env=EnvConfig(
                "Pendulum-v1", bins=(10, 10, 10), extra_top_bin=True, actions=BLOG_TORQUES
            ),
            learning=QLearningConfig(
                alpha=0.2,
                gamma=0.99,
                n_steps=1_000_000,
                epsilon=ExponentialDecay(1.0, 0.99995, 0.1),
                truncation_is_terminal=True,
                callback_freq=5_000,
            ),
            test=CheckpointTest("blog", length=1_000),
        ),
        Preset(
            name="pendulum",
            description="Pendulum-v1 tuned: angle/velocity in 51x41 bins, 9 kernel torques, "
            "alpha 0.2, gamma 0.99, epsilon x0.9999995 a step to 0.05, 20M steps on the "
            "batched engine (1,024 envs), bootstrapping on truncation",
            env=EnvConfig(
                "Pendulum-v1",
                angle_features=True,
                bins=(51, 41),
                actions=tuple(gaussian_kernel_torques(9, sigma=0.5).round(6).tolist()),
            ),
            learning=QLearningConfig(
                alpha=0.2,
                gamma=0.99,
                n_steps=20_480_000,
                epsilon=ExponentialDecay(1.0, 0.9999995, 0.05),
                callback_freq=2_048_000,
            ),
            test=CheckpointTest("episodes", length=500),
            engine="batched",
            n_envs=1024,
        ),
    )
}
"""Every preset by name."""


def get_preset(name: str) -> Preset:
    """The preset called ``name``.

    Raises:
        ValueError: for an unknown name, listing the known ones.
    """
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; known presets: {', '.join(PRESETS)}")
    return PRESETS[name]


def train_preset(
    preset: Preset, seed: int, n_steps: int | None = None, progress: bool = True
) -> TrainResult:
    """Train ``preset`` with ``seed`` on the engine it names, optionally for another number
    of environment steps.

    The periodic test runs on its own instance of the env, seeded ``TEST_SEED + seed``:
    apart from training and from the held-out evaluation.
    """
    if preset.engine == "batched":
        return train_runs(preset, [seed], n_steps, progress).run(0)
    test = preset.test.make(preset.env, seed=TEST_SEED + seed)
    return q_learning(
        preset.env.make(), _learning(preset, n_steps), seed=seed, callback=test, progress=progress
    )


def train_runs(
    preset: Preset,
    seeds: list[int],
    n_steps: int | None = None,
    progress: bool = True,
    **changes,
) -> BatchedResult:
    """Train one independent run of ``preset`` per seed, all at once on the batched engine
    (``preset.n_envs`` sub-envs per run, whatever engine the preset names).

    ``changes`` replace fields of the preset's learning config (``alpha=0.05``, ...), for
    experiments that vary one thing at a time.
    """
    vector_env = preset.env.make_vector(len(seeds) * preset.n_envs)
    test = preset.test.make(preset.env, seed=TEST_SEED + seeds[0], n_runs=len(seeds))
    learning = dataclasses.replace(_learning(preset, n_steps), **changes)
    return batched_q_learning(vector_env, learning, seeds=seeds, callback=test, progress=progress)


def _learning(preset: Preset, n_steps: int | None) -> QLearningConfig:
    if n_steps is None:
        return preset.learning
    return dataclasses.replace(preset.learning, n_steps=n_steps)


def held_out_returns(
    env: EnvConfig, q_tables: np.ndarray, n_episodes: int = 500, seed: int = EVALUATION_SEED
) -> np.ndarray:
    """Greedy returns of each stacked Q-table on ``n_episodes`` fresh episodes, shape
    (R, n_episodes): all at once on tabq's vector env (which reproduces gymnasium's, see
    the tests), every table on the same episodes, seeds ``seed .. seed + n_episodes - 1``."""
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    stacked = q_tables if q_tables.ndim == 3 else q_tables[None]
    returns = vector_greedy_returns(env.make_vector(len(stacked) * n_episodes), stacked, seed)
    return returns if q_tables.ndim == 3 else returns[0]

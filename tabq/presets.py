"""Named configurations: an env, how to test it during training, and the hyperparameters.

>>> [preset.name for preset in PRESETS.values()]
['frozenlake', 'frozenlake8x8']
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import gymnasium as gym

from tabq.batched import BatchedResult, batched_q_learning
from tabq.evaluation import TEST_SEED, BlogTest, EpisodeTest, ExactTest
from tabq.learner import QLearningConfig, TrainResult, q_learning
from tabq.policy import ExponentialDecay
from tabq.vector_envs import PendulumVectorEnv, TabularVectorEnv

__all__ = [
    "PRESETS",
    "CheckpointTest",
    "EnvConfig",
    "Preset",
    "get_preset",
    "train_preset",
    "train_runs",
]


@dataclass(frozen=True)
class EnvConfig:
    """How to build the env: ``gymnasium.make(id, **kwargs)``."""

    id: str
    """the registered gymnasium id, e.g. "FrozenLake-v1"."""
    kwargs: dict = field(default_factory=dict)
    """keyword arguments of ``gymnasium.make`` (map_name, is_slippery, max_episode_steps)."""
    success_return: float | None = None
    """an episode whose return reaches this succeeded (1.0 on FrozenLake); None: no notion."""

    def make(self, render_mode: str | None = None) -> gym.Env:
        """A new instance of the env."""
        return gym.make(self.id, render_mode=render_mode, **self.kwargs)

    def make_vector(self, num_envs: int) -> gym.vector.VectorEnv:
        """``num_envs`` copies as one of tabq's numpy vector envs (same-step autoreset):
        a toy-text env from its transition table, Pendulum-v1 from its equations."""
        env = self.make()
        if hasattr(env.unwrapped, "P"):
            return TabularVectorEnv(env, num_envs)
        if self.id == "Pendulum-v1":
            return PendulumVectorEnv(
                num_envs, env.spec.max_episode_steps, g=self.kwargs.get("g", 10.0)
            )
        raise ValueError(
            f"no numpy vector env for {self.id}: the batched engine supports toy-text envs "
            "(with a transition table P) and Pendulum-v1"
        )

    @classmethod
    def from_dict(cls, data: dict) -> EnvConfig:
        return cls(**data)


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

    def make(self, env: gym.Env, seed: int = TEST_SEED):
        """The test as a callable ``q_table -> score`` on ``env`` (a separate instance).

        The exact test also scores a stack of tables at once (the batched engine's)."""
        if self.kind == "exact":
            return ExactTest(env)
        if self.kind == "episodes":
            return EpisodeTest(env, n_episodes=self.length, seed=seed)
        if self.kind == "blog":
            return BlogTest(env, n_steps=self.length, seed=seed)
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
    return QLearningConfig(**{**data, "epsilon": ExponentialDecay(**data["epsilon"])})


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
    env = preset.env.make()
    test = preset.test.make(preset.env.make(), seed=TEST_SEED + seed)
    return q_learning(env, _learning(preset, n_steps), seed=seed, callback=test, progress=progress)


def train_runs(
    preset: Preset, seeds: list[int], n_steps: int | None = None, progress: bool = True
) -> BatchedResult:
    """Train one independent run of ``preset`` per seed, all at once on the batched engine
    (``preset.n_envs`` sub-envs per run)."""
    vector_env = preset.env.make_vector(len(seeds) * preset.n_envs)
    test = preset.test.make(preset.env.make(), seed=TEST_SEED + seeds[0])
    return batched_q_learning(
        vector_env, _learning(preset, n_steps), seeds=seeds, callback=test, progress=progress
    )


def _learning(preset: Preset, n_steps: int | None) -> QLearningConfig:
    if n_steps is None:
        return preset.learning
    return dataclasses.replace(preset.learning, n_steps=n_steps)

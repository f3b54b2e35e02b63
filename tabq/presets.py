"""Named configurations: an env, how to test it during training, and the hyperparameters.

>>> [preset.name for preset in PRESETS.values()]
['frozenlake', 'frozenlake8x8']
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import gymnasium as gym

from tabq.evaluation import TEST_SEED, BlogTest, EpisodeTest, ExactTest
from tabq.learner import QLearningConfig, TrainResult, q_learning
from tabq.policy import ExponentialDecay

__all__ = ["PRESETS", "EnvConfig", "Preset", "CheckpointTest", "get_preset", "train_preset"]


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

    @classmethod
    def from_dict(cls, data: dict) -> EnvConfig:
        return cls(**data)


TEST_KINDS = ("exact", "episodes", "blog")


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
        """The test as a callable ``q_table -> score`` on ``env`` (a separate instance)."""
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
            "1M steps, epsilon x0.99999 a step to 0.1, best checkpoint by exact test",
            env=EnvConfig("FrozenLake8x8-v1", {"is_slippery": True}, success_return=1.0),
            learning=QLearningConfig(
                alpha=0.05,
                gamma=0.999,
                n_steps=1_000_000,
                epsilon=ExponentialDecay(1.0, 0.99999, 0.1),
                callback_freq=10_000,
            ),
            test=CheckpointTest("exact"),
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
    """Train ``preset`` with ``seed``, optionally for another number of environment steps.

    The periodic test runs on its own instance of the env, seeded ``TEST_SEED + seed``:
    apart from training and from the held-out evaluation.
    """
    learning = preset.learning
    if n_steps is not None:
        learning = dataclasses.replace(learning, n_steps=n_steps)
    env = preset.env.make()
    test = preset.test.make(preset.env.make(), seed=TEST_SEED + seed)
    return q_learning(env, learning, seed=seed, callback=test, progress=progress)

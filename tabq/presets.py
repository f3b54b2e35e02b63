"""Named configurations: an env and its wrappers, the periodic test, the hyperparameters.

>>> list(PRESETS)
['frozenlake', 'frozenlake8x8', 'pendulum-blog', 'pendulum']
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tabq.batched import BatchedResult, batched_q_learning
from tabq.checks import check_int
from tabq.config import CheckpointTest, Preset, QLearningConfig
from tabq.envs import EnvConfig
from tabq.evaluation import (
    EVALUATION_SEED,
    MAX_EVALUATION_EPISODES,
    TEST_SEED,
    BlogTest,
    EpisodeTest,
    ExactTest,
    VectorEpisodeTest,
    vector_greedy_returns,
)
from tabq.learner import TrainResult, q_learning
from tabq.policy import ExponentialDecay
from tabq.wrappers import gaussian_kernel_torques

__all__ = [
    "PRESETS",
    "get_preset",
    "held_out_returns",
    "train_preset",
    "train_runs",
    "with_steps",
]


def make_test(test: CheckpointTest, env: EnvConfig, seed: int, n_runs: int | None = None):
    """The periodic test as a callable ``q_table -> score``, on its own instance of the env.

    With ``n_runs`` (the batched engine), a callable ``q_tables -> scores`` instead.
    """
    if test.kind == "exact":
        return ExactTest(env.make())
    if test.kind == "episodes" and n_runs is not None:
        return VectorEpisodeTest(env.make_vector(n_runs * test.length), n_runs, seed)
    if test.kind == "episodes":
        return EpisodeTest(env.make(), n_episodes=test.length, seed=seed)
    if test.kind == "blog" and n_runs is None:
        return BlogTest(env.make(), n_steps=test.length, seed=seed)
    if test.kind == "blog":
        raise ValueError("the blog's test runs on the scalar engine only")
    return None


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
        raise ValueError(f"unknown preset {str(name)[:40]!r}; known presets: {', '.join(PRESETS)}")
    return PRESETS[name]


def with_steps(preset: Preset, n_steps: int) -> Preset:
    """The same preset with another step budget (a new, checked :class:`Preset`)."""
    return dataclasses.replace(
        preset, learning=dataclasses.replace(preset.learning, n_steps=n_steps)
    )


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
    test = make_test(preset.test, preset.env, seed=TEST_SEED + seed)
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
    test = make_test(preset.test, preset.env, TEST_SEED + seeds[0], n_runs=len(seeds))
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
    check_int("n_episodes", n_episodes, 1, MAX_EVALUATION_EPISODES)
    q_tables = np.asarray(q_tables)
    stacked = q_tables if q_tables.ndim == 3 else q_tables[None]
    vector_env = env.make_vector(1)
    expected = (vector_env.single_observation_space.n, vector_env.single_action_space.n)
    if stacked.ndim != 3 or stacked.shape[1:] != expected:
        raise ValueError(
            f"q_tables must have shape (n_runs, {expected[0]}, {expected[1]}) or "
            f"({expected[0]}, {expected[1]}) for this env, got {q_tables.shape}"
        )
    returns = vector_greedy_returns(env.make_vector(len(stacked) * n_episodes), stacked, seed)
    return returns if q_tables.ndim == 3 else returns[0]

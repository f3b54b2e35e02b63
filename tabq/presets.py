"""Named configurations: an env and its wrappers, the periodic test, the hyperparameters.

>>> list(PRESETS)
['frozenlake', 'frozenlake8x8', 'pendulum-blog', 'pendulum', 'cliffwalking', \
'maximization-bias', 'taxi']
"""

from __future__ import annotations

import dataclasses

from tabq.checks import (
    check_bool,
    check_choice,
    check_fields,
    check_instance,
    check_int,
    check_seeds,
)
from tabq.config import CheckpointTest, Preset, QLearningConfig
from tabq.engine import BlogTestRuns, EpisodeTest, PreparedEnv, train_model_runs
from tabq.envs import EnvConfig
from tabq.evaluation import TEST_SEED, ExactTest
from tabq.learner import q_learning
from tabq.policy import ExponentialDecay, LinearDecay
from tabq.results import RunsResult, TrainResult
from tabq.toy_envs import MAXIMIZATION_BIAS_ID
from tabq.wrappers import gaussian_kernel_torques

__all__ = [
    "PRESETS",
    "get_preset",
    "train_preset",
    "train_preset_runs",
    "with_learning",
]


def _checkpoint_test(test: CheckpointTest, env: PreparedEnv, seeds: list[int]):
    """The periodic test of runs with these (checked) training seeds, a callable ``q_tables
    -> scores``: the exact one on ``env``'s transition table (it only reads it), the others
    compiled, on ``env``'s arrays, each run tested on episodes (or, for the blog's test, an
    env) of its own, seeded ``TEST_SEED + seed`` as the scalar loop seeds its own.
    """
    test_seeds = [TEST_SEED + seed for seed in seeds]
    if test.kind == "exact":
        return ExactTest(env.env)
    if test.kind == "episodes":
        return EpisodeTest.on_model(env.model, test.length, test_seeds)
    if test.kind == "blog":  # compiled, as BlogTest on the env seeded TEST_SEED + seed
        return BlogTestRuns.on_model(env.model, test.length, test_seeds)
    return None


def _single(test):
    """A test of stacked tables, applied to one table."""
    return None if test is None else (lambda q_table: float(test(q_table[None])[0]))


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
            engine="compiled",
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
            engine="compiled",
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
            engine="compiled",
        ),
        Preset(
            name="pendulum",
            description="Pendulum-v1 tuned: angle/velocity in 91x81 bins, 3 kernel torques "
            "(-2, 0, 2), alpha 0.8 falling linearly to 0.01 at the last step, gamma 0.99, "
            "epsilon x0.9999996 a step to 0.05, 10M steps, bootstrapping on truncation, the "
            "final table kept (no checkpoint test)",
            env=EnvConfig(
                "Pendulum-v1",
                angle_features=True,
                bins=(91, 81),
                actions=tuple(gaussian_kernel_torques(3, sigma=0.5).round(6).tolist()),
            ),
            learning=QLearningConfig(
                alpha=LinearDecay(0.8, 0.01, 10_000_000),
                gamma=0.99,
                n_steps=10_000_000,
                epsilon=ExponentialDecay(1.0, 0.9999996, 0.05),
                callback_freq=1_000_000,
            ),
            test=CheckpointTest(None),
            engine="compiled",
        ),
        Preset(
            name="cliffwalking",
            description="CliffWalking-v1 as in Sutton and Barto's Example 6.6: epsilon 0.1 "
            "throughout, alpha 0.5, gamma 1, 25k steps (500+ episodes), a 1,000-step limit, "
            "best checkpoint by exact test; --rule sarsa learns the safe path",
            env=EnvConfig("CliffWalking-v1", {"max_episode_steps": 1_000}),
            learning=QLearningConfig(
                alpha=0.5,
                gamma=1.0,
                n_steps=25_000,
                epsilon=0.1,
                callback_freq=2_500,
            ),
            test=CheckpointTest("exact"),
            engine="compiled",
        ),
        Preset(
            name="maximization-bias",
            description="Sutton and Barto's Example 6.7 (tabq/MaximizationBias-v0): "
            "Double Q-learning, epsilon 0.1, alpha 0.1, gamma 1, 600 steps (300+ episodes), "
            "the final table; --rule q-learning shows the bias",
            env=EnvConfig(MAXIMIZATION_BIAS_ID),
            learning=QLearningConfig(
                alpha=0.1,
                gamma=1.0,
                n_steps=600,
                epsilon=0.1,
                update_rule="double-q",
                callback_freq=600,
            ),
            test=CheckpointTest(None),
            engine="compiled",
        ),
        Preset(
            name="taxi",
            description="Taxi-v4 (Taxi-v3's dynamics; the Hugging Face course's env): "
            "alpha 0.2, gamma 0.99, epsilon x0.99999 a step to 0.05, 500k steps, best "
            "checkpoint by exact test",
            env=EnvConfig("Taxi-v4"),
            learning=QLearningConfig(
                alpha=0.2,
                gamma=0.99,
                n_steps=500_000,
                epsilon=ExponentialDecay(1.0, 0.99999, 0.05),
                callback_freq=50_000,
            ),
            test=CheckpointTest("exact"),
            engine="compiled",
        ),
    )
}
"""Every preset by name."""


def get_preset(name: str) -> Preset:
    """The preset called ``name``.

    Raises:
        TypeError: if ``name`` is not a string.
        ValueError: for an unknown name, listing the known ones.
    """
    return PRESETS[check_choice("preset", name, tuple(PRESETS))]


def with_learning(preset: Preset, **changes) -> Preset:
    """The same preset with some learning fields replaced (a new, checked :class:`Preset`;
    without changes, ``preset`` itself), such as another step budget or update rule:
    ``with_learning(preset, n_steps=5_000)``."""
    hint = f"tabq.get_preset({preset!r}) gives one" if isinstance(preset, str) else ""
    check_instance("preset", preset, Preset, hint)
    check_fields(QLearningConfig, changes, "the learning config")
    if not changes:  # a Preset is checked whole when it is made, and frozen
        return preset
    return dataclasses.replace(preset, learning=dataclasses.replace(preset.learning, **changes))


def _learning(preset: Preset, n_steps: int | None, changes: dict) -> QLearningConfig:
    """``preset``'s learning config with ``changes``, and ``n_steps`` unless it is None,
    checked (the preset too)."""
    steps = {} if n_steps is None else {"n_steps": n_steps}
    return with_learning(preset, **changes, **steps).learning


def train_preset(
    preset: Preset, seed: int, n_steps: int | None = None, progress: bool = True
) -> TrainResult:
    """Train ``preset`` with ``seed`` on the engine it names, optionally for another number
    of environment steps.

    The periodic test plays episodes of its own, seeded ``TEST_SEED + seed``, apart from
    training and from the held-out evaluation (the exact one plays none: it reads ``P``).
    """
    learning = _learning(preset, n_steps, {})
    seed = check_int("seed", seed, 0)
    check_bool("progress", progress)
    if preset.engine == "compiled":
        return _train_compiled(preset, learning, [seed], progress).run(0)
    env = PreparedEnv(preset.env)  # trained on; the test reads it (or its arrays) only
    test = _single(_checkpoint_test(preset.test, env, [seed]))
    return q_learning(env.env, learning, seed=seed, callback=test, progress=progress)


def train_preset_runs(
    preset: Preset,
    seeds: list[int],
    n_steps: int | None = None,
    progress: bool = True,
    **changes,
) -> RunsResult:
    """Train one independent run of ``preset`` per seed, all at once on the compiled engine
    (``preset.n_envs`` envs per run, whatever engine the preset names). Run ``r`` is the run
    ``train_preset(preset, seeds[r])`` trains, bit for bit, its periodic test included: each
    run is tested on episodes (or an env) of its own, seeded as the scalar loop seeds them.

    ``changes`` replace fields of the preset's learning config (``alpha=0.05``, ...), for
    experiments that vary one thing at a time.
    """
    learning = _learning(preset, n_steps, changes)
    seeds = check_seeds(seeds)
    check_bool("progress", progress)
    return _train_compiled(preset, learning, seeds, progress)


def _train_compiled(
    preset: Preset, learning: QLearningConfig, seeds: list[int], progress: bool
) -> RunsResult:
    """The runs of ``preset`` with its ``learning`` replaced, all checked: its env built and
    its arrays read once, for the engine and the periodic test alike."""
    env = PreparedEnv(preset.env)
    test = _checkpoint_test(preset.test, env, seeds)
    return train_model_runs(env.model, learning, seeds, preset.n_envs, test, progress)

"""Every public function and class of tabq, tabq.engine and tabq.plots, each parameter in
turn given a value of the wrong kind: it refuses it with a TypeError or a ValueError, never
another error (an AttributeError from deep inside), and accepts None only where None is the
parameter's default or in its declared type.

The messages themselves are specified one by one in ``test_checks.py``; this is the sweep
that finds the parameter nobody thought to check.
"""

import importlib.metadata
import inspect
import warnings

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pytest

import tabq
from tabq import engine, plots

from .conftest import at_most

WRONG_VALUES = {
    "None": None,
    "a string": "x",
    "-1": -1,
    "2.5": 2.5,
    "NaN": float("nan"),
    "True": True,
    "[]": [],
    "10**30": 10**30,
    "{}": {},
}

NOT_SWEPT = {
    "TrainResult": "a result tabq builds and returns",
    "RunsResult": "a result tabq builds and returns",
    "LakeScores": "a result tabq builds and returns",
    "td_target": "every step's arithmetic; QLearningConfig checks its inputs once",
    "td_update": "every step's arithmetic; QLearningConfig checks its inputs once",
    "expected_sarsa_value": "every step's arithmetic; QLearningConfig checks its inputs once",
    "double_q_value": "every step's arithmetic; QLearningConfig checks its inputs once",
    "engine.train_model_runs": "the loop on plain data: train_runs and train_preset_runs "
    "check its arguments, once",
    "Estimate": "a result tabq builds and returns",
}


def frozen_lake(**keywords):
    return gym.make("FrozenLake-v1", **keywords)


def valid_calls(tmp_path):
    """A call of every swept name that works, as (callable, keyword arguments)."""
    q_table = np.zeros((16, 4))
    model = tabq.tabular_model(frozen_lake())
    preset = tabq.get_preset("frozenlake")
    run_file = tabq.save_run(tmp_path / "run.npz", q_table, preset, 0)
    return {
        "ExponentialDecay": (tabq.ExponentialDecay, dict(start=1.0, factor=0.9, floor=0.1)),
        "LinearDecay": (tabq.LinearDecay, dict(start=1.0, floor=0.1, n_steps=10)),
        "greedy_action": (
            tabq.greedy_action,
            dict(
                q_values=np.zeros(4), rng=np.random.default_rng(0), random_ties=True, n_valid=None
            ),
        ),
        "CheckpointTest": (tabq.CheckpointTest, dict(kind="exact", length=10)),
        "agent_generator": (tabq.agent_generator, dict(seed=0)),
        "Preset": (
            tabq.Preset,
            dict(
                name="p", description="d", env=preset.env, learning=preset.learning,
                test=preset.test, engine="compiled", n_envs=2,
            ),
        ),
        "QLearningConfig": (
            tabq.QLearningConfig,
            dict(
                alpha=0.1, gamma=0.9, n_steps=10, epsilon=tabq.LinearDecay(), random_ties=True,
                truncation_is_terminal=False, callback_freq=5, update_rule="sarsa",
            ),
        ),
        "q_learning": (
            tabq.q_learning,
            dict(
                env=frozen_lake(), config=tabq.QLearningConfig(n_steps=10), seed=0,
                callback=None, progress=False,
            ),
        ),
        "EnvConfig": (
            tabq.EnvConfig,
            dict(
                id="Pendulum-v1", kwargs={"g": 9.8}, success_return=-100.0, angle_features=True,
                bins=(5, 5), bins_low=(None, -4.0), bins_high=(None, 4.0), extra_top_bin=False,
                actions=(-2.0, 2.0), time_buckets=4,
            ),
        ),
        "MaximizationBiasEnv": (tabq.MaximizationBiasEnv, dict(n_b_actions=10, render_mode=None)),
        "AngleFeatures": (tabq.AngleFeatures, dict(env=gym.make("Pendulum-v1"))),
        "BoxBins": (tabq.BoxBins, dict(low=[0.0], high=[1.0], bins=3, extra_top_bin=False)),
        "DiscreteActions": (
            tabq.DiscreteActions,
            dict(env=gym.make("Pendulum-v1"), actions=[-1.0, 1.0]),
        ),
        "DiscretizeBox": (
            tabq.DiscretizeBox,
            dict(
                env=gym.make("Pendulum-v1"), bins=3, low=[None, None, -4.0],
                high=[None, None, 4.0], extra_top_bin=False,
            ),
        ),
        "TimeBuckets": (tabq.TimeBuckets, dict(env=frozen_lake(), n_buckets=4)),
        "angle_features": (tabq.angle_features, dict(obs=np.array([1.0, 0.0, 0.0]))),
        "bin_indices": (
            tabq.bin_indices,
            dict(obs=np.array([0.5]), bins=tabq.BoxBins([0.0], [1.0], 3)),
        ),
        "gaussian_kernel_torques": (
            tabq.gaussian_kernel_torques,
            dict(n_torques=5, sigma=0.5, amplitude=2.0, mu=0.0),
        ),
        "exact_greedy_return": (
            tabq.exact_greedy_return,
            dict(model=model, q_table=q_table, gamma=0.9),
        ),
        "greedy_policy": (tabq.greedy_policy, dict(q_table=q_table)),
        "optimal_return": (tabq.optimal_return, dict(model=model, gamma=0.9)),
        "tabular_model": (tabq.tabular_model, dict(env=frozen_lake())),
        "time_bucket_greedy_return": (
            tabq.time_bucket_greedy_return,
            dict(model=model, q_table=np.zeros((64, 4)), n_buckets=4, gamma=0.9),
        ),
        "value_iteration": (
            tabq.value_iteration,
            dict(model=model, gamma=0.9, horizon=10, tolerance=1e-9, max_iterations=100),
        ),
        "BlogTest": (tabq.BlogTest, dict(env=frozen_lake(), n_steps=10, seed=0)),
        "ExactTest": (tabq.ExactTest, dict(env=frozen_lake(), gamma=1.0)),
        "bootstrap_ci": (
            tabq.bootstrap_ci,
            dict(values=np.arange(4.0), confidence=0.9, n_resamples=10, seed=0),
        ),
        "greedy_returns": (
            tabq.greedy_returns,
            dict(env=frozen_lake(), q_table=q_table, n_episodes=2, seed=0),
        ),
        "keep_best": (
            tabq.keep_best,
            dict(best_q_table=q_table.copy(), best_score=0.0, q_table=q_table, score=1.0),
        ),
        "get_preset": (tabq.get_preset, dict(name="frozenlake")),
        "random_lake": (tabq.random_lake, dict(size=4, map_seed=0, max_episode_steps=20)),
        "random_lake_scores": (
            tabq.random_lake_scores,
            dict(
                sizes=[4], maps_per_size=1, learning=tabq.QLearningConfig(n_steps=10), seeds=[0],
                max_episode_steps=20,
            ),
        ),
        "held_out_returns": (
            tabq.held_out_returns,
            dict(env_config=preset.env, q_tables=q_table, n_episodes=2, seed=0),
        ),
        "train_preset": (
            tabq.train_preset,
            dict(preset=preset, seed=0, n_steps=100, progress=False),
        ),
        "train_preset_runs": (
            tabq.train_preset_runs,
            dict(preset=preset, seeds=[0], n_steps=100, progress=False),
        ),
        "load_run": (tabq.load_run, dict(path=run_file)),
        "Run": (tabq.Run, dict(q_table=q_table, preset=preset, seed=0, best_test_score=0.5)),
        "save_run": (
            tabq.save_run,
            dict(
                path=tmp_path / "saved.npz", q_table=q_table, preset=preset, seed=0,
                best_test_score=0.5,
            ),
        ),
        "train_runs": (
            tabq.train_runs,
            dict(
                env_config=preset.env, config=tabq.QLearningConfig(n_steps=100), seeds=[0],
                n_envs=2, callback=None, progress=False,
            ),
        ),
        "EpisodeTest": (
            tabq.EpisodeTest,
            dict(env_config=preset.env, n_episodes=3, seeds=[0]),
        ),
        "engine.BlogTestRuns": (
            engine.BlogTestRuns,
            dict(env_config=preset.env, n_steps=10, seeds=[0]),
        ),
        "engine.env_model": (engine.env_model, dict(env_config=preset.env)),
        "engine.PreparedEnv": (engine.PreparedEnv, dict(env_config=preset.env)),
        "engine.steps_env": (engine.steps_env, dict(env_config=preset.env)),
        "Ablation": (tabq.Ablation, dict(preset=preset, seeds=[0, 1], n_episodes=None)),
        "mean_interval": (tabq.mean_interval, dict(values=np.arange(4.0), confidence=0.9)),
        "paired_difference": (
            tabq.paired_difference,
            dict(scores_a=np.arange(4.0), scores_b=np.zeros(4), confidence=0.9),
        ),
        "plots.plot_interval": (
            plots.plot_interval,
            dict(x=1.0, values=np.arange(4.0), ax=None, label="a", confidence=0.9),
        ),
        "plots.plot_band": (
            plots.plot_band,
            dict(x=np.arange(3), values=np.zeros((4, 3)), ax=None, label="a", confidence=0.9),
        ),
        "plots.plot_cliffwalking_paths": (
            plots.plot_cliffwalking_paths,
            dict(paths={"edge": [36, 24, 25]}, ax=None, title="t"),
        ),
        "plots.plot_epsilon_schedule": (
            plots.plot_epsilon_schedule,
            dict(schedule=tabq.ExponentialDecay(), n_steps=100, ax=None),
        ),
        "plots.plot_frozenlake_policy": (
            plots.plot_frozenlake_policy,
            dict(desc=frozen_lake().unwrapped.desc, q_table=q_table, ax=None, title="t"),
        ),
        "plots.plot_gaussian_kernel": (
            plots.plot_gaussian_kernel,
            dict(sigmas=(0.2, 0.4), amplitude=2.0, mu=0.0, n_points=20, ax=None),
        ),
        "plots.plot_learning_curve": (
            plots.plot_learning_curve,
            dict(episode_returns=np.zeros(200), episode_lengths=np.ones(200), window=10, ax=None),
        ),
        "plots.plot_pendulum_map": (
            plots.plot_pendulum_map,
            dict(values=np.zeros(12), bins=(3, 4), ax=None, title="t", label="l", cmap="viridis"),
        ),
        "plots.plot_torque_set": (
            plots.plot_torque_set,
            dict(torques=[-1.0, 1.0], ax=None, label="l", y=0.0),
        ),
        "plots.rolling_mean": (plots.rolling_mean, dict(values=np.zeros(10), window=3)),
        "plots.plot_bands": (
            plots.plot_bands,
            dict(x=[1, 2], curves={"a": np.zeros((3, 2))}, ax=None, confidence=0.9),
        ),
        "plots.slice_means": (
            plots.slice_means,
            dict(end_steps=[3, 8], values=[1.0, 2.0], n_steps=10, n_slices=2),
        ),
        "exact_greedy_values": (
            tabq.exact_greedy_values,
            dict(model=model, q_table=q_table, gamma=0.9),
        ),
        "record_gif": (
            tabq.record_gif,
            dict(
                env=frozen_lake(render_mode="rgb_array"), q_table=q_table,
                path=tmp_path / "a.gif", n_episodes=1, seed=0, frame_duration_ms=100,
                downsample=1,
            ),
        ),
    }  # fmt: skip


def public_callables():
    """The callables of ``tabq.__all__``, and those of engine's and plots' ``__all__`` that
    the package does not export itself, as "engine.train_runs"."""
    exported = {id(getattr(tabq, name)) for name in tabq.__all__}
    names = [name for name in tabq.__all__ if callable(getattr(tabq, name))]
    for module in (engine, plots):
        prefix = module.__name__.removeprefix("tabq.")
        names += [
            f"{prefix}.{name}"
            for name in module.__all__
            if callable(getattr(module, name)) and id(getattr(module, name)) not in exported
        ]
    return sorted(name for name in names if not inspect.ismodule(getattr(tabq, name, None)))


def test_the_package_holds_nothing_public_beyond_its_api_and_its_modules():
    # a name imported into tabq/__init__.py for its own use would pass for the API
    stray = [
        name
        for name, value in vars(tabq).items()
        if not name.startswith("_") and name not in tabq.__all__ and not inspect.ismodule(value)
    ]
    assert stray == []
    assert tabq.__version__ == importlib.metadata.version("tabq")


def test_every_public_callable_is_swept_or_says_why_not(tmp_path):
    swept = set(valid_calls(tmp_path))
    assert sorted(swept | set(NOT_SWEPT)) == public_callables()
    assert not swept & set(NOT_SWEPT)


@pytest.mark.parametrize("name", sorted(set(public_callables()) - set(NOT_SWEPT)))
def test_a_wrong_argument_gets_a_type_or_value_error_and_nothing_else(tmp_path, name):
    call, arguments = valid_calls(tmp_path)[name]
    parameters = inspect.signature(call).parameters
    passed_on = {"changes", "plot_kwargs", "imshow_kwargs"}  # to a preset or to matplotlib
    assert set(arguments) == set(parameters) - passed_on, "the valid call gives every parameter"
    call(**arguments)
    plt.close("all")
    wrong = []
    for parameter in arguments:
        declared = parameters[parameter]
        for label, value in WRONG_VALUES.items():
            if parameter == "path" and isinstance(value, str):
                continue  # a string is a path
            with warnings.catch_warnings(), at_most(seconds=20):
                warnings.simplefilter("ignore")  # gymnasium's checker warns before it fails
                try:
                    call(**{**arguments, parameter: value})
                except (TypeError, ValueError):
                    continue
                except Exception as error:  # what this test is for
                    wrong.append(f"{parameter}={label}: {type(error).__name__}: {error}")
                    continue
                finally:
                    plt.close("all")
            if value is None and declared.default is not None and "None" not in declared.annotation:
                wrong.append(f"{parameter}=None accepted, though neither its default nor its type")
    assert wrong == []

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest

from tabq.bounds import MAX_ENVS
from tabq.config import CheckpointTest, Preset
from tabq.envs import EnvConfig
from tabq.evaluation import TEST_SEED, BlogTest
from tabq.learner import q_learning
from tabq.planning import (
    exact_greedy_return,
    optimal_return,
    tabular_model,
    time_bucket_greedy_return,
)
from tabq.policy import ExponentialDecay, LinearDecay
from tabq.presets import PRESETS, get_preset, train_preset, train_preset_runs, with_learning
from tabq.wrappers import gaussian_kernel_torques


def test_frozenlake_keeps_the_blogs_learning_hyperparameters():
    preset = get_preset("frozenlake")
    assert preset.env.make().spec.id == "FrozenLake-v1"
    assert preset.env.make().unwrapped.desc.shape == (4, 4)
    assert preset.env.make().spec.kwargs["is_slippery"] is True
    learning = preset.learning
    assert (learning.alpha, learning.gamma, learning.n_steps) == (0.1, 0.99, 100_000)
    epsilon = learning.epsilon
    assert (epsilon.start, epsilon.factor, epsilon.floor) == (1.0, 0.99995, 0.1)
    assert learning.callback_freq == 5_000
    assert learning.truncation_is_terminal is False


def test_frozenlake8x8_has_the_registered_200_step_limit():
    env = get_preset("frozenlake8x8").env.make()
    assert env.spec.id == "FrozenLake8x8-v1"
    assert tabular_model(env).horizon == 200
    assert env.observation_space == gym.spaces.Discrete(64)


def json_round_trip(preset: Preset) -> Preset:
    return Preset.from_dict(json.loads(json.dumps(preset.to_dict())))


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_round_trips_through_json(name):
    assert json_round_trip(get_preset(name)) == get_preset(name)


def test_a_linear_schedule_round_trips_as_linear():
    preset = get_preset("frozenlake")
    preset = dataclasses.replace(
        preset, learning=dataclasses.replace(preset.learning, epsilon=LinearDecay(1.0, 0.05, 10))
    )
    restored = json_round_trip(preset)
    assert restored == preset and isinstance(restored.learning.epsilon, LinearDecay)


def test_a_scheduled_alpha_round_trips_as_its_kind():
    preset = with_learning(get_preset("frozenlake"), alpha=ExponentialDecay(0.5, 0.999, 0.01))
    restored = json_round_trip(preset)
    assert restored == preset and isinstance(restored.learning.alpha, ExponentialDecay)
    assert preset.to_dict()["learning"]["alpha"]["kind"] == "exponential"


def test_an_unknown_test_kind_is_refused():
    with pytest.raises(ValueError, match="test kind must be one of"):
        CheckpointTest("lucky")


@pytest.mark.parametrize(
    ("change", "error", "message"),
    [
        ({"name": None}, TypeError, "preset name must be a string, got NoneType"),
        ({"description": 3}, TypeError, "preset description must be a string, got int"),
        ({"description": "x" * 1_001}, ValueError, "at most 1000 characters, got 1,001"),
        ({"name": "x" * 1_001}, ValueError, "preset name must be at most 1000 characters"),
        (
            {"learning": {"alpha": 0.1}},
            TypeError,
            r"^preset learning must be a tabq.QLearningConfig, got dict \{'alpha': 0.1\}$",
        ),
        (
            {"n_envs": 2, "engine": "scalar"},
            ValueError,
            "the scalar engine runs one env, got n_envs=2",
        ),
        # the compiled engine's own bound: a preset it accepts, it trains
        ({"n_envs": 100_001}, ValueError, r"n_envs must be an integer in \[1, 100000\]"),
    ],
)
def test_a_preset_s_fields_are_checked_naming_what_came(change, error, message):
    with pytest.raises(error, match=message):
        dataclasses.replace(get_preset("frozenlake"), **change)


@pytest.mark.parametrize("engine", ["scalar", "compiled"])
def test_a_presets_blog_test_runs_on_an_env_seeded_test_seed_plus_the_seed(engine):
    """The reference: the scalar loop with BlogTest built by hand, not by the preset."""
    preset = with_learning(
        dataclasses.replace(
            get_preset("frozenlake"), test=CheckpointTest("blog", 200), engine=engine
        ),
        n_steps=20_000,
    )
    seed = 3
    reference = q_learning(
        preset.env.make(),
        preset.learning,
        seed=seed,
        callback=BlogTest(preset.env.make(), n_steps=200, seed=TEST_SEED + seed),
        progress=False,
    )
    result = train_preset(preset, seed=seed, progress=False)
    np.testing.assert_array_equal(result.test_scores, reference.test_scores)
    assert len(set(result.test_scores)) > 1  # (the test moved: a real comparison)
    np.testing.assert_array_equal(result.best_q_table, reference.best_q_table)


def test_sizes_at_their_bounds_are_accepted():
    preset = dataclasses.replace(
        get_preset("frozenlake"), name="x" * 1_000, description="y" * 1_000
    )
    assert len(preset.name) == len(preset.description) == 1_000
    lake = EnvConfig("FrozenLake-v1", {"desc": ["S" + "F" * 31, *["F" * 32] * 30, "F" * 31 + "G"]})
    assert lake.make().observation_space.n == 1_024  # MAX_MAP_CELLS
    # 100 x 100 x 100 bins x 10 torques: MAX_TABLE_ENTRIES, 10,000,000
    torques = tuple(np.linspace(-2.0, 2.0, 10))
    pendulum = EnvConfig("Pendulum-v1", bins=(100, 100, 100), actions=torques)
    with pytest.raises(ValueError, match="would have 11,000,000 entries, more than 10,000,000"):
        dataclasses.replace(pendulum, actions=(*torques, 0.0))


def test_a_time_bucketed_preset_keeps_its_best_table_by_the_exact_test_on_both_engines():
    frozenlake = get_preset("frozenlake")
    bucketed = dataclasses.replace(
        frozenlake, env=dataclasses.replace(frozenlake.env, time_buckets=4), engine="scalar"
    )
    scalar = train_preset(bucketed, seed=1, n_steps=20_000, progress=False)
    compiled = train_preset(
        dataclasses.replace(bucketed, engine="compiled"), seed=1, n_steps=20_000, progress=False
    )
    np.testing.assert_array_equal(compiled.best_q_table, scalar.best_q_table)
    model = tabular_model(bucketed.env.make())
    exact = time_bucket_greedy_return(model, scalar.best_q_table, 4)
    untrained = time_bucket_greedy_return(model, np.zeros((64, 4)), 4)  # uniformly random
    assert scalar.best_score == compiled.best_score == exact > 10 * untrained


def test_a_preset_with_the_most_envs_accepted_trains_on_the_compiled_engine():
    preset = dataclasses.replace(
        get_preset("frozenlake"), n_envs=MAX_ENVS, test=CheckpointTest(None)
    )
    # the check is that this trains at all: the engine once refused what the preset accepted
    result = train_preset(preset, seed=0, n_steps=2 * MAX_ENVS, progress=False)
    assert result.q_table.shape == (16, 4)


@pytest.mark.parametrize("seed", range(5))
def test_frozenlake_reaches_072_exact_success_for_every_seed(seed):
    # the target, checked on the exact success probability, not on samples
    preset = get_preset("frozenlake")
    result = train_preset(preset, seed=seed, progress=False)
    assert exact_greedy_return(tabular_model(preset.env.make()), result.best_q_table) >= 0.72


def test_pendulum_blog_is_the_blogs_configuration_as_published():
    preset = get_preset("pendulum-blog")
    env = preset.env.make()
    assert env.spec.id == "Pendulum-v1" and env.spec.max_episode_steps == 200
    assert preset.env.bins == (10, 10, 10) and preset.env.extra_top_bin
    assert env.observation_space == gym.spaces.Discrete(11**3)  # with its off-by-one bin
    np.testing.assert_allclose(
        preset.env.actions, gaussian_kernel_torques(11, sigma=0.5), atol=1e-6
    )
    learning = preset.learning
    assert (learning.alpha, learning.gamma, learning.n_steps) == (0.2, 0.99, 1_000_000)
    assert (learning.epsilon.factor, learning.epsilon.floor) == (0.99995, 0.1)
    assert learning.truncation_is_terminal is True
    assert (preset.test.kind, preset.test.length, learning.callback_freq) == ("blog", 1_000, 5_000)


def test_the_tuned_pendulum_observes_angle_and_velocity_in_discrete_bins():
    preset = get_preset("pendulum")
    env = preset.env.make()
    assert preset.engine == "compiled"
    assert env.observation_space == gym.spaces.Discrete(int(np.prod(preset.env.bins)))
    assert env.action_space == gym.spaces.Discrete(len(preset.env.actions))
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert preset.learning.truncation_is_terminal is False


def test_the_chapter_6_presets_use_the_book_s_parameters():
    cliff, bias = get_preset("cliffwalking").learning, get_preset("maximization-bias").learning
    for learning in (cliff, bias):
        assert [learning.epsilon_at(step) for step in (0, 10**6)] == [0.1, 0.1]
        assert learning.gamma == 1.0
    assert (cliff.alpha, bias.alpha, bias.update_rule) == (0.5, 0.1, "double-q")


@pytest.mark.parametrize("seed", range(3))
def test_cliffwalking_q_learning_learns_the_edge_and_sarsa_a_safer_path(seed):
    preset = get_preset("cliffwalking")
    model = tabular_model(preset.env.make())
    q_learning = train_preset(preset, seed=seed, progress=False)
    sarsa = train_preset_runs(preset, [seed], progress=False, update_rule="sarsa").run(0)
    assert exact_greedy_return(model, q_learning.best_q_table) == optimal_return(model) == -13
    assert -17 <= exact_greedy_return(model, sarsa.best_q_table) < -13


@pytest.mark.parametrize("seed", range(3))
def test_taxi_comes_within_0_05_of_the_exact_optimum(seed):
    preset = get_preset("taxi")
    model = tabular_model(preset.env.make())
    result = train_preset(preset, seed=seed, progress=False)
    assert exact_greedy_return(model, result.best_q_table) >= optimal_return(model) - 0.05


def test_double_q_learning_never_goes_left_more_than_at_its_start_where_q_learning_does():
    """Over 2,000 runs of Example 6.7, Q-learning goes left far more often than half the
    time early on; Double Q-learning never does (the standard error is about 0.011)."""
    preset = get_preset("maximization-bias")
    left = {}
    for rule in ("q-learning", "double-q"):
        result = train_preset_runs(preset, range(2_000), progress=False, update_rule=rule)
        lengths = np.array([run_lengths[:300] for run_lengths in result.episode_lengths])
        left[rule] = np.mean(lengths == 2, axis=0)
    assert left["q-learning"][:20].max() > 0.6
    assert left["double-q"][:20].max() < 0.55
    assert left["double-q"][-100:].mean() < left["q-learning"][-100:].mean()


@pytest.mark.parametrize("kind", ["exact", "episodes", "blog", None])
@pytest.mark.parametrize("engine", ["compiled", "scalar"])
def test_a_preset_builds_its_env_once_for_training_and_its_test(monkeypatch, kind, engine):
    preset = dataclasses.replace(
        get_preset("frozenlake"), test=CheckpointTest(kind, length=10), engine=engine
    )
    built, make = [], EnvConfig.make
    monkeypatch.setattr(
        EnvConfig, "make", lambda self, **kw: built.append(self) or make(self, **kw)
    )
    if engine == "compiled":
        train_preset_runs(preset, [0, 1], n_steps=2_000, progress=False)
    else:
        train_preset(preset, seed=0, n_steps=2_000, progress=False)
    assert built == [preset.env]

"""The Python API's boundary: one set of checks, the same answer everywhere."""

import dataclasses
import re

import gymnasium as gym
import numpy as np
import pytest

from tabq.checks import check_bool, check_instance, check_int, check_real
from tabq.config import CheckpointTest, Preset, QLearningConfig
from tabq.engine import BlogTestRuns, EpisodeTest, held_out_returns
from tabq.engine import train_runs as train_runs_on_engine
from tabq.envs import EnvConfig
from tabq.evaluation import BlogTest, ExactTest, bootstrap_ci, greedy_returns, keep_best
from tabq.learner import double_q_value, q_learning
from tabq.pcg64 import generator_states
from tabq.planning import (
    TabularModel,
    exact_greedy_return,
    greedy_policy,
    optimal_return,
    policy_values,
    tabular_model,
    time_bucket_greedy_return,
    value_iteration,
)
from tabq.plots import plot_cliffwalking_paths, plot_frozenlake_policy
from tabq.policy import ExponentialDecay, LinearDecay, greedy_action
from tabq.presets import get_preset, train_preset, train_preset_runs
from tabq.recording import record_frames
from tabq.runs import Run, load_run, save_run
from tabq.toy_envs import MAXIMIZATION_BIAS_ID
from tabq.wrappers import (
    AngleFeatures,
    BoxBins,
    DiscreteActions,
    DiscretizeBox,
    TimeBuckets,
    angle_features,
    bin_indices,
    gaussian_kernel_torques,
)


@pytest.mark.parametrize("value", [3, np.int64(3), np.uint8(3)])
def test_integers_of_any_kind_are_integers(value):
    assert check_int("n", value, low=1) == 3 and type(check_int("n", value)) is int


@pytest.mark.parametrize("value", [0.5, np.float32(0.5), np.float64(0.5), 1])
def test_reals_of_any_kind_are_reals(value):
    assert check_real("x", value, 0.0, 1.0) == float(value)


def test_closed_bounds_hold_their_ends_and_open_ones_refuse_them():
    assert check_real("x", 0.0, 0.0, 1.0) == 0.0 and check_real("x", 1.0, 0.0, 1.0) == 1.0
    with pytest.raises(ValueError, match=r"x must be a finite number in \(0.0, 1.0\], got 0.0"):
        check_real("x", 0.0, 0.0, 1.0, low_open=True)
    with pytest.raises(ValueError, match=r"x must be a finite number in \[0.0, 1.0\), got 1.0"):
        check_real("x", 1.0, 0.0, 1.0, high_open=True)


@pytest.mark.parametrize("check", [check_int, check_real])
@pytest.mark.parametrize("value", [True, np.bool_(False)])
def test_bools_are_not_numbers(check, value):
    with pytest.raises(TypeError, match=r"x must be an? (integer|real number), got bool"):
        check("x", value)


def test_bool_checks_refuse_strings_and_numbers():
    for value in ("no", 0, None):
        with pytest.raises(TypeError, match="flag must be true or false"):
            check_bool("flag", value)


@pytest.mark.parametrize("check", [check_int, check_real, check_bool])
def test_a_refused_array_is_shown_on_one_short_line(check):
    with pytest.raises(TypeError) as refusal:
        check("x", np.zeros((16, 4)))
    message = str(refusal.value)
    assert message.startswith("x must be ") and "got ndarray array([[0., 0., " in message
    assert "\n" not in message and len(message) < 120


@pytest.mark.parametrize(
    "cls, hint, name",
    [
        (Preset, "", "tabq.Preset"),  # exported: named as the user reaches it
        (ExactTest, "", "tabq.ExactTest"),
        (TabularModel, "tabular_model(env) gives one", "tabq.planning.TabularModel"),
        (gym.Env, "", "gymnasium.Env"),  # another package's: by its package, not gymnasium.core
    ],
)
def test_a_wrong_instance_is_named_by_how_the_user_reaches_its_class(cls, hint, name):
    shown_hint = rf" \({re.escape(hint)}\)" if hint else ""
    with pytest.raises(
        TypeError, match=rf"^thing must be a {re.escape(name)}{shown_hint}, got int 3$"
    ):
        check_instance("thing", 3, cls, hint)


def test_a_right_instance_is_returned_as_it_came():
    config = QLearningConfig()
    assert check_instance("config", config, QLearningConfig) is config


def frozen_lake():
    return gym.make("FrozenLake-v1")


class StatesFromOne(gym.ObservationWrapper):
    """FrozenLake's states numbered 1 to 16."""

    def __init__(self, env):
        super().__init__(env)
        self.observation_space = gym.spaces.Discrete(16, start=1)

    def observation(self, observation):
        return observation + 1


@pytest.mark.parametrize(
    "call, error, message",
    [
        (
            lambda: QLearningConfig(alpha=True),
            TypeError,
            r"alpha must be a real number or a schedule .*, got bool",
        ),
        (lambda: QLearningConfig(n_steps=2.0), TypeError, "n_steps must be an integer, got float"),
        (lambda: ExponentialDecay(factor=True), TypeError, "schedule factor must be a real number"),
        (lambda: ExponentialDecay(floor=float("nan")), ValueError, "schedule floor must be a fin"),
        (lambda: LinearDecay(n_steps=10.0), TypeError, "schedule n_steps must be an integer"),
        (lambda: BlogTest(frozen_lake(), n_steps=2.5), TypeError, "n_steps must be an integer"),
        (
            lambda: record_frames(
                gym.make("FrozenLake-v1", render_mode="rgb_array"),
                np.zeros((16, 4)),
                n_episodes=2.0,
            ),
            TypeError,
            "n_episodes must be an integer, got float 2.0",
        ),
        (
            lambda: EpisodeTest(EnvConfig("FrozenLake-v1"), n_episodes=0, seeds=[0]),
            ValueError,
            r"n_episodes must be an integer in \[1, 1000000\], got 0",
        ),
        (
            lambda: held_out_returns(EnvConfig("FrozenLake-v1"), np.zeros((2, 64, 4))),
            ValueError,
            r"q_tables must have shape \(n_runs, 16, 4\) or \(16, 4\) for this env, got \(2, 64",
        ),
        (
            lambda: held_out_returns(EnvConfig("FrozenLake-v1"), np.zeros((11, 16, 4)), 10**6),
            ValueError,
            r"one evaluation plays at most 10,000,000 \(table, episode\) pairs, got 11 tables x "
            "1,000,000 episodes",
        ),
        (
            lambda: train_preset_runs(
                dataclasses.replace(get_preset("frozenlake"), test=CheckpointTest("episodes")),
                range(10_001),
                progress=False,
            ),
            ValueError,
            "at most 10,000,000 .* pairs, got 10,001 tables x 1,000 episodes",
        ),
        (
            lambda: greedy_returns(frozen_lake(), np.zeros((16, 4), dtype=int), 3),
            TypeError,
            "a Q-table must be a float numpy array",
        ),
        (
            lambda: value_iteration(tabular_model(frozen_lake()), gamma=1.5),
            ValueError,
            r"gamma must be a finite number in \[0.0, 1.0\], got 1.5",
        ),
        (
            lambda: value_iteration(tabular_model(frozen_lake()), 0.9, horizon=-5),
            ValueError,
            r"horizon must be an integer in \[1, 1000000\], got -5",
        ),
        (
            lambda: bootstrap_ci(np.ones(3), n_resamples=0),
            ValueError,
            r"n_resamples must be an integer in \[1, 1000000\], got 0",
        ),
        (
            lambda: gaussian_kernel_torques(amplitude=float("nan")),
            ValueError,
            "amplitude must be a finite number",
        ),
        (
            lambda: gaussian_kernel_torques(amplitude=0),
            ValueError,
            r"amplitude must be a finite number in \(0.0, inf\), got 0.0",
        ),
        (
            lambda: q_learning(frozen_lake(), QLearningConfig(n_steps=10), seed=None),
            TypeError,
            "seed must be an integer, got NoneType",
        ),
        (
            lambda: q_learning("FrozenLake-v1", QLearningConfig(n_steps=10), seed=0),
            TypeError,
            r"^env must be a gymnasium.Env \(gymnasium.make\(...\) gives one\), "
            r"got str 'FrozenLake-v1'$",
        ),
        (
            lambda: train_preset_runs(get_preset("frozenlake"), 5, progress=False),
            TypeError,
            "seeds must be a sequence of integers, got int 5",
        ),
        (
            lambda: train_preset_runs(get_preset("frozenlake"), "01", progress=False),
            TypeError,
            "seeds must be a sequence of integers, got str '01'",
        ),
        (
            lambda: train_preset_runs(get_preset("frozenlake"), [], progress=False),
            ValueError,
            "seeds must hold at least one seed, got none",
        ),
        (
            lambda: train_preset_runs(
                get_preset("frozenlake"), range(100_001), n_steps=10, progress=False
            ),
            ValueError,
            "seeds must hold at most 100,000 seeds, got 100,001",
        ),
        (
            lambda: train_runs_on_engine(
                get_preset("taxi").env,
                QLearningConfig(n_steps=10),
                seeds=range(40_000),
                progress=False,
            ),
            ValueError,
            r"40,000 runs of a \(500, 6\) Q-table hold 120,000,000 entries, more than one call "
            r"takes \(100,000,000\); train fewer seeds per call",
        ),
        (
            lambda: train_runs_on_engine(
                EnvConfig("FrozenLake-v1"),
                QLearningConfig(n_steps=10),
                seeds=range(101),
                n_envs=100_000,
                progress=False,
            ),
            ValueError,
            r"101 runs of 100,000 envs step 10,100,000 envs, more than one call takes "
            r"\(10,000,000\); train fewer seeds per call",
        ),
        (
            lambda: train_preset_runs("frozenlake", [0], progress=False),
            TypeError,
            r"^preset must be a tabq.Preset \(tabq.get_preset\('frozenlake'\) gives one\), "
            r"got str 'frozenlake'$",
        ),
        (
            lambda: train_preset(get_preset("frozenlake"), seed="0", progress=False),
            TypeError,
            "seed must be an integer, got str '0'",
        ),
        (
            lambda: train_preset_runs(get_preset("frozenlake"), [0], progress=False, alhpa=0.2),
            ValueError,
            r"the learning config has unknown fields \['alhpa'\]; it takes alpha, gamma",
        ),
        (
            lambda: bootstrap_ci(np.array([0.5, np.nan, 0.7])),
            ValueError,
            "a bootstrap over seeds needs finite values, got NaN or infinite ones",
        ),
        (
            lambda: train_runs_on_engine(
                EnvConfig("FrozenLake-v1"),
                QLearningConfig(n_steps=10, callback_freq=5),
                seeds=[0, 1],
                callback=lambda q_tables: [0.5],
                progress=False,
            ),
            ValueError,
            r"callback must return 2 scores, one a run, got shape \(1,\)",
        ),
        (
            lambda: BlogTestRuns(EnvConfig("FrozenLake-v1"), 10, seeds=[0, 1])(
                np.zeros((3, 16, 4))
            ),
            ValueError,
            r"q_tables must have shape \(2, 16, 4\), got \(3, 16, 4\)",
        ),
        (
            lambda: BlogTest(frozen_lake(), n_steps=10, seed=0)(np.zeros((2, 2))),
            ValueError,
            r"Q-table must have shape \(16, 4\) for this env, got \(2, 2\)",
        ),
        (
            lambda: generator_states([np.random.Generator(np.random.MT19937(0))]),
            TypeError,
            "expected PCG64 generators, got <numpy.random._mt19937.MT19937",
        ),
        (
            lambda: policy_values(
                tabular_model(frozen_lake()), np.full((16, 4), 0.25), gamma=1.0, max_iterations=3
            ),
            ValueError,
            "policy evaluation did not converge in 3 iterations",
        ),
        (
            lambda: time_bucket_greedy_return(
                tabular_model(frozen_lake().unwrapped), np.zeros((64, 4)), 4
            ),
            ValueError,
            "a time-aware policy needs a model with a time limit",
        ),
        (
            lambda: record_frames(
                gym.make("FrozenLake-v1", render_mode="rgb_array").unwrapped, np.zeros((16, 4))
            ),
            ValueError,
            r"recording needs an env with a time limit, .*gymnasium.wrappers.TimeLimit",
        ),
        (
            lambda: greedy_returns(gym.make("FrozenLake-v1").unwrapped, np.zeros((16, 4)), 1),
            ValueError,
            "greedy evaluation needs an env with a time limit, as a greedy episode may never end",
        ),
        (
            lambda: EnvConfig(MAXIMIZATION_BIAS_ID).make(render_mode="rgb_array"),
            ValueError,
            "tabq/MaximizationBias-v0 renders nothing .*, got render_mode 'rgb_array'",
        ),
        (
            lambda: q_learning(StatesFromOne(frozen_lake()), QLearningConfig(n_steps=10), seed=0),
            ValueError,
            r"the observation space must start at 0, got Discrete\(16, start=1\)",
        ),
        (
            lambda: train_runs_on_engine("FrozenLake-v1", QLearningConfig(n_steps=10), seeds=[0]),
            TypeError,
            r"^env_config must be a tabq.EnvConfig \(a preset's .env is one\), "
            r"got str 'FrozenLake-v1'$",
        ),
        (
            lambda: held_out_returns(frozen_lake(), np.zeros((16, 4))),
            TypeError,
            r"^env_config must be a tabq.EnvConfig \(a preset's .env is one\), got TimeLimit ",
        ),
        (
            lambda: train_runs_on_engine(
                EnvConfig("FrozenLake-v1"), QLearningConfig(n_steps=10), seeds=[0], callback="x"
            ),
            TypeError,
            "callback must be callable or None, got str 'x'",
        ),
        (
            lambda: q_learning(frozen_lake(), QLearningConfig(n_steps=10), seed=0, callback=0.5),
            TypeError,
            "callback must be callable or None, got float 0.5",
        ),
        (
            lambda: value_iteration(frozen_lake(), 0.9),
            TypeError,
            r"^model must be a tabq.planning.TabularModel \(tabq.tabular_model\(env\) gives one\), "
            r"got TimeLimit ",
        ),
        (
            lambda: optimal_return(None),
            TypeError,
            r"^model must be a tabq.planning.TabularModel \(.*\), got NoneType None$",
        ),
        (
            lambda: exact_greedy_return(tabular_model(frozen_lake()), [[0.0] * 4] * 16),
            TypeError,
            "a Q-table must be a float numpy array, got list",
        ),
        (
            lambda: exact_greedy_return(tabular_model(frozen_lake()), np.zeros((16, 4), int)),
            TypeError,
            r"a Q-table must be a float numpy array, got ndarray array\(\[\[0, 0, 0, 0\], ",
        ),
        (
            lambda: exact_greedy_return(tabular_model(frozen_lake()), np.zeros((3, 64, 4))),
            ValueError,
            r"Q-table must have shape \(\.\.\., 16, 4\) for this model, got \(3, 64, 4\)",
        ),
        (
            lambda: time_bucket_greedy_return("model", np.zeros((64, 4)), 4),
            TypeError,
            r"^model must be a tabq.planning.TabularModel \(.*\), got str 'model'$",
        ),
        (
            lambda: bin_indices(np.array([0.5]), (4,)),
            TypeError,
            r"^bins must be a tabq.BoxBins, got tuple \(4,\)$",
        ),
        (
            lambda: bin_indices(["0.5"], BoxBins([-1], [1], 4)),
            TypeError,
            "an observation must hold real numbers, got dtype <U3",
        ),
        (
            lambda: bin_indices(np.array([True]), BoxBins([-1], [1], 4)),
            TypeError,
            "an observation must hold real numbers, got dtype bool",
        ),
        (lambda: get_preset(["taxi"]), TypeError, r"preset must be one of .*, got list \['taxi'\]"),
        (lambda: get_preset(None), TypeError, "preset must be one of frozenlake, .*, got NoneType"),
        (
            lambda: ExponentialDecay(factor=10**400),
            ValueError,
            r"schedule factor must be a finite number in \(0.0, 1.0\], got an integer of 1329 bits",
        ),
        (
            lambda: QLearningConfig(n_steps=10**5000),
            ValueError,
            r"n_steps must be an integer in \[1, .*\], got an integer of 16610 bits",
        ),
        (
            lambda: bin_indices(np.zeros((5, 2)), BoxBins([-1, -1, -8], [1, 1, 8], 10)),
            ValueError,
            r"expected an observation of shape \(3,\) or a batch of them, got shape \(5, 2\)",
        ),
        (lambda: tabular_model(None), TypeError, r"env must be a gymnasium.Env .*, got NoneType"),
        (lambda: DiscretizeBox(None, 10), TypeError, "env must be a gymnasium.Env"),
        (lambda: DiscreteActions("Pendulum-v1", [0, 1]), TypeError, "env must be a gymnasium.Env"),
        (lambda: AngleFeatures(None), TypeError, "env must be a gymnasium.Env"),
        (lambda: TimeBuckets(None, 4), TypeError, "env must be a gymnasium.Env"),
        (lambda: BlogTest(None), TypeError, "env must be a gymnasium.Env"),
        (
            lambda: BlogTest(frozen_lake(), seed=-1),
            ValueError,
            "seed must be an integer >= 0, got -1",
        ),
        (
            lambda: ExactTest(frozen_lake(), gamma=5.0),
            ValueError,
            r"gamma must be a finite number in \[0.0, 1.0\], got 5.0",
        ),
        (
            lambda: CheckpointTest(kind=3),
            TypeError,
            "test kind must be one of exact, episodes, blog, None, got int 3",
        ),
        (
            lambda: CheckpointTest(kind="lucky"),
            ValueError,
            "test kind must be one of exact, episodes, blog, None, got 'lucky'",
        ),
        (
            lambda: Preset("p", "d", EnvConfig("FrozenLake-v1"), QLearningConfig(), engine=[]),
            TypeError,
            r"engine must be one of scalar, compiled, got list \[\]",
        ),
        (
            lambda: BoxBins(["-1"], [1.0], 4),
            TypeError,
            "low must hold real numbers, got dtype <U2",
        ),
        (
            lambda: DiscreteActions(gym.make("Pendulum-v1"), ["-2", "2"]),
            TypeError,
            "actions must hold real numbers, got dtype <U2",
        ),
        (
            lambda: DiscreteActions(gym.make("Pendulum-v1"), [True, False]),
            TypeError,
            "actions must hold real numbers, got dtype bool",
        ),
        (
            lambda: DiscreteActions(gym.make("Pendulum-v1"), np.zeros((16, 4))),
            ValueError,
            r"actions must have shape \(n, 1\), one action a row, got \(16, 4\)",
        ),
        (
            lambda: DiscreteActions(gym.make("Pendulum-v1"), 2.0),
            ValueError,
            r"actions must have shape \(n, 1\), one action a row, got \(\)",
        ),
        (
            lambda: angle_features(["1", "0", "0"]),
            TypeError,
            "an observation must hold real numbers, got dtype <U1",
        ),
        (
            lambda: gaussian_kernel_torques(mu=float("nan")),
            ValueError,
            "mu must be a finite number, got nan$",  # no interval when there is no bound
        ),
        (
            lambda: greedy_returns(frozen_lake(), np.zeros((16, 4)), 3, seed=-3),
            ValueError,
            "seed must be an integer >= 0, got -3",
        ),
        (
            lambda: bootstrap_ci(np.zeros(4), seed=1.5),
            TypeError,
            "seed must be an integer, got float 1.5",
        ),
        (
            lambda: record_frames(
                gym.make("FrozenLake-v1", render_mode="rgb_array"), np.zeros((16, 4)), seed=None
            ),
            TypeError,
            "seed must be an integer, got NoneType None",
        ),
        (
            lambda: greedy_action(np.zeros(4), None),
            TypeError,
            "rng must be a numpy Generator or an array of keys, got NoneType",
        ),
        (
            lambda: greedy_action(np.zeros(4), np.zeros(3)),
            ValueError,
            r"expected one random key per action, shape \(4,\), got \(3,\)",
        ),
        (
            lambda: greedy_policy(None),
            TypeError,
            "a Q-table must be a float numpy array, got NoneType",
        ),
        (
            lambda: greedy_policy(np.zeros(4)),
            ValueError,
            r"Q-table must have shape \(\.\.\., n_states, n_actions\), got \(4,\)",
        ),
        (
            lambda: greedy_policy(np.zeros((0, 4))),
            ValueError,
            r"Q-table must have shape \(\.\.\., n_states, n_actions\), got \(0, 4\)",
        ),
        (
            lambda: time_bucket_greedy_return(tabular_model(frozen_lake()), [[0.0] * 4] * 64, 4),
            TypeError,
            "a Q-table must be a float numpy array, got list",
        ),
        (
            lambda: time_bucket_greedy_return(tabular_model(frozen_lake()), np.zeros((16, 4)), 4),
            ValueError,
            r"Q-table must have shape \(\.\.\., 64, 4\) for 4 time buckets, got \(16, 4\)",
        ),
        (
            lambda: time_bucket_greedy_return(
                tabular_model(frozen_lake()), np.zeros((64, 4)), 4, 2
            ),
            ValueError,
            r"gamma must be a finite number in \[0.0, 1.0\], got 2.0",
        ),
        (
            lambda: record_frames(None, np.zeros((16, 4))),
            TypeError,
            r"^env must be a gymnasium.Env \(gymnasium.make\(...\) gives one\), got NoneType None$",
        ),
        (
            lambda: BoxBins([0.0], [1.0], 4, extra_top_bin="yes"),
            TypeError,
            "extra_top_bin must be true or false, got str 'yes'",
        ),
        (
            lambda: BlogTest(frozen_lake(), n_steps=10**30),
            ValueError,
            r"n_steps must be an integer in \[1, 1000000\], got an integer of 100 bits",
        ),
        (
            lambda: q_learning(frozen_lake(), QLearningConfig(n_steps=10), seed=0, progress=None),
            TypeError,
            "progress must be true or false, got NoneType None",
        ),
        (
            lambda: train_preset_runs(get_preset("frozenlake"), [0], progress="no"),
            TypeError,
            "progress must be true or false, got str 'no'",
        ),
        (
            lambda: greedy_action(np.zeros(4), np.zeros(4), random_ties=None),
            TypeError,
            "random_ties must be true or false, got NoneType None",
        ),
        (
            lambda: QLearningConfig(callback_freq=10**13),
            ValueError,
            r"callback_freq must be an integer in \[1, 1000000000000\], got 10000000000000",
        ),
        (
            lambda: bootstrap_ci(3.0),
            ValueError,
            "a bootstrap over seeds needs at least 2 seeds, got a single number",
        ),
        (
            lambda: bootstrap_ci(["a", "b"]),
            TypeError,
            "values must hold real numbers, got dtype <U1",
        ),
        (
            lambda: keep_best(np.zeros((2, 16, 4)), np.zeros(2), np.zeros((16, 4)), np.ones(2)),
            ValueError,
            r"q_table must have best_q_table's shape \(2, 16, 4\), got \(16, 4\)",
        ),
        (
            lambda: keep_best(np.zeros((2, 16, 4)), np.zeros(2), np.zeros((2, 16, 4)), 1.0),
            ValueError,
            r"score must have shape \(2,\), one per table, got \(\)",
        ),
        (
            lambda: keep_best(np.zeros((16, 4)), None, np.zeros((16, 4)), 1.0),
            TypeError,
            "best_score must hold real numbers, got dtype object",
        ),
        (
            lambda: keep_best([[0.0] * 4] * 16, 0.0, np.zeros((16, 4)), 1.0),
            TypeError,
            "best_q_table must be a float numpy array, got list",
        ),
        (
            lambda: value_iteration(tabular_model(frozen_lake()), 0.9, horizon=10**30),
            ValueError,
            r"horizon must be an integer in \[1, 1000000\], got an integer of 100 bits",
        ),
        (
            lambda: value_iteration(tabular_model(frozen_lake()), 0.9, tolerance=-1.0),
            ValueError,
            r"tolerance must be a finite number in \[0.0, inf\), got -1.0",
        ),
        (
            lambda: EnvConfig("FrozenLake-v1", {"desc": ["SF\x1b[", "FFG\n"]}),
            ValueError,
            re.escape(r"desc may hold only S, F, H and G, got \n\x1bFGS[") + "$",
        ),
        (
            lambda: q_learning(
                DiscreteActions(
                    DiscretizeBox(gym.make("Pendulum-v1"), [10_000] * 3), gaussian_kernel_torques()
                ),
                QLearningConfig(n_steps=10),
                seed=0,
            ),
            ValueError,
            "the Q-table would have 11,000,000,000,000 entries, more than 10,000,000$",
        ),
        (
            lambda: bootstrap_ci(np.zeros(2_000), n_resamples=1_000_000),
            ValueError,
            r"1,000,000 resamples of 2,000 seeds hold 2,001,000,000 numbers, more than one "
            r"bootstrap takes \(20,000,000\); ask for fewer resamples$",
        ),
        *[
            (
                lambda returned=returned: q_learning(
                    frozen_lake(),
                    QLearningConfig(n_steps=10, callback_freq=5),
                    seed=0,
                    callback=lambda q_table: returned,
                    progress=False,
                ),
                TypeError,
                rf"callback must return a test score, a real number \(NaN for none\), got {shown}$",
            )
            for returned, shown in (("abc", "str 'abc'"), (None, "NoneType None"))
        ],
        (
            lambda: q_learning(
                frozen_lake(),
                QLearningConfig(n_steps=10, callback_freq=5),
                seed=0,
                callback=lambda q_table: [0.5, 0.5],
                progress=False,
            ),
            ValueError,
            r"callback must return a test score, a real number, got shape \(2,\)$",
        ),
        *[
            (
                lambda reward=reward: q_learning(
                    gym.wrappers.TransformReward(frozen_lake(), lambda _: reward),
                    QLearningConfig(n_steps=10),
                    seed=0,
                    progress=False,
                ),
                error,
                f"the env's reward at step 0 must be {message}$",
            )
            for reward, error, message in (
                (float("nan"), ValueError, "a finite number, got nan"),
                ("1", TypeError, "a real number, got str '1'"),
                (
                    np.array([1.0], dtype=object),
                    TypeError,
                    r"a real number, got ndarray array\(\[1.0\], dtype=object\)",
                ),
            )
        ],
        (
            lambda: double_q_value(np.zeros(4), np.zeros(3), np.zeros(4)),
            ValueError,
            "the two tables' rows must hold one value per action each, got 4 and 3$",
        ),
        (
            lambda: train_runs_on_engine(
                EnvConfig("FrozenLake-v1"), QLearningConfig(n_steps=10), seeds=[0], progress=False
            ).run(5),
            ValueError,
            "this result holds runs 0 to 0, got run 5$",
        ),
        (
            lambda: q_learning(frozen_lake(), {"n_steps": 10}, seed=0),
            TypeError,
            r"^config must be a tabq.QLearningConfig, got dict \{'n_steps': 10\}$",
        ),
        (
            lambda: train_runs_on_engine(EnvConfig("FrozenLake-v1"), None, seeds=[0]),
            TypeError,
            "^config must be a tabq.QLearningConfig, got NoneType None$",
        ),
        (
            lambda: dataclasses.replace(get_preset("frozenlake"), test="exact"),
            TypeError,
            "^preset test must be a tabq.CheckpointTest, got str 'exact'$",
        ),
        (
            lambda: Run(q_table="x", preset=None, seed=-1),
            TypeError,
            "^preset must be a tabq.Preset, got NoneType None$",
        ),
        (
            lambda: Run(q_table="x", preset=get_preset("frozenlake"), seed=0),
            TypeError,
            "a Q-table must be a float numpy array, got str 'x'$",
        ),
        (
            lambda: Run(q_table=np.zeros((16, 4)), preset=get_preset("frozenlake"), seed=-1),
            ValueError,
            "seed must be an integer >= 0, got -1$",
        ),
        (
            lambda: Run(np.zeros((64, 4)), get_preset("frozenlake"), 0),
            ValueError,
            r"Q-table must have shape \(16, 4\) for this env, got \(64, 4\)$",
        ),
        (
            lambda: plot_cliffwalking_paths({"edge": [36, 24.5, 25]}),
            ValueError,
            r"path 'edge' must list whole states 0 to 47, got \[36, 24.5, 25\]$",
        ),
        (
            lambda: plot_frozenlake_policy(frozen_lake().unwrapped.desc, np.full((16, 4), np.nan)),
            ValueError,
            "Q-table holds NaN or infinite values$",
        ),
        *[
            (
                lambda sigma=sigma: gaussian_kernel_torques(11, sigma=sigma),
                ValueError,
                rf"sigma {re.escape(str(sigma))} with mu 0.0 makes the 11 torques collapse into "
                r"3 distinct ones; take a sigma nearer the samples' spacing, 1 / 4$",
            )
            for sigma in (1e-320, 1e300)
        ],
        (
            lambda: angle_features(np.array([1.0, 0.0])),
            ValueError,
            r"expected \(cos, sin, velocity\) on the last axis, got shape \(2,\)",
        ),
    ],
)
def test_bad_arguments_get_one_clear_error(call, error, message):
    with pytest.raises(error, match=message):
        call()


def test_numpy_scalars_are_accepted_where_python_numbers_are():
    config = QLearningConfig(alpha=np.float32(0.1), n_steps=np.int64(10), gamma=np.float64(0.9))
    assert q_learning(frozen_lake(), config, seed=np.int64(0), progress=False).q_table.shape == (
        16,
        4,
    )


def test_a_preset_of_numpy_scalars_is_stored_as_the_same_preset_of_python_numbers(tmp_path):
    plain = get_preset("pendulum")
    env = dataclasses.replace(
        plain.env,
        angle_features=np.bool_(True),
        extra_top_bin=np.bool_(False),
        bins=tuple(np.int64(n) for n in plain.env.bins),
        actions=tuple(np.float64(a) for a in plain.env.actions),
        time_buckets=np.int64(2),
    )
    learning = dataclasses.replace(
        plain.learning,
        gamma=np.float64(plain.learning.gamma),
        n_steps=np.int64(plain.learning.n_steps),
        random_ties=np.bool_(True),
        truncation_is_terminal=np.bool_(False),
    )
    test = CheckpointTest(kind=plain.test.kind, length=np.int64(plain.test.length))
    preset = dataclasses.replace(plain, env=env, learning=learning, test=test, n_envs=np.int64(2))
    expected = dataclasses.replace(
        plain, env=dataclasses.replace(plain.env, time_buckets=2), n_envs=2
    )
    assert preset == expected and Preset.from_dict(preset.to_dict()) == expected
    q_table = np.zeros((expected.env.make().observation_space.n, len(plain.env.actions)))
    assert load_run(save_run(tmp_path / "run.npz", q_table, preset, seed=0)).preset == expected

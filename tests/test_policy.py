import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tabq.config import QLearningConfig
from tabq.engine import train_runs
from tabq.envs import EnvConfig
from tabq.kernels import _scheduled
from tabq.policy import (
    MAX_SCHEDULE_STEP,
    SCHEDULES,
    ExponentialDecay,
    LinearDecay,
    Schedule,
    compiled_rate,
    greedy_action,
    rate_from_dict,
    rate_to_dict,
)

from .conftest import at_most


def test_greedy_action_picks_the_unique_maximum(rng):
    q_values = np.array([0.1, 0.7, 0.2, -1.0])
    assert {int(greedy_action(q_values, rng)) for _ in range(200)} == {1}


@pytest.mark.parametrize(
    "q_values, tied",
    [
        (np.zeros(4), [0, 1, 2, 3]),
        (np.array([0.5, 0.2, 0.5, 0.5]), [0, 2, 3]),
        (np.array([-1.0, 3.0, 3.0]), [1, 2]),
    ],
)
def test_greedy_action_is_uniform_over_tied_actions(rng, q_values, tied):
    n_draws = 12_000
    counts = np.bincount(
        [int(greedy_action(q_values, rng)) for _ in range(n_draws)], minlength=len(q_values)
    )
    expected = n_draws / len(tied)
    # each tied count is Binomial(n, 1/k): 5 standard deviations is a safe band
    band = 5 * np.sqrt(n_draws * (1 / len(tied)) * (1 - 1 / len(tied)))
    assert set(np.flatnonzero(counts)) == set(tied)
    assert np.all(np.abs(counts[tied] - expected) < band)


def test_without_random_ties_the_first_tied_action_always_wins(rng):
    # the blog's point: np.argmax's choice, which random tie-breaking avoids
    q_values = np.array([0.0, 1.0, 1.0, 1.0])
    assert {int(greedy_action(q_values, rng, random_ties=False)) for _ in range(50)} == {1}


def test_greedy_action_is_reproducible_from_the_seed():
    draws = [
        [int(greedy_action(np.zeros(4), np.random.default_rng(7))) for _ in range(5)]
        for _ in range(2)
    ]
    assert draws[0] == draws[1]


def test_exponential_decay_follows_its_formula():
    schedule = ExponentialDecay(start=1.0, factor=0.5, floor=0.1)
    # 1, 0.5, 0.25, 0.125, then the floor
    assert [schedule(t) for t in range(5)] == [1.0, 0.5, 0.25, 0.125, 0.1]
    assert schedule.steps_to_floor == 4


@given(
    start=st.floats(0.01, 1.0),
    factor=st.floats(0.5, 0.99999),
    floor_share=st.floats(0.001, 0.999),  # the floor as a share of the start
)
def test_steps_to_floor_is_the_first_step_at_the_floor(start, factor, floor_share):
    schedule = ExponentialDecay(start=start, factor=factor, floor=start * floor_share)
    steps = schedule.steps_to_floor
    assert schedule(steps) == schedule.floor < schedule(steps - 1)


@given(
    start=st.floats(0.01, 1.0),
    floor_share=st.floats(0.0, 0.999),
    n_steps=st.integers(1, 2**62),
)
def test_a_linear_schedules_steps_to_floor_is_the_first_step_at_the_floor(
    start, floor_share, n_steps
):
    schedule = LinearDecay(start=start, floor=start * floor_share, n_steps=n_steps)
    steps = schedule.steps_to_floor
    assert schedule(steps) == schedule.floor < schedule(steps - 1)


@pytest.mark.parametrize("schedule", [ExponentialDecay(factor=1.0), ExponentialDecay(floor=0.0)])
def test_a_schedule_that_never_reaches_its_floor_says_so(schedule):
    # a factor of 1 keeps epsilon at its start; a floor of 0 is reached only where the powers
    # underflow, not by the formula
    with pytest.raises(ValueError, match="this schedule never reaches its floor"):
        _ = schedule.steps_to_floor


def test_the_blogs_schedule_reaches_its_floor_after_46051_steps():
    schedule = ExponentialDecay()
    assert (schedule.start, schedule.factor, schedule.floor) == (1.0, 0.99995, 0.1)
    assert schedule(46_050) > 0.1
    assert schedule(46_051) == 0.1
    assert schedule.steps_to_floor == 46_051


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"start": 1.5}, r"schedule start must be a finite number in \[0.0, 1.0\], got 1.5"),
        ({"floor": -0.1}, r"schedule floor must be a finite number in \[0.0, 1.0\], got -0.1"),
        ({"factor": 0.0}, r"schedule factor must be a finite number in \(0.0, 1.0\], got 0.0"),
        ({"factor": 1.01}, r"schedule factor must be a finite number in \(0.0, 1.0\], got 1.01"),
        ({"start": 0.1, "floor": 0.5}, "schedule floor must not exceed start"),
    ],
)
def test_bad_schedules_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ExponentialDecay(**kwargs)


def test_linear_decay_follows_its_formula():
    schedule = LinearDecay(start=1.0, floor=0.2, n_steps=4)
    # 1 - 0.8 * t / 4: 1.0, 0.8, 0.6, 0.4, then the floor
    assert [round(schedule(t), 10) for t in range(6)] == [1.0, 0.8, 0.6, 0.4, 0.2, 0.2]
    assert schedule.steps_to_floor == 4


def test_linear_decay_refuses_bad_input():
    bounds = r"schedule n_steps must be an integer in \[1, 9223372036854775807\]"
    with pytest.raises(ValueError, match=f"{bounds}, got 0"):
        LinearDecay(n_steps=0)
    with pytest.raises(ValueError, match=f"{bounds}, got an integer of 64 bits"):
        LinearDecay(n_steps=2**63)  # past what the compiled engine's int64 step can reach
    with pytest.raises(ValueError, match="schedule floor must not exceed start"):
        LinearDecay(start=0.1, floor=0.5)


def test_random_ties_off_is_np_argmax(rng):
    q_values = rng.integers(0, 2, size=(200, 4)).astype(float)
    keys = rng.random((200, 4))
    chosen = [
        int(greedy_action(q, k, random_ties=False)) for q, k in zip(q_values, keys, strict=True)
    ]
    assert chosen == np.argmax(q_values, axis=1).tolist()
    assert int(greedy_action(np.zeros(4), rng, random_ties=False)) == 0


@pytest.mark.parametrize("schedule", [ExponentialDecay(), LinearDecay()])
def test_a_schedule_refuses_a_negative_step(schedule):
    # before step 0 both formulas rise above their start (the linear one gave 1.09 at -1)
    assert schedule(0) == 1.0
    with pytest.raises(
        ValueError, match=r"a schedule's step must be an integer in \[0, .*\], got -1"
    ):
        schedule(-1)


@pytest.mark.parametrize("schedule", [ExponentialDecay(), LinearDecay()])
@pytest.mark.parametrize(
    "step, error, message",
    [
        (1.5, TypeError, "a schedule's step must be an integer, got float 1.5"),
        (True, TypeError, "a schedule's step must be an integer, got bool True"),
        (10**400, ValueError, "got an integer of 1329 bits"),  # 0.99995 ** 10**400 overflowed
    ],
)
def test_a_schedule_is_defined_at_integer_steps_only(schedule, step, error, message):
    assert schedule(np.int64(2**63 - 1)) == schedule.floor
    with pytest.raises(error, match=message):
        schedule(step)


@pytest.mark.parametrize("q_values", [np.zeros((16, 4)), np.zeros(0), np.float64(1.0)])
def test_greedy_action_refuses_anything_but_one_row(q_values, rng):
    # a whole table once returned a row of indices: lexsort sorts along its last axis
    with pytest.raises(ValueError, match=r"one state's Q-values, shape \(n_actions,\), got shape"):
        greedy_action(q_values, rng)


def test_the_floor_step_of_a_floor_near_the_smallest_float_is_found_promptly():
    # the float arithmetic puts it 10^15 steps before the exact one: a step-by-step walk
    # there never ended, nor did 100 steps of training with the schedule
    schedule = ExponentialDecay(1.0, math.nextafter(1.0, 0.0), 1e-320)
    with at_most(seconds=10):
        step = schedule.steps_to_floor
        config = QLearningConfig(n_steps=100, epsilon=schedule)
        train_runs(EnvConfig("FrozenLake-v1"), config, seeds=[0], progress=False)
    assert schedule(step) == schedule.floor < schedule(step - 1)


RATES = [
    0.1,
    ExponentialDecay(),
    ExponentialDecay(0.9, 0.999, 0.05),
    ExponentialDecay(1.0, 1.0, 0.1),  # never at its floor
    LinearDecay(0.8, 0.01, 10_000),
]


@pytest.mark.parametrize("rate", RATES, ids=repr)
def test_a_rate_s_compiled_form_is_the_rate_at_every_step(rate):
    compiled = compiled_rate(rate)
    for step in (0, 1, 999, 10_000, 46_050, 46_051, 46_052, 10**9, MAX_SCHEDULE_STEP - 1):
        expected = rate if isinstance(rate, float) else rate(step)
        assert _scheduled(step, compiled) == expected, step


@pytest.mark.parametrize("rate", RATES, ids=repr)
def test_a_rate_s_dict_form_names_its_kind_and_comes_back_the_same(rate):
    data = json.loads(json.dumps(rate_to_dict(rate)))
    if isinstance(rate, Schedule):
        assert SCHEDULES[data["kind"]] is type(rate)
    assert rate_from_dict("epsilon", data) == rate

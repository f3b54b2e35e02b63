"""The plotting helpers: the numbers they draw, checked by hand, and their bad arguments."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from tabq.plots import (
    plot_band,
    plot_cliffwalking_paths,
    plot_epsilon_schedule,
    plot_gaussian_kernel,
    plot_learning_curve,
    plot_pendulum_map,
    rolling_mean,
)
from tabq.policy import ExponentialDecay


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_rolling_mean_is_the_mean_of_each_window():
    np.testing.assert_allclose(rolling_mean([1.0, 2.0, 4.0, 8.0, 0.0], 3), [7 / 3, 14 / 3, 4.0])
    assert rolling_mean([1.0, 2.0], 3).size == 0


def test_learning_curve_against_steps_ends_each_window_at_its_last_episode():
    ax = plot_learning_curve(np.array([0.0, 1.0, 1.0, 0.0]), np.array([5, 3, 2, 10]), window=2)
    x, y = ax.lines[0].get_data()
    np.testing.assert_array_equal(x, [8, 10, 20])  # steps at which episodes 2, 3, 4 ended
    np.testing.assert_allclose(y, [0.5, 1.0, 0.5])


def test_epsilon_schedule_plots_every_step():
    schedule = ExponentialDecay(start=1.0, factor=0.5, floor=0.1)
    _, y = plot_epsilon_schedule(schedule, 5).lines[0].get_data()
    np.testing.assert_allclose(y, [1.0, 0.5, 0.25, 0.125, 0.1])


def test_band_draws_the_mean_over_seeds():
    values = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 6.0, 9.0]])  # median 0
    _, y = plot_band([1, 2, 3], values).lines[0].get_data()
    np.testing.assert_allclose(y, [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda: rolling_mean([1.0, 2.0], 0), ValueError, "window must be an integer >= 1, got 0"),
        (lambda: rolling_mean([1.0, 2.0], 1.5), TypeError, "window must be an integer, got float"),
        (
            lambda: plot_learning_curve(np.array([])),
            ValueError,
            "no learning curve without a finished episode",
        ),
        (
            lambda: plot_epsilon_schedule(ExponentialDecay(), 2.5),
            TypeError,
            "n_steps must be an integer, got float 2.5",
        ),
        (
            lambda: plot_epsilon_schedule(ExponentialDecay(), 10, ax="left"),
            TypeError,
            "ax must be a matplotlib Axes or None, got str",
        ),
        (
            lambda: rolling_mean(np.zeros((2, 3)), 1),
            ValueError,
            r"values must be one-dimensional, got shape \(2, 3\)",
        ),
        (
            lambda: rolling_mean(None, 2),
            TypeError,
            "values must hold real numbers, got dtype object",
        ),
        (
            lambda: plot_learning_curve(np.zeros(5), np.ones(4)),
            ValueError,
            r"episode_lengths must give one length per episode \(5\), got 4",
        ),
        (
            lambda: plot_band([1, 2, 3], np.zeros(3)),
            ValueError,
            r"values must have one row per seed and one column per x, \(n_seeds, 3\), got "
            r"shape \(3,\)",
        ),
        (
            lambda: plot_cliffwalking_paths({"edge": [36, 48]}),
            ValueError,
            "path 'edge' must list states 0 to 47, got",
        ),
        (lambda: plot_cliffwalking_paths({}), ValueError, "paths must hold at least one path"),
        (lambda: plot_cliffwalking_paths([36]), TypeError, "paths must be a dict .*, got list"),
        (lambda: plot_gaussian_kernel(()), ValueError, "sigmas must hold at least one sigma"),
        (
            lambda: plot_pendulum_map(np.zeros(11), (3, 4)),
            ValueError,
            "values must hold one value per bin, 3 x 4, got 11",
        ),
    ],
)
def test_bad_arguments_get_one_clear_error(call, error, message):
    with pytest.raises(error, match=message):
        call()

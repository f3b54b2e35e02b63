"""The plotting helpers: the numbers they draw, checked by hand, and their bad arguments."""

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.text import Annotation

from tabq.plots import (
    plot_band,
    plot_bands,
    plot_cliffwalking_paths,
    plot_epsilon_schedule,
    plot_frozenlake_policy,
    plot_gaussian_kernel,
    plot_learning_curve,
    plot_pendulum_map,
    plot_torque_set,
    rolling_mean,
    slice_means,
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


def test_learning_curve_against_episodes_ends_each_window_at_its_last_episode():
    x, y = plot_learning_curve(np.array([0.0, 1.0, 1.0, 0.0]), window=2).lines[0].get_data()
    np.testing.assert_array_equal(x, [2, 3, 4])
    np.testing.assert_allclose(y, [0.5, 1.0, 0.5])


def test_epsilon_schedule_plots_every_step():
    schedule = ExponentialDecay(start=1.0, factor=0.5, floor=0.1)
    _, y = plot_epsilon_schedule(schedule, 5).lines[0].get_data()
    np.testing.assert_allclose(y, [1.0, 0.5, 0.25, 0.125, 0.1])


def test_a_constant_epsilon_plots_as_a_flat_line():
    _, y = plot_epsilon_schedule(0.1, 3).lines[0].get_data()
    np.testing.assert_array_equal(y, [0.1, 0.1, 0.1])


def test_band_draws_the_mean_over_seeds():
    values = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 6.0, 9.0]])  # median 0
    _, y = plot_band([1, 2, 3], values).lines[0].get_data()
    np.testing.assert_allclose(y, [1.0, 2.0, 3.0])


def arrows_by_tile(ax) -> dict:
    """Each arrow the policy plot drew, as (tile column, tile row): (dx, dy) of its head."""
    arrows = {}
    for arrow in (text for text in ax.texts if isinstance(text, Annotation)):
        (head_x, head_y), (tail_x, tail_y) = arrow.xy, arrow.xyann
        tile = (round((head_x + tail_x) / 2), round((head_y + tail_y) / 2))
        arrows.setdefault(tile, []).append((np.sign(head_x - tail_x), np.sign(head_y - tail_y)))
    return arrows


@pytest.mark.parametrize("action", [0, 1, 2, 3])
def test_the_policy_arrow_points_where_gymnasium_moves(action):
    env = gym.make("FrozenLake-v1", is_slippery=False)
    env.reset(seed=0)
    env.unwrapped.s = 9  # row 2, column 1: frozen, with room to move every way
    next_state = env.step(action)[0]
    (row, col), (next_row, next_col) = divmod(9, 4), divmod(next_state, 4)
    q_table = np.zeros((16, 4))
    q_table[:, action] = 1.0
    arrows = arrows_by_tile(plot_frozenlake_policy(env.unwrapped.desc, q_table))
    assert arrows[(col, row)] == [(next_col - col, next_row - row)]


def test_the_policy_plot_draws_every_tied_action_and_the_state_values():
    desc = gym.make("FrozenLake-v1").unwrapped.desc  # 4 holes and the goal: 11 tiles to act on
    q_table = np.zeros((16, 4))
    q_table[0] = [0.5, 0.2, 0.5, 0.1]  # LEFT and RIGHT tie at the start
    ax = plot_frozenlake_policy(desc, q_table)
    arrows = arrows_by_tile(ax)
    assert arrows[(0, 0)] == [(-1, 0), (1, 0)]
    assert sum(len(tile) for tile in arrows.values()) == 2 + 10 * 4  # all-zero rows: 4 ties
    assert {(1, 1), (3, 1), (3, 2), (0, 3), (3, 3)}.isdisjoint(arrows)  # holes, the goal
    assert sorted(text.get_text() for text in ax.texts if not isinstance(text, Annotation)) == [
        *"GHHHH",
        "S",
    ]
    np.testing.assert_array_equal(ax.images[0].get_array(), q_table.max(axis=1).reshape(4, 4))


def test_cliff_paths_run_through_the_cell_centres_a_little_apart():
    edge, safe = [36, 24, 25, 37], [36, 24, 12, 0, 1, 13, 25, 37]  # made up, start to goal
    ax = plot_cliffwalking_paths({"edge": edge, "safe": safe})
    paths = [line for line in ax.lines if line.get_label() in ("edge", "safe")]
    for line, path, offset in zip(paths, (edge, safe), (-0.15, 0.15), strict=True):
        x, y = line.get_data()
        rows, cols = np.divmod(path, 12)
        np.testing.assert_allclose(x, cols + offset)
        np.testing.assert_allclose(y, rows + offset)
    cells = np.asarray(ax.images[0].get_array())
    assert cells[3, 1:11].tolist() == [1.0] * 10 and cells.sum() == 10  # the cliff alone
    labels = {text.get_text(): text.get_position() for text in ax.texts}
    assert labels["S"] == (0, 3) and labels["G"] == (11, 3)


def test_a_single_path_runs_through_the_cell_centres():
    x, y = plot_cliffwalking_paths({"edge": [36, 24, 25, 37]}).lines[0].get_data()
    assert list(x) == [0, 0, 1, 1] and list(y) == [3, 2, 2, 3]


def test_the_kernel_plot_draws_the_formula():
    ax = plot_gaussian_kernel(sigmas=(0.5,), amplitude=2.0, mu=0.5, n_points=5)
    x, y = ax.lines[0].get_data()
    np.testing.assert_allclose(x, [-1.0, -0.5, 0.0, 0.5, 1.0])
    # 2 exp(-0.5 ((x - 0.5) / 0.5)^2): exponents -4.5, -2, -0.5, 0, -0.5
    np.testing.assert_allclose(y, 2 * np.exp([-4.5, -2.0, -0.5, 0.0, -0.5]))


def test_a_torque_set_is_drawn_as_points_on_its_row():
    x, y = plot_torque_set([-2.0, 0.0, 2.0], y=1.5).lines[0].get_data()
    assert list(x) == [-2.0, 0.0, 2.0] and list(y) == [1.5, 1.5, 1.5]


def test_the_pendulum_map_puts_angle_across_and_velocity_up():
    values = np.arange(6.0)  # 3 angle bins x 2 velocity bins, the angle varying slowest
    image = plot_pendulum_map(values, (3, 2)).images[0]
    # row: velocity bin (origin at the bottom), column: angle bin
    np.testing.assert_array_equal(image.get_array(), [[0.0, 2.0, 4.0], [1.0, 3.0, 5.0]])
    assert image.origin == "lower" and image.get_extent() == [-np.pi, np.pi, -8.0, 8.0]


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
            lambda: plot_epsilon_schedule("0.1", 10),
            TypeError,
            r"schedule must be an epsilon schedule \(a callable\) or a constant epsilon, "
            "got str '0.1'",
        ),
        (
            lambda: plot_epsilon_schedule(True, 10),
            TypeError,
            "schedule must be an epsilon schedule .*, got bool",
        ),
        (
            lambda: plot_epsilon_schedule(1.5, 10),
            ValueError,
            r"schedule must be a finite number in \[0.0, 1.0\], got 1.5",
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
            "path 'edge' must list whole states 0 to 47, got",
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


def test_slice_means_average_the_episodes_that_ended_in_each_slice():
    # slices [0, 2), [2, 4), [4, 6), [6, 8), [8, 10]: episodes end at 3, 4, 9 and 10
    means = slice_means([3, 4, 9, 10], [1.0, 2.0, 3.0, 7.0], n_steps=10, n_slices=5)
    np.testing.assert_array_equal(means, [np.nan, 1.0, 2.0, np.nan, 5.0])


def test_slice_means_are_the_digitized_bincount_they_replace():
    rng = np.random.default_rng(0)
    ends = np.sort(rng.choice(np.arange(1, 100_001), size=2_000, replace=False))
    returns = rng.normal(size=2_000)
    edges = np.linspace(0, 100_000, 51)
    slices = np.digitize(ends, edges[1:-1])
    by_hand = np.bincount(slices, returns, 50) / np.bincount(slices, None, 50)
    np.testing.assert_array_equal(slice_means(ends, returns, 100_000, 50), by_hand)


def test_bands_draw_one_labelled_mean_per_curve_in_order():
    curves = {"first": [[0.0, 2.0], [2.0, 4.0]], "second": [[5.0, 5.0], [7.0, 7.0]]}
    ax = plot_bands([10, 20], curves)
    assert [line.get_label() for line in ax.lines] == ["first", "second"]
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), [1.0, 3.0])
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), [6.0, 6.0])


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda: plot_bands([1], [[1.0], [2.0]]), TypeError, "curves must be a dict"),
        (lambda: plot_bands([1], {}), ValueError, "curves must hold at least one curve"),
        (lambda: slice_means([1, 2], [1.0], 10, 2), ValueError, r"one value per episode \(2\)"),
        (lambda: slice_means([1, 11], [1.0, 2.0], 10, 2), ValueError, r"lie in 0 .. 10"),
        (lambda: slice_means([1], [1.0], 10, 11), ValueError, "n_slices must be"),
    ],
)
def test_bands_and_slices_refuse_bad_arguments(call, error, message):
    with pytest.raises(error, match=message):
        call()

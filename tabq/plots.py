"""Figures of the series. Each function draws on ``ax`` (a new figure if None) and returns it."""

from __future__ import annotations

import matplotlib.axes
import matplotlib.colors
import matplotlib.pyplot as plt
import numpy as np

from tabq.checks import check_int, check_q_table, check_real, check_real_array
from tabq.evaluation import bootstrap_ci

__all__ = [
    "plot_band",
    "plot_cliffwalking_paths",
    "plot_epsilon_schedule",
    "plot_frozenlake_policy",
    "plot_gaussian_kernel",
    "plot_interval",
    "plot_learning_curve",
    "plot_pendulum_map",
    "plot_torque_set",
    "rolling_mean",
    "plot_bands",
    "slice_means",
]

FROZENLAKE_ARROWS = {0: (-1, 0), 1: (0, 1), 2: (1, 0), 3: (0, -1)}
"""FrozenLake's actions LEFT, DOWN, RIGHT, UP as (dx, dy) = (column, row) steps on the map
as ``imshow`` draws it, row 0 at the top (y grows downward: DOWN is +1)."""


MAX_SCHEDULE_POINTS = 10_000_000
"""The most steps :func:`plot_epsilon_schedule` evaluates its schedule at, one by one."""


def _axes(ax: plt.Axes | None) -> plt.Axes:
    if ax is not None and not isinstance(ax, matplotlib.axes.Axes):
        raise TypeError(f"ax must be a matplotlib Axes or None, got {type(ax).__name__}")
    return plt.subplots()[1] if ax is None else ax


def _series(name: str, values) -> np.ndarray:
    """``values`` as a 1-D float array of real numbers."""
    values = check_real_array(name, values).astype(float)
    if values.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {values.shape}")
    return values


def rolling_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of each run of ``window`` consecutive values (``len(values) - window + 1`` of
    them, none if there are fewer values than ``window``)::

        mean_i = (values[i] + ... + values[i + window - 1]) / window

    >>> rolling_mean([1.0, 2.0, 4.0, 8.0], 2)
    array([1.5, 3. , 6. ])
    """
    window = check_int("window", window, 1)
    cumulative = np.cumsum(np.insert(_series("values", values), 0, 0.0))
    return (cumulative[window:] - cumulative[:-window]) / window


def plot_learning_curve(
    episode_returns: np.ndarray,
    episode_lengths: np.ndarray | None = None,
    window: int = 100,
    ax: plt.Axes | None = None,
    **plot_kwargs,
) -> plt.Axes:
    """The rolling mean of training episode returns, against the episode or, given the
    episode lengths, against the environment step at which each episode ended."""
    episode_returns = _series("episode_returns", episode_returns)
    if len(episode_returns) == 0:
        raise ValueError("no learning curve without a finished episode: episode_returns is empty")
    if episode_lengths is not None:
        episode_lengths = _series("episode_lengths", episode_lengths)
        if len(episode_lengths) != len(episode_returns):
            raise ValueError(
                f"episode_lengths must give one length per episode ({len(episode_returns)}), "
                f"got {len(episode_lengths)}"
            )
    window = min(check_int("window", window, 1), len(episode_returns))
    ax = _axes(ax)
    means = rolling_mean(episode_returns, window)
    if episode_lengths is None:
        x, xlabel = np.arange(window, len(episode_returns) + 1), "episode"
    else:
        x, xlabel = np.cumsum(episode_lengths)[window - 1 :], "environment step"
    ax.plot(x, means, **plot_kwargs)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"mean return of the last {window} episodes")
    return ax


def plot_epsilon_schedule(
    schedule, n_steps: int, ax: plt.Axes | None = None, **plot_kwargs
) -> plt.Axes:
    """epsilon(t) for t = 0 .. n_steps - 1, of a schedule or of a constant epsilon (as
    :class:`tabq.QLearningConfig` takes either)."""
    if callable(schedule):
        epsilon_at = schedule
    else:
        expected = "an epsilon schedule (a callable) or a constant epsilon"
        constant = check_real("schedule", schedule, 0.0, 1.0, expected=expected)

        def epsilon_at(step: int) -> float:  # a schedule that never moves
            return constant

    steps = np.arange(check_int("n_steps", n_steps, 1, MAX_SCHEDULE_POINTS))
    ax = _axes(ax)
    ax.plot(steps, [epsilon_at(int(step)) for step in steps], **plot_kwargs)
    ax.set_xlabel("environment step")
    ax.set_ylabel("epsilon")
    return ax


def plot_frozenlake_policy(
    desc: np.ndarray, q_table: np.ndarray, ax: plt.Axes | None = None, title: str | None = None
) -> plt.Axes:
    """A FrozenLake map coloured by the state value max_a Q(s, a), with the greedy action as
    an arrow on each frozen tile (every tied action gets one) and S, H, G marked.

    Args:
        desc: the map, ``env.unwrapped.desc`` (rows of bytes such as b"SFFF").
        q_table: shape (n_rows * n_cols, 4).
    """
    tiles = np.asarray(desc).astype(str)
    if tiles.ndim != 2:
        raise ValueError(f"desc must be a map, rows of tiles, got shape {tiles.shape}")
    n_rows, n_cols = tiles.shape
    q_table = check_real_array("q_table", q_table).astype(float)
    check_q_table(q_table, (n_rows * n_cols, 4), fits="this map")  # NaN would draw no value
    ax = _axes(ax)
    values = q_table.max(axis=1).reshape(n_rows, n_cols)
    image = ax.imshow(values, cmap="viridis", vmin=0.0, vmax=max(values.max(), 1e-9))
    plt.colorbar(image, ax=ax, fraction=0.046, pad=0.04, label="max_a Q(s, a)")
    for state in range(n_rows * n_cols):
        row, col = divmod(state, n_cols)
        tile = tiles[row, col]
        if tile in "HG":
            ax.text(
                col,
                row,
                tile,
                ha="center",
                va="center",
                color="white",
                fontsize=14,
                fontweight="bold",
            )
            continue
        row_q = q_table[state]
        for action in np.flatnonzero(row_q == row_q.max()):
            dx, dy = FROZENLAKE_ARROWS[int(action)]
            ax.annotate(  # an arrow from (xytext) to (xy) through the tile's centre
                "",
                xy=(col + 0.3 * dx, row + 0.3 * dy),
                xytext=(col - 0.3 * dx, row - 0.3 * dy),
                arrowprops={"arrowstyle": "-|>", "color": "white", "lw": 1.5},
            )
        if tile == "S":
            ax.text(col - 0.35, row - 0.3, "S", color="white", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title)
    return ax


CLIFFWALKING_SHAPE = (4, 12)
"""CliffWalking's grid: state = row * 12 + col, the start at (3, 0), the goal at (3, 11) and
the cliff between them on the bottom row."""


def plot_cliffwalking_paths(
    paths: dict[str, list[int]], ax: plt.Axes | None = None, title: str | None = None
) -> plt.Axes:
    """The CliffWalking grid with the cliff shaded and each path (a list of states, start
    to goal) drawn through the cell centres, each a little apart so that shared cells show.

    >>> ax = plot_cliffwalking_paths({"edge": [36, 24, 25, 37]})
    >>> ax.get_legend_handles_labels()[1]
    ['edge']
    """
    if not isinstance(paths, dict):
        raise TypeError(f"paths must be a dict of label: states, got {type(paths).__name__}")
    if not paths:
        raise ValueError("paths must hold at least one path, got none")
    n_rows, n_cols = CLIFFWALKING_SHAPE
    for label, path in paths.items():
        states = check_real_array(f"path {label!r}", path)
        within = (states >= 0) & (states < n_rows * n_cols) & (states == np.round(states))
        if states.ndim != 1 or not np.all(within):
            raise ValueError(
                f"path {label!r} must list whole states 0 to {n_rows * n_cols - 1}, "
                f"got {path!r:.60}"
            )
    ax = _axes(ax)
    cells = np.zeros(CLIFFWALKING_SHAPE)
    cells[n_rows - 1, 1 : n_cols - 1] = 1.0
    ax.imshow(cells, cmap="Greys", vmin=0.0, vmax=1.6)
    ax.text(n_cols / 2 - 0.5, n_rows - 1, "the cliff", ha="center", va="center", color="white")
    for text, col in (("S", 0), ("G", n_cols - 1)):
        ax.text(col, n_rows - 1, text, ha="center", va="center", fontsize=14, fontweight="bold")
    offsets = np.linspace(-0.15, 0.15, len(paths)) if len(paths) > 1 else [0.0]
    for (label, path), offset in zip(paths.items(), offsets, strict=True):
        rows, cols = np.divmod(np.asarray(path), n_cols)
        ax.plot(cols + offset, rows + offset, "-o", markersize=3, lw=2, label=label)
    for row in range(1, n_rows):
        ax.axhline(row - 0.5, color="lightgrey", lw=0.8, zorder=0.5)
    for col in range(1, n_cols):
        ax.axvline(col - 0.5, color="lightgrey", lw=0.8, zorder=0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=len(paths), frameon=False)
    if title:
        ax.set_title(title)
    return ax


def plot_gaussian_kernel(
    sigmas=(0.2, 0.4, 0.6),
    amplitude: float = 2.0,
    mu: float = 0.0,
    n_points: int = 20,
    ax: plt.Axes | None = None,
) -> plt.Axes:
    """The blog's kernel ``amplitude * exp(-0.5 * ((x - mu) / sigma)^2)`` on x in [-1, 1]
    (``n_points`` points, as the blog's figure), one curve per sigma."""
    sigmas = [check_real("sigma", sigma, 0.0, low_open=True) for sigma in _series("sigmas", sigmas)]
    if not sigmas:
        raise ValueError("sigmas must hold at least one sigma, got none")
    amplitude = check_real("amplitude", amplitude)
    mu = check_real("mu", mu)
    n_points = check_int("n_points", n_points, 2, 10_000)
    ax = _axes(ax)
    x = np.linspace(-1.0, 1.0, n_points)
    for sigma in sigmas:
        ax.plot(
            x,
            amplitude * np.exp(-0.5 * ((x - mu) / sigma) ** 2),
            "o-",
            ms=3,
            label=f"sigma = {sigma}",
        )
    ax.set_xlabel("x")
    ax.set_ylabel("kernel value")
    ax.legend()
    return ax


def plot_torque_set(
    torques, ax: plt.Axes | None = None, label: str | None = None, y: float = 0.0
) -> plt.Axes:
    """A torque set as points on the torque axis (one row per call, at height ``y``)."""
    torques = _series("torques", torques)
    if torques.size == 0:
        raise ValueError("torques must hold at least one torque, got none")
    y = check_real("y", y)
    ax = _axes(ax)
    ax.plot(torques, np.full(len(torques), y), "o", label=label)
    ax.axvline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("torque")
    ax.set_yticks([])
    return ax


def plot_pendulum_map(
    values: np.ndarray,
    bins: tuple[int, int],
    ax: plt.Axes | None = None,
    title: str | None = None,
    label: str | None = None,
    cmap: str | matplotlib.colors.Colormap = "viridis",
    **imshow_kwargs,
) -> plt.Axes:
    """One value per (angle, velocity) bin, as an image over the plane.

    Args:
        values: flat per-state values, shape (n_angle_bins * n_velocity_bins,), in the
            order of :class:`tabq.wrappers.BoxBins` (angle varies slowest): a greedy torque
            ``torques[q_table.argmax(1)]``, a state value ``q_table.max(1)``, a visit count.
        bins: (n_angle_bins, n_velocity_bins).
    """
    if not (isinstance(bins, (tuple, list)) and len(bins) == 2):
        raise TypeError(f"bins must be (n_angle_bins, n_velocity_bins), got {bins!r:.60}")
    n_angles, n_velocities = (check_int("bins", n, 1) for n in bins)
    values = _series("values", values)
    if values.size != n_angles * n_velocities:
        raise ValueError(
            f"values must hold one value per bin, {n_angles} x {n_velocities}, got {values.size}"
        )
    if not isinstance(cmap, (str, matplotlib.colors.Colormap)):
        raise TypeError(f"cmap must be a colormap or its name, got {type(cmap).__name__}")
    ax = _axes(ax)
    grid = values.reshape(n_angles, n_velocities).T  # rows: velocity, columns: angle
    image = ax.imshow(
        grid,
        origin="lower",
        aspect="auto",
        cmap=cmap,
        extent=(-np.pi, np.pi, -8.0, 8.0),
        **imshow_kwargs,
    )
    plt.colorbar(image, ax=ax, label=label)
    ax.set_xlabel("angle theta (0 = upright)")
    ax.set_ylabel("angular velocity")
    if title:
        ax.set_title(title)
    return ax


def plot_band(
    x,
    values: np.ndarray,
    ax: plt.Axes | None = None,
    label: str | None = None,
    confidence: float = 0.95,
    **plot_kwargs,
) -> plt.Axes:
    """The mean over seeds of ``values`` against ``x``, with a bootstrap confidence band.

    The one helper behind every multi-seed figure of the series: a learning curve (``x`` the
    environment steps), or a score against a hyperparameter (``x`` its values).

    Args:
        x: the positions, shape (n_points,).
        values: one row per seed, shape (n_seeds, n_points).
        confidence: of the band, by :func:`tabq.evaluation.bootstrap_ci` over the seeds.
    """
    values = check_real_array("values", values).astype(float)
    x = _series("x", x)
    if values.ndim != 2 or values.shape[1] != len(x):
        raise ValueError(
            f"values must have one row per seed and one column per x, (n_seeds, {len(x)}), "
            f"got shape {values.shape}"
        )
    low, high = bootstrap_ci(values, confidence)
    ax = _axes(ax)
    (line,) = ax.plot(x, values.mean(axis=0), label=label, **plot_kwargs)
    ax.fill_between(x, low, high, color=line.get_color(), alpha=0.25, lw=0)
    return ax


def plot_bands(x, curves: dict, ax: plt.Axes | None = None, confidence: float = 0.95) -> plt.Axes:
    """One :func:`plot_band` per entry of ``curves``, in order, each labelled with its key:
    several rules or settings, each over its seeds, on one set of axes.

    >>> ax = plot_bands([1, 2], {"a": [[0.0, 1.0], [2.0, 3.0]], "b": [[1.0, 1.0], [1.0, 1.0]]})
    >>> [line.get_label() for line in ax.lines], ax.lines[0].get_ydata().tolist()
    (['a', 'b'], [1.0, 2.0])

    Args:
        x: the positions, shape (n_points,).
        curves: ``{label: values}``, each of shape (n_seeds, n_points).
        confidence: of each band (:func:`plot_band`).
    """
    if not isinstance(curves, dict):
        raise TypeError(f"curves must be a dict of label: values, got {type(curves).__name__}")
    if not curves:
        raise ValueError("curves must hold at least one curve, got none")
    ax = _axes(ax)
    for label, values in curves.items():
        plot_band(x, values, ax=ax, label=str(label), confidence=confidence)
    return ax


def slice_means(end_steps, values, n_steps: int, n_slices: int) -> np.ndarray:
    """The mean value of the episodes that ended in each of ``n_slices`` equal slices of a
    run's ``n_steps`` environment steps (NaN for a slice in which none ended)::

        slice j = [j n_steps / n_slices, (j + 1) n_steps / n_slices), the last one closed
        mean_j  = mean of values[i] over the episodes i whose end_steps[i] lies in slice j

    A learning curve against the environment step that every run of a sweep shares, however
    long its episodes: the runs' curves stack into (n_runs, n_slices) for :func:`plot_band`.

    >>> slice_means([3, 5, 9, 10], [1.0, 2.0, 3.0, 7.0], n_steps=10, n_slices=2)
    array([1., 4.])

    Args:
        end_steps: the step at which each episode ended, in 0 .. n_steps
            (:attr:`tabq.RunsResult.episode_end_steps` of one run).
        values: one value per episode (its return, its length).
    """
    n_steps = check_int("n_steps", n_steps, 1)
    n_slices = check_int("n_slices", n_slices, 1, n_steps)
    end_steps, values = _series("end_steps", end_steps), _series("values", values)
    if len(values) != len(end_steps):
        raise ValueError(
            f"values must give one value per episode ({len(end_steps)}), got {len(values)}"
        )
    if np.any((end_steps < 0) | (end_steps > n_steps)):
        raise ValueError(f"end_steps must lie in 0 .. {n_steps}, got {end_steps.min()} to "
                         f"{end_steps.max()}")  # fmt: skip
    inner_edges = np.linspace(0, n_steps, n_slices + 1)[1:-1]
    slices = np.digitize(end_steps, inner_edges)
    totals = np.bincount(slices, values, n_slices)
    counts = np.bincount(slices, None, n_slices)
    return np.divide(totals, counts, out=np.full(n_slices, np.nan), where=counts > 0)


def plot_interval(
    x: float,
    values: np.ndarray,
    ax: plt.Axes | None = None,
    label: str | None = None,
    confidence: float = 0.95,
    **plot_kwargs,
) -> plt.Axes:
    """One point: the mean over seeds of ``values`` at position ``x``, with its bootstrap
    confidence interval as an error bar (:func:`tabq.evaluation.bootstrap_ci`), for a
    configuration that is not one of a band's values of x.

    Args:
        x: the position on the x axis.
        values: one number per seed, shape (n_seeds,).
        confidence: of the error bar.
    """
    values = _series("values", values)
    x = check_real("x", x)
    low, high = bootstrap_ci(values, confidence)
    mean = values.mean()
    ax = _axes(ax)
    plot_kwargs = {"fmt": "o", "capsize": 5, **plot_kwargs}  # matplotlib's errorbar keywords
    ax.errorbar([x], [mean], yerr=[[mean - low], [high - mean]], label=label, **plot_kwargs)
    return ax

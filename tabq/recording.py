"""Greedy rollouts rendered as ``rgb_array`` frames and written as a looping GIF."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import imageio.v3 as iio
import numpy as np

from tabq.checks import check_int, check_real
from tabq.evaluation import EVALUATION_SEED, greedy_episode
from tabq.files import write_atomically
from tabq.wrappers import time_limit

__all__ = ["MAX_FRAMES", "record_frames", "record_gif", "write_gif"]

MAX_FRAMES = 20_000
"""The most frames one recording may render (about 1 GB of 400x400 RGB frames)."""


def record_frames(
    env: gym.Env,
    q_table: np.ndarray,
    n_episodes: int = 3,
    seed: int = EVALUATION_SEED,
    downsample: int = 1,
) -> list[np.ndarray]:
    """Render ``n_episodes`` greedy episodes; returns their frames, (height, width, 3) uint8,
    keeping every ``downsample``-th pixel in each direction (2 quarters the file).

    Raises:
        ValueError: if the env does not render ``rgb_array`` frames, has no time limit,
            ``n_episodes < 1``, or the episodes could take more than :data:`MAX_FRAMES`.
    """
    if env.render_mode != "rgb_array":
        raise ValueError(
            f'recording needs an env made with render_mode="rgb_array", got {env.render_mode!r}'
        )
    n_episodes = check_int("n_episodes", n_episodes, 1)
    downsample = check_int("downsample", downsample, 1)
    limit = time_limit(env)
    if limit is None:
        raise ValueError("recording needs an env with a time limit: an episode must end")
    if n_episodes * (limit + 1) > MAX_FRAMES:
        raise ValueError(
            f"{n_episodes} episodes of up to {limit} steps could take {n_episodes * (limit + 1):,} "
            f"frames, more than {MAX_FRAMES:,}; record fewer episodes"
        )
    rng = np.random.default_rng(seed)
    frames: list[np.ndarray] = []
    obs, _ = env.reset(seed=seed)
    for episode in range(n_episodes):
        if episode > 0:
            obs, _ = env.reset()
        greedy_episode(env, q_table, obs, rng, frames)
    return [frame[::downsample, ::downsample] for frame in frames]


def write_gif(frames: list[np.ndarray], path: str | Path, frame_duration_ms: float = 100) -> Path:
    """Write frames as a GIF that loops forever, atomically (see :mod:`tabq.files`).

    imageio's GIF writer takes the frame ``duration`` in milliseconds (it no longer takes
    ``fps``) and ``loop=0`` for endless looping.
    """
    if not frames:
        raise ValueError("no frames to write")
    check_real("frame_duration_ms", frame_duration_ms, 0.0, 60_000.0, low_open=True)
    gif = iio.imwrite(
        "<bytes>", np.stack(frames), extension=".gif", duration=frame_duration_ms, loop=0
    )
    return write_atomically(path, gif)


def record_gif(
    env: gym.Env,
    q_table: np.ndarray,
    path: str | Path,
    n_episodes: int = 3,
    seed: int = EVALUATION_SEED,
    frame_duration_ms: float = 100,
    downsample: int = 1,
) -> int:
    """Record greedy episodes of ``q_table`` on ``env`` to a GIF at ``path``.

    >>> env = gym.make("FrozenLake-v1", is_slippery=False, render_mode="rgb_array")
    >>> import tempfile, os
    >>> record_gif(env, np.zeros((16, 4)), os.path.join(tempfile.mkdtemp(), "a.gif"), 1) > 1
    True

    Returns:
        The number of frames rendered. The GIF encoder merges identical consecutive frames
        (an agent pushing against a wall) into one that is shown longer, so the file may
        hold fewer.
    """
    frames = record_frames(env, q_table, n_episodes, seed, downsample)
    write_gif(frames, path, frame_duration_ms)
    return len(frames)

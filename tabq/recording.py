"""Greedy rollouts rendered as ``rgb_array`` frames and written as a looping GIF."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import imageio.v3 as iio
import numpy as np

from tabq.evaluation import EVALUATION_SEED, greedy_episode
from tabq.files import write_atomically

__all__ = ["record_frames", "record_gif", "write_gif"]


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
        ValueError: if the env does not render ``rgb_array`` frames, or ``n_episodes < 1``.
    """
    if env.render_mode != "rgb_array":
        raise ValueError(
            f'recording needs an env made with render_mode="rgb_array", got {env.render_mode!r}'
        )
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    if downsample < 1:
        raise ValueError(f"downsample must be >= 1, got {downsample}")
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
    if frame_duration_ms <= 0:
        raise ValueError(f"frame_duration_ms must be > 0, got {frame_duration_ms}")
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

"""Run files: a trained Q-table saved with the configuration that rebuilds its env.

A run file is an ``.npz`` holding two arrays: ``q_table`` (float, shape (n_states,
n_actions)) and ``config`` (a JSON string). It loads with ``allow_pickle=False``: a Q-table
from a stranger must not run code.
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from tabq.files import write_atomically
from tabq.learner import check_discrete_env
from tabq.presets import EnvConfig

__all__ = ["Run", "load_run", "save_run"]

RUN_FORMAT = "tabq-run/1"
"""Written into every run file's config; a file without it is not a tabq run."""


@dataclass(frozen=True)
class Run:
    """A loaded run file."""

    q_table: np.ndarray
    """float array, shape (n_states, n_actions)."""
    config: dict
    """the configuration it was trained with: preset, seed, env, learning, test."""

    @property
    def env_config(self) -> EnvConfig:
        return EnvConfig.from_dict(self.config["env"])

    def make_env(self, render_mode: str | None = None) -> gym.Env:
        """Rebuild the env the Q-table was trained on, with the same wrappers."""
        return self.env_config.make(render_mode=render_mode)


def save_run(path: str | Path, q_table: np.ndarray, config: dict) -> Path:
    """Write a run file atomically: to a temporary file beside ``path``, then renamed.

    An interrupted write never leaves a half-written file at ``path``.
    """
    q_table = np.asarray(q_table)
    if q_table.ndim != 2 or not np.issubdtype(q_table.dtype, np.floating):
        raise ValueError(
            f"q_table must be a 2-D float array, got {q_table.dtype} of shape {q_table.shape}"
        )
    config_json = json.dumps({"format": RUN_FORMAT, **config})
    buffer = io.BytesIO()
    np.savez(buffer, q_table=q_table, config=np.array(config_json))
    return write_atomically(path, buffer.getvalue())


def load_run(path: str | Path) -> Run:
    """Load and validate a run file.

    Raises:
        FileNotFoundError: if there is no file at ``path``.
        ValueError: if it is not an npz run file, lacks ``q_table`` or ``config``, holds an
            object array, or its Q-table holds NaN or does not fit its env's spaces.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"run file not found: {path}")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is not a run file: expected an .npz archive")
    try:
        with np.load(path, allow_pickle=False) as archive:
            missing = [key for key in ("q_table", "config") if key not in archive.files]
            if missing:
                raise ValueError(f"{path} is not a run file: it lacks {' and '.join(missing)}")
            q_table, config_array = archive["q_table"], archive["config"]
    except ValueError as error:
        if "pickle" in str(error):
            raise ValueError(
                f"{path} holds an object array; refusing to unpickle it (allow_pickle=False)"
            ) from None
        raise
    except (zipfile.BadZipFile, OSError) as error:
        raise ValueError(f"{path} is not a readable npz archive: {error}") from None

    if config_array.shape != () or config_array.dtype.kind != "U":
        raise ValueError(f"{path}: config must be a JSON string, got {config_array.dtype}")
    try:
        config = json.loads(config_array.item())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: config is not valid JSON ({error})") from None
    if not isinstance(config, dict) or config.get("format") != RUN_FORMAT:
        raise ValueError(f"{path}: config is not a {RUN_FORMAT} configuration")
    if q_table.ndim != 2 or not np.issubdtype(q_table.dtype, np.floating):
        raise ValueError(
            f"{path}: q_table must be a 2-D float array, got {q_table.dtype} "
            f"of shape {q_table.shape}"
        )
    if not np.all(np.isfinite(q_table)):
        raise ValueError(f"{path}: q_table holds NaN or infinite values")

    run = Run(q_table=q_table, config=config)
    try:
        env = run.make_env()
    except (KeyError, TypeError) as error:
        raise ValueError(f"{path}: config does not describe an env ({error})") from None
    expected_shape = check_discrete_env(env)
    env.close()
    if q_table.shape != expected_shape:
        raise ValueError(
            f"{path}: q_table has shape {q_table.shape} but its env "
            f"{run.env_config.id} needs (n_states, n_actions) = {expected_shape}"
        )
    return run

"""Run files: a trained Q-table saved with the preset that rebuilds its env.

A run file is an ``.npz`` (a zip) holding exactly two npy arrays: ``q_table`` (float, shape
(n_states, n_actions)) and ``config`` (a JSON string: the format tag, the preset, the seed,
the best test score). A run file from a stranger is data, never code. Loading it:

- never unpickles (only plain float and string arrays are read);
- reads the member count and the directory's size from the zip's end record before the
  directory is parsed, each npy header's declared length before the header is read, and
  each array's declared dtype and shape from its header *before* reading it, and reads no
  more bytes than that shape needs, so a tiny file cannot claim gigabytes;
- checks the whole configuration (every field, its type and range, the env id against an
  allowlist) before anything is built, so a file cannot make gymnasium import a module;
  JSON that could be read two ways (a key given twice) is refused;
- bounds the time limit, the map, the bins and the table, so evaluating it ends.

The same preset and seed give a byte-identical file (fixed zip timestamps, no wall-clock
time inside), so a checksum confirms a rerun.
"""

from __future__ import annotations

import io
import json
import lzma
import math
import zipfile
import zlib
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from tabq.bounds import MAX_TABLE_ENTRIES
from tabq.checks import (
    check_discrete_env,
    check_instance,
    check_int,
    check_q_table,
    check_real,
    printable,
)
from tabq.config import Preset
from tabq.envs import EnvConfig
from tabq.files import check_file_name, write_atomically

__all__ = ["Run", "load_run", "save_run"]

RUN_FORMAT = "tabq-run/2"
"""Written into every run file's config; a file without it is not a tabq run."""
MAX_CONFIG_CHARS = 65_536
"""The longest configuration JSON a run file may hold."""
MAX_FILE_BYTES = 8 * MAX_TABLE_ENTRIES + 4 * MAX_CONFIG_CHARS + 65_536
"""The largest run file: the largest table, the longest config, and the zip's overhead."""
MEMBERS = ("q_table.npy", "config.npy")
ONLY_MEMBERS = f"it must hold exactly {' and '.join(MEMBERS)}"
CONFIG_KEYS = ("format", "preset", "seed", "best_test_score")
MAX_DIRECTORY_BYTES = 4_096
"""The largest zip directory a run file may have: its two entries take 46 bytes each, their
names and whatever extra fields a writer adds (about 120 bytes from numpy or tabq)."""
MAX_HEADER_BYTES = 10_000
"""The longest npy header a member may declare: numpy's own bound (``max_header_size``),
checked before the header is read (numpy checks it after reading it, up to 4 GiB)."""
HEADER_LENGTH_BYTES = {(1, 0): 2, (2, 0): 4}
"""The size of the field that gives an npy header's length, by format version."""
ZIP_TIMESTAMP = (1980, 1, 1, 0, 0, 0)
"""Every member's timestamp: the file depends on its content alone."""


@dataclass(frozen=True)
class Run:
    """A loaded run file."""

    q_table: np.ndarray
    """float array, shape (n_states, n_actions)."""
    preset: Preset
    """the configuration it was trained with."""
    seed: int
    """its training seed."""
    best_test_score: float | None = None
    """the kept table's score in the periodic test (None if no test ran)."""

    def __post_init__(self) -> None:
        """Check each field, the Q-table against the preset's env.

        Raises:
            TypeError, ValueError: if the preset is not a :class:`Preset`, the seed not an
                integer >= 0, the score not a finite real number, or the Q-table does not fit.
        """
        check_instance("preset", self.preset, Preset)
        object.__setattr__(self, "seed", check_int("seed", self.seed, 0))  # frozen
        if self.best_test_score is not None:
            score = check_real("best_test_score", self.best_test_score)
            object.__setattr__(self, "best_test_score", score)
        env = self.preset.env.make()
        check_q_table(self.q_table, check_discrete_env(env), fits="this env")
        env.close()

    @property
    def env_config(self) -> EnvConfig:
        return self.preset.env

    def make_env(self, render_mode: str | None = None) -> gym.Env:
        """Rebuild the env the Q-table was trained on, with the same wrappers."""
        return self.env_config.make(render_mode=render_mode)


def save_run(
    path: str | Path,
    q_table: np.ndarray,
    preset: Preset,
    seed: int,
    best_test_score: float | None = None,
) -> Path:
    """Write a run file atomically (see :func:`tabq.files.write_atomically`).

    Raises:
        TypeError, ValueError: as :class:`Run`: if the Q-table does not fit the preset's env,
            or a field is not what a run file holds.
    """
    run = Run(q_table, preset, seed, best_test_score)
    config = {
        "format": RUN_FORMAT,
        "preset": preset.to_dict(),
        "seed": run.seed,
        "best_test_score": run.best_test_score,
    }
    arrays = {
        "q_table": np.asarray(q_table, dtype=np.float64),
        "config": np.array(json.dumps(config)),
    }
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        for name, array in arrays.items():
            with archive.open(zipfile.ZipInfo(f"{name}.npy", ZIP_TIMESTAMP), "w") as member:
                np.lib.format.write_array(member, array, allow_pickle=False)
    return write_atomically(path, buffer.getvalue())


def _read_header(member, name: str) -> tuple[tuple[int, ...], bool, np.dtype]:
    """An npy member's (shape, fortran_order, dtype), parsed as literals (numpy's
    ``ast.literal_eval``: a header is never evaluated as code), its declared length checked
    against :data:`MAX_HEADER_BYTES` before it is read."""
    version = np.lib.format.read_magic(member)
    if version not in HEADER_LENGTH_BYTES:
        raise ValueError(f"unsupported npy format version {version}")
    length_field = member.read(HEADER_LENGTH_BYTES[version])
    length = int.from_bytes(length_field, "little")
    if length > MAX_HEADER_BYTES:
        raise ValueError(
            f"{name}'s npy header declares {length:,} bytes, more than an array's header "
            f"takes ({MAX_HEADER_BYTES:,}); refusing to read it"
        )
    header = io.BytesIO(length_field + member.read(length))
    readers = {
        (1, 0): np.lib.format.read_array_header_1_0,
        (2, 0): np.lib.format.read_array_header_2_0,
    }
    try:
        return readers[version](header)
    except (ValueError, SyntaxError):  # numpy's messages can hold an ast node's address
        raise ValueError(f"{name} has a malformed npy header") from None


def _check_zip_directory(path: Path) -> None:
    """Refuse a zip whose end record declares more members than a run file's two, or a
    directory of more than :data:`MAX_DIRECTORY_BYTES`, before :class:`zipfile.ZipFile`
    parses the directory: it builds an entry for every one that the directory's size holds,
    whatever the count says, so either could make it build millions. The end record is read
    by zipfile's own reader (``_EndRecData``, its zip64 extension included), so that the two
    never disagree on what the directory is."""
    with path.open("rb") as file:
        end_record = zipfile._EndRecData(file)
    if end_record[zipfile._ECD_ENTRIES_TOTAL] > len(MEMBERS):
        raise ValueError(ONLY_MEMBERS)
    size = end_record[zipfile._ECD_SIZE]
    if size > MAX_DIRECTORY_BYTES:
        raise ValueError(
            f"its zip directory is {size:,} bytes, more than a run file's two members take "
            f"({MAX_DIRECTORY_BYTES:,})"
        )


def _read_array(archive: zipfile.ZipFile, name: str, check_header) -> np.ndarray:
    """Read one npy member, its header checked by ``check_header(shape, dtype)`` first."""
    with archive.open(name) as member:
        shape, fortran_order, dtype = _read_header(member, name)
        if dtype.hasobject:
            raise ValueError(f"{name} holds an object array; refusing to unpickle it")
        check_header(shape, dtype)
        n_bytes = math.prod(shape) * dtype.itemsize
        data = member.read(n_bytes)
    if len(data) != n_bytes:
        raise ValueError(f"{name} is truncated: {len(data)} of {n_bytes} bytes")
    order = "F" if fortran_order else "C"
    return np.frombuffer(data, dtype=dtype).reshape(shape, order=order).copy()


def _check_config_header(shape, dtype) -> None:
    if dtype.kind != "U" or shape != ():
        raise ValueError(f"config must be a JSON string, got {dtype} of shape {shape}")
    if dtype.itemsize > 4 * MAX_CONFIG_CHARS:
        raise ValueError(f"config is longer than {MAX_CONFIG_CHARS} characters")


def _object_without_duplicate_keys(pairs: list[tuple[str, object]]) -> dict:
    """A JSON object as a dict, refusing a key given twice (json keeps the last silently)."""
    config = dict(pairs)
    if len(config) != len(pairs):
        counts = Counter(key for key, _ in pairs)  # linear: a 64 KB config may hold 10,000 keys
        duplicates = sorted(key for key, count in counts.items() if count > 1)
        raise ValueError(f"a key is given twice: {', '.join(duplicates)[:80]}")
    return config


def _parse_config(text: str) -> tuple[Preset, int, float | None]:
    try:
        config = json.loads(text, object_pairs_hook=_object_without_duplicate_keys)
    except ValueError as error:  # JSONDecodeError, a key twice, an integer of 4,300+ digits
        raise ValueError(f"config is not valid JSON ({str(error)[:200]})") from None
    except RecursionError:
        raise ValueError("config is nested too deeply") from None
    if not isinstance(config, dict) or config.get("format") != RUN_FORMAT:
        raise ValueError(f"config is not a {RUN_FORMAT} configuration")
    if sorted(config) != sorted(CONFIG_KEYS):
        raise ValueError(f"config must hold exactly {', '.join(CONFIG_KEYS)}")
    preset = Preset.from_dict(config["preset"])
    seed = check_int("seed", config["seed"], 0)
    score = config["best_test_score"]
    return preset, seed, None if score is None else check_real("best_test_score", score)


def load_run(path: str | Path) -> Run:
    """Load and validate a run file (see the module docstring for what is checked).

    Raises:
        FileNotFoundError: if there is no file at ``path``.
        ValueError, TypeError: if it is not a run file of this format, or anything in it is
            out of place, naming what.
    """
    path = check_file_name(path, "{path} is not a run file")
    shown = printable(path)  # a name from a stranger may hold a newline or an escape
    if not path.exists():
        raise FileNotFoundError(f"run file not found: {shown}")
    if not path.is_file():
        raise ValueError(f"{shown} is not a run file: it is not a regular file")
    if path.stat().st_size > MAX_FILE_BYTES:
        raise ValueError(f"{shown} is larger than any run file ({MAX_FILE_BYTES:,} bytes)")
    if not zipfile.is_zipfile(path):  # (it has an end record, then)
        raise ValueError(f"{shown} is not a run file: expected an .npz archive")
    try:
        _check_zip_directory(path)  # before zipfile parses it
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            missing = [name[:-4] for name in MEMBERS if name not in names]
            if missing:
                raise ValueError(f"it lacks {' and '.join(missing)}")
            if sorted(names) != sorted(MEMBERS):
                raise ValueError(ONLY_MEMBERS)
            config_array = _read_array(archive, "config.npy", _check_config_header)
            preset, seed, score = _parse_config(str(config_array.item()))
            env = preset.env.make()
            expected_shape = check_discrete_env(env)
            env.close()

            def check_table_header(shape, dtype) -> None:
                if dtype.kind != "f" or dtype.itemsize not in (4, 8):
                    raise ValueError(f"q_table must be a float array, got {dtype}")
                if shape != expected_shape:
                    raise ValueError(
                        f"q_table has shape {shape} but its env {preset.env.id} needs "
                        f"(n_states, n_actions) = {expected_shape}"
                    )

            q_table = _read_array(archive, "q_table.npy", check_table_header)
    except (ValueError, TypeError) as error:
        raise type(error)(printable(f"{shown}: {error}")) from None  # its text, as well
    except (
        zipfile.BadZipFile,
        OSError,
        EOFError,
        NotImplementedError,
        RuntimeError,
        zlib.error,  # a damaged deflate member (np.savez_compressed's)
        lzma.LZMAError,
    ) as error:
        reason = printable(str(error)[:200])
        raise ValueError(f"{shown} is not a readable npz archive: {reason}") from None
    q_table = q_table.astype(np.float64)
    if not np.all(np.isfinite(q_table)):
        raise ValueError(f"{shown}: q_table holds NaN or infinite values")
    return Run(q_table=q_table, preset=preset, seed=seed, best_test_score=score)

"""The input checks every public boundary of tabq uses, written once.

A wrong type is a ``TypeError``, a wrong value a ``ValueError``; the message names the
parameter, what was expected and what came. numpy scalars count as numbers (``np.int64(3)``
is an integer, ``np.float32(0.1)`` a real); ``True`` and ``False`` count as neither.

>>> check_int("n_episodes", np.int64(3), low=1)
3
>>> check_real("alpha", True, 0.0, 1.0)
Traceback (most recent call last):
...
TypeError: alpha must be a real number, got bool True
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from tabq.bounds import MAX_SEEDS, MAX_TABLE_ENTRIES

__all__ = [
    "check_bool",
    "check_callback",
    "check_choice",
    "check_discrete_env",
    "check_fields",
    "check_instance",
    "check_int",
    "check_q_table",
    "check_real",
    "check_real_array",
    "check_scores",
    "check_seeds",
    "check_table_entries",
    "printable",
]


def printable(text) -> str:
    """``str(text)`` with each character that is not printable (a newline, ESC and the rest
    of a terminal's control characters, a bidirectional override) written as a Python string
    literal writes it (``\\n``, ``\\x1b``, ``\\u202e``): a message that shows a name from a
    file or an argument stays one line, and cannot move the cursor or forge a line.

    >>> print(printable("no\\nsuch\\x1b[2J.npz"))
    no\\nsuch\\x1b[2J.npz
    """
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def _describe(value) -> str:
    text = " ".join(repr(value).split())  # one line: an array's repr spans several
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def _show_int(value: int) -> str:
    """An int for a message; past 18 digits its size in bits (Python will not print an int
    of more than 4,300 digits, and no message needs one)."""
    return str(value) if abs(value) < 10**18 else f"an integer of {value.bit_length()} bits"


def check_int(name: str, value, low: int | None = None, high: int | None = None) -> int:
    """``value`` as a Python int, checked to be an integer in ``[low, high]``.

    Raises:
        TypeError: if ``value`` is a bool or not an integer (a float ``2.0`` included).
        ValueError: if it lies outside ``[low, high]``.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {_describe(value)}")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        if high is None:
            expected = f">= {low}"
        elif low is None:
            expected = f"<= {high}"
        else:
            expected = f"in [{low}, {high}]"
        raise ValueError(f"{name} must be an integer {expected}, got {_show_int(value)}")
    return value


def check_seeds(seeds) -> list[int]:
    """``seeds`` as a non-empty list of Python ints, each an integer ``>= 0``, at most
    :data:`MAX_SEEDS` of them.

    Raises:
        TypeError: if ``seeds`` is not a sequence (an int or a string included) or a seed is
            not an integer.
        ValueError: if it is empty or too long, or a seed is negative.
    """
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, (Sequence, np.ndarray)):
        raise TypeError(f"seeds must be a sequence of integers, got {_describe(seeds)}")
    if len(seeds) == 0:
        raise ValueError("seeds must hold at least one seed, got none")
    if len(seeds) > MAX_SEEDS:  # before a generator is made for each
        raise ValueError(f"seeds must hold at most {MAX_SEEDS:,} seeds, got {len(seeds):,}")
    return [check_int("seed", seed, 0) for seed in seeds]


def check_real(
    name: str,
    value,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
    expected: str = "a real number",
) -> float:
    """``value`` as a Python float, checked to be a finite real in the interval from ``low``
    to ``high`` (closed unless ``low_open``/``high_open``).

    Raises:
        TypeError: if ``value`` is a bool or not a real number (the message says it must be
            ``expected``, for a parameter that takes something else too).
        ValueError: if it is NaN, infinite (an integer too large for a float included) or
            outside the interval.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be {expected}, got {_describe(value)}")
    opening = "(" if low_open or math.isinf(low) else "["  # a finite number never reaches inf
    closing = ")" if high_open or math.isinf(high) else "]"
    within = f" in {opening}{low}, {high}{closing}"
    if math.isinf(low) and math.isinf(high):  # no bounds to name
        within = ""
    try:
        number = float(value)
    except OverflowError:  # an integer past a float's range, such as 10**400
        shown = _show_int(int(value))
        raise ValueError(f"{name} must be a finite number{within}, got {shown}") from None
    above = number > low if low_open else number >= low
    below = number < high if high_open else number <= high
    if not (math.isfinite(number) and above and below):
        raise ValueError(f"{name} must be a finite number{within}, got {number!r}")
    return number


def check_real_array(what: str, values) -> np.ndarray:
    """``values`` as a numpy array, checked to hold real numbers (ints or floats, of any
    precision); strings, objects, complex numbers and bools are refused.

    Raises:
        TypeError: otherwise, naming the dtype that came.
    """
    array = np.asarray(values)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{what} must hold real numbers, got dtype {array.dtype}")
    return array


def check_scores(scores, n_runs: int | None = None) -> np.ndarray:
    """What a periodic test's callback returned, as a float array: one score (``n_runs``
    None), or one per run. A score is a real number, or NaN for a test that saw no finished
    episode.

    Raises:
        TypeError: if it is not real numbers (a string, None), naming what came.
        ValueError: if it is not one score, or one per run.
    """
    expected = "a test score, a real number" if n_runs is None else f"{n_runs} scores, one a run"
    array = np.asarray(scores)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"callback must return {expected} (NaN for none), got {_describe(scores)}")
    if array.shape != (() if n_runs is None else (n_runs,)):
        raise ValueError(f"callback must return {expected}, got shape {array.shape}")
    return array.astype(float)


def check_table_entries(n_entries: int) -> None:
    """Refuse, before it is allocated, a Q-table of more than :data:`MAX_TABLE_ENTRIES`.

    Raises:
        ValueError: naming how many entries it would have.
    """
    if n_entries > MAX_TABLE_ENTRIES:
        raise ValueError(
            f"the Q-table would have {n_entries:,} entries, more than {MAX_TABLE_ENTRIES:,}"
        )


def check_bool(name: str, value) -> bool:
    """``value`` checked to be a bool (``np.bool_`` included); "no" or 0 is not one.

    Raises:
        TypeError: otherwise.
    """
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be true or false, got {_describe(value)}")
    return bool(value)


def check_choice(name: str, value, choices: tuple[str | None, ...]) -> str | None:
    """``value`` checked to be one of ``choices``: strings, and None where None is one.

    >>> check_choice("engine", 3, ("scalar", "compiled"))
    Traceback (most recent call last):
    ...
    TypeError: engine must be one of scalar, compiled, got int 3

    Raises:
        TypeError: if ``value`` is not a string (nor an allowed None).
        ValueError: if it is a string not in ``choices``.
    """
    if value is None and None in choices:
        return None
    expected = f"{name} must be one of {', '.join(map(str, choices))}"
    if not isinstance(value, str):
        raise TypeError(f"{expected}, got {_describe(value)}")
    if value not in choices:
        raise ValueError(f"{expected}, got {value[:80]!r}")
    return value


def check_callback(callback) -> None:
    """Check that ``callback`` is None or can be called.

    Raises:
        TypeError: if it is neither.
    """
    if callback is not None and not callable(callback):
        raise TypeError(f"callback must be callable or None, got {_describe(callback)}")


def _class_name(cls: type) -> str:
    """How a user reaches ``cls``: ``tabq.Preset`` for a name tabq exports, else its module's
    path (``tabq.planning.TabularModel``), or its package's for another package's class
    (``gymnasium.Env``, defined in ``gymnasium.core``)."""
    import tabq  # the package's face only: it imports its modules when a name is first used

    package, *_ = cls.__module__.split(".")
    if package != "tabq" or cls.__qualname__ in tabq.__all__:
        return f"{package}.{cls.__qualname__}"
    return f"{cls.__module__}.{cls.__qualname__}"


def check_instance(name: str, value, cls: type, hint: str = ""):
    """``value`` checked to be an instance of ``cls``; ``hint`` says how to make one.

    >>> check_instance("config", {"alpha": 0.1}, dict) == {"alpha": 0.1}
    True
    >>> check_instance("env", "FrozenLake-v1", gym.Env, "gymnasium.make(...) gives one")
    Traceback (most recent call last):
    ...
    TypeError: env must be a gymnasium.Env (gymnasium.make(...) gives one), got str 'FrozenLake-v1'

    Raises:
        TypeError: if it is not one, naming the class, the hint and what came.
    """
    if not isinstance(value, cls):
        shown_hint = f" ({hint})" if hint else ""
        raise TypeError(f"{name} must be a {_class_name(cls)}{shown_hint}, got {_describe(value)}")
    return value


def check_env(env) -> gym.Env:
    """Check that ``env`` is a gymnasium env.

    Raises:
        TypeError: if it is not.
    """
    return check_instance("env", env, gym.Env, "gymnasium.make(...) gives one")


def check_discrete_env(env: gym.Env) -> tuple[int, int]:
    """Check that an env is tabular and return ``(n_states, n_actions)``.

    Raises:
        TypeError: if ``env`` is not a gymnasium env, or its observation or action space is
            not ``gymnasium.spaces.Discrete`` (naming the wrapper that would make it so).
    """
    check_env(env)
    fixes = {  # tabq's wrapper, and gymnasium's
        "observation": "tabq.DiscretizeBox(env, bins) or gymnasium.wrappers.DiscretizeObservation",
        "action": "tabq.DiscreteActions(env, actions) or gymnasium.wrappers.DiscretizeAction",
    }
    for kind, space in (("observation", env.observation_space), ("action", env.action_space)):
        if not isinstance(space, gym.spaces.Discrete):
            raise TypeError(
                f"tabular Q-learning needs a Discrete {kind} space, got {space}; "
                f"wrap the env in a discretizing wrapper: {fixes[kind]}"
            )
        if space.start != 0:
            raise ValueError(f"the {kind} space must start at 0, got {space}")
    return int(env.observation_space.n), int(env.action_space.n)


def check_q_table(
    q_table, shape: tuple[int, int] | None = None, stacked: bool | None = False, fits: str = ""
) -> None:
    """Check a Q-table, or a stack of them, and that each table has shape ``shape``.

    Args:
        shape: ``(n_states, n_actions)``, or None for any non-empty table.
        stacked: False for one table, True for a stack ``(n_runs, n_states, n_actions)``,
            None for either, with any number of leading dimensions ``(..., n_states,
            n_actions)``.
        fits: what the shape must fit, for the message ("this env", "4 time buckets").

    Raises:
        TypeError: if it is not a float numpy array.
        ValueError: if its shape does not fit, or it holds NaN or infinite values.
    """
    if not isinstance(q_table, np.ndarray) or q_table.dtype.kind != "f":
        raise TypeError(f"a Q-table must be a float numpy array, got {_describe(q_table)}")
    leading = {False: [], True: ["n_runs"], None: ["..."]}[stacked]
    dims = ["n_states", "n_actions"] if shape is None else [str(n) for n in shape]
    n_dims_fit = q_table.ndim >= 2 if stacked is None else q_table.ndim == 2 + stacked
    if not n_dims_fit or q_table.size == 0 or shape and q_table.shape[-2:] != tuple(shape):
        expected = f"({', '.join(leading + dims)})" + (f" for {fits}" if fits else "")
        raise ValueError(f"Q-table must have shape {expected}, got {q_table.shape}")
    if not np.all(np.isfinite(q_table)):
        raise ValueError("Q-table holds NaN or infinite values")


def check_fields(cls, data, what: str) -> dict:
    """``data`` (parsed JSON) checked to be an object whose keys are all fields of the
    dataclass ``cls``; ``what`` names it in the message.

    Raises:
        TypeError: if ``data`` is not a dict.
        ValueError: for a key that is not a field, listing the fields.
    """
    if not isinstance(data, dict):
        raise TypeError(f"{what} must be a JSON object, got {type(data).__name__}")
    names = [field.name for field in dataclasses.fields(cls)]
    unknown = [str(key)[:40] for key in data if key not in names]
    if unknown:
        more = f" and {len(unknown) - 3:,} more" if len(unknown) > 3 else ""
        raise ValueError(
            f"{what} has unknown fields {unknown[:3]}{more}; it takes {', '.join(names)}"
        )
    return data

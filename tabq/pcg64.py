"""numpy's default bit generator, PCG64, as plain arrays that compiled code can step.

The compiled engine needs one generator per run and per env, in parallel and in any number.
numpy's ``Generator`` objects cannot be held in a numba array, so each generator's state is
copied into a row of four ``uint64`` (state high and low word, increment high and low word),
stepped here exactly as numpy steps it, and copied back afterwards::

    state  <- state * 0x2360ED051FC65DA44385DF649FCCF645 + increment     (mod 2^128)
    output  = rotate_right(high(state) xor low(state), high(state) >> 58)  (64 bits)
    uniform = (output >> 11) * 2^-53                                       in [0, 1)

so that ``uniform`` is the number ``Generator.random()`` would have returned, bit for bit.

>>> generator = np.random.default_rng(7)
>>> states = generator_states([generator])
>>> bool(next_uniform(states[0]) == np.random.default_rng(7).random())
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

__all__ = ["generator_states", "next_uniform", "store_generator_states"]

_MULTIPLIER_HIGH = np.uint64(0x2360ED051FC65DA4)
_MULTIPLIER_LOW = np.uint64(0x4385DF649FCCF645)
_MASK32 = np.uint64(0xFFFFFFFF)
_WORD = 1 << 64


def generator_states(generators: Sequence[np.random.Generator]) -> np.ndarray:
    """The states of PCG64 generators as an array of shape (n, 4), uint64."""
    states = np.empty((len(generators), 4), dtype=np.uint64)
    for row, generator in zip(states, generators, strict=True):
        if not isinstance(generator.bit_generator, np.random.PCG64):
            raise TypeError(f"expected PCG64 generators, got {generator.bit_generator}")
        state = generator.bit_generator.state["state"]
        row[:] = [
            state["state"] // _WORD,
            state["state"] % _WORD,
            state["inc"] // _WORD,
            state["inc"] % _WORD,
        ]
    return states


def store_generator_states(generators: Sequence[np.random.Generator], states: np.ndarray) -> None:
    """Copy stepped states back into the generators, so that they continue from there."""
    for generator, row in zip(generators, states, strict=True):
        full = generator.bit_generator.state
        full["state"] = {
            "state": int(row[0]) * _WORD + int(row[1]),
            "inc": int(row[2]) * _WORD + int(row[3]),
        }
        generator.bit_generator.state = full


@numba.njit(cache=True, inline="always")
def _multiply_64(a, b):
    """The 128-bit product of two 64-bit words, as (high, low)."""
    a_low, a_high = a & _MASK32, a >> np.uint64(32)
    b_low, b_high = b & _MASK32, b >> np.uint64(32)
    low_low = a_low * b_low
    low_high = a_low * b_high
    high_low = a_high * b_low
    middle = (low_low >> np.uint64(32)) + (low_high & _MASK32) + (high_low & _MASK32)
    low = (low_low & _MASK32) | (middle << np.uint64(32))
    high = (
        a_high * b_high
        + (low_high >> np.uint64(32))
        + (high_low >> np.uint64(32))
        + (middle >> np.uint64(32))
    )
    return high, low


@numba.njit(cache=True, inline="always")
def next_uniform(state) -> float:
    """Step one generator state (a row of 4 uint64, changed in place); its next uniform."""
    carry_high, low = _multiply_64(state[1], _MULTIPLIER_LOW)
    high = carry_high + state[1] * _MULTIPLIER_HIGH + state[0] * _MULTIPLIER_LOW
    new_low = low + state[3]
    high = high + state[2] + (np.uint64(1) if new_low < low else np.uint64(0))
    state[0], state[1] = high, new_low
    xored = high ^ new_low
    rotation = high >> np.uint64(58)
    output = (xored >> rotation) | (xored << ((np.uint64(64) - rotation) & np.uint64(63)))
    return float(output >> np.uint64(11)) * (1.0 / 9007199254740992.0)

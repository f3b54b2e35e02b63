"""numpy's default bit generator, PCG64, as plain values that compiled code can step.

The compiled engine needs one generator per run and per env, in parallel and in any number.
numpy's ``Generator`` objects cannot be held in a numba array, so each generator's state is
copied into a row of four ``uint64`` (state high and low word, increment high and low word),
stepped here exactly as numpy steps it, and copied back afterwards::

    state  <- state * M + increment          (mod 2^128, M = 0x2360ED051FC65DA44385DF649FCCF645)
    output  = rotate_right(high(state) xor low(state), high(state) >> 58)  (64 bits)
    uniform = (output >> 11) * 2^-53                                       in [0, 1)

so that ``uniform`` is the number ``Generator.random()`` would have returned, bit for bit.
The 128-bit arithmetic is LLVM's own ``i128`` (two or three machine multiplies).

**A generator is a value.** Compiled code reads a row into a tuple of its four words
(:func:`as_generator`), steps the tuple (:func:`next_uniform` returns the uniform and the
stepped tuple) and writes it back when it is done (:func:`store_generator`). Held as a value,
the state stays in registers from one draw to the next instead of going through memory (see
:func:`tabq.kernels.train_steps` for what that saves).

**Skipping ahead.** The loop often has no use for some of the uniforms it must consume to stay
in step with the scalar loop (the tie keys of a state without ties). ``delta`` steps of ``x ->
M x + c`` are one affine map ``x -> M^delta x + c (1 + M + ... + M^(delta-1))``. Its two
factors depend on ``delta`` alone and are computed once, in Python (:func:`skip_factors`);
compiled code folds in its generator's increment (:func:`skip_map`) and applies the map in
one step (:func:`skip`), so a loop that skips the same count again and again computes its map
once.

>>> row = generator_states([np.random.default_rng(7)])[0]
>>> uniform, generator = next_uniform(as_generator(row))
>>> bool(uniform == np.random.default_rng(7).random())
True
>>> generator = skip(generator, skip_map(generator, skip_factors(1000)))
>>> store_generator(row, generator)
>>> expected = np.random.default_rng(7)
>>> _ = expected.random(1001)
>>> bool(next_uniform(as_generator(row))[0] == expected.random())
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from tabq.compiling import cached_njit

__all__ = [
    "as_generator",
    "generator_states",
    "next_uniform",
    "skip",
    "skip_factors",
    "skip_map",
    "store_generator",
    "store_generator_states",
]

_MULTIPLIER = 0x2360ED051FC65DA44385DF649FCCF645
_WORD = 1 << 64
_MODULUS = _WORD * _WORD  # 2^128
_MULTIPLIER_HIGH, _MULTIPLIER_LOW = np.uint64(_MULTIPLIER // _WORD), np.uint64(_MULTIPLIER % _WORD)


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


@intrinsic
def _affine_128(typing_context, x_high, x_low, a_high, a_low, b_high, b_low):
    """``a * x + b`` (mod 2^128) of 128-bit numbers given as (high, low) uint64 words."""
    u64 = types.uint64
    signature = types.UniTuple(u64, 2)(u64, u64, u64, u64, u64, u64)

    def codegen(context, builder, signature, args):
        i128, i64 = ir.IntType(128), ir.IntType(64)
        shift = ir.Constant(i128, 64)

        def wide(high, low):
            high = builder.shl(builder.zext(high, i128), shift)
            return builder.or_(high, builder.zext(low, i128))

        x, a, b = wide(*args[0:2]), wide(*args[2:4]), wide(*args[4:6])
        result = builder.add(builder.mul(a, x), b)
        high, low = builder.trunc(builder.lshr(result, shift), i64), builder.trunc(result, i64)
        return context.make_tuple(builder, signature.return_type, [high, low])

    return signature, codegen


@cached_njit(inline="always")
def as_generator(row) -> tuple:
    """A generator state row (4 uint64) as compiled code steps it: the tuple (state high, state
    low, increment high, increment low), a value the compiler keeps in registers."""
    return row[0], row[1], row[2], row[3]


@cached_njit(inline="always")
def store_generator(row, generator) -> None:
    """Write a stepped generator back into its state row (the increment never changes)."""
    row[0], row[1] = generator[0], generator[1]


@cached_njit(_nrt=False)  # a call, which LLVM inlines: compiled once
def next_uniform(generator) -> tuple:
    """(the next uniform of ``generator``, the generator stepped past it)."""
    high, low = _affine_128(
        generator[0], generator[1], _MULTIPLIER_HIGH, _MULTIPLIER_LOW, generator[2], generator[3]
    )
    xored = high ^ low
    rotation = high >> np.uint64(58)
    output = (xored >> rotation) | (xored << ((np.uint64(64) - rotation) & np.uint64(63)))
    uniform = float(output >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return uniform, (high, low, generator[2], generator[3])


def skip_factors(delta: int) -> np.ndarray:
    """``M^delta`` and ``1 + M + ... + M^(delta - 1)`` (mod 2^128), the factors of the map that
    skips ``delta`` uniforms, as four uint64 (the high and low word of each) for
    :func:`skip_map`. The sum is ``(M^delta - 1) / (M - 1)``, and that division is exact on the
    power taken modulo ``(M - 1) 2^128``."""
    if delta < 0:
        raise ValueError(f"delta must be a count of uniforms (>= 0), got {delta}")
    power = pow(_MULTIPLIER, delta, (_MULTIPLIER - 1) * _MODULUS)
    series = (power - 1) // (_MULTIPLIER - 1) % _MODULUS
    power %= _MODULUS
    words = [power // _WORD, power % _WORD, series // _WORD, series % _WORD]
    return np.array(words, dtype=np.uint64)


@cached_njit(inline="always")
def skip_map(generator, factors) -> tuple:
    """The affine map ``x -> A x + B`` (mod 2^128) that skips ``delta`` uniforms of
    ``generator``, from ``factors = skip_factors(delta)``: ``A = M^delta``, ``B = increment (1
    + M + ... + M^(delta - 1))``, as four uint64 (A's high and low word, B's) for
    :func:`skip`."""
    zero = np.uint64(0)
    b_high, b_low = _affine_128(generator[2], generator[3], factors[2], factors[3], zero, zero)
    return factors[0], factors[1], b_high, b_low


@cached_njit(inline="always")
def skip(generator, map_) -> tuple:
    """``generator`` stepped by a :func:`skip_map` of it."""
    high, low = _affine_128(generator[0], generator[1], map_[0], map_[1], map_[2], map_[3])
    return high, low, generator[2], generator[3]

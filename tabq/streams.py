"""Independent streams of uniform random numbers, drawn a block of steps at a time.

A batched learner needs fresh uniforms every step for hundreds of envs and several
independent runs. One call per stream per step would cost more than the learning; one
generator for everything would tie every run to every other. Here stream ``i`` draws only
from its own generator, ``block_steps`` steps at a time, so its numbers depend on its seed
alone and come out exactly as ``generator.random(shape)`` called once per step would give
them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["UniformBlocks"]

NUMBERS_PER_BLOCK = 1 << 20
"""About how many uniforms one block holds, over all streams (8 MiB of float64)."""


class UniformBlocks:
    """Uniforms in [0, 1) for many streams, one array of shape (n_streams, *shape) a step.

    >>> blocks = UniformBlocks([np.random.default_rng(0)], shape=(3,))
    >>> bool(np.array_equal(blocks.next()[0], np.random.default_rng(0).random(3)))
    True

    Args:
        generators: one ``np.random.Generator`` per stream.
        shape: the numbers each stream needs per step.
    """

    def __init__(self, generators: Sequence[np.random.Generator], shape: tuple[int, ...]):
        if len(generators) < 1:
            raise ValueError("UniformBlocks needs at least one generator")
        self.generators = list(generators)
        self.shape = tuple(shape)
        per_step = len(self.generators) * int(np.prod(self.shape, dtype=int))
        self.block_steps = max(1, NUMBERS_PER_BLOCK // max(per_step, 1))
        # stream-major, so that each generator fills its own contiguous slice in place
        self._block = np.empty((len(self.generators), self.block_steps, *self.shape))
        self._position = self.block_steps

    def next(self) -> np.ndarray:
        """The next step's uniforms, shape (n_streams, *shape)."""
        if self._position == self.block_steps:
            for generator, stream_block in zip(self.generators, self._block, strict=True):
                generator.random(out=stream_block)
            self._position = 0
        self._position += 1
        return self._block[:, self._position - 1]

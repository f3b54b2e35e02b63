"""One seed in, independent random streams out: one for the env, one for the agent.

numpy's ``default_rng(s)`` and gymnasium's ``env.reset(seed=s)`` both build PCG64 from
``SeedSequence(s)``: they are one stream. An agent seeded with its env's seed draws the
env's own uniforms, one along, so that its exploration and the env's slips are correlated.

tabq splits every seed the way numpy documents (``SeedSequence.spawn``: children are
independent of their parent and of each other)::

    the env          env.reset(seed=seed)           SeedSequence(seed), as gymnasium seeds it
    the agent        spawn child 0 of SeedSequence(seed)   exploration and tie-breaking
    env j >= 1       spawn child j                  the compiled engine's further envs of a run

So the env sees exactly the episodes gymnasium's ``reset(seed=seed)`` gives, and the agent's
numbers come from a stream of their own.

>>> seed = 5
>>> env_draws = np.random.default_rng(seed).random(3)       # what reset(seed=5) seeds
>>> agent_draws = agent_generator(seed).random(3)
>>> bool(np.intersect1d(env_draws, agent_draws).size == 0)
True
"""

from __future__ import annotations

import numpy as np

from tabq.bounds import MAX_ENVS
from tabq.checks import check_int

__all__ = ["agent_generator", "env_generators"]


def agent_generator(seed: int) -> np.random.Generator:
    """The agent's generator for ``seed`` (exploration, ties): ``SeedSequence(seed)``'s first
    spawned child, independent of the env's stream ``env.reset(seed=seed)``.

    Raises:
        TypeError, ValueError: if ``seed`` is not a non-negative integer.
    """
    seed = check_int("seed", seed, 0)
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])


def env_generators(seed: int, n_envs: int) -> list[np.random.Generator]:
    """The generators of a run's ``n_envs`` envs: env 0's is the one ``env.reset(seed=seed)``
    gives gymnasium's env, env ``j >= 1``'s is ``SeedSequence(seed)``'s spawned child ``j``
    (child 0 is the agent's).

    Raises:
        TypeError, ValueError: if ``seed`` is not a non-negative integer, or ``n_envs`` not a
            positive one.
    """
    seed, n_envs = check_int("seed", seed, 0), check_int("n_envs", n_envs, 1, MAX_ENVS)
    children = np.random.SeedSequence(seed).spawn(n_envs)[1:]
    return [np.random.default_rng(seed), *(np.random.default_rng(child) for child in children)]

"""Random FrozenLake maps, and how far Q-learning lands from each map's optima.

A random lake is gymnasium's ``generate_random_map(size, p=0.8, seed)``: each tile frozen
with probability 0.8, redrawn until a path joins start and goal. Each map is scored three
ways, all exact (policy evaluation on its transition table, within its time limit):

- ``optimum``: the best success probability over all policies, time-dependent ones included
  (value iteration with the time limit as its horizon);
- ``stationary``: the success of the greedy policy of ``Q*`` for the learner's gamma, the best
  a Q-table (a policy that ignores the clock) can be expected to encode;
- ``learned``: the success of Q-learning's final table, averaged over the training seeds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium.envs.toy_text.frozen_lake import generate_random_map

from tabq.checks import check_instance, check_int, check_seeds
from tabq.config import QLearningConfig
from tabq.engine import train_runs
from tabq.envs import EnvConfig
from tabq.planning import exact_greedy_return, optimal_return, tabular_model, value_iteration

__all__ = ["LakeScores", "random_lake", "random_lake_scores"]

MAX_LAKE_SIZE = 32
"""The largest side a random lake may have (1,024 tiles)."""


def random_lake(size: int, map_seed: int, max_episode_steps: int = 200) -> EnvConfig:
    """The slippery lake ``generate_random_map(size, seed=map_seed)`` with a time limit.

    >>> random_lake(4, map_seed=0).kwargs["desc"]
    ['SFFF', 'HHFF', 'FHHF', 'HFFG']
    """
    size = check_int("size", size, 2, MAX_LAKE_SIZE)
    map_seed = check_int("map_seed", map_seed, 0)
    max_episode_steps = check_int("max_episode_steps", max_episode_steps, 1)
    desc = generate_random_map(size=size, seed=map_seed)
    return EnvConfig(
        "FrozenLake-v1", {"desc": desc, "max_episode_steps": max_episode_steps}, success_return=1.0
    )


@dataclass(frozen=True)
class LakeScores:
    """One entry per map, in the order sizes x map seeds."""

    size: np.ndarray
    map_seed: np.ndarray
    optimum: np.ndarray
    """the best success within the time limit, over all policies."""
    stationary: np.ndarray
    """the success of the greedy policy of Q* for the learner's gamma."""
    learned: np.ndarray
    """the mean success of the final Q-tables over the training seeds."""


def random_lake_scores(
    sizes: Sequence[int],
    maps_per_size: int,
    learning: QLearningConfig,
    seeds: Sequence[int],
    max_episode_steps: int = 200,
) -> LakeScores:
    """Q-learning with ``learning`` on ``maps_per_size`` random lakes of each size (map seeds
    0, 1, ...), one run per training seed, each map scored as the module says."""
    if isinstance(sizes, (str, bytes)) or not isinstance(sizes, (Sequence, np.ndarray)):
        raise TypeError(f"sizes must be a sequence of integers, got {type(sizes).__name__}")
    if not 1 <= len(sizes) <= MAX_LAKE_SIZE:
        raise ValueError(f"sizes must hold 1 to {MAX_LAKE_SIZE} sizes, got {len(sizes)}")
    sizes = [check_int("size", size, 2, MAX_LAKE_SIZE) for size in sizes]
    maps_per_size = check_int("maps_per_size", maps_per_size, 1, 1_000)
    check_instance("learning", learning, QLearningConfig)
    seeds = check_seeds(seeds)
    rows = []
    for size in sizes:
        for map_seed in range(maps_per_size):
            lake = random_lake(size, map_seed, max_episode_steps)
            model = tabular_model(lake.make())
            q_star = value_iteration(model, learning.gamma)
            runs = train_runs(lake, learning, seeds=seeds, progress=False)
            rows.append(
                (
                    size,
                    map_seed,
                    optimal_return(model),
                    exact_greedy_return(model, q_star),
                    np.mean(exact_greedy_return(model, runs.q_tables)),
                )
            )
    size, map_seed, optimum, stationary, learned = np.array(rows).T
    return LakeScores(size.astype(int), map_seed.astype(int), optimum, stationary, learned)

"""Random lakes and their three scores, against the computation written out by hand."""

import numpy as np
import pytest
from gymnasium.envs.toy_text.frozen_lake import generate_random_map

import tabq


def test_a_random_lake_is_gymnasiums_map_with_its_time_limit():
    lake = tabq.random_lake(7, map_seed=3, max_episode_steps=50)
    env = lake.make()
    assert env.unwrapped.desc.astype(str).tolist() == [
        list(row) for row in generate_random_map(size=7, seed=3)
    ]
    assert env.spec.max_episode_steps == 50 and len(env.unwrapped.P[0][0]) == 3  # slippery


def test_each_maps_scores_are_its_optimum_its_stationary_optimum_and_the_mean_learned():
    learning = tabq.QLearningConfig(alpha=0.1, gamma=0.95, n_steps=3_000)
    scores = tabq.random_lake_scores([4, 5], 2, learning, seeds=[0, 1], max_episode_steps=60)
    assert scores.size.tolist() == [4, 4, 5, 5] and scores.map_seed.tolist() == [0, 1, 0, 1]
    for i, (size, map_seed) in enumerate(zip(scores.size, scores.map_seed, strict=True)):
        lake = tabq.random_lake(int(size), int(map_seed), max_episode_steps=60)
        model = tabq.tabular_model(lake.make())
        tables = tabq.train_runs(lake, learning, seeds=[0, 1], progress=False).q_tables
        assert scores.optimum[i] == tabq.optimal_return(model)
        q_star = tabq.value_iteration(model, 0.95)
        assert scores.stationary[i] == tabq.exact_greedy_return(model, q_star)
        assert scores.learned[i] == np.mean(tabq.exact_greedy_return(model, tables))
    assert np.all(scores.learned <= scores.optimum + 1e-12)
    assert np.all(scores.stationary <= scores.optimum + 1e-12)


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        (dict(sizes=4), TypeError, "sizes must be a sequence of integers, got int"),
        (dict(sizes=[]), ValueError, "sizes must hold 1 to 32 sizes, got 0"),
        (dict(sizes=[1]), ValueError, r"size must be an integer in \[2, 32\], got 1"),
        (dict(maps_per_size=0), ValueError, r"maps_per_size must be an integer in \[1, 1000\]"),
        (
            dict(learning="fast"),
            TypeError,
            "^learning must be a tabq.QLearningConfig, got str 'fast'$",
        ),
        (dict(seeds=[]), ValueError, "seeds must hold at least one seed"),
    ],
)
def test_bad_sweeps_are_refused_before_any_training(arguments, error, message):
    valid = dict(sizes=[4], maps_per_size=1, learning=tabq.QLearningConfig(n_steps=10), seeds=[0])
    with pytest.raises(error, match=message):
        tabq.random_lake_scores(**{**valid, **arguments})

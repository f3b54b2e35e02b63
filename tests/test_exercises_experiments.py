"""tabq.exercises, notebooks 04 to 06 (the checks that train): each check rejects a list of
wrong answers, each with its reason, and accepts the right answer on at least 5 seeds (or 5
versions of the question). Notebooks 01 to 03: test_exercises.py."""

import functools

import gymnasium as gym
import numpy as np
import pytest

import tabq
from tabq import exercises

from .exercise_verdicts import accepts as _accepts
from .exercise_verdicts import rejects as _rejects
from .exercise_verdicts import verdict as _verdict

# notebook 04: the untried share ---------------------------------------------------------


def _pendulum_like_table(seed):
    """A table of negative values with some bins never visited and some pairs never tried."""
    rng = np.random.default_rng(seed)
    table = -rng.uniform(0.1, 10, size=(200, 3))
    table[rng.random(200) < 0.4] = 0.0  # unvisited bins
    table[rng.random((200, 3)) < 0.03] = 0.0  # untried pairs, some in visited bins
    return table


def _untried(table):
    rows = [row for row in table if any(row != 0)]
    return sum(int(x == 0) for row in rows for x in row) / (3 * len(rows))


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda t: 0.5, r"given 0\.5, counted"),  # the starting cell
        (lambda t: 100 * _untried(t), r"a share is a fraction"),
        (lambda t: float(np.mean(t == 0)), r"counted .* visited bins"),  # unvisited bins in
        (lambda t: 1 - _untried(t), r"given 0\.9"),  # the tried share
        (lambda t: int(np.sum(t[np.any(t != 0, axis=1)] == 0)), r"between 0 and 1"),  # a count
        (lambda t: 0.0, r"given 0, counted"),
        (lambda t: _untried(_pendulum_like_table(99)), r"counted"),  # another table's share
        (lambda t: "few", r"must be a number"),
        (lambda t: None, r"must be a number"),
    ],
)
def test_check_untried_share_rejects(capsys, wrong, reason):
    table = _pendulum_like_table(0)
    _rejects(capsys, reason, exercises.check_untried_share, wrong(table), table)


def test_check_untried_share_accepts_on_5_tables(capsys):
    for seed in range(5):
        table = _pendulum_like_table(seed)
        _accepts(capsys, exercises.check_untried_share, _untried(table), table)
        _accepts(capsys, exercises.check_untried_share, round(_untried(table), 4), table)


def test_check_untried_share_on_a_table_never_visited(capsys):
    _rejects(capsys, r"no bin .* visited", exercises.check_untried_share, 0.0, np.zeros((4, 3)))


# notebook 04: a quarter of the budget --------------------------------------------------

QUARTER_STEPS, QUARTER_EPISODES = 20_000, 50


@functools.cache
def _quarter_means_cached(seeds, n_steps):
    preset = tabq.get_preset("pendulum")
    runs = tabq.train_preset_runs(preset, list(seeds), n_steps=n_steps, progress=False)
    return tabq.held_out_returns(preset.env, runs.q_tables, QUARTER_EPISODES).mean(axis=1)


def _quarter_means(seeds, n_steps=QUARTER_STEPS):
    return _quarter_means_cached(tuple(seeds), n_steps).copy()


def _check_quarter(means, seeds, **kwargs):
    return exercises.check_quarter_budget(
        means, tabq.get_preset("pendulum"), seeds, QUARTER_STEPS, QUARTER_EPISODES, **kwargs
    )


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda: [0.0, 0.0, 0.0], r"seed 0: .* given 0\.0 \(3 of 3"),  # the starting cell
        (lambda: _quarter_means([0, 1, 2], 2 * QUARTER_STEPS), r"seed 0: 20,000 steps score"),
        (lambda: np.roll(_quarter_means([0, 1, 2]), 1), r"seed 0: .*given"),  # others' seeds
        (lambda: _quarter_means([0, 1, 2]) + 0.1, r"seed 0"),
        (lambda: [_quarter_means([0, 1, 2]).mean()] * 3, r"seed \d"),  # the mean for each
        (lambda: _quarter_means([0, 1, 2])[:2], r"3 in all, got 2"),
        (lambda: None, r"give one mean"),
        (lambda: "better", r"give one mean"),
    ],
)
def test_check_quarter_budget_rejects(capsys, wrong, reason):
    _rejects(capsys, reason, _check_quarter, wrong(), [0, 1, 2])


def test_check_quarter_budget_accepts_on_5_seed_sets(capsys):
    for seeds in ([0, 1, 2], [3, 4], [5], [6, 7, 8, 9], [10, 11]):
        _accepts(capsys, _check_quarter, _quarter_means(seeds), seeds)
    _accepts(capsys, _check_quarter, np.round(_quarter_means([3, 4]), 1), [3, 4])
    full = _quarter_means([3, 4], 2 * QUARTER_STEPS)
    passed, line = _verdict(capsys, _check_quarter, _quarter_means([3, 4]), [3, 4], full_means=full)
    assert passed and "seed by seed" in line, line


# notebook 04: the swing-up from hanging starts -----------------------------------------


def _hanging_seeds(n=20):
    env, first = gym.make("Pendulum-v1"), tabq.EVALUATION_SEED
    seeds = []
    for seed in range(first, first + 20 * n):
        env.reset(seed=seed)
        if abs(env.unwrapped.state[0]) > np.pi - 0.3:
            seeds.append(seed)
    return seeds[:n]


def _rates(env_config, q_table, seeds):
    """The notebook's swing_up_rates, written again."""
    rose, upright = 0, 0
    for seed in seeds:
        env, rng = env_config.make(), tabq.agent_generator(seed)
        obs, _ = env.reset(seed=seed)
        tips, done = [np.cos(env.unwrapped.state[0])], False
        while not done:
            obs, _, terminated, truncated, _ = env.step(int(tabq.greedy_action(q_table[obs], rng)))
            tips.append(np.cos(env.unwrapped.state[0]))
            done = terminated or truncated
        rose += max(tips) > 0
        upright += tips[-1] > np.cos(0.3)
    return rose / len(seeds), upright / len(seeds)


@pytest.fixture(scope="module")
def swing_tables():
    """Five tables trained 300,000 steps (most rise above the pivot, few end upright), the
    hanging starts, and each table's rates from them."""
    preset = tabq.get_preset("pendulum")
    runs = tabq.train_preset_runs(preset, list(range(5)), n_steps=300_000, progress=False)
    seeds = _hanging_seeds()
    rates = [_rates(preset.env, table, seeds) for table in runs.q_tables]
    return preset.env, runs.q_tables, seeds, rates


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda r, o: (0.0, 0.0), r"rose: given 0\.00, .* 20 starts give 0\.95"),  # the start
        (lambda r, o: (r[1], r[0]), r"rose: given 0\.30"),  # swapped
        (lambda r, o: (r[0], r[0]), r"ended_up: given 0\.95, .* give 0\.30"),  # rose twice
        (lambda r, o: (1.0, 1.0), r"rose: given 1\.00"),  # a constant
        (lambda r, o: o, r"ended_up: given 0\.05"),  # another seed's table
        (lambda r, o: (100 * r[0], 100 * r[1]), r"rose: given 95\.00"),  # percentages
        (lambda r, o: r[0], r"give the pair"),
        (lambda r, o: None, r"give the pair"),
    ],
)
def test_check_swing_up_rejects(capsys, swing_tables, wrong, reason):
    env_config, tables, seeds, rates = swing_tables
    right, other = rates[0], rates[2]
    _rejects(capsys, reason, exercises.check_swing_up, wrong(right, other), env_config,
             tables[0], seeds)  # fmt: skip


def test_check_swing_up_accepts_on_5_tables(capsys, swing_tables):
    env_config, tables, seeds, rates = swing_tables
    for table, right in zip(tables, rates, strict=True):
        _accepts(capsys, exercises.check_swing_up, right, env_config, table, seeds)


# notebook 05: a bootstrap interval -----------------------------------------------------


def _scores(seed, n=20):
    return np.random.default_rng(seed).beta(8, 2, size=n)


def _bootstrap(scores, rng_seed=0, transposed=False, quantiles=(0.025, 0.975), replace=True):
    rng, n = np.random.default_rng(rng_seed), len(scores)
    if not replace:
        draws = np.array([rng.permutation(n) for _ in range(10_000)])
    elif transposed:
        draws = rng.integers(n, size=(n, 10_000)).T
    else:
        draws = rng.integers(n, size=(10_000, n))
    return np.quantile(scores[draws].mean(axis=1), quantiles)


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda s: (0.0, 1.0), r"low: given 0\.0000, tabq\.bootstrap_ci gives"),  # the start
        (lambda s: np.quantile(s, [0.025, 0.975]), r"low: given"),  # the scores, not means
        (lambda s: _bootstrap(s, quantiles=(0.05, 0.95)), r"low: .*Monte Carlo error"),  # 90%
        (lambda s: _bootstrap(s, replace=False), r"low: given"),  # without replacement
        (lambda s: _bootstrap(s)[::-1], r"low: given"),  # the ends swapped
        (lambda s: _bootstrap(_scores(99)), r"low: given"),  # another run's scores
        (lambda s: (s.mean(), s.mean()), r"low: given"),  # a constant
        (lambda s: _bootstrap(s)[0], r"give the pair"),
    ],
)
def test_check_bootstrap_ci_rejects(capsys, wrong, reason):
    scores = _scores(0)
    _rejects(capsys, reason, exercises.check_bootstrap_ci, wrong(scores), scores)


def test_check_bootstrap_ci_accepts_any_correct_bootstrap_on_5_score_sets(capsys):
    for seed in range(5):
        scores = _scores(seed)
        _accepts(capsys, exercises.check_bootstrap_ci, _bootstrap(scores, seed + 7), scores)
        _accepts(capsys, exercises.check_bootstrap_ci,
                 _bootstrap(scores, seed, transposed=True), scores)  # fmt: skip
    _accepts(capsys, exercises.check_bootstrap_ci, tabq.bootstrap_ci(scores), scores)


# notebook 05: constant epsilon, and a longer run ----------------------------------------

FROZEN = tabq.get_preset("frozenlake")


def _means_of(seeds, epsilon=0.1, **changes):
    return tuple(
        float(tabq.train_preset_runs(FROZEN, list(seeds), progress=False, random_ties=ties,
                              epsilon=epsilon, **changes).test_scores[-1].mean())
        for ties in (True, False)
    )  # fmt: skip


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda: (0.0, 0.0), r"random ties with epsilon 0\.1 from the start: .* given 0\.0000"),
        (lambda: _means_of([0, 1, 2])[::-1], r"random ties .*given"),  # swapped
        (lambda: _means_of([0, 1, 2], epsilon=0.2), r"random ties"),  # another epsilon
        (lambda: _means_of([3, 4, 5]), r"over 3 seeds"),  # other seeds
        (lambda: (_means_of([0, 1, 2])[0],) * 2, r"np\.argmax with epsilon"),  # ties for both
        (lambda: _means_of([0, 1, 2])[0], r"give the pair"),
        (lambda: "random ties", r"give the pair"),
    ],
)
def test_check_constant_epsilon_ties_rejects(capsys, wrong, reason):
    _rejects(capsys, reason, exercises.check_constant_epsilon_ties, wrong(), FROZEN, [0, 1, 2])


def test_check_constant_epsilon_ties_accepts_on_5_seed_sets(capsys):
    for seeds in ([0, 1, 2], [3], [4, 5], [6, 7, 8, 9], [10, 11]):
        _accepts(capsys, exercises.check_constant_epsilon_ties, _means_of(seeds), FROZEN, seeds)


def _final(seeds, **changes):
    runs = tabq.train_preset_runs(FROZEN, list(seeds), progress=False, **changes)
    return float(runs.test_scores[-1].mean())


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda: 0.0, r"frozenlake \(n_steps=40,000, gamma=1\.0\): .* given 0\.0000"),
        (lambda: _final([0, 1, 2], n_steps=20_000, gamma=1.0), r"given"),  # the shorter run
        (lambda: _final([0, 1, 2], n_steps=40_000, gamma=0.999), r"given"),  # another gamma
        (lambda: _final([3, 4, 5], n_steps=40_000, gamma=1.0), r"over 3 seeds, given"),
        (lambda: 1.0, r"given 1\.0000"),
        (lambda: "no", r"must be a number"),
    ],
)
def test_check_final_score_rejects(capsys, wrong, reason):
    _rejects(capsys, reason, exercises.check_final_score, wrong(), FROZEN, [0, 1, 2],
             n_steps=40_000, gamma=1.0)  # fmt: skip


def test_check_final_score_accepts_on_5_seed_sets(capsys):
    for seeds in ([0, 1, 2], [3], [4, 5], [6, 7, 8, 9], [10, 11]):
        right = _final(seeds, n_steps=40_000, gamma=1.0)
        _accepts(capsys, exercises.check_final_score, right, FROZEN, seeds, n_steps=40_000,
                 gamma=1.0)  # fmt: skip


# notebook 06: Expected SARSA at the two ends --------------------------------------------


def _first_max(row):
    return row[np.argmax(row)]


@pytest.mark.parametrize(
    ("at_zero", "at_one", "reason"),
    [
        (lambda r: r[0], lambda r: r[0], r"at epsilon 0, on the row .*expected"),  # the start
        (np.mean, np.max, r"at epsilon 0, .*expected"),  # swapped
        (np.max, np.max, r"at epsilon 1, .*expected"),  # a max where the mean belongs
        (np.max, np.median, r"at epsilon 1"),
        (np.max, lambda r: np.sum(r), r"at epsilon 1"),  # a sum, not the mean
        (np.max, lambda r: (r.sum() - r.max()) / (len(r) - 1), r"at epsilon 1"),  # others only
        (lambda r: 0.0, np.mean, r"given 0\.0000"),  # zeros
        (np.min, np.mean, r"at epsilon 0"),
        (lambda r: 1 / 0, np.mean, r"raised ZeroDivisionError"),
    ],
)
def test_check_expected_sarsa_ends_rejects(capsys, at_zero, at_one, reason):
    _rejects(capsys, reason, exercises.check_expected_sarsa_ends, at_zero, at_one)


def test_check_expected_sarsa_ends_accepts_5_versions(capsys):
    versions = [
        (np.max, np.mean),
        (lambda r: max(r), lambda r: sum(r) / len(r)),
        (_first_max, lambda r: np.sum(r) / r.size),
        (lambda r: np.sort(r)[-1], lambda r: np.average(r)),
        (lambda r: tabq.expected_sarsa_value(r, 0.0), lambda r: tabq.expected_sarsa_value(r, 1)),
    ]
    for at_zero, at_one in versions:
        _accepts(capsys, exercises.check_expected_sarsa_ends, at_zero, at_one)


# notebook 06: a decaying epsilon on the cliff, and Taxi's checkpoint --------------------

CLIFF = tabq.get_preset("cliffwalking")
CLIFF_MODEL = tabq.tabular_model(CLIFF.env.make())


def _cliff_learning(rule="sarsa", epsilon=0.1, n_steps=5_000):
    import dataclasses

    return dataclasses.replace(CLIFF.learning, update_rule=rule, epsilon=epsilon, n_steps=n_steps)


def _edge_counts(learning, seeds):
    runs = tabq.train_runs(CLIFF.env, learning, seeds=list(seeds), progress=False)
    returns = tabq.exact_greedy_return(CLIFF_MODEL, runs.q_tables)
    return int(np.sum(returns == -13)), int(np.sum(returns <= -1_000))


def _check_edge(counts, learning, seeds):
    return exercises.check_decaying_epsilon_cliff(counts, CLIFF.env, learning, CLIFF_MODEL, seeds)


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda right: None, r"give the pair of counts"),  # the starting cell
        (lambda right: (0, 0), r"on the edge: \d+ of 20 runs, given 0"),  # zeros
        (lambda right: right[::-1], r"on the edge"),  # swapped
        (lambda right: (right[0] + 1, right[1]), r"on the edge: .*given"),  # off by one
        (lambda right: (right[0], right[1] + 1), r"lost: .*given"),
        (lambda right: (20, 0), r"on the edge"),  # a constant: every run
        (
            lambda right: _edge_counts(_cliff_learning("q-learning", 0.1, 2_500), range(20)),
            r"given",
        ),
        (lambda right: right[0], r"give the pair"),
    ],
)
def test_check_decaying_epsilon_cliff_rejects(capsys, wrong, reason):
    learning = _cliff_learning("q-learning", n_steps=2_700)  # 14 on the edge, 4 lost
    right = _edge_counts(learning, range(20))
    assert right[0] not in (0, 20, right[1]), right  # the cases above need a count between
    _rejects(capsys, reason, _check_edge, wrong(right), learning, range(20))


def test_check_decaying_epsilon_cliff_accepts_5_versions(capsys):
    for learning, seeds in [
        (_cliff_learning("q-learning", n_steps=2_700), range(20)),
        (_cliff_learning("sarsa"), range(10)),
        (_cliff_learning("sarsa", tabq.LinearDecay(0.1, 0.0, 5_000)), range(10)),
        (_cliff_learning("expected-sarsa"), range(5, 15)),
        (_cliff_learning("q-learning", n_steps=2_000), range(8)),
    ]:
        _accepts(capsys, _check_edge, _edge_counts(learning, seeds), learning, seeds)


TAXI = tabq.get_preset("taxi")
TAXI_MODEL = tabq.tabular_model(TAXI.env.make())


def _kept_final(seeds, **changes):
    return _kept_final_cached(tuple(seeds), tuple(changes.items()))


@functools.cache
def _kept_final_cached(seeds, changes):
    runs = tabq.train_preset_runs(TAXI, list(seeds), progress=False, **dict(changes))
    return (
        float(tabq.exact_greedy_return(TAXI_MODEL, runs.best_q_tables).mean()),
        float(tabq.exact_greedy_return(TAXI_MODEL, runs.q_tables).mean()),
    )


def _check_taxi(means, seeds):
    return exercises.check_kept_and_final(means, TAXI, seeds, TAXI_MODEL, update_rule="sarsa")


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        (lambda: None, r"give the pair of means"),  # the starting cell
        (lambda: (0.0, 0.0), r"the kept tables: .* given 0\.0000"),
        (lambda: _kept_final([0, 1])[::-1], r"the kept tables"),  # swapped
        (lambda: _kept_final([0, 1], update_rule="q-learning"), r"given"),  # another rule
        (lambda: _kept_final([2, 3], update_rule="sarsa"), r"over 2 seeds, given"),  # others
        (lambda: np.add(_kept_final([0, 1], update_rule="sarsa"), (0, -0.01)), r"the final tables"),
        (lambda: "kept", r"give the pair"),
    ],
)
def test_check_kept_and_final_rejects(capsys, wrong, reason):
    _rejects(capsys, reason, _check_taxi, wrong(), [0, 1])


def test_check_kept_and_final_accepts_on_5_seed_sets(capsys):
    for seeds in ([0, 1], [2], [3, 4], [5], [6, 7]):
        _accepts(capsys, _check_taxi, _kept_final(seeds, update_rule="sarsa"), seeds)

"""tabq.exercises: each check rejects a list of wrong answers, each with its reason, and accepts
the right answer on at least 5 seeds (or 5 versions of the question)."""

import functools
import re

import gymnasium as gym
import numpy as np
import pytest

import tabq
from tabq import exercises


def _verdict(capsys, check, *args, **kwargs):
    """The check's return value and its one printed line."""
    passed = check(*args, **kwargs)
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1, lines
    assert isinstance(passed, bool)
    assert lines[0][0] == ("✓" if passed else "✗"), lines[0]
    return passed, lines[0]


def _rejects(capsys, reason, check, *args, **kwargs):
    passed, line = _verdict(capsys, check, *args, **kwargs)
    assert not passed, line
    assert re.search(reason, line), line


def _accepts(capsys, check, *args, **kwargs):
    passed, line = _verdict(capsys, check, *args, **kwargs)
    assert passed, line


# the TD target ---------------------------------------------------------------------------


def _td_if(reward, next_max_q, terminated, gamma):
    if terminated:  # the loop's own branch: numpy refuses it on an array
        return reward
    return reward + gamma * next_max_q


WRONG_TD_TARGETS = {
    "the if of the loop, on arrays": (_td_if, r"raised ValueError .*np\.where"),
    "no terminal case": (lambda r, q, t, g: r + g * q, r"terminated True.*expected"),
    "terminal case inverted": (lambda r, q, t, g: np.where(t, r + g * q, r), r"expected"),
    "gamma left out": (lambda r, q, t, g: np.where(t, r, r + q), r"expected .*given"),
    "gamma squared": (lambda r, q, t, g: np.where(t, r, r + g**2 * q), r"expected .*given"),
    "zeros": (lambda r, q, t, g: np.zeros_like(np.asarray(r, float)), r"given 0\.0000"),
    "a constant": (lambda r, q, t, g: 1.0 if np.ndim(r) == 0 else np.ones(100), r"given 1\.0000"),
    "one number for an array": (
        lambda r, q, t, g: float(np.mean(np.where(t, r, r + g * q))),
        r"on arrays of 100 it returned shape \(\)",
    ),
    "raises": (lambda r, q, t, g: 1 / 0, r"raised ZeroDivisionError"),
}


@pytest.mark.parametrize("wrong", WRONG_TD_TARGETS, ids=list(WRONG_TD_TARGETS))
def test_check_td_target_rejects(capsys, wrong):
    function, reason = WRONG_TD_TARGETS[wrong]
    _rejects(capsys, reason, exercises.check_td_target, function)


def test_check_td_target_accepts_np_where_on_5_seeds(capsys):
    right = lambda r, q, t, g: np.where(t, r, r + g * q)  # noqa: E731
    _accepts(capsys, exercises.check_td_target, right, n_seeds=5)
    _accepts(capsys, exercises.check_td_target, tabq.td_target, n_seeds=8)


# the greedy share -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("prediction", "reason"),
    [
        (0.7, r"0\.7 is not .*measured at 0\.77"),
        (1 - 0.3, r"measured at"),  # the explore share left out
        (0.3 / 4, r"measured at"),
        (1 - 0.1 + 0.1 / 4, r"measured at"),  # the right answer for another epsilon
        (1 - 0.3 + 0.3 / 3, r"measured at"),  # off by one in the action count
        ("0.775", r"must be a number"),
        (float("nan"), r"must be a number"),
        (None, r"must be a number"),
    ],
)
def test_check_greedy_share_rejects(capsys, prediction, reason):
    _rejects(capsys, reason, exercises.check_greedy_share, prediction, epsilon=0.3, n_actions=4)


@pytest.mark.parametrize(("epsilon", "n_actions"), [(0.3, 4), (0.1, 4), (0.5, 2), (0.2, 6), (1, 4)])
def test_check_greedy_share_accepts_the_formula(capsys, epsilon, n_actions):
    right = 1 - epsilon + epsilon / n_actions
    _accepts(capsys, exercises.check_greedy_share, right, epsilon=epsilon, n_actions=n_actions)


# the learning loops ---------------------------------------------------------------------


def _choose(q_row, uniforms, epsilon, mistake=None):
    if uniforms[0] < epsilon:
        return int(uniforms[1] * (len(q_row) - (mistake == "a random action of n - 1")))
    if mistake == "np.argmax ties":
        return int(np.argmax(q_row))
    keys = uniforms[1:] if mistake == "keys from uniforms[1:]" else uniforms[2:]
    greedy = np.flatnonzero(q_row == q_row.max())
    return int(greedy[np.argmax(keys[greedy])])


def _loop(rule="q-learning", mistake=None):
    """A by-hand loop of rule, right unless mistake names one."""

    def loop(env, n_steps, alpha, gamma, epsilon, seed):
        n_actions = env.action_space.n
        rng = tabq.agent_generator(seed + (mistake == "another seed"))
        if mistake == "the env's seed for the agent":
            rng = np.random.default_rng(seed)
        q_table = np.zeros((env.observation_space.n, n_actions))
        obs, _ = env.reset(seed=seed)
        next_action = None
        for step in range(n_steps):
            eps_now = epsilon(step + (mistake == "epsilon one step late"))
            if next_action is None:
                action = _choose(q_table[obs], rng.random(n_actions + 2), eps_now, mistake)
            else:
                action, next_action = next_action, None
            next_obs, reward, terminated, truncated, _ = env.step(action)
            ends = terminated and mistake != "no terminal case"
            ends = ends or (truncated and mistake == "truncation as terminal")
            target = reward
            if not ends:
                if rule == "sarsa" and mistake != "max where a' belongs":
                    uniforms = rng.random(n_actions + 2)
                    chosen = _choose(q_table[next_obs], uniforms, epsilon(step + 1), mistake)
                    target = reward + gamma * q_table[next_obs, chosen]
                    next_action = None if truncated else chosen
                else:
                    target = reward + gamma * q_table[next_obs].max()
            step_size = 1.0 if mistake == "alpha 1" else alpha
            q_table[obs, action] += step_size * (target - q_table[obs, action])
            obs = env.reset()[0] if terminated or truncated else next_obs
        return q_table

    return loop


def _zeros(env, n_steps, alpha, gamma, epsilon, seed):
    return np.zeros((env.observation_space.n, env.action_space.n))


def _a_constant(env, n_steps, alpha, gamma, epsilon, seed):
    return np.full((16, 4), 0.5)


def _a_list(env, n_steps, alpha, gamma, epsilon, seed):
    return [0.0] * 16


def _raises(env, n_steps, alpha, gamma, epsilon, seed):
    return env.step(None)


WRONG_LOOPS = {
    "zeros": (_zeros, r"Q\[\d+, \d\] is 0, tabq's"),
    "a constant": (_a_constant, r"is 0\.5, tabq's"),
    "a list of 16": (_a_list, r"shape \(16,\), expected \(16, 4\)"),
    "raises": (_raises, r"_raises raised ResetNeeded .*on seed 0"),
    "another seed": (_loop(mistake="another seed"), r"seed 0: Q\["),
    "the env's seed for the agent": (_loop(mistake="the env's seed for the agent"), r"seed 0"),
    # a uniform between epsilon(t + 1) and epsilon(t): on seed 2 of the check's three
    "epsilon one step late": (_loop(mistake="epsilon one step late"), r"seed 2: Q\["),
    "np.argmax ties": (_loop(mistake="np.argmax ties"), r"entries differ"),
    "keys from uniforms[1:]": (_loop(mistake="keys from uniforms[1:]"), r"entries differ"),
    "a random action of n - 1": (_loop(mistake="a random action of n - 1"), r"entries differ"),
    "truncation as terminal": (_loop(mistake="truncation as terminal"), r"entries differ"),
    "alpha 1": (_loop(mistake="alpha 1"), r"entries differ"),
    "SARSA for Q-learning": (_loop("sarsa"), r"differs from tabq's q-learning"),
}


@pytest.mark.parametrize("wrong", WRONG_LOOPS, ids=list(WRONG_LOOPS))
def test_check_learning_loop_rejects(capsys, wrong):
    loop, reason = WRONG_LOOPS[wrong]
    _rejects(capsys, reason, exercises.check_learning_loop, loop)


WRONG_SARSAS = {
    "zeros": (_zeros, r"differs from tabq's sarsa: seed 0: Q\[\d+, \d\] is 0"),
    "Q-learning for SARSA": (_loop(), r"differs from tabq's sarsa"),
    "max where a' belongs": (_loop("sarsa", "max where a' belongs"), r"entries differ"),
    "another seed": (_loop("sarsa", "another seed"), r"seed 0"),
    "truncation as terminal": (_loop("sarsa", "truncation as terminal"), r"entries differ"),
    "np.argmax ties": (_loop("sarsa", "np.argmax ties"), r"entries differ"),
}


@pytest.mark.parametrize("wrong", WRONG_SARSAS, ids=list(WRONG_SARSAS))
def test_check_learning_loop_rejects_as_sarsa(capsys, wrong):
    loop, reason = WRONG_SARSAS[wrong]
    _rejects(capsys, reason, exercises.check_learning_loop, loop, "sarsa")


# A loop that bootstraps from terminal states is not among them: on FrozenLake a terminal
# state's row is never updated (each episode resets there), so max Q(terminal) is 0 and the
# tables agree bit for bit. check_td_target catches the missing case instead.


def test_a_truncation_happens_in_the_loop_checks():
    """Otherwise 'truncation as terminal' and SARSA's fresh draw after one go untested."""
    config = tabq.QLearningConfig(n_steps=3_000, epsilon=exercises.LOOP_EPSILON)
    result = tabq.q_learning(gym.make("FrozenLake-v1"), config, seed=0, progress=False)
    assert np.any(result.episode_lengths == 100)


@pytest.mark.parametrize("rule", ["q-learning", "sarsa"])
def test_check_learning_loop_accepts_the_right_loop_on_5_seeds(capsys, rule):
    _accepts(capsys, exercises.check_learning_loop, _loop(rule), rule, seeds=range(5))


# greedy SARSA, Sutton and Barto's Exercise 6.12 ------------------------------------------


@pytest.mark.parametrize(
    ("answer", "reason"),
    [
        ("yes", r"not 'yes': .*part at step .*\(s' = s\)"),
        ("maybe", r'answer "yes" or "no"'),
        (True, r'answer "yes" or "no"'),
        ("", r'answer "yes" or "no"'),
    ],
)
def test_check_greedy_sarsa_answer_rejects(capsys, answer, reason):
    _rejects(capsys, reason, exercises.check_greedy_sarsa_answer, answer)


@pytest.mark.parametrize("seed", range(5))
def test_check_greedy_sarsa_answer_accepts_no_after_a_self_loop(capsys, seed):
    passed, line = _verdict(capsys, exercises.check_greedy_sarsa_answer, " No ", seed=seed)
    assert passed and "(s' = s)" in line, line


# tuning ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("alpha", "decay", "reason"),
    [
        (0.1, 0.99995, r"below 0\.74 on 2 of 10 seeds: \[2, 7\]"),  # the blog's pair
        (0.9, 0.999, r"below 0\.74 on \d+ of 10"),
        (0.2, 0.99998, r"below 0\.74 on"),  # right at 0.99997, too slow a decay for alpha 0.2
        (-0.1, 0.99997, r"alpha -0\.1, decay 0\.99997: .*alpha"),
        (0.1, 1.5, r"decay 1\.5: "),
        ("fast", 0.99997, r"alpha 'fast'"),
    ],
)
def test_check_tuning_rejects(capsys, alpha, decay, reason):
    _rejects(capsys, reason, exercises.check_tuning, alpha, decay)


def test_check_tuning_accepts_a_slower_decay_on_10_seeds(capsys):
    _accepts(capsys, exercises.check_tuning, 0.1, 0.99997, seeds=range(10))


# value iteration -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def model():
    return tabq.tabular_model(gym.make("FrozenLake-v1"))


def _backups(model, gamma, n, expectation=True):
    q = np.zeros((model.n_states, model.n_actions))
    for _ in range(n):
        if expectation:
            q = model.expected_reward + gamma * model.continue_prob @ q.max(axis=1)
        else:  # a max where an expectation belongs: the best landing state, as if no slip
            q = model.expected_reward + gamma * (model.continue_prob * q.max(axis=1)).max(axis=2)
    return q


@pytest.mark.parametrize(
    ("wrong", "reason"),
    [
        ("zeros", r"Q\[0, 0\] is 0\.000000, value iteration gives 0\.542026"),
        ("one backup", r"value iteration gives"),
        ("max over s'", r"value iteration gives"),
        ("another gamma", r"value iteration gives"),
        ("transposed", r"shape \(4, 16\), expected \(16, 4\)"),
    ],
)
def test_check_value_iteration_rejects(capsys, model, wrong, reason):
    given = {
        "zeros": np.zeros((16, 4)),
        "one backup": _backups(model, 0.99, 1),
        "max over s'": _backups(model, 0.99, 3_000, expectation=False),
        "another gamma": _backups(model, 0.9, 3_000),
        "transposed": tabq.value_iteration(model, 0.99).T,
    }[wrong]
    _rejects(capsys, reason, exercises.check_value_iteration, given, model)


@pytest.mark.parametrize("gamma", [0.5, 0.9, 0.95, 0.99, 0.999])
def test_check_value_iteration_accepts_backups_to_convergence(capsys, model, gamma):
    _accepts(capsys, exercises.check_value_iteration, _backups(model, gamma, 30_000), model, gamma)


# episodes per test -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("given", "reason"),
    [
        (10, r"10 episodes would give a standard deviation of 0\.139, not the measured 0\.090"),
        (0.74 * 0.26 / 0.09, r"standard deviation of"),  # the std where its square belongs
        (np.sqrt(0.74 * 0.26) / 0.09, r"standard deviation of"),
        (1_000, r"standard deviation of 0\.014"),  # steps, not episodes
        (0, r"standard deviation of inf"),
        ("24", r"must be a number"),
    ],
)
def test_check_episodes_per_test_rejects(capsys, given, reason):
    _rejects(capsys, reason, exercises.check_episodes_per_test, given, test_std=0.09)


@pytest.mark.parametrize("test_std", [0.07, 0.08, 0.09, 0.1, 0.12])
def test_check_episodes_per_test_accepts_the_formula(capsys, test_std):
    right = 0.74 * 0.26 / test_std**2
    _accepts(capsys, exercises.check_episodes_per_test, right, test_std=test_std)


# the flat bin ----------------------------------------------------------------------------

OBS = np.array([np.cos(-0.9), np.sin(-0.9), 5.0], dtype=np.float32)


@pytest.mark.parametrize(
    ("given", "reason"),
    [
        (0, r"0 reads as \(cos 0, sin 0, velocity 0\): the cos, sin and velocity indices"),
        (819, r"the velocity index is wrong"),  # off by one
        (918, r"the cos index is wrong"),
        (828, r"the sin index is wrong"),
        (8 * 11 * 11 + 1 * 11 + 8, r"the cos, sin and velocity indices"),  # 11 bins' strides
        (1_000, r"an integer in \[0, 1000\)"),
        (818.5, r"an integer"),
        ("818", r"an integer"),
    ],
)
def test_check_flat_bin_rejects(capsys, given, reason):
    _rejects(capsys, reason, exercises.check_flat_bin, given, OBS)


@pytest.mark.parametrize("seed", range(5))
def test_check_flat_bin_accepts_the_formula_on_random_observations(capsys, seed):
    rng = np.random.default_rng(seed)
    theta, velocity = rng.uniform(-np.pi, np.pi), rng.uniform(-8, 8)
    obs = np.array([np.cos(theta), np.sin(theta), velocity], dtype=np.float32)
    low, high = np.array([-1, -1, -8]), np.array([1, 1, 8])
    index = np.minimum(np.floor((obs - low) / (high - low) * 10), 9).astype(int)
    _accepts(capsys, exercises.check_flat_bin, int(index @ [100, 10, 1]), obs)


# the reachable share ---------------------------------------------------------------------


def _counted(n_bins):
    theta = np.linspace(-np.pi, np.pi, 100_001)
    circle = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    index = np.minimum(((circle + 1) / 2 * n_bins).astype(int), n_bins - 1)
    return len(set(map(tuple, index))) / n_bins**2


@pytest.mark.parametrize(
    ("given", "reason"),
    [
        ({20: 0.28, 50: 0.28}, r"at 20 bins: given 0\.28, counted 0\.170 \(68 of 400 cells\)"),
        ({20: 0.17, 50: 0.17}, r"at 50 bins: given 0\.17, counted 0\.072"),
        ({20: 68}, r"given 68, counted 0\.170"),  # a count where a fraction belongs
        ({20: 4 * 19 / 400}, r"counted 0\.170"),  # the bound, not the count
        ([0.17, 0.072], r"give a dict"),
        ({}, r"give a dict"),
    ],
)
def test_check_reachable_share_rejects(capsys, given, reason):
    _rejects(capsys, reason, exercises.check_reachable_share, given)


def test_check_reachable_share_accepts_counts_at_5_resolutions(capsys):
    _accepts(
        capsys, exercises.check_reachable_share, {n: _counted(n) for n in (10, 20, 30, 40, 50)}
    )


# sigma -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("sigma", "n_torques", "reason"),
    [
        (0.05, 9, r"sigma 0\.05 with 9 torques leaves a gap of 2\.000 between -2\.000 and 0\.000"),
        (0.48, 9, r"leaves a gap of 0\.8\d\d"),  # one step too small
        (0.6, 9, r"a smaller sigma has none either"),  # fits, not the smallest
        (0.49, 11, r"a smaller sigma has none either"),  # the right answer for 9 torques
        (0.37, 9, r"sigma 0\.37 with 9 torques leaves a gap"),  # the right answer for 11
        (2.0, 9, r"leaves a gap"),
        (0, 9, r"positive number"),
        ("0.49", 9, r"positive number"),
    ],
)
def test_check_sigma_rejects(capsys, sigma, n_torques, reason):
    _rejects(capsys, reason, exercises.check_sigma, sigma, n_torques=n_torques)


@pytest.mark.parametrize("n_torques", [7, 9, 11, 13, 21])
def test_check_sigma_accepts_the_smallest_sigma_for_each_count(capsys, n_torques):
    sigmas = np.round(np.arange(0.05, 2.0, 0.01), 2)  # (below 0.05 some counts collapse)
    fits = [np.diff(tabq.gaussian_kernel_torques(n_torques, sigma=s)).max() <= 0.8 for s in sigmas]
    _accepts(capsys, exercises.check_sigma, sigmas[np.argmax(fits)], n_torques=n_torques)


def test_a_sigma_whose_torques_collapse_is_rejected_with_the_reason(capsys):
    reason = r"sigma 0\.01 makes the 9 kernel torques collapse"
    _rejects(capsys, reason, exercises.check_sigma, 0.01)


def test_the_sigma_answer_depends_on_the_torque_count(capsys):
    assert exercises.check_sigma(0.49, n_torques=9) and not exercises.check_sigma(0.49, 11)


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

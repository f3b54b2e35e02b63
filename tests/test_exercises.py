"""tabq.exercises, notebooks 01 to 03: each check rejects a list of wrong answers, each with
its reason, and accepts the right answer on at least 5 seeds (or 5 versions of the question).
Notebooks 04 to 06: test_exercises_experiments.py."""

import gymnasium as gym
import numpy as np
import pytest

import tabq
from tabq import exercises

from .exercise_verdicts import accepts as _accepts
from .exercise_verdicts import rejects as _rejects
from .exercise_verdicts import verdict as _verdict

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

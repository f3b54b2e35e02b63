"""Checks for the notebooks' exercises: each judges the learner's own answer.

A check takes what the learner wrote (a function, a number, a pair of hyperparameters) and
compares it with a reference: tabq's own function on random inputs over several seeds, or an
exact computation. It prints one line, ``✓ ...`` when the answer is right, ``✗ ...`` saying
what differs (the first input where it does, the value expected and the value given, or the
seed on which it fails), and returns whether the answer is right. It never raises on a wrong
answer: a learner's function that raises is a wrong answer, and its exception is reported.

>>> check_greedy_share(0.775, epsilon=0.3, n_actions=4)
✓ 0.7750; measured at 0.7768 (± 0.0013, 100,000 draws)
True
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from tabq.config import QLearningConfig
from tabq.learner import q_learning, td_target
from tabq.planning import exact_greedy_return, tabular_model, value_iteration
from tabq.policy import ExponentialDecay, greedy_action
from tabq.wrappers import BoxBins, bin_indices, gaussian_kernel_torques

__all__ = [
    "check_bootstrap_ci",
    "check_constant_epsilon_ties",
    "check_decaying_epsilon_cliff",
    "check_episodes_per_test",
    "check_expected_sarsa_ends",
    "check_final_score",
    "check_flat_bin",
    "check_greedy_sarsa_answer",
    "check_greedy_share",
    "check_kept_and_final",
    "check_learning_loop",
    "check_quarter_budget",
    "check_reachable_share",
    "check_sigma",
    "check_swing_up",
    "check_td_target",
    "check_tuning",
    "check_untried_share",
    "check_value_iteration",
]

CHECK_SEEDS = (0, 1, 2)
"""The seeds on which a learner's training loop is compared with tabq's, bit for bit."""

LOOP_EPSILON = ExponentialDecay(start=1.0, factor=0.999, floor=0.1)
"""The exploration schedule of the loop checks: at its floor after 2,302 steps, so a
3,000-step run both explores and exploits."""


def _report(passed: bool, message: str) -> bool:
    print(("✓ " if passed else "✗ ") + message)
    return passed


def _raised(name: str, error: Exception, where: str) -> bool:
    hint = ""
    if "truth value of an array" in str(error):
        hint = "; `if` cannot branch on an array: np.where(condition, a, b) picks elementwise"
    return _report(False, f"{name} raised {type(error).__name__} ({error}) {where}{hint}")


def _number(value) -> float | None:
    """value as a float, or None if it is not one real number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) and not isinstance(value, (bool, str)) else None


def _pair(values) -> list[float] | None:
    """values as two real numbers, or None if they are not a pair of them."""
    try:
        numbers = [_number(value) for value in values]
    except TypeError:  # not a sequence
        return None
    return numbers if len(numbers) == 2 and None not in numbers else None


def check_td_target(my_td_target: Callable, n_seeds: int = 5) -> bool:
    """Compare ``my_td_target(reward, next_max_q, terminated, gamma)`` with
    :func:`tabq.td_target`: on scalars (terminated and not), then on arrays of 100, over
    ``n_seeds`` seeds."""
    for seed in range(n_seeds):
        rng = np.random.default_rng(seed)
        gamma = float(rng.uniform(0.5, 1.0))
        cases = [
            (float(rng.normal()), float(rng.normal()), terminated, gamma)
            for terminated in (False, True)
        ]
        cases.append((rng.normal(size=100), rng.normal(size=100), rng.random(100) < 0.3, gamma))
        for reward, next_max_q, terminated, gamma in cases:
            shape = "scalars" if np.ndim(reward) == 0 else "arrays of 100"
            try:
                given = np.asarray(my_td_target(reward, next_max_q, terminated, gamma), float)
            except Exception as error:  # a learner's error is a wrong answer
                return _raised("my_td_target", error, f"on {shape} (seed {seed})")
            expected = np.asarray(td_target(reward, next_max_q, terminated, gamma), float)
            if given.shape != expected.shape:
                return _report(
                    False, f"on {shape} it returned shape {given.shape}, expected {expected.shape}"
                )
            wrong = np.flatnonzero(~np.isclose(given, expected).reshape(-1))
            if wrong.size:
                i = wrong[0]
                r, q, t = (np.asarray(x).reshape(-1)[i if np.ndim(x) else 0]
                           for x in (reward, next_max_q, terminated))  # fmt: skip
                return _report(
                    False,
                    f"reward {r:.3f}, next_max_q {q:.3f}, terminated {bool(t)}, gamma "
                    f"{gamma:.3f}: expected {expected.reshape(-1)[i]:.4f}, given "
                    f"{given.reshape(-1)[i]:.4f}",
                )
    return _report(True, f"equals tabq.td_target on scalars and arrays, {n_seeds} seeds")


def check_greedy_share(prediction, epsilon: float = 0.3, n_actions: int = 4) -> bool:
    """Compare a predicted probability of taking the greedy action under epsilon-greedy
    with its measurement on 100,000 of the loop's draws (a row with one clear maximum)."""
    draws = np.random.default_rng(2).random((100_000, n_actions + 2))
    row = np.arange(n_actions, dtype=float)[::-1].copy()  # action 0 is the greedy one
    tied = row == row.max()  # greedy_action's rule: the largest key among the tied maximizers
    greedy = np.argmax(np.where(tied, draws[:, 2:], -np.inf), axis=1)
    picked = np.where(draws[:, 0] < epsilon, (draws[:, 1] * n_actions).astype(int), greedy)
    measured = float(np.mean(picked == 0))
    error = math.sqrt(measured * (1 - measured) / len(draws))
    value = _number(prediction)
    if value is None:
        return _report(False, f"the prediction must be a number, got {prediction!r}")
    exact = 1 - epsilon + epsilon / n_actions
    measured_text = f"measured at {measured:.4f} (± {error:.4f}, {len(draws):,} draws)"
    if abs(value - exact) > 5e-4:
        return _report(
            False, f"{value} is not how often the greedy action is taken: it is {measured_text}"
        )
    return _report(True, f"{value:.4f}; {measured_text}")


def _first_difference(given, expected, seed: int) -> str | None:
    if given.shape != expected.shape:
        return f"seed {seed}: a table of shape {given.shape}, expected {expected.shape}"
    if np.array_equal(given, expected):
        return None
    different = np.argwhere(given != expected)
    s, a = different[0]
    return (
        f"seed {seed}: Q[{s}, {a}] is {given[s, a]:.6g}, tabq's {expected[s, a]:.6g} "
        f"({len(different)} of {given.size} entries differ)"
    )


def check_learning_loop(
    my_loop: Callable,
    update_rule: str = "q-learning",
    n_steps: int = 3_000,
    seeds=CHECK_SEEDS,
) -> bool:
    """Run ``my_loop(env, n_steps, alpha, gamma, epsilon, seed)`` on slippery FrozenLake and
    compare its Q-table, bit for bit, with :func:`tabq.q_learning` (``update_rule``
    "q-learning" or "sarsa") on each seed. ``epsilon`` is a schedule, called as
    ``epsilon(step)``."""
    name = getattr(my_loop, "__name__", "your loop")
    config = QLearningConfig(
        alpha=0.1, gamma=0.99, n_steps=n_steps, epsilon=LOOP_EPSILON, update_rule=update_rule
    )
    for seed in seeds:
        expected = q_learning(gym.make("FrozenLake-v1"), config, seed=seed, progress=False).q_table
        try:
            given = my_loop(gym.make("FrozenLake-v1"), n_steps, 0.1, 0.99, LOOP_EPSILON, seed)
            given = np.asarray(given, dtype=float)
        except Exception as error:  # a learner's error is a wrong answer
            return _raised(name, error, f"on seed {seed}")
        difference = _first_difference(given, expected, seed)
        if difference is not None:
            return _report(False, f"{name} differs from tabq's {update_rule}: {difference}")
    return _report(
        True,
        f"{name} equals tabq.q_learning(update_rule={update_rule!r}) bit for bit on seeds "
        f"{list(seeds)}, {n_steps:,} steps each",
    )


def _greedy_tables(n_steps: int, seed: int):
    """Q-learning's and SARSA's tables with epsilon = 0, after every step, and the
    transitions (obs, action, next_obs) Q-learning took."""
    tables, transitions = {}, []

    class Recorder(gym.Wrapper):
        def step(self, action):
            result = self.env.step(action)
            transitions.append((self.obs, int(action), int(result[0])))
            self.obs = int(result[0]) if not (result[2] or result[3]) else None
            return result

        def reset(self, **kwargs):
            obs, info = self.env.reset(**kwargs)
            self.obs = int(obs)
            return obs, info

    for rule in ("q-learning", "sarsa"):
        history = []

        def record(q_table, history=history):
            history.append(q_table.copy())
            return 0.0

        config = QLearningConfig(n_steps=n_steps, epsilon=0.0, update_rule=rule, callback_freq=1)
        env = gym.make("CliffWalking-v1")
        env = Recorder(env) if rule == "q-learning" else env
        q_learning(env, config, seed=seed, callback=record, progress=False)
        tables[rule] = np.array(history)
    return tables, transitions


def check_greedy_sarsa_answer(my_answer, n_steps: int = 2_000, seed: int = 0) -> bool:
    """Sutton and Barto's Exercise 6.12: with greedy action choice (epsilon = 0), is
    Q-learning the same algorithm as SARSA? ``my_answer`` is "yes" or "no"; the check trains
    both with epsilon = 0 on CliffWalking (a step costs -1, and a move into the edge leaves
    the agent where it was) on the same seed, and finds the first step at which they part."""
    answer = str(my_answer).strip().lower()
    if answer not in ("yes", "no"):
        return _report(False, f'answer "yes" or "no", got {my_answer!r}')
    tables, transitions = _greedy_tables(n_steps, seed)
    same = np.all(tables["q-learning"] == tables["sarsa"], axis=(1, 2))
    if same.all():
        verdict = f"the two tables agree at every one of {n_steps:,} steps"
        return _report(answer == "yes", verdict)
    step = int(np.argmin(same))  # the tables differ after step step + 1, counted from 1
    obs, _, next_obs = transitions[step - 1]
    why = (
        "with epsilon = 0 both bootstrap from the greedy value of s', yet on CliffWalking "
        f"(seed {seed}) they part at step {step + 1:,}: at step {step:,} the agent went from "
        f"state {obs} to {next_obs}" + (" (s' = s)" if obs == next_obs else "")
        + "; SARSA chose its next action before that step's update, Q-learning after it"
    )  # fmt: skip
    return _report(answer == "no", f"no: {why}" if answer == "no" else f"not 'yes': {why}")


def check_tuning(
    my_alpha, my_decay, seeds=range(10), threshold: float = 0.74, n_steps: int = 100_000
) -> bool:
    """Train Q-learning on slippery FrozenLake with ``alpha = my_alpha`` and epsilon decaying
    by ``my_decay`` a step to 0.1, ``n_steps`` steps, on each seed; the final table's exact
    success must reach ``threshold`` on every one."""
    from tabq import engine
    from tabq.presets import get_preset

    preset = get_preset("frozenlake")
    try:
        config = dataclasses.replace(
            preset.learning,
            alpha=my_alpha,
            n_steps=n_steps,
            epsilon=ExponentialDecay(1.0, my_decay, 0.1),
        )
    except (TypeError, ValueError) as error:
        return _report(False, f"alpha {my_alpha!r}, decay {my_decay!r}: {error}")
    seeds = list(seeds)
    runs = engine.train_runs(preset.env, config, seeds=seeds, progress=False)
    model = tabular_model(preset.env.make())
    success = np.array([exact_greedy_return(model, q) for q in runs.q_tables])
    failing = [seed for seed, value in zip(seeds, success, strict=True) if value < threshold]
    summary = f"alpha {my_alpha}, decay {my_decay}: exact success {success.min():.4f} at worst"
    if failing:
        worst = seeds[int(np.argmin(success))]
        return _report(
            False,
            f"{summary} (seed {worst}); below {threshold} on {len(failing)} of {len(seeds)} "
            f"seeds: {failing}",
        )
    return _report(True, f"{summary}, at least {threshold} on all {len(seeds)} seeds")


def check_value_iteration(my_q, model, gamma: float = 0.99) -> bool:
    """Compare a learner's Q-table with :func:`tabq.value_iteration` on ``model``."""
    expected = value_iteration(model, gamma)
    given = np.asarray(my_q, dtype=float)
    if given.shape != expected.shape:
        return _report(False, f"a table of shape {given.shape}, expected {expected.shape}")
    wrong = np.argwhere(~np.isclose(given, expected, atol=1e-8))
    if wrong.size:
        s, a = wrong[0]
        return _report(
            False,
            f"Q[{s}, {a}] is {given[s, a]:.6f}, value iteration gives {expected[s, a]:.6f} "
            f"({len(wrong)} of {given.size} entries differ)",
        )
    return _report(True, f"equals tabq.value_iteration(model, {gamma}) within 1e-8")


def check_episodes_per_test(my_episodes, test_std: float, p: float = 0.74) -> bool:
    """A test of n episodes of success probability p has standard deviation
    sqrt(p (1 - p) / n): the n that ``test_std`` implies, within the uncertainty of a
    standard deviation measured from 100 tests (7%, so 14% on n)."""
    value = _number(my_episodes)
    if value is None:
        return _report(False, f"the estimate must be a number, got {my_episodes!r}")
    expected = p * (1 - p) / test_std**2
    if abs(value - expected) > 0.14 * expected:
        return _report(
            False,
            f"{value:g} episodes would give a standard deviation of "
            f"{math.sqrt(p * (1 - p) / value) if value > 0 else math.inf:.3f}, "
            f"not the measured {test_std:.3f}",
        )
    return _report(True, f"{value:.1f} episodes: sqrt(p (1 - p) / n) = {test_std:.3f}")


PENDULUM_LOW, PENDULUM_HIGH = np.array([-1.0, -1.0, -8.0]), np.array([1.0, 1.0, 8.0])


def check_flat_bin(my_flat_bin, obs, n_bins: int = 10) -> bool:
    """Compare a learner's flat bin of a Pendulum observation (cos, sin, velocity) with
    :func:`tabq.bin_indices`, dimension by dimension."""
    bins = BoxBins(PENDULUM_LOW, PENDULUM_HIGH, n_bins)
    expected = int(bin_indices(np.asarray(obs, dtype=np.float32), bins))
    value = _number(my_flat_bin)
    if value is None or value != int(value) or not 0 <= value < n_bins**3:
        return _report(False, f"a flat bin is an integer in [0, {n_bins**3}), got {my_flat_bin!r}")
    given = np.unravel_index(int(value), (n_bins,) * 3)
    right = np.unravel_index(expected, (n_bins,) * 3)
    names = ("cos", "sin", "velocity")
    wrong = [name for name, g, r in zip(names, given, right, strict=True) if g != r]
    if wrong:
        read = ", ".join(f"{name} {int(g)}" for name, g in zip(names, given, strict=True))
        listed = wrong[0] if len(wrong) == 1 else ", ".join(wrong[:-1]) + " and " + wrong[-1]
        which = listed + (" index is" if len(wrong) == 1 else " indices are")
        return _report(False, f"{int(value)} reads as ({read}): the {which} wrong")
    return _report(True, f"bin {expected}: indices {tuple(int(r) for r in right)}")


def check_reachable_share(my_shares: dict) -> bool:
    """Compare a learner's fractions of the (cos, sin) grid cells the unit circle reaches,
    ``{n_bins: fraction}``, with a count over 100,001 angles."""
    if not isinstance(my_shares, dict) or not my_shares:
        return _report(False, f"give a dict {{n_bins: fraction}}, got {my_shares!r}")
    theta = np.linspace(-np.pi, np.pi, 100_001)
    circle = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    for n_bins, share in sorted(my_shares.items()):
        value = _number(share)
        cells = np.unique(bin_indices(circle, BoxBins([-1, -1], [1, 1], int(n_bins))))
        expected = len(cells) / int(n_bins) ** 2
        if value is None or abs(value - expected) > 0.005:
            return _report(
                False, f"at {n_bins} bins: given {share!r}, counted {expected:.3f} "
                f"({len(cells)} of {int(n_bins) ** 2} cells)"
            )  # fmt: skip
    return _report(True, "; ".join(f"{n} bins: {s:.3f}" for n, s in sorted(my_shares.items())))


def check_sigma(my_sigma, n_torques: int = 9, max_gap: float = 0.8) -> bool:
    """The smallest sigma, in steps of 0.01, whose ``n_torques`` kernel torques leave no gap
    wider than ``max_gap`` between neighbours (the finest torques near zero without a hole)."""
    value = _number(my_sigma)
    if value is None or value <= 0:
        return _report(False, f"sigma must be a positive number, got {my_sigma!r}")

    def widest(sigma):
        """(the widest gap, its two ends), or None if the torques collapse into repeats."""
        try:
            torques = gaussian_kernel_torques(n_torques, sigma=sigma)
        except ValueError:
            return None
        i = int(np.argmax(np.diff(torques)))
        return torques[i + 1] - torques[i], torques[i], torques[i + 1]

    sigmas = np.round(np.arange(0.01, 2.001, 0.01), 2)
    fitting = [s for s in sigmas if (found := widest(s)) is not None and found[0] <= max_gap]
    if widest(value) is None:
        return _report(
            False, f"sigma {value:g} makes the {n_torques} kernel torques collapse into repeated "
            "ones (the kernel underflows to 0): a larger sigma"
        )  # fmt: skip
    gap, below, above = widest(value)
    if gap > max_gap:
        return _report(
            False,
            f"sigma {value:g} with {n_torques} torques leaves a gap of {gap:.3f} between "
            f"{round(below, 3) + 0.0:.3f} and {round(above, 3) + 0.0:.3f}, wider than {max_gap}",
        )
    if abs(value - fitting[0]) > 0.005:
        return _report(
            False, f"sigma {value:g} has no gap wider than {max_gap}, but a smaller sigma has "
            "none either: look for the smallest"
        )  # fmt: skip
    return _report(
        True, f"sigma {value:g}: widest gap {gap:.3f}, the smallest sigma for {n_torques} torques"
    )


def check_untried_share(my_share, q_table) -> bool:
    """Compare a learner's share of never-tried (bin, action) pairs among the visited bins
    (the rows of ``q_table`` not all zero) with the exact share counted from the table: on
    Pendulum every reward is negative, so a tried pair is never exactly 0."""
    table = np.asarray(q_table, dtype=float)
    visited = table[np.any(table != 0, axis=1)]
    if visited.size == 0:
        return _report(False, "no bin of this table was visited: nothing to count")
    untried = int(np.sum(visited == 0))
    exact = untried / visited.size
    counted = f"{untried} of {visited.size} pairs of {len(visited)} visited bins ({exact:.4%})"
    value = _number(my_share)
    if value is None:
        return _report(False, f"the share must be a number, got {my_share!r}; counted {counted}")
    if abs(value - exact) > max(5e-5, 0.01 * exact):
        hint = ""
        if abs(value / 100 - exact) <= max(5e-5, 0.01 * exact):
            hint = f": a share is a fraction, {value:g}% is {value / 100:.4g}"
        elif not 0 <= value <= 1:
            hint = ": a share lies between 0 and 1"
        return _report(False, f"given {value:.4g}, counted {exact:.4g}: {counted}{hint}")
    return _report(True, f"{value:.4g}: {counted} were never tried")


def check_quarter_budget(
    my_means, preset, seeds, n_steps: int, n_episodes: int, full_means=None
) -> bool:
    """Compare a learner's per-seed mean returns of ``preset`` trained ``n_steps`` steps on
    each of ``seeds`` (``tabq.train_preset_runs``) and measured on ``n_episodes`` fresh episodes
    (``tabq.held_out_returns``) with the same computation, within 0.05 (one decimal, rounded).
    With ``full_means`` (the full budget's, per seed), the line says what the rest buys."""
    from tabq import engine
    from tabq.presets import train_preset_runs

    seeds = list(seeds)
    try:
        given = np.asarray(my_means, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return _report(False, f"give one mean return a seed, got {my_means!r}")
    if given.shape != (len(seeds),):
        return _report(False, f"give one mean a seed, {len(seeds)} in all, got {given.size}")
    result = train_preset_runs(preset, seeds, n_steps=n_steps, progress=False)
    expected = engine.held_out_returns(preset.env, result.q_tables, n_episodes).mean(axis=1)
    wrong = np.flatnonzero(~(np.abs(given - expected) <= 0.05))
    if wrong.size:
        i = wrong[0]
        return _report(
            False,
            f"seed {seeds[i]}: {n_steps:,} steps score {expected[i]:.1f} on {n_episodes:,} "
            f"fresh episodes, given {given[i]:.1f} ({wrong.size} of {len(seeds)} seeds differ)",
        )
    line = f"{n_steps:,} steps: {expected.mean():.1f} over {len(seeds)} seeds"
    if full_means is not None:
        full = np.asarray(full_means, dtype=float)
        gain = full - expected
        line += (
            f"; the full budget's {full.mean():.1f} gains {gain.mean():+.1f} ± "
            f"{gain.std(ddof=1) / np.sqrt(len(gain)):.1f} on it, seed by seed"
        )
    return _report(True, line)


def _swing_up_rates(env_config, q_table, seeds) -> tuple[float, float]:
    """Over the greedy episodes of ``seeds`` (each as ``tabq.greedy_returns`` plays it: the
    env reset with the seed, its ties from the agent's stream of it): the share that ever
    lifts the tip above the pivot (cos theta > 0), and the share that ends within 0.3 rad of
    upright."""
    from tabq.seeding import agent_generator

    rose, ended_up = [], []
    for seed in seeds:
        env, rng = env_config.make(), agent_generator(seed)
        obs, _ = env.reset(seed=seed)
        tip, done = [np.cos(env.unwrapped.state[0])], False
        while not done:
            obs, _, terminated, truncated, _ = env.step(int(greedy_action(q_table[obs], rng)))
            tip.append(np.cos(env.unwrapped.state[0]))
            done = terminated or truncated
        rose.append(max(tip) > 0)
        ended_up.append(tip[-1] > np.cos(0.3))
    return float(np.mean(rose)), float(np.mean(ended_up))


def check_swing_up(my_rates, env_config, q_table, seeds) -> bool:
    """Compare a learner's ``(rose, ended_up)``, the shares of the greedy episodes of
    ``seeds`` that lift the tip above the pivot and that end upright, with
    :func:`_swing_up_rates`."""
    seeds = list(seeds)
    try:
        rose, ended_up = (float(x) for x in my_rates)
    except (TypeError, ValueError):
        return _report(False, f"give the pair (rose, ended_up), got {my_rates!r}")
    expected = _swing_up_rates(env_config, q_table, seeds)
    for name, value, right in zip(("rose", "ended_up"), (rose, ended_up), expected, strict=True):
        if not abs(value - right) <= 0.5 / len(seeds):
            return _report(
                False,
                f"{name}: given {value:.2f}, the table's greedy episodes from the "
                f"{len(seeds)} starts give {right:.2f}",
            )
    return _report(
        True, f"of {len(seeds)} starts, {expected[0]:.0%} rose above the pivot, "
        f"{expected[1]:.0%} ended upright"
    )  # fmt: skip


def check_bootstrap_ci(my_interval, scores, n_resamples: int = 10_000) -> bool:
    """Compare a learner's 95% percentile-bootstrap interval ``(low, high)`` of the mean of
    ``scores`` (one a seed) with :func:`tabq.bootstrap_ci`, within the Monte Carlo error of
    ``n_resamples`` resamples: four standard deviations of each end over 30 bootstraps of
    other seeds, so any correct bootstrap passes, whatever order it draws its indices in."""
    from tabq.evaluation import bootstrap_ci

    scores = np.asarray(scores, dtype=float)
    try:
        low, high = (float(x) for x in my_interval)
    except (TypeError, ValueError):
        return _report(False, f"give the pair (low, high), got {my_interval!r}")
    expected = np.array(bootstrap_ci(scores, n_resamples=n_resamples), dtype=float)
    ends = np.array(
        [bootstrap_ci(scores, n_resamples=n_resamples, seed=seed) for seed in range(1, 31)]
    )
    tolerance = 4 * ends.std(axis=0, ddof=1) + 1e-12
    for name, value, right, error in zip(("low", "high"), (low, high), expected, tolerance,
                                         strict=True):  # fmt: skip
        if not abs(value - right) <= error:
            return _report(
                False,
                f"{name}: given {value:.4f}, tabq.bootstrap_ci gives {right:.4f} (a bootstrap's "
                f"Monte Carlo error at {n_resamples:,} resamples is ± {error / 4:.4f})",
            )
    return _report(
        True, f"[{low:.4f}, {high:.4f}]: tabq.bootstrap_ci gives [{expected[0]:.4f}, "
        f"{expected[1]:.4f}], within the Monte Carlo error of {n_resamples:,} resamples"
    )  # fmt: skip


def _final_scores(preset, seeds, **changes) -> np.ndarray:
    from tabq.presets import train_preset_runs

    return train_preset_runs(preset, list(seeds), progress=False, **changes).test_scores[-1]


def check_constant_epsilon_ties(my_means, preset, seeds, epsilon: float = 0.1) -> bool:
    """Compare a learner's ``(random ties, np.argmax)`` mean final test scores of ``preset``
    over ``seeds`` with epsilon held at ``epsilon`` with the same training
    (``tabq.train_preset_runs`` with ``random_ties`` True, then False), within 5e-4."""
    try:
        given = [float(x) for x in my_means]
    except (TypeError, ValueError):
        given = []
    if len(given) != 2:
        return _report(False, f"give the pair (random ties, np.argmax), got {my_means!r}")
    seeds = list(seeds)
    expected = [
        float(_final_scores(preset, seeds, random_ties=ties, epsilon=epsilon).mean())
        for ties in (True, False)
    ]
    for rule, value, right in zip(("random ties", "np.argmax"), given, expected, strict=True):
        if not abs(value - right) <= 5e-4:
            return _report(
                False,
                f"{rule} with epsilon {epsilon} from the start: {right:.4f} over "
                f"{len(seeds)} seeds, given {value:.4f}",
            )
    better = "random ties" if expected[0] > expected[1] else "np.argmax"
    return _report(
        True, f"random ties {expected[0]:.4f}, np.argmax {expected[1]:.4f}: {better} does "
        f"better over {len(seeds)} seeds"
    )  # fmt: skip


def check_final_score(my_mean, preset, seeds, **changes) -> bool:
    """Compare a learner's mean final test score of ``tabq.train_preset_runs(preset, seeds,
    **changes)`` over ``seeds`` with the same training, within 5e-4."""
    value = _number(my_mean)
    if value is None:
        return _report(False, f"the mean must be a number, got {my_mean!r}")
    seeds = list(seeds)
    expected = float(_final_scores(preset, seeds, **changes).mean())
    shown = ", ".join(
        f"{k}={v:,}" if isinstance(v, int) else f"{k}={v}"
        for k, v in changes.items()
        if isinstance(v, (int, float))
    )
    if not abs(value - expected) <= 5e-4:
        return _report(
            False, f"{preset.name} ({shown}): {expected:.4f} over {len(seeds)} seeds, given "
            f"{value:.4f}"
        )  # fmt: skip
    return _report(True, f"{preset.name} ({shown}): {expected:.4f} over {len(seeds)} seeds")


def check_expected_sarsa_ends(my_at_zero: Callable, my_at_one: Callable, n_rows: int = 200) -> bool:
    """Compare a learner's ``my_at_zero(row)`` and ``my_at_one(row)``, what Expected SARSA's
    value of s' is at epsilon 0 and at epsilon 1 written with numpy, with
    :func:`tabq.expected_sarsa_value` on ``n_rows`` random rows of 2 to 9 actions, ties
    included."""
    from tabq.learner import expected_sarsa_value

    rng = np.random.default_rng(12)
    for k in range(n_rows):
        row = rng.normal(size=int(rng.integers(2, 10)))
        if k % 4 == 0:
            row[rng.integers(len(row))] = row.max()  # a tie at the top
        for epsilon, function in ((0.0, my_at_zero), (1.0, my_at_one)):
            name = getattr(function, "__name__", "your function")
            try:
                given = float(function(row.copy()))
            except Exception as error:  # a learner's error is a wrong answer
                return _raised(name, error, f"at epsilon {epsilon:g}")
            expected = float(expected_sarsa_value(row, epsilon))
            if not np.isclose(given, expected):
                return _report(
                    False, f"at epsilon {epsilon:g}, on the row {np.round(row, 3).tolist()}: "
                    f"expected {expected:.4f}, given {given:.4f}"
                )  # fmt: skip
    return _report(
        True, f"equal tabq.expected_sarsa_value at epsilon 0 and 1 on {n_rows} random rows"
    )


def check_decaying_epsilon_cliff(
    my_counts, env_config, learning, model, seeds, optimum: float = -13.0
) -> bool:
    """Compare a learner's ``(on the edge, lost)``: how many of the final greedy policies of
    ``tabq.train_runs(env_config, learning, seeds)`` return ``optimum`` exactly, and
    how many at most -1,000 (the step limit's penalty: lost), with the same count."""
    from tabq import engine

    given = _pair(my_counts)
    if given is None:
        return _report(False, f"give the pair of counts (on the edge, lost), got {my_counts!r}")
    seeds = list(seeds)
    runs = engine.train_runs(env_config, learning, seeds=seeds, progress=False)
    returns = exact_greedy_return(model, runs.q_tables)
    expected = (int(np.sum(returns == optimum)), int(np.sum(returns <= -1_000)))
    for name, value, right in zip(("on the edge", "lost"), given, expected, strict=True):
        if value != right:
            return _report(
                False, f"{name}: {right} of {len(seeds)} runs, given {value:g}"
            )  # fmt: skip
    values, counts = np.unique(returns, return_counts=True)
    spread = ", ".join(f"{v:g} in {c}" for v, c in zip(values, counts, strict=True))
    return _report(
        True, f"{expected[0]} of {len(seeds)} on the edge, {expected[1]} lost (returns: {spread})"
    )


def check_kept_and_final(my_means, preset, seeds, model, **changes) -> bool:
    """Compare a learner's ``(kept, final)``: the mean exact greedy return over ``seeds`` of
    the best checkpoints and of the final tables of ``tabq.train_preset_runs(preset, seeds,
    **changes)``, with the same training, within 5e-4."""
    from tabq.presets import train_preset_runs

    given = _pair(my_means)
    if given is None:
        return _report(False, f"give the pair of means (kept, final), got {my_means!r}")
    seeds = list(seeds)
    runs = train_preset_runs(preset, seeds, progress=False, **changes)
    kept = exact_greedy_return(model, runs.best_q_tables)
    final = exact_greedy_return(model, runs.q_tables)
    for name, value, right in zip(("kept", "final"), given, (kept.mean(), final.mean()),
                                  strict=True):  # fmt: skip
        if not abs(value - right) <= 5e-4:
            return _report(
                False, f"the {name} tables: {right:.4f} over {len(seeds)} seeds, given {value:.4f}"
            )
    return _report(
        True, f"kept {kept.mean():.4f}, final {final.mean():.4f} over {len(seeds)} seeds; the "
        f"kept table is at least the final one on {int(np.sum(kept >= final))} of {len(seeds)}"
    )  # fmt: skip

"""Ablations: the seed-paired comparison against its hand computation, and the sweep runner
against the trainings it stands for."""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest

import tabq

SCORES_A = np.array([0.8, 0.5, 0.9, 0.6, 0.7])
SCORES_B = np.array([0.7, 0.6, 0.6, 0.5, 0.6])


def test_a_paired_difference_is_the_mean_and_bootstrap_interval_of_the_per_seed_gains():
    gains = SCORES_A - SCORES_B  # 0.1, -0.1, 0.3, 0.1, 0.1: mean 0.1
    low, high = tabq.bootstrap_ci(gains)
    difference = tabq.paired_difference(SCORES_A, SCORES_B)
    assert difference.mean == pytest.approx(0.1)
    assert (difference.low, difference.high) == (low, high)
    assert tuple(difference) == (difference.mean, low, high)


def test_a_paired_interval_is_narrower_than_the_unpaired_one_when_seeds_share_their_luck():
    luck = np.linspace(-0.3, 0.3, 10)  # each seed's own difficulty, shared by both sides
    paired = tabq.paired_difference(0.6 + luck + 0.05, 0.6 + luck)
    assert paired.mean == pytest.approx(0.05) and paired.high - paired.low < 1e-9
    assert paired.excludes_zero


def test_mean_interval_is_the_mean_and_bootstrap_ci():
    estimate = tabq.mean_interval(SCORES_A)
    assert estimate.mean == pytest.approx(0.7)
    assert (estimate.low, estimate.high) == tuple(tabq.bootstrap_ci(SCORES_A))


@pytest.mark.parametrize(
    ("low", "high", "excludes"), [(0.1, 0.2, True), (-0.2, -0.1, True), (-0.1, 0.2, False)]
)
def test_an_estimate_excludes_zero_only_when_its_interval_lies_on_one_side(low, high, excludes):
    assert tabq.Estimate(0.0, low, high).excludes_zero is excludes


def test_an_estimate_formats_each_of_its_numbers_with_the_spec():
    assert f"{tabq.Estimate(0.8612, 0.8378, 0.88):.3f}" == "0.861 [0.838, 0.880]"
    assert f"{tabq.Estimate(-142.94, -143.1, -142.8):+.1f}" == "-142.9 [-143.1, -142.8]"


def test_a_paired_difference_refuses_scores_of_different_seeds():
    with pytest.raises(ValueError, match=r"one score per seed on both sides, got shapes \(5,\)"):
        tabq.paired_difference(SCORES_A, SCORES_B[:4])


def test_mean_interval_refuses_more_than_one_number_per_seed():
    with pytest.raises(ValueError, match=r"one number per seed, got shape \(5, 2\)"):
        tabq.mean_interval(np.ones((5, 2)))


def test_a_change_goes_to_the_env_or_to_the_learning_config_by_its_name():
    pendulum = tabq.get_preset("pendulum")
    changed = tabq.Ablation(pendulum, seeds=[0]).configuration(bins=(51, 41), alpha=0.2)
    assert changed.env.bins == (51, 41) and changed.learning.alpha == 0.2
    assert changed.env == dataclasses.replace(pendulum.env, bins=(51, 41))
    assert changed.learning == dataclasses.replace(pendulum.learning, alpha=0.2)


def test_a_change_that_names_no_field_is_refused_with_the_fields():
    ablation = tabq.Ablation(tabq.get_preset("frozenlake"), seeds=[0])
    with pytest.raises(ValueError, match=r"fields of the env \(.*bins.*\) or .*\['n_bins'\]"):
        ablation.configuration(n_bins=3)


FAST = dict(n_steps=20_000, callback_freq=5_000)  # the last exact test is on the final table


def test_exact_scores_are_the_final_tables_exact_test_and_each_configuration_trains_once():
    preset = tabq.get_preset("frozenlake")
    ablation = tabq.Ablation(preset, seeds=[0, 1, 2])
    trained = tabq.train_preset_runs(preset, [0, 1, 2], progress=False, alpha=0.05, **FAST)
    np.testing.assert_array_equal(ablation.scores(alpha=0.05, **FAST), trained.test_scores[-1])
    np.testing.assert_array_equal(ablation.result(alpha=0.05, **FAST).q_tables, trained.q_tables)
    # the preset's own alpha, named or not, is one configuration, trained once
    assert ablation.result(alpha=preset.learning.alpha, **FAST) is ablation.result(**FAST)


def test_held_out_scores_are_each_final_tables_mean_return_on_the_same_fresh_episodes():
    preset = tabq.get_preset("pendulum")
    ablation = tabq.Ablation(preset, seeds=[0, 1], n_episodes=3)
    trained = tabq.train_preset_runs(preset, [0, 1], n_steps=2_000, progress=False)
    returns = tabq.held_out_returns(preset.env, trained.q_tables, 3)
    np.testing.assert_array_equal(ablation.scores(n_steps=2_000), returns.mean(axis=1))


def test_plot_interval_draws_the_mean_with_its_bootstrap_interval():
    skewed = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # mean 0.125, nearer its low end
    ax = tabq.plots.plot_interval(2.0, skewed)
    low, high = tabq.bootstrap_ci(skewed)
    (errorbar,) = ax.containers
    point, _, (bar,) = errorbar.lines
    np.testing.assert_allclose(point.get_xydata(), [[2.0, 0.125]])
    np.testing.assert_allclose(bar.get_segments()[0], [[2.0, low], [2.0, high]])
    plt.close("all")

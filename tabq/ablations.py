"""Ablations: one preset trained on the same seeds with one thing changed at a time, and two
configurations compared seed by seed.

Two configurations trained on the same seeds are paired: run ``i`` of each starts from the
same seed, so the gain of one over the other is measured seed by seed, and its interval is
the bootstrap interval of those per-seed gains:

    gain_i = score_a,i - score_b,i,   paired_difference = mean_i gain_i,  [2.5%, 97.5%]

>>> a, b = np.array([0.8, 0.7, 0.9, 0.6]), np.array([0.7, 0.6, 0.8, 0.5])
>>> f"{paired_difference(a, b):.2f}"
'0.10 [0.10, 0.10]'
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tabq.checks import check_instance, check_int, check_seeds
from tabq.config import Preset, QLearningConfig
from tabq.engine import held_out_returns
from tabq.envs import EnvConfig
from tabq.evaluation import ExactTest, bootstrap_ci
from tabq.presets import train_preset_runs
from tabq.results import RunsResult

__all__ = ["Ablation", "Estimate", "mean_interval", "paired_difference"]


@dataclasses.dataclass(frozen=True)
class Estimate:
    """A mean over seeds and its bootstrap confidence interval, ``low <= mean <= high``
    (usually). Formats as ``mean [low, high]`` with the format spec applied to each:
    ``f"{estimate:.3f}"`` gives ``0.861 [0.838, 0.880]``."""

    mean: float
    low: float
    high: float

    @property
    def excludes_zero(self) -> bool:
        """True if the interval lies wholly above or wholly below 0: for a paired difference,
        the data settle which configuration is better."""
        return self.low > 0 or self.high < 0

    def __iter__(self):
        return iter((self.mean, self.low, self.high))

    def __format__(self, spec: str) -> str:
        mean, low, high = (format(value, spec) for value in self)
        return f"{mean} [{low}, {high}]"


def mean_interval(values, confidence: float = 0.95) -> Estimate:
    """The mean of ``values`` over seeds (shape ``(n_seeds,)``) and its percentile-bootstrap
    interval, :func:`tabq.bootstrap_ci`.

    Raises:
        TypeError, ValueError: as :func:`tabq.bootstrap_ci`, or for values that are not one
            number per seed.
    """
    low, high = bootstrap_ci(values, confidence)  # checks the values first
    if np.ndim(values) != 1:
        raise ValueError(f"values must hold one number per seed, got shape {np.shape(values)}")
    return Estimate(float(np.mean(np.asarray(values, dtype=float))), float(low), float(high))


def paired_difference(scores_a, scores_b, confidence: float = 0.95) -> Estimate:
    """The seed-by-seed gain of configuration a over b: the mean of ``scores_a - scores_b``
    and its bootstrap interval over the seeds. Both arrays hold one score per seed, seed
    ``i`` of each trained from the same seed.

    Raises:
        ValueError: for arrays of different shapes (not the same seeds), or as
            :func:`mean_interval`.
    """
    if np.shape(scores_a) != np.shape(scores_b):
        raise ValueError(
            "a paired difference needs one score per seed on both sides, got shapes "
            f"{np.shape(scores_a)} and {np.shape(scores_b)}"
        )
    gains = np.asarray(scores_a, dtype=float) - np.asarray(scores_b, dtype=float)
    return mean_interval(gains, confidence)


_ENV_FIELDS = frozenset(field.name for field in dataclasses.fields(EnvConfig))
_LEARNING_FIELDS = frozenset(field.name for field in dataclasses.fields(QLearningConfig))


class Ablation:
    """One preset, trained on the same seeds with one thing changed at a time.

    ``ablation.scores(**changes)`` trains the preset with ``changes`` (fields of its env,
    :class:`tabq.EnvConfig`, such as ``bins=(51, 41)``, or of its learning config,
    :class:`tabq.QLearningConfig`, such as ``alpha=0.2``) over the seeds, on the compiled
    engine (:func:`tabq.train_preset_runs`), and returns one score per seed: the final
    table's exact expected success (:class:`tabq.ExactTest`) when ``n_episodes`` is None,
    otherwise its mean greedy return on the same ``n_episodes`` fresh episodes for every
    table (:func:`tabq.held_out_returns`). Each configuration is trained once: asking again,
    in whatever words, returns the stored runs.

    >>> from tabq.presets import get_preset
    >>> ablation = Ablation(get_preset("frozenlake"), seeds=[0, 1, 2])
    >>> gain = paired_difference(ablation.scores(alpha=0.05), ablation.scores())

    Args:
        preset: the configuration every change starts from.
        seeds: the training seeds, the same for every configuration.
        n_episodes: fresh episodes per final table, or None for the exact score (toy-text
            envs only).
    """

    def __init__(self, preset: Preset, seeds, n_episodes: int | None = None):
        self.preset = check_instance("preset", preset, Preset, 'tabq.get_preset("...") gives one')
        self.seeds = check_seeds(seeds)
        self.n_episodes = None if n_episodes is None else check_int("n_episodes", n_episodes, 1)
        self._runs: list[tuple[Preset, RunsResult]] = []  # each configuration, trained once
        self._scores: dict[int, np.ndarray] = {}  # by index into _runs

    def configuration(self, **changes) -> Preset:
        """The preset with ``changes`` applied to its env or its learning config.

        Raises:
            ValueError: for a name that is a field of neither (listing both).
        """
        unknown = sorted(set(changes) - _ENV_FIELDS - _LEARNING_FIELDS)
        if unknown:
            raise ValueError(
                f"changes must name fields of the env ({', '.join(sorted(_ENV_FIELDS))}) or "
                f"of the learning config ({', '.join(sorted(_LEARNING_FIELDS))}), got {unknown}"
            )
        env = {name: value for name, value in changes.items() if name in _ENV_FIELDS}
        learning = {name: value for name, value in changes.items() if name in _LEARNING_FIELDS}
        return dataclasses.replace(
            self.preset,
            env=dataclasses.replace(self.preset.env, **env),
            learning=dataclasses.replace(self.preset.learning, **learning),
        )

    def result(self, **changes) -> RunsResult:
        """The runs of the preset with ``changes``, one per seed (trained on first request)."""
        return self._runs[self._index(self.configuration(**changes))][1]

    def scores(self, **changes) -> np.ndarray:
        """Each seed's final score with ``changes``, shape ``(n_seeds,)``."""
        index = self._index(self.configuration(**changes))
        if index not in self._scores:
            preset, result = self._runs[index]
            if self.n_episodes is None:
                scores = ExactTest(preset.env.make())(result.q_tables)
            else:
                scores = held_out_returns(preset.env, result.q_tables, self.n_episodes).mean(axis=1)
            self._scores[index] = np.asarray(scores, dtype=float)
        return self._scores[index]

    def _index(self, preset: Preset) -> int:
        """Where the runs of ``preset`` are stored, training them first if they are new."""
        for index, (trained, _) in enumerate(self._runs):
            if trained == preset:
                return index
        self._runs.append((preset, train_preset_runs(preset, self.seeds, progress=False)))
        return len(self._runs) - 1

"""What training returns: one run's :class:`TrainResult` (the scalar loop's), and
:class:`RunsResult`, R runs at once (the compiled engine's), whose run ``r`` is a
:class:`TrainResult` again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tabq.checks import check_int

__all__ = ["RunsResult", "TrainResult"]


@dataclass
class TrainResult:
    """What a training run produced."""

    q_table: np.ndarray
    """the final Q-table, shape (n_states, n_actions)."""
    best_q_table: np.ndarray
    """the Q-table that scored best in the periodic tests (the final one if none ran)."""
    best_score: float
    """its test score (NaN if no test ran)."""
    episode_returns: np.ndarray
    """undiscounted return of each finished training episode, in order."""
    episode_lengths: np.ndarray
    """length in steps of each finished training episode."""
    test_steps: np.ndarray
    """the steps at which the callback ran."""
    test_scores: np.ndarray
    """the score it returned at each of them."""


@dataclass
class RunsResult:
    """What R runs produced; index ``[r]`` is run r."""

    q_tables: np.ndarray
    """the final Q-tables, shape (R, n_states, n_actions)."""
    best_q_tables: np.ndarray
    """per run, the Q-table that scored best in the periodic tests (the final if none ran)."""
    best_scores: np.ndarray
    """their test scores, shape (R,) (NaN if no test ran)."""
    episode_returns: list[np.ndarray]
    """per run, the undiscounted return of each finished training episode, by end step."""
    episode_lengths: list[np.ndarray]
    """per run, the length of each finished training episode."""
    episode_end_steps: list[np.ndarray]
    """per run, the run's environment step at which each episode ended."""
    test_steps: np.ndarray
    """the run's environment steps at which the callback ran, shape (T,)."""
    test_scores: np.ndarray
    """the scores it returned, shape (T, R)."""
    double_q_tables: np.ndarray | None = None
    """double-q's two final tables, shape (2, R, n_states, n_actions) (``q_tables`` is their
    mean); None for the other rules."""

    def run(self, index: int) -> TrainResult:
        """Run ``index`` alone, as the scalar loop's :class:`TrainResult`.

        Raises:
            TypeError, ValueError: if ``index`` is not an integer that names a run.
        """
        n_runs = len(self.q_tables)
        if not -n_runs <= check_int("index", index) < n_runs:
            raise ValueError(f"this result holds runs 0 to {n_runs - 1}, got run {index}")
        return TrainResult(
            q_table=self.q_tables[index],
            best_q_table=self.best_q_tables[index],
            best_score=float(self.best_scores[index]),
            episode_returns=self.episode_returns[index],
            episode_lengths=self.episode_lengths[index],
            test_steps=self.test_steps,
            test_scores=self.test_scores[:, index],
        )

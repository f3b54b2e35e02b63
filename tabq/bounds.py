"""The size bounds that more than one module checks, in one place: each is checked before
anything of that size is allocated or looped over (a run file or an argument from a stranger
must not exhaust memory or run for ever). A bound that one module alone checks stands beside
its check (a run file's bytes in :mod:`tabq.runs`, a GIF's frames in :mod:`tabq.recording`).
"""

__all__ = [
    "MAX_ENVS",
    "MAX_EVALUATION_EPISODES",
    "MAX_EVALUATION_PLAYS",
    "MAX_SEEDS",
    "MAX_STEPS",
    "MAX_TABLE_ENTRIES",
    "MAX_TEST_LENGTH",
]

MAX_STEPS = 10**12
"""The largest step budget accepted (about a day at 10M steps/s)."""
MAX_ENVS = 100_000
"""The most envs a compiled run steps in turn (each holds its own state and generator)."""
MAX_SEEDS = 100_000
"""The most seeds (runs) one call takes: ten times the 10,000 runs of Sutton and Barto's
Figure 6.5, which notebook 06 trains in one call."""
MAX_TABLE_ENTRIES = 10_000_000
"""The largest Q-table, n_states * n_actions entries (80 MB of float64)."""
MAX_TEST_LENGTH = 1_000_000
"""The longest periodic test: episodes for an episode test, steps for the blog's."""
MAX_EVALUATION_EPISODES = 1_000_000
"""The most episodes one evaluation plays (their returns are held in memory)."""
MAX_EVALUATION_PLAYS = 10_000_000
"""The most (Q-table, episode) pairs one compiled evaluation plays: each holds two generator
states and a return, 72 bytes, so 720 MB at most (10 tables of 1,000,000 episodes, or
20,000 of 500)."""

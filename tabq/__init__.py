"""tabq: tabular Q-learning, done right.

The package behind the tutorial series: one module per concept, the names the notebooks,
the README and the command line use re-exported here, grouped in ``__all__`` by topic.
Each is imported when first used (PEP 562), so that ``python -m tabq`` starts without
importing numba and matplotlib first, and Ctrl-C is answered from its first line.
"""

import importlib

_EXPORTS = {  # each public name, and the module that defines it
    # choosing actions
    "ExponentialDecay": "tabq.policy",
    "LinearDecay": "tabq.policy",
    "greedy_action": "tabq.policy",
    # one seed, independent streams for the agent and the env
    "agent_generator": "tabq.seeding",
    # learning
    "CheckpointTest": "tabq.config",
    "Preset": "tabq.config",
    "QLearningConfig": "tabq.config",
    "TrainResult": "tabq.results",
    "UPDATE_RULES": "tabq.config",
    "q_learning": "tabq.learner",
    "td_target": "tabq.learner",
    "td_update": "tabq.learner",
    "expected_sarsa_value": "tabq.learner",
    "double_q_value": "tabq.learner",
    "RunsResult": "tabq.results",
    "train_runs": "tabq.engine",
    "EpisodeTest": "tabq.engine",
    # envs and wrappers
    "EnvConfig": "tabq.envs",
    "MAXIMIZATION_BIAS_ID": "tabq.toy_envs",
    "MaximizationBiasEnv": "tabq.toy_envs",
    "AngleFeatures": "tabq.wrappers",
    "BoxBins": "tabq.wrappers",
    "DiscreteActions": "tabq.wrappers",
    "DiscretizeBox": "tabq.wrappers",
    "TimeBuckets": "tabq.wrappers",
    "angle_features": "tabq.wrappers",
    "bin_indices": "tabq.wrappers",
    "gaussian_kernel_torques": "tabq.wrappers",
    "random_lake": "tabq.lakes",
    # exact planning
    "exact_greedy_return": "tabq.planning",
    "greedy_policy": "tabq.planning",
    "optimal_return": "tabq.planning",
    "tabular_model": "tabq.planning",
    "time_bucket_greedy_return": "tabq.planning",
    "value_iteration": "tabq.planning",
    "exact_greedy_values": "tabq.planning",
    "LakeScores": "tabq.lakes",
    "random_lake_scores": "tabq.lakes",
    # evaluation and the periodic tests
    "EVALUATION_SEED": "tabq.evaluation",
    "TEST_SEED": "tabq.evaluation",
    "BlogTest": "tabq.evaluation",
    "ExactTest": "tabq.evaluation",
    "bootstrap_ci": "tabq.evaluation",
    "greedy_returns": "tabq.evaluation",
    "keep_best": "tabq.evaluation",
    # presets, run files, GIFs
    "PRESETS": "tabq.presets",
    "get_preset": "tabq.presets",
    "held_out_returns": "tabq.engine",
    "train_preset": "tabq.presets",
    "train_preset_runs": "tabq.presets",
    "Run": "tabq.runs",
    "load_run": "tabq.runs",
    "save_run": "tabq.runs",
    "record_gif": "tabq.recording",
    # ablations: one thing changed at a time, compared seed by seed
    "Ablation": "tabq.ablations",
    "Estimate": "tabq.ablations",
    "mean_interval": "tabq.ablations",
    "paired_difference": "tabq.ablations",
}

__all__ = ["exercises", "plots", *_EXPORTS]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    elif name in ("exercises", "plots"):
        value = importlib.import_module(f"tabq.{name}")
    elif name == "__version__":
        value = importlib.import_module("importlib.metadata").version("tabq")
    else:
        raise AttributeError(f"module 'tabq' has no attribute {name!r}")
    globals()[name] = value  # imported once
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})

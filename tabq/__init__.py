"""tabq: tabular Q-learning, done right.

The package behind the tutorial series: one module per concept, re-exported here.
"""

from tabq import plots
from tabq.batched import BatchedResult, batched_q_learning, sub_env_seeds
from tabq.evaluation import (
    EVALUATION_SEED,
    TEST_SEED,
    BlogTest,
    EpisodeTest,
    ExactTest,
    VectorEpisodeTest,
    bootstrap_ci,
    greedy_episode,
    greedy_returns,
    keep_best,
    success_rate,
    vector_greedy_returns,
)
from tabq.learner import (
    QLearningConfig,
    TrainResult,
    check_discrete_env,
    q_learning,
    td_target,
    td_update,
)
from tabq.planning import (
    TabularModel,
    greedy_policy,
    greedy_return,
    optimal_return,
    policy_values,
    tabular_model,
    time_bucket_greedy_return,
    value_iteration,
)
from tabq.policy import ExponentialDecay, LinearDecay, epsilon_greedy_action, greedy_action
from tabq.presets import (
    PRESETS,
    CheckpointTest,
    EnvConfig,
    Preset,
    get_preset,
    held_out_returns,
    train_preset,
    train_runs,
)
from tabq.recording import record_frames, record_gif, write_gif
from tabq.runs import Run, load_run, save_run
from tabq.vector_envs import PendulumVectorEnv, TabularVectorEnv
from tabq.wrappers import (
    AngleFeatures,
    BoxBins,
    DiscreteActions,
    DiscretizeBox,
    TimeBuckets,
    VectorAngleFeatures,
    VectorDiscreteActions,
    VectorDiscretizeBox,
    VectorTimeBuckets,
    angle_features,
    bin_indices,
    gaussian_kernel_torques,
)

__version__ = "0.1.0"

__all__ = [
    "TimeBuckets",
    "VectorTimeBuckets",
    "time_bucket_greedy_return",
    "bootstrap_ci",
    "LinearDecay",
    "held_out_returns",
    "AngleFeatures",
    "VectorAngleFeatures",
    "VectorEpisodeTest",
    "angle_features",
    "vector_greedy_returns",
    "BatchedResult",
    "BoxBins",
    "DiscreteActions",
    "DiscretizeBox",
    "PendulumVectorEnv",
    "TabularVectorEnv",
    "VectorDiscreteActions",
    "VectorDiscretizeBox",
    "batched_q_learning",
    "bin_indices",
    "gaussian_kernel_torques",
    "sub_env_seeds",
    "train_runs",
    "EVALUATION_SEED",
    "PRESETS",
    "TEST_SEED",
    "BlogTest",
    "EnvConfig",
    "EpisodeTest",
    "ExactTest",
    "ExponentialDecay",
    "Preset",
    "QLearningConfig",
    "Run",
    "TabularModel",
    "CheckpointTest",
    "TrainResult",
    "check_discrete_env",
    "epsilon_greedy_action",
    "get_preset",
    "greedy_action",
    "greedy_episode",
    "greedy_policy",
    "greedy_return",
    "greedy_returns",
    "keep_best",
    "load_run",
    "optimal_return",
    "policy_values",
    "q_learning",
    "record_frames",
    "record_gif",
    "save_run",
    "write_gif",
    "plots",
    "success_rate",
    "tabular_model",
    "td_target",
    "td_update",
    "train_preset",
    "value_iteration",
]

import ctypes
import ctypes.util
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from tabq.wrappers import (
    AngleFeatures,
    BoxBins,
    DiscreteActions,
    DiscretizeBox,
    TimeBuckets,
    angle_features,
    bin_indices,
    gaussian_kernel_torques,
    time_bucket,
)

PENDULUM_BINS = BoxBins(low=[-1, -1, -8], high=[1, 1, 8], bins=(10, 10, 10))
BOUNDS = [-8.0, -1.0, 1.0, 8.0, 0.0, np.nextafter(1.0, 0.0), np.nextafter(-1.0, 0.0)]
finite_or_bound = st.one_of(
    st.sampled_from(BOUNDS),
    st.floats(-20, 20, allow_nan=False, allow_infinity=False),
    st.floats(allow_nan=False, allow_infinity=False),
)


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 16), st.just(3)), elements=finite_or_bound))
def test_batched_binning_equals_the_scalar_wrapper_on_any_finite_observation(observations):
    env = DiscretizeBox(gym.make("Pendulum-v1"), bins=10)
    one_by_one = [env.observation(obs) for obs in observations]
    assert bin_indices(observations, env.box_bins).tolist() == one_by_one
    assert all(0 <= index < 1_000 for index in one_by_one)


@pytest.mark.parametrize(
    "x, expected",
    [(-1.0, 0), (-0.95, 0), (-0.75, 1), (0.0, 5), (0.99, 9), (1.0, 9), (7.5, 9), (-3.0, 0)],
)
def test_bins_follow_the_formula_and_the_upper_bound_is_the_last_bin(x, expected):
    # floor((x + 1) / 2 * 10), clipped: the blog's int() gives 10 at x = 1, one past the end
    bins = BoxBins(low=[-1.0], high=[1.0], bins=10)
    assert int(bin_indices(np.array([x]), bins)) == expected


def test_the_flat_index_puts_the_first_dimension_slowest():
    obs = np.array([[-1.0, -1.0, -8.0], [-1.0, -1.0, 8.0], [1.0, -1.0, -8.0], [1.0, 1.0, 8.0]])
    assert bin_indices(obs, PENDULUM_BINS).tolist() == [0, 9, 900, 999]


@pytest.mark.parametrize("seed", range(3))
def test_our_bins_agree_with_gymnasiums_discretize_observation(seed):
    gym_env = gym.wrappers.DiscretizeObservation(gym.make("Pendulum-v1"), bins=(10, 10, 10))
    ours = DiscretizeBox(gym.make("Pendulum-v1"), bins=(10, 10, 10))
    rng = np.random.default_rng(seed)
    observations = rng.uniform([-1, -1, -8], [1, 1, 8], size=(2_000, 3)).astype(np.float32)
    observations[:3] = [[-1, -1, -8], [1, 1, 8], [0, 0, 0]]
    assert [ours.observation(o) for o in observations] == [
        gym_env.observation(o) for o in observations
    ]


def test_nan_is_an_error_never_bin_zero():
    with pytest.raises(ValueError, match="cannot bin an observation holding NaN"):
        bin_indices(np.array([0.0, np.nan, 0.0]), PENDULUM_BINS)


def test_bounds_can_be_overridden_per_dimension():
    env = DiscretizeBox(
        gym.make("Pendulum-v1"), bins=(2, 2, 4), low=[None, None, -4.0], high=[None, None, 4.0]
    )
    assert env.box_bins.low.tolist() == [-1, -1, -4] and env.box_bins.high.tolist() == [1, 1, 4]
    assert env.observation(np.array([0.5, 0.5, 3.9])) == 3 * 4 // 4 * 4 + 3


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"bins": (0, 10, 10)}, ValueError, "bins must be an integer >= 1, got 0"),
        ({"bins": (10, 10)}, ValueError, r"one count per observation dimension \(3\), got 2"),
        ({"bins": 2.5}, TypeError, "bins must be an integer, got float 2.5"),
        ({"bins": (10, True, 10)}, TypeError, "bins must be an integer, got bool True"),
        ({"bins": "10"}, TypeError, "bins must be an integer, got str '10'"),
        ({"bins": 10, "low": [None, None, -np.inf]}, ValueError, "low must be a finite number"),
        ({"bins": 10, "high": [None, "1", None]}, TypeError, "high must be a real number, got str"),
        (
            {"bins": 10, "low": [None, -1.0]},
            ValueError,
            r"low needs 3 entries \(None keeps the space's\), got 2$",
        ),
        (
            {"bins": 2**21},  # (2^21)^3 = 2^63 states: int64 strides and counts would wrap
            ValueError,
            r"bins \(2097152, 2097152, 2097152\) make 9,223,372,036,854,775,808 states, more",
        ),
        (
            {"bins": 10, "low": [-1e308] * 3, "high": [1e308] * 3},
            ValueError,
            r"bins need a finite high - low .*, got high - low = \[inf, inf, inf\]",
        ),
        (
            {"bins": 10, "low": [0.0] * 3, "high": [5e-324] * 3},
            ValueError,
            r"and a finite bins / \(high - low\), got high - low = \[5e-324",
        ),
    ],
)
@pytest.mark.filterwarnings("error")  # one clear error, no numpy warning on the way
def test_bad_bins_and_bounds_are_refused(kwargs, error, message):
    with pytest.raises(error, match=message):
        DiscretizeBox(gym.make("Pendulum-v1"), **kwargs)


def test_bounds_that_meet_are_refused():
    with pytest.raises(ValueError, match=r"low must be below high, got low=\[1.\], high=\[1.\]"):
        BoxBins(low=[1.0], high=[1.0], bins=4)


def test_bounds_of_two_shapes_are_refused():
    with pytest.raises(ValueError, match=r"low and high differ in shape: \(2,\), \(1,\)"):
        BoxBins(low=[0.0, 0.0], high=[1.0], bins=4)


def test_infinite_bounds_need_an_override():
    with pytest.raises(ValueError, match="finite bounds.*override the infinite ones"):
        DiscretizeBox(gym.make("CartPole-v1"), bins=10)
    env = DiscretizeBox(
        gym.make("CartPole-v1"), bins=10, low=[None, -3, None, -3], high=[None, 3, None, 3]
    )
    assert env.observation_space == gym.spaces.Discrete(10_000)


def test_a_non_box_observation_space_is_refused():
    with pytest.raises(TypeError, match="binning needs a Box observation space, got Discrete"):
        DiscretizeBox(gym.make("FrozenLake-v1"), bins=4)


@pytest.mark.parametrize("n_torques", [5, 9, 11, 17, 21])
@pytest.mark.parametrize("sigma", [0.25, 0.4, 0.5, 1.0])
def test_kernel_torques_take_the_c_librarys_exp_not_numpys(n_torques, sigma):
    # numpy's exp depends on the CPU (SVML's on AVX-512 machines); math.exp does not
    exponents = -0.5 * (np.linspace(0.0, 1.0, n_torques // 2) / sigma) ** 2
    kernel = sorted(2.0 * math.exp(exponent) for exponent in exponents)
    assert gaussian_kernel_torques(n_torques, sigma=sigma)[-len(kernel) :].tolist() == kernel


def test_the_blogs_eleven_torques():
    # 2 * exp(-0.5 * (x / 0.5)^2) at x = 0, 0.25, 0.5, 0.75, 1, mirrored about zero
    kernel = 2 * np.exp(-0.5 * (np.array([0, 0.25, 0.5, 0.75, 1.0]) / 0.5) ** 2)
    expected = np.concatenate([-kernel, [0.0], kernel[::-1]])
    np.testing.assert_allclose(gaussian_kernel_torques(11, sigma=0.5), expected)


def test_a_kernel_centred_off_zero():
    # x = 0 and 1, mu = 0.25, sigma = 0.5: exponents -0.5 * (0.25 / 0.5)^2 = -1/8 and
    # -0.5 * (0.75 / 0.5)^2 = -9/8
    kernel = [2 * math.exp(-1 / 8), 2 * math.exp(-9 / 8)]
    expected = [-kernel[0], -kernel[1], 0.0, kernel[1], kernel[0]]
    np.testing.assert_allclose(gaussian_kernel_torques(5, sigma=0.5, mu=0.25), expected)


@pytest.mark.parametrize("n_torques", [2, 3, 8, 9, 21])
def test_torque_sets_of_any_size_are_symmetric_and_odd_ones_hold_zero(n_torques):
    torques = gaussian_kernel_torques(n_torques, sigma=0.4)
    assert torques.shape == (n_torques,)
    np.testing.assert_allclose(torques, -torques[::-1])
    assert (0.0 in torques) == (n_torques % 2 == 1)
    assert torques.max() == 2.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"n_torques": 1}, r"n_torques must be an integer in \[2, 1000\], got 1"),
        ({"sigma": 0.0}, "sigma must be"),
        ({"sigma": float("inf")}, r"sigma must be a finite number in \(0.0, inf\), got inf"),
    ],
)
def test_bad_torque_sets_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gaussian_kernel_torques(**kwargs)


def test_discrete_actions_plays_the_listed_torques():
    env = DiscreteActions(gym.make("Pendulum-v1"), gaussian_kernel_torques(11))
    assert env.action_space == gym.spaces.Discrete(11)
    np.testing.assert_allclose(env.action(0), [-2.0])
    np.testing.assert_allclose(env.action(5), [0.0])


def test_discrete_actions_refuses_torques_outside_the_bounds_and_single_actions():
    with pytest.raises(ValueError, match=r"actions \[3.0\] lie outside the env's action bounds"):
        DiscreteActions(gym.make("Pendulum-v1"), [-2.0, 3.0])
    with pytest.raises(ValueError, match="at least 2 actions, got 1"):
        DiscreteActions(gym.make("Pendulum-v1"), [0.0])
    with pytest.raises(TypeError, match="needs a Box action space"):
        DiscreteActions(gym.make("FrozenLake-v1"), [0, 1])


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
def test_wrapped_pendulum_passes_gymnasiums_env_checker():
    env = DiscreteActions(
        DiscretizeBox(gym.make("Pendulum-v1").unwrapped, bins=10), gaussian_kernel_torques(11)
    )
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0, options={"x_init": 0.5})
    assert isinstance(obs, int) and 0 <= obs < 1_000


def test_extra_top_bin_reproduces_the_blogs_off_by_one():
    # the blog's int((x - low) / (high - low) * 10) sends x = high to index 10: 11 bins
    bins = BoxBins(low=[-8.0], high=[8.0], bins=10, extra_top_bin=True)
    assert bins.bins == (11,)
    assert [int(bin_indices(np.array([x]), bins)) for x in (-8.0, 7.99, 8.0)] == [0, 9, 10]
    blog = DiscretizeBox(gym.make("Pendulum-v1"), bins=10, extra_top_bin=True)
    assert blog.observation_space == gym.spaces.Discrete(11**3)


@pytest.mark.parametrize("theta", [-np.pi + 1e-3, -1.0, 0.0, 0.5, 3.0])
def test_angle_features_recover_the_angle(theta):
    obs = np.array([np.cos(theta), np.sin(theta), 2.5], dtype=np.float32)
    features = angle_features(obs)
    assert features.dtype == np.float32
    np.testing.assert_allclose(features, [theta, 2.5], atol=1e-6)
    np.testing.assert_array_equal(angle_features(np.stack([obs, obs])), [features, features])


def test_angle_features_take_the_c_librarys_atan2f_not_numpys():
    # numpy's float32 arctan2 depends on the CPU (SVML's on AVX-512 machines); libm's does not
    libm_atan2f = ctypes.CDLL(ctypes.util.find_library("m")).atan2f
    libm_atan2f.argtypes, libm_atan2f.restype = [ctypes.c_float] * 2, ctypes.c_float
    thetas = np.random.default_rng(0).uniform(-np.pi, np.pi, 10_000)
    obs = np.stack([np.cos(thetas), np.sin(thetas), thetas], axis=1).astype(np.float32)
    expected = [np.float32(libm_atan2f(sin, cos)) for cos, sin, _ in obs]
    np.testing.assert_array_equal(angle_features(obs)[:, 0], expected)
    assert [angle_features(o)[0] for o in obs[:100]] == expected[:100]


def test_angle_features_need_pendulums_observation():
    with pytest.raises(TypeError, match=r"angle features need Pendulum's \(cos, sin, velocity\)"):
        AngleFeatures(gym.make("MountainCar-v0"))


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
# Pendulum's own action space, Box [-2, 2], kept by the first two (no DiscreteActions), draws
# gymnasium's advice to normalize a Box action space: advice about Pendulum, not the wrappers
@pytest.mark.filterwarnings("ignore:.*For Box action spaces, we recommend using a symmetric")
@pytest.mark.parametrize(
    "wrap",
    [
        lambda env: DiscretizeBox(env, bins=10, extra_top_bin=True),
        lambda env: DiscretizeBox(AngleFeatures(env), bins=(51, 41)),
        lambda env: DiscreteActions(
            DiscretizeBox(AngleFeatures(env), bins=(5, 5)), gaussian_kernel_torques(4, sigma=0.3)
        ),
    ],
    ids=["blog bins", "angle bins", "angle bins and torques"],
)
def test_every_wrapped_pendulum_passes_the_env_checker(wrap):
    env = wrap(gym.make("Pendulum-v1").unwrapped)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_time_buckets_encode_the_elapsed_time():
    env = TimeBuckets(gym.make("FrozenLake-v1", is_slippery=False), n_buckets=4)  # 100 steps
    assert env.observation_space == gym.spaces.Discrete(64)
    obs, _ = env.reset(seed=0)
    assert obs == 0 * 4 + 0
    for step in range(1, 100):
        obs, *_ = env.step(0)  # LEFT: stays on tile 0
        assert obs == time_bucket(step, 100, 4) == min(3, step * 4 // 100)
    obs, _, _, truncated, _ = env.step(0)  # step 100, where 100 * 4 // 100 = 4: the last bucket
    assert truncated and obs == time_bucket(100, 100, 4) == 3
    obs, _ = env.reset()
    assert obs == 0 * 4 + 0  # a reset restarts the clock


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
@pytest.mark.parametrize(
    "make",
    [
        lambda: gym.make("FrozenLake8x8-v1"),
        lambda: DiscreteActions(
            DiscretizeBox(AngleFeatures(gym.make("Pendulum-v1")), bins=(5, 5)),
            gaussian_kernel_torques(4, sigma=0.3),
        ),
    ],
    ids=["FrozenLake8x8", "wrapped Pendulum"],
)
def test_time_buckets_pass_the_env_checker(make):
    env = TimeBuckets(make(), n_buckets=4)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs) and obs % 4 == 0  # the first bucket


def test_time_buckets_need_a_time_limit_and_discrete_states():
    with pytest.raises(ValueError, match="need an env with a time limit"):
        TimeBuckets(gym.make("FrozenLake-v1", max_episode_steps=None).unwrapped, n_buckets=4)
    with pytest.raises(ValueError, match=r"n_buckets must be an integer in \[1, 100\], got 0"):
        TimeBuckets(gym.make("FrozenLake-v1"), n_buckets=0)
    with pytest.raises(TypeError, match="n_buckets must be an integer, got float 4.0"):
        TimeBuckets(gym.make("FrozenLake-v1"), n_buckets=4.0)
    with pytest.raises(TypeError, match="Discrete observation space"):
        TimeBuckets(gym.make("Pendulum-v1"), n_buckets=4)

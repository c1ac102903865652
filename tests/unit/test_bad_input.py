"""Bad input gets one clear error of the package, never a traceback or a silent NaN.

The named cases come from a review of the package; the property tests drive every public
configuration dataclass and the command line with random bad values and accept only the package's
documented errors (:class:`spiking_obs.errors.SpikingObsError` subclasses; CLI exit codes 0/1/2).
"""

import dataclasses
import importlib
import inspect
import math

import numpy as np
import pytest
from brian2 import Hz, mV, ms, nA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spiking_obs.errors import ConfigError, SpikingObsError

# --------------------------------------------------------------------------- named cases


def test_td_critic_refuses_a_feature_vector_of_the_wrong_length():
    from spiking_obs.learning.reference import TDCritic

    critic = TDCritic(gamma=0.9, learning_rate=0.1)
    with pytest.raises(ConfigError, match=r"TDCritic.features: expected shape \(3,\), got .*\(2,\)"):
        critic.step(np.zeros((3, 2)), [1.0, 0.0], 0.0)
    with pytest.raises(ConfigError, match=r"TDCritic.prediction: expected shape \(2,\)"):
        critic.step(np.zeros((3, 2)), [1.0, 0.0, 0.0], 0.0, prediction=[0.0])


@pytest.mark.parametrize("make, message", [
    (lambda: __import__("spiking_obs.learning.reference").learning.reference.TDCritic("0.9", 0.1),
     r"TDCritic.gamma: expected a number in \[0.0, 1.0\], got '0.9' \(str\)"),
    (lambda: __import__("circuits.reward").reward.RewardConfig(gamma=True),
     r"RewardConfig.gamma: expected a number in \[0.0, 1.0\], got True \(bool\)"),
    (lambda: __import__("spiking_obs.substrate.liquid").substrate.liquid.SubstrateBuilder(rng="abc"),
     r"SubstrateBuilder.rng: expected a non-negative integer seed.*got 'abc'"),
])
def test_wrong_types_are_named_with_what_is_accepted(make, message):
    with pytest.raises(ConfigError, match=message):
        make()


def test_inverse_kinematics_of_a_nan_target_says_it_is_not_finite():
    from spiking_obs.errors import PlantError
    from spiking_obs.motor.arm import TwoLinkArm

    with pytest.raises(PlantError, match=r"xy must be finite, got \[nan, 1.0\].*r_min=0 m <= r"):
        TwoLinkArm().inverse_kinematics([np.nan, 1.0])


def test_decoding_silence_is_an_error_not_a_value():
    from spiking_obs.substrate.encoders import decode_population

    with pytest.raises(ConfigError, match="dimension 1 of sample 0 is silent"):
        decode_population(np.r_[np.full(10, 20.0), np.zeros(10)], 10)
    with pytest.raises(ConfigError, match=">= 0 Hz"):
        decode_population(np.full(10, -1.0), 10)


# --------------------------------------------------------------------------- silent API cases (#23)

def _force():
    from spiking_obs.motor.force import HigherOrderForce

    return HigherOrderForce(f0=10.0, decay=2.0, direction="up")


def _profile():
    from spiking_obs.motor.force import ForceProfile

    return ForceProfile([1.0, 2.0], "up")


def _arm():
    from spiking_obs.motor.arm import TwoLinkArm

    return TwoLinkArm()


def _fields():
    from spiking_obs.motor.primitives import BasisFields

    return BasisFields()


def _liquid(shape):
    from spiking_obs.substrate.liquid import LiquidConfig

    return LiquidConfig(shape=shape)


def _square(center):
    from spiking_obs.motor.trajectories import square_trajectory

    return square_trajectory(center)


def _block_average(values):
    from spiking_obs.substrate.readouts import block_average

    return block_average(values)


def _write_nan_metric(value):
    import tempfile

    from spiking_obs.runner.results import write_json

    with tempfile.TemporaryDirectory() as tmp:
        return write_json(f"{tmp}/r.json", {"metrics": {"m": value}})


def _random_tests(rng):
    from spiking_obs.motor.trajectories import random_test_trajectories

    return random_test_trajectories(2, rng)


SILENT_CASES = [
    (lambda: _force().magnitude(math.nan), r"HigherOrderForce.magnitude: t must be finite.*nan"),
    (lambda: _profile().magnitude(math.nan), r"ForceProfile.magnitude: t must be finite.*nan"),
    (lambda: _arm().forward_kinematics([math.nan, 0.0]),
     r"forward_kinematics: q must be finite joint angles \(rad\), got \[nan, 0.0\]"),
    (lambda: _fields().torques([0.1, math.nan]), r"BasisFields.torques: q must be finite.*nan"),
    (lambda: _liquid((10_000,) * 3),
     r"LiquidConfig.shape: \(10000, 10000, 10000\) is 1000000000000 neurons, more than the 10000"),
    (lambda: _square((5.0, 5.0)), r"square_trajectory: center=\[5.0, 5.0\] m.*outside the reach"),
    (lambda: _block_average(np.arange(25.0)), r"2 block\(s\) of 10 and 5 left over.*drop_partial"),
    (lambda: _write_nan_metric(math.nan), r"metrics.m is not finite"),
    (lambda: _arm().step([0.0, 0.5, 0.0, 0.0], [1e12, 0.0]),
     r"torque \[1000000000000.0, 0.0\] N·m .* past max_speed=1000 rad/s; expected \|tau\| <="),
    (lambda: _random_tests(None), r"random_test_trajectories.rng: expected a numpy.random.Generator"
                                  r".*got None"),
]


@pytest.mark.parametrize("call, message", SILENT_CASES,
                         ids=["force-nan", "profile-nan", "fk-nan", "torques-nan", "liquid-size",
                              "square-unreachable", "partial-block", "nan-metric", "huge-torque",
                              "rng-none"])
def test_the_silent_api_cases_raise_one_clear_error(call, message):
    import time

    start = time.perf_counter()
    with pytest.raises(SpikingObsError, match=message):
        call()
    assert time.perf_counter() - start < 2.0  # refused up front (a 1e12 N·m step took > 15 s)


non_finite = st.sampled_from([math.nan, math.inf, -math.inf])
finite = st.floats(-10.0, 10.0)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(a=st.one_of(non_finite, finite), b=non_finite, swap=st.booleans())
def test_kinematics_fields_and_forces_never_pass_a_nan_through(a, b, swap):
    q = [b, a] if swap else [a, b]
    for call in (lambda: _arm().forward_kinematics(q), lambda: _fields().torques(q),
                 lambda: _force().magnitude(q), lambda: _profile().magnitude(q)):
        with pytest.raises(SpikingObsError):
            call()


@settings(max_examples=40, deadline=None, derandomize=True)
@given(torque=st.floats(1e7, 1e300), sign=st.sampled_from([-1.0, 1.0]), joint=st.integers(0, 1))
def test_a_huge_torque_is_refused_before_the_integration(torque, sign, joint):
    from spiking_obs.errors import PlantError

    tau = [0.0, 0.0]
    tau[joint] = sign * torque
    with pytest.raises(PlantError, match="past max_speed"):
        _arm().step([0.0, 0.5, 0.0, 0.0], tau)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(n=st.integers(10, 200), spb=st.integers(2, 9))
def test_block_average_never_drops_samples_unasked(n, spb):
    from spiking_obs.substrate.readouts import block_average

    values = np.arange(float(n))
    if n % spb:
        with pytest.raises(ConfigError, match="left over"):
            block_average(values, spb)
        assert block_average(values, spb, drop_partial=True).shape == (n // spb,)
    else:
        assert block_average(values, spb).shape == (n // spb,)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(x=st.floats(-6, 6), y=st.floats(-6, 6))
def test_square_trajectory_is_reachable_or_refused(x, y):
    from spiking_obs.errors import UnreachableTargetError

    try:
        points = _square((x, y))
    except UnreachableTargetError:
        return
    assert np.all(np.hypot(*points.T) <= 2.0 + 1e-12)


# --------------------------------------------------------------------------- every config

def _config_classes():
    """Every public frozen dataclass of the engine and the circuits that is a configuration."""
    not_configs = {"Movements", "ObjectImageSet", "LiquidHandle", "Reproduction", "BasisFields",
                   "PrimitiveSet", "Outcome", "TrainingBlock", "BasisSearch",
                   "ForceProfile", "Demonstration", "ReachingSizes", "SizeTable",
                   "Percept"}   # not configs
    modules = ["spiking_obs.substrate.encoders", "spiking_obs.substrate.liquid.config",
               "spiking_obs.substrate.equations",
               "spiking_obs.motor.primitives", "spiking_obs.motor.trajectories", "circuits.reward",
               "circuits.reaching", "circuits.distance", "circuits.visual",
               "circuits.state_estimation", "spiking_obs.learning.actor_critic", "spiking_obs.motor.force",
               "circuits.higher_order", "circuits.dorsal", "circuits.observation", "circuits.agent",
               "analysis.experiments.reaching"]
    found = {}
    for name in modules:
        mod = importlib.import_module(name)
        for cname, cls in vars(mod).items():
            if (inspect.isclass(cls) and dataclasses.is_dataclass(cls) and cls.__module__ == name
                    and not cname.startswith("_") and cname not in not_configs
                    and cls.__dataclass_params__.frozen):
                found[cname] = cls
    from spiking_obs.learning.reference import TDCritic
    found["TDCritic"] = TDCritic
    return found


CONFIGS = _config_classes()


def test_the_config_search_finds_the_configs():
    assert {"LiquidConfig", "LIFConfig", "RewardConfig", "ReachingConfig", "VentralConfig",
            "ForwardModelConfig", "SymbolicMapConfig", "DistanceConfig", "MovementRules",
            "ReachingTraining"} <= set(CONFIGS)


def _init_fields(cls):
    return [f for f in dataclasses.fields(cls) if f.init]


def _construct(cls, field, value):
    required = {f.name: 0.5 for f in _init_fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    return cls(**{**required, field: value})


NOT_FINITE = [math.nan, math.inf, -math.inf]
bad_values = st.one_of(
    st.none(), st.booleans(), st.text(max_size=4), st.sampled_from(NOT_FINITE),
    st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([5 * mV, -3 * ms, 2 * Hz, 1 * nA, math.nan * ms, [1, 2], (), {}, object()]),
    st.lists(st.floats(allow_nan=True), max_size=3).map(tuple),
)
fields = st.sampled_from([(cls, f.name) for cls in CONFIGS.values() for f in _init_fields(cls)])


@settings(max_examples=400, deadline=None, derandomize=True)  # the same examples in every run
@given(target=fields, value=bad_values)
def test_configs_raise_only_package_errors_and_never_take_a_nan(target, value):
    cls, field = target
    try:
        _construct(cls, field, value)
    except SpikingObsError:
        return
    # accepted: a value of the right kind within range; never a NaN or an infinity
    shown = value if not hasattr(value, "dim") else np.asarray(value)
    if isinstance(value, float) or hasattr(value, "dim"):
        assert np.all(np.isfinite(np.asarray(shown, dtype=float))), \
            f"{cls.__name__}.{field} accepted {value!r}"


# --------------------------------------------------------------------------- the command line

TOKENS = ["list", "reproduce", "all", "fig05", "fig07", "nope", "--seed", "-1", "3", "x",
          "--out", "--quick", "--target", "numpy", "cpp_standalone", "--debug", "--quiet", "-h",
          "--bogus", "", "--", "=", "--seed=2"]


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(argv=st.lists(st.one_of(st.sampled_from(TOKENS), st.text(max_size=6)), max_size=6))
def test_random_argv_gives_a_status_and_never_a_traceback(argv, tmp_path, monkeypatch, capsys):
    from spiking_obs.runner import cli
    from spiking_obs.runner import reproduce

    outcomes = iter([{}, ValueError("boom"), ConfigError("bad")] * 100)

    def fake_run(rid, out, **kw):  # no simulation: the CLI's handling is under test
        result = next(outcomes)
        if isinstance(result, Exception):
            raise result
        return result

    monkeypatch.setattr(reproduce, "run_reproduction", fake_run)
    monkeypatch.chdir(tmp_path)
    status = cli.main(list(argv))
    captured = capsys.readouterr()
    assert status in (0, 1, 2)
    assert "Traceback" not in captured.err or "--debug" in argv
    if status:
        assert captured.err.strip().splitlines()[-1].startswith("spiking-obs: error: ")

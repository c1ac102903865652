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


# --------------------------------------------------------------------------- every config

def _config_classes():
    """Every public frozen dataclass of the engine and the circuits that is a configuration."""
    not_configs = {"Movements", "ObjectImageSet", "LiquidHandle", "Reproduction", "BasisFields",
                   "PrimitiveSet", "Outcome", "TrainingBlock", "BasisSearch",
                   "ForceProfile", "Demonstration", "ReachingSizes", "SizeTable"}   # not configs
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

"""``--export nwb`` records every spiking run the same way: the engine's substrates, arm bridges
and actor-critics report to the open recording session, so a figure module needs no export code.
Checked on the smallest run that has all three (a 27-neuron liquid, an arm, one actor-critic)."""

import json

import numpy as np
import pytest

pynwb = pytest.importorskip("pynwb")

from brian2 import Clock, Hz, Network, NeuronGroup, ms, nA  # noqa: E402

from spiking_obs import recording  # noqa: E402
from spiking_obs.runner import reproduce  # noqa: E402
from spiking_obs.runner.export import to_neo, validate_nwb  # noqa: E402
from spiking_obs.runner.reproduce import Outcome, reproduction, run_reproduction  # noqa: E402


def _tiny_run(ctx):
    """Two trials of three 20 ms blocks: a liquid driven by Poisson events, an arm moved by a
    constant torque, an actor-critic rewarded at the last block of the first trial."""
    import matplotlib.pyplot as plt

    from spiking_obs.learning.actor_critic import ActorCriticConfig, build_actor_critic
    from spiking_obs.motor.arm import TwoLinkArm
    from spiking_obs.motor.coupling import ArmBridge
    from spiking_obs.substrate.encoders import PoissonEventConfig
    from spiking_obs.substrate.liquid import LiquidConfig, SubstrateBuilder

    b = SubstrateBuilder("tiny", rng=ctx.rng("tiny"))
    b.add_liquid("liq", LiquidConfig(shape=(3, 3, 3)))
    b.add_poisson_events("stim", 3, PoissonEventConfig(rate_on=200 * Hz, rate_off=50 * Hz))
    b.connect("stim", "liq", p=0.5, weight=20 * nA)
    sub = b.build()
    clock = Clock(dt=10 * ms, name="tiny_clock")
    features = NeuronGroup(2, "feature : 1", name="tiny_features")
    features.feature = [0.5, 1.0]
    ac = build_actor_critic(features, "feature", ActorCriticConfig(n_actors=2), clock=clock,
                            prefix="tiny")
    bridge = ArmBridge(TwoLinkArm(), torque=lambda t, y: np.array([0.5, 0.0]), clock=clock,
                       name="tiny_bridge")
    net = Network(*sub.objects, features, *ac.objects, bridge.operation, name="tiny_net")
    for trial in range(2):
        for block in range(3):
            net.run(20 * ms, namespace={})
            ac.end_block(1.0 if (trial, block) == (0, 2) else 0.0, last=block == 2)
        net.run(10 * ms, namespace={})
        bridge.reset()
    return Outcome(figure=plt.figure(figsize=(1, 1)), metrics={"n": len(sub.objects)})


@pytest.fixture
def tiny():
    reproduction("t_tiny_spiking", "a tiny spiking run", order=995)(_tiny_run)
    yield "t_tiny_spiking"
    reproduce._REGISTRY.pop("t_tiny_spiking", None)


def test_a_spiking_run_is_exported_without_figure_code_and_the_file_is_valid(tmp_path, tiny):
    paths = run_reproduction(tiny, tmp_path, seed=1, quick=True, target="numpy", export=("nwb",))
    record = json.loads(paths["json"].read_text())
    assert record["export"] == {"nwb": "written"} and record["files"]["nwb"]["sha256"]
    assert record["metrics"]["n"] == 5               # the substrate's 4 objects and the monitor
    assert validate_nwb(paths["nwb"]) == []
    with pynwb.NWBHDF5IO(str(paths["nwb"]), "r") as io:
        nwb = io.read()
        assert nwb.session_start_time.isoformat().startswith(record["provenance"]["started_at"])
        units = nwb.units.to_dataframe()
        assert len(units) == 27 and set(units.group) == {"tiny.liq"}
        assert set(units.pathway) == {"tiny"} and units.excitatory.sum() < 27
        assert np.asarray(units.position.iloc[26]).tolist() == [2.0, 2.0, 2.0]
        assert sum(len(s) for s in units.spike_times) > 0
        blocks = nwb.intervals["blocks"].to_dataframe()
        assert len(blocks) == 6 and blocks.reward.tolist() == [0, 0, 1, 0, 0, 0]
        assert nwb.intervals["rewards"].to_dataframe().reward.tolist() == [1.0]
        assert len(nwb.trials) == 2
        hand = nwb.processing["behavior"]["Position"]["hand"]
        assert hand.unit == "meters" and hand.data.shape == (14, 2)   # 7 periods per trial
    assert len(to_neo(paths["nwb"])) == 27


def test_without_export_nothing_is_added_or_recorded(tmp_path, tiny):
    paths = run_reproduction(tiny, tmp_path, seed=1, quick=True, target="numpy")
    assert "nwb" not in paths and recording.active() is None
    assert json.loads(paths["json"].read_text())["metrics"]["n"] == 4


def test_substrates_built_twice_under_one_prefix_are_named_apart():
    from spiking_obs.substrate.liquid import LiquidConfig, SubstrateBuilder

    def build():
        b = SubstrateBuilder("bank", rng=0)
        b.add_liquid("liq", LiquidConfig(shape=(2, 2, 2)))
        return b.build()

    with recording.session() as rec:
        subs = [build(), build()]
        for sub in subs:
            sub.objects  # noqa: B018 - what a Network does with them
        spikes = rec.recordings()["spikes"]
    assert sorted(spikes) == ["bank#1.liq", "bank.liq"]
    assert len({m.name for _, m in rec.substrates}) == 2

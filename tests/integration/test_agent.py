"""The agent: all pathways in one Network, fixed names, execution and covert observation; with
its trained parts loaded (Fig 16's quick policy, the attractor of Figs 18–20: Cython, ~25 s of
training unless this process has them) it reaches, rehearses covertly and runs its attractor
as the trained parts do on their own."""

import numpy as np
import pytest
from brian2 import Network, ms
from brian2.codegen.codeobject import CodeObject
from brian2.codegen.runtime.cython_rt import extension_manager

from circuits.agent import AgentConfig, build_agent
from circuits.dorsal import build_dorsal_stream
from circuits.higher_order import build_higher_order_circuit
from circuits.reaching import BIAS_FEATURE, PRIMITIVES, ReachingController, build_reaching_circuit
from circuits.visual import build_ventral_stream
from spiking_obs.runtime import rng_for
from spiking_obs.errors import ConfigError, PlantError
from spiking_obs.motor.force import HigherOrderForce

QUICK = AgentConfig.quick()
START, TARGET = (0.0, 1.1), (0.25, 1.25)
LIQUID_WEIGHT = 0.01


def _drive_right(circuit, liquid_weight: float = 0.0) -> None:
    """A readout of (dx, dy) ≈ (0.25, 0.15) m plus random liquid weights of sd
    ``liquid_weight`` (so the path depends on the liquid), and the "right" actor always on (its
    constant-feature weight): the arm is pushed along +x."""
    n = circuit.distance.n_neurons
    w = np.random.default_rng(5).normal(0.0, liquid_weight, size=(n, 2))
    circuit.distance.set_weights(w, np.array([0.25, 0.15]))
    full = circuit.actor_critic.actor_matrix
    full[:] = 0.0
    full[BIAS_FEATURE, PRIMITIVES.index("right")] = 1.0
    circuit.actor_critic.set_weights(actor=full)


def test_agent_builds_and_runs_200_ms_with_every_pathway_active():
    agent = build_agent(QUICK, rng=0)
    monitors = {name: agent.spike_monitor(name) for name in
                ("distance_liquid", "attractor", "planner", "dorsal", "ventral",
                 "proprioception")}
    critic = agent.state_monitor("reaching_critic", "value")
    net = Network(agent.objects)
    agent.execute(START, [TARGET])
    net.run(200 * ms, namespace={})
    agent.finish()
    for name, mon in monitors.items():
        assert mon.num_spikes > 0, name
    assert critic.value.shape[1] == 20                    # the control clock: one per 10 ms
    assert len(agent.bridge.history()["t"]) >= 19


def _part_structure(substrate, part):
    """A part's neuron values and the synapses onto it, in the part's own indices."""
    a, b = part.span
    out = {v: getattr(substrate.neurons, v + "_")[a:b].copy() for v in ("v", "I_bg", "is_exc")}
    for key, syn in (("dynamic", substrate.dynamic_synapses), ("input", substrate.input_synapses)):
        if syn is None or (key == "input" and not part.input_handles):
            continue
        j = np.asarray(syn.j[:])
        sel = (j >= a) & (j < b)
        pre = np.asarray(syn.i[:])[sel]
        # input rows in the order of the part's inputs (its own rows, from 0)
        if key == "input":
            rows = np.concatenate([np.arange(h.start, h.stop)
                                   for h in part.input_handles.values()])
            pre = np.searchsorted(rows, pre)
        else:
            pre = pre - a
        w = syn.A_[:] if key == "dynamic" else syn.w_[:]
        out[key] = (pre, j[sel] - a, np.asarray(w)[sel])
    return out


def test_each_pathway_in_the_merged_substrate_is_its_builder_alone():
    """The agent merges its pathways' liquids into one substrate; each pathway keeps the
    structure its builder draws alone from the same generator (independently built here)."""
    agent = build_agent(QUICK, rng=0)
    alone = {
        "agent_higher_order": build_higher_order_circuit(
            QUICK.higher_order, rng=rng_for(0, "agent", "higher_order"),
            prefix="agent_higher_order"),
        "agent_dorsal": build_dorsal_stream(QUICK.dorsal, rng=rng_for(0, "agent", "dorsal"),
                                            prefix="agent_dorsal"),
        "agent_ventral": build_ventral_stream(QUICK.ventral, rng=rng_for(0, "agent", "ventral"),
                                              prefix="agent_ventral"),
        "distance": build_reaching_circuit(QUICK.reaching, seed=0).distance,
    }
    for prefix, circuit in alone.items():
        mine = _part_structure(agent.substrate, agent.substrate.part(prefix))
        ref = _part_structure(circuit.substrate, circuit.substrate)
        for key, want in ref.items():
            got = mine[key]
            for g, w in (zip(got, want) if isinstance(want, tuple) else [(got, want)]):
                np.testing.assert_array_equal(g, w, err_msg=f"{prefix} {key}")
    ho, ref = agent.higher_order, alone["agent_higher_order"]
    a = ho.substrate.span[0]
    np.testing.assert_array_equal(np.asarray(ho.analog_synapses.j[:]),
                                  np.asarray(ref.analog_synapses.j[:]))
    np.testing.assert_array_equal(ho.analog_synapses.g_an_[:], ref.analog_synapses.g_an_[:])
    assert ho.analog_synapses.target.start == a     # onto its own rows only


def test_second_build_has_the_same_object_names():
    a, b = build_agent(QUICK, rng=0), build_agent(QUICK, rng=0)
    names_a = sorted(o.name for o in a.objects)
    assert names_a == sorted(o.name for o in b.objects)
    assert len(set(names_a)) == len(names_a)
    assert all(n.startswith(("agent_", "reaching_", "distance_")) for n in names_a)


def _build_and_run(duration) -> None:
    agent = build_agent(QUICK, rng=0)
    net = Network(agent.objects)
    agent.execute(START, [TARGET])
    net.run(duration, namespace={})
    agent.finish()


def test_second_build_generates_the_same_code(monkeypatch):
    """The reduced check of the long test below, on the numpy target: a second build and run
    generate exactly the code of the first (Cython's cache is keyed on the code, so it would
    compile nothing)."""
    made = []
    init = CodeObject.__init__

    def record(self, *args, **kwargs):
        init(self, *args, **kwargs)
        made.append(str(self.code))

    monkeypatch.setattr(CodeObject, "__init__", record)

    def run_once():
        _build_and_run(1 * ms)
        codes = sorted(made)
        made.clear()
        return codes

    first = run_once()
    assert len(first) > 10
    assert run_once() == first


def test_the_build_compiles_nothing_under_cython(monkeypatch):
    """Build-time code (``connect``) goes through the numpy target even when Cython is the
    target; only the run compiles, and the target is back to Cython after the build."""
    from brian2 import prefs

    kinds = []
    init = CodeObject.__init__
    monkeypatch.setattr(CodeObject, "__init__", lambda self, *a, **k: (
        init(self, *a, **k), kinds.append(type(self).__name__)))
    prefs.codegen.target = "cython"
    build_agent(QUICK, rng=0)
    assert kinds and set(kinds) == {"NumpyCodeObject"}
    assert prefs.codegen.target == "cython"


@pytest.mark.long  # a cold Cython cache (CI's) compiles the whole agent first: ~2 min
@pytest.mark.cython
def test_second_build_compiles_nothing_new(monkeypatch):
    """Brian2 cythonizes a code object only when its module is not in the cache: count the
    calls during a second build and run (the cache is shared, so its file count is not a
    reliable measure while others compile)."""
    _build_and_run(20 * ms)
    calls = []
    cythonize = extension_manager.Cython_Build.cythonize
    monkeypatch.setattr(extension_manager.Cython_Build, "cythonize",
                        lambda *a, **k: calls.append(a) or cythonize(*a, **k))
    _build_and_run(20 * ms)
    assert calls == []


def test_covert_mode_keeps_the_real_arm_still_while_the_internal_arm_moves():
    agent = build_agent(QUICK, rng=0)
    _drive_right(agent.reaching)
    net = Network(agent.objects)
    agent.execute((-0.1, 1.2), [TARGET])                  # put the real arm somewhere
    net.run(50 * ms, namespace={})
    agent.finish()
    real = agent.bridge.state.copy()
    agent.observe(START, [TARGET])
    net.run(300 * ms, namespace={})
    agent.finish()
    assert np.array_equal(agent.bridge.state, real)      # bit for bit
    hist = agent.bridge.history()
    assert np.all(hist["y"] == real)                     # every period saw the frozen state
    assert np.abs(hist["tau"]).max() > 0                 # while motor commands were issued
    hand0 = agent.reaching.arm.forward_kinematics(agent.controller.start_state(START)[:2])
    moved = agent.reaching.arm.forward_kinematics(agent.internal.state[:2]) - hand0
    assert moved[0] > 0.02                                # the copy went right
    labels = agent.covert_labels()
    assert len(labels) == 30 and len(np.unique(labels)) >= 2


def test_reaching_equals_the_reaching_circuit_alone_when_the_higher_order_force_is_zero():
    """Same seed, same weights: the agent's hand path is the reaching circuit's, period by
    period (the higher-order readout is unfitted, so its force is zero)."""
    alone = build_reaching_circuit(QUICK.reaching, seed=3)
    _drive_right(alone, LIQUID_WEIGHT)
    controller = ReachingController(alone)
    net = Network(*alone.objects, controller.bridge.operation)
    controller.begin("follow", np.array(START), np.array([TARGET]))
    net.run(300 * ms, namespace={})
    h_alone = controller.bridge.history()["hand"]
    assert np.ptp(h_alone[:, 0]) > 0.02                   # the hand did move

    paths = {}
    # no force, and a control with 0.2 · force_scale on "up" from onset (the unfitted readout
    # relaxes to its bias, which starts where the force's F0 puts it)
    for out in (0.0, 0.2):
        agent = build_agent(QUICK, rng=3)
        _drive_right(agent.reaching, LIQUID_WEIGHT)
        agent.higher_order.unit.out_bias = out
        agent.higher_order.unit.out = out
        net = Network(agent.objects)
        scale = QUICK.higher_order.force_scale
        agent.execute(START, [TARGET], force=HigherOrderForce(out * scale, 2.0, "up")
                      if out else None)
        net.run(300 * ms, namespace={})
        agent.finish()
        paths[out] = agent.bridge.history()["hand"]
    np.testing.assert_allclose(paths[0.0], h_alone, atol=1e-9)
    assert np.abs(paths[0.2] - h_alone).max() > 1e-3     # the comparison sees a force


def test_covert_mode_refuses_a_real_arm_that_moved():
    """The frozen bridge's state is checked every period: anything moving the real arm during
    covert observation is an error, not a silent rehearsal."""
    agent = build_agent(QUICK, rng=0)
    net = Network(agent.objects)
    agent.observe(START, [TARGET])
    agent.bridge.state = agent.bridge.state + np.array([0.0, 1e-12, 0.0, 0.0])
    with pytest.raises(PlantError, match="real arm moved"):
        net.run(30 * ms, namespace={})


# -- the agent with its trained parts (analysis.experiments.agent; Cython: training) -------------
#: A reach the quick policy makes on seeds 0–2 (within its 3 cm follow tolerance, no timeout):
#: the first reach of the demonstrations of Figs 18–20, 1 m left to right.
TRAINED_START, TRAINED_TARGET = (-0.5, 1.1), (0.5, 1.1)
#: Simulated seconds of an executed or covert reach: settle (0.1 s) + follow_timeout (1.5 s).
REACH_S = 1.6
#: Free-running attractor trials: (F0 N, decay 1/s, object class), 1.5 s each (an execution);
#: slow decays, where a readout of zero weights (the unit relaxing from F0 with its 100 ms time
#: constant) is far from the analytic force (block NRMSE 1.14, 1.48, 0.80).
ATTRACTOR_TRIALS = ((30.0, 2.0, 0), (20.0, 1.5, 1), (35.0, 3.0, 3))
ATTRACTOR_STEPS = 150
#: Bounds, measured on quick seeds 0, 1, 2 (Cython, load average 8–23 on the shared cores;
#: session 10). Executed: the hand's last distance to the target 2.5, 1.1, 1.9 cm (the trained
#: policy's own reach: 2.3, 2.9, 2.6 cm; the control stays 1 m away); the agent's hand path
#: against the policy's own, mean over the common periods 1.9, 2.2, 2.8 cm (max 4.0, 3.6,
#: 5.8 cm). Covert: the internal copy's last distance 4.1, 1.6, 1.6 cm, the plant bit for bit
#: still on every seed.
EXECUTED_FINAL_M = 0.035
PATH_MEAN_M = 0.035
COVERT_FINAL_M = 0.05
#: The attractor run free in the agent, block NRMSE against the analytic force, mean over
#: :data:`ATTRACTOR_TRIALS`: 0.31, 0.26, 0.24 (its own rig's records: 0.26, 0.27, 0.25; the
#: agent's force against the rig's record: 0.13, 0.07, 0.11; the zero-weight control 1.14).
ATTRACTOR_EXCESS = 0.1      # the agent's NRMSE may exceed the rig's by this much
ATTRACTOR_NRMSE = 0.4
AGENT_VS_RIG_NRMSE = 0.25
CONTROL_NRMSE = 0.8


def _with_network(agent):
    """``(agent, monitor of its higher-order unit's out every 10 ms, Network)``: Brian2 lets an
    object run in one Network only, so each agent gets its one here."""
    mon = agent.state_monitor(f"{agent.prefix}_higher_order_unit", "out", record=0, dt=10 * ms)
    return agent, mon, Network(agent.objects)


def _reach(agent, net, mode: str, start, target, seed: int) -> None:
    """Run ``agent.execute`` or ``agent.observe`` (``mode``) from ``start`` to ``target`` for
    :data:`REACH_S`; Brian2 seeded from the seed and the mode."""
    import brian2
    from brian2 import second

    brian2.seed(int(rng_for(seed, "test-agent", mode).integers(2**31)))
    getattr(agent, mode)(start, [target])
    net.run(REACH_S * second, namespace={})
    agent.finish()


def _hand(agent, y) -> np.ndarray:
    return np.asarray(agent.reaching.arm.forward_kinematics(np.asarray(y)[:2]))


def _free_attractor(agent, mon, net, f0: float, decay: float, label: int,
                    seed: int) -> np.ndarray:
    """The agent's higher-order readout force (N, one per 10 ms) in a free-running trial of
    :data:`ATTRACTOR_STEPS` periods for ``(f0, decay)`` and object class ``label`` (the arm
    idle: the attractor has no arm feedback), from freshly reset liquids."""
    import brian2
    from brian2 import second

    from circuits.higher_order import DRIVE_CLIP
    from spiking_obs.motor.force import HigherOrderForce

    ho = agent.higher_order
    key = ("test-agent-attractor", f0, decay, label)
    ho.substrate.reset_state(rng_for(seed, *key, "reset"))
    brian2.seed(int(rng_for(seed, *key).integers(2**31)))
    ho.start_trial(HigherOrderForce(f0, decay, ho.config.direction), net.t, closed=True,
                   object_label=label)
    net.run(ATTRACTOR_STEPS * 0.01 * second, namespace={})
    out = np.asarray(mon.out[0])[-ATTRACTOR_STEPS:]
    return ho.config.force_scale * np.clip(out, 0.0, DRIVE_CLIP)


def test_loading_refuses_another_seed_config_or_structure():
    """A trained circuit of another seed, reaching config or structure key is refused with one
    ConfigError naming the parameter, the value and what is accepted (untrained circuits here:
    the checks come before any value is copied); so are an unknown force source and a
    fixed length that is not a bool."""
    from analysis.experiments.higher_order import CIRCUIT_KEY
    from analysis.experiments.reaching import quick_config

    agent = build_agent(QUICK, rng=0)
    with pytest.raises(ConfigError, match=r"load_policy.seed: .*seed 1.*accepted: .*seed 0"):
        agent.load_policy(build_reaching_circuit(QUICK.reaching, seed=1), seed=1)
    with pytest.raises(ConfigError, match=r"circuit.config: .*distance.liquid.shape: got "
                                          r"\(5, 5, 4\); accepted: \(4, 4, 4\)"):
        agent.load_policy(build_reaching_circuit(quick_config().circuit, seed=0), seed=0)
    # the right seed claimed for a circuit drawn from another: its structure differs
    with pytest.raises(ConfigError, match=r"structure differs .* at 'distance\."):
        agent.load_policy(build_reaching_circuit(QUICK.reaching, seed=1), seed=0)
    with pytest.raises(ConfigError, match=r"load_policy.circuit: expected a trained"):
        agent.load_policy(agent.higher_order, seed=0)
    # Fig 17's attractor is drawn from its rig's key, the agent's default is its own
    rig_circuit = build_higher_order_circuit(QUICK.higher_order, rng=rng_for(0, *CIRCUIT_KEY))
    with pytest.raises(ConfigError, match=r"drawn from key \('agent', 'higher_order'\)"):
        agent.load_attractor(rig_circuit, seed=0)
    keyed = build_agent(QUICK, rng=0, structure_keys={"higher_order": CIRCUIT_KEY})
    keyed.load_attractor(rig_circuit, seed=0)          # the same structure: accepted
    assert keyed.higher_order.fitted
    with pytest.raises(ConfigError, match=r"structure_keys: unknown pathway 'reaching'"):
        build_agent(QUICK, rng=0, structure_keys={"reaching": ("x",)})
    # an execution's force source and fixed length are checked likewise
    force = HigherOrderForce(10.0, 3.0, "up")
    with pytest.raises(ConfigError, match=r"begin.force_source: expected one of "
                                          r"\('attractor', 'analytic'\), got 'replay'"):
        agent.execute(START, [TARGET], force=force, force_source="replay")
    with pytest.raises(ConfigError, match=r"begin.fixed_length: expected True or False, got 1.5"):
        agent.execute(START, [TARGET], force=force, fixed_length=1.5)


@pytest.fixture(scope="module")
def trained_agents():
    """Seed 0's quick agent with its trained parts (Fig 16's quick policy, the attractor of
    Figs 18–20; trained here first if this process has not), and the same agent without them
    (the control), each with its Network and its higher-order monitor (every 10 ms)."""
    import brian2

    from analysis.experiments.agent import agent_rig, trained_agent

    brian2.prefs.codegen.target = "cython"
    # the trained one is the store's: the agent Figs 19/20 execute on (test_observation.py's
    # quick run built it already when it ran first in this process), with its Network
    rig = agent_rig(0, True)
    return {"trained": (rig.agent, rig.force_monitor, rig.network),
            "control": _with_network(trained_agent(0, True, policy=False, attractor=False))}


@pytest.mark.cython
def test_the_agent_that_executes_is_the_agent_of_circuits_agent(trained_agents):
    """Issue 24 §3: the Network that executes Figs 19/20's reaches (the store's agent of seed 0
    at quick size, :func:`analysis.experiments.agent.agent_rig`; test_observation.py checks
    that its reaches are the quick run's, bit for bit) holds every object of a fresh
    :func:`circuits.agent.build_agent` agent of the same config, seed and structure keys (the
    control: ``trained_agent`` without its trained parts is that build), by name; its executing
    plant is its agent's bridge, and its attractor readout is loaded."""
    from analysis.experiments.agent import agent_rig, trained_agent_config
    from analysis.experiments.higher_order import CIRCUIT_KEY

    rig = agent_rig(0, True)
    fresh = trained_agents["control"][0]
    assert fresh.config == rig.agent.config == trained_agent_config(True)
    assert fresh.structure_keys["higher_order"] == CIRCUIT_KEY
    names = {o.name for o in rig.network.objects}
    want = {o.name for o in fresh.objects}
    assert want <= names, sorted(want - names)
    assert rig.plant is rig.agent.bridge and rig.agent.bridge.operation in rig.network.objects
    assert rig.agent.higher_order.fitted and not fresh.higher_order.fitted


def _distance(path, target) -> np.ndarray:
    return np.hypot(*(np.asarray(path) - np.asarray(target)).T)


@pytest.mark.cython
def test_the_agent_reaches_with_the_loaded_policy_as_the_policy_does(trained_agents):
    """Executed with the loaded quick policy, the agent's hand ends at the target and follows
    the trained policy's own reach (other spike draws, so not bit for bit); without the loaded
    policy it does not move."""
    from analysis.experiments.demonstrations import trained_policy

    ends = {}
    for name, (agent, _, net) in trained_agents.items():
        _reach(agent, net, "execute", TRAINED_START, TRAINED_TARGET, 0)
        ends[name] = _distance(agent.controller.movement.path, TRAINED_TARGET)
    assert ends["trained"][-1] < EXECUTED_FINAL_M
    assert ends["control"].min() > 0.9                  # 1 m away, where it started
    policy = trained_policy(0, True)
    mine, theirs = trained_agents["trained"][0].reaching, policy.experiment.circuit
    for get in (lambda c: c.distance.readout_synapses.w_ro[:],
                lambda c: c.distance.readout.out_bias[:],
                lambda c: c.actor_critic.actor_matrix, lambda c: c.actor_critic.critic_matrix):
        np.testing.assert_array_equal(get(mine), get(theirs))    # every trained value copied
    own = np.asarray(policy.follow(TRAINED_TARGET, TRAINED_START, key=("test-agent",))["hand"])
    path = np.asarray(trained_agents["trained"][0].controller.movement.path)
    n = min(len(own), len(path))
    assert np.hypot(*(own[:n] - path[:n]).T).mean() < PATH_MEAN_M


@pytest.mark.cython
def test_covert_mode_never_changes_the_executing_plants_state(trained_agents):
    """Covert, the loaded policy drives the internal copy to the target while the executing
    plant's state stays bit for bit what it was (checked on the state itself, every period);
    the control agent's copy does not move, and an execution does change the plant's state."""
    finals = {}
    for name, (agent, _, net) in trained_agents.items():
        real = agent.bridge.state.copy()
        _reach(agent, net, "observe", TRAINED_START, TRAINED_TARGET, 0)
        assert np.array_equal(agent.bridge.state, real), name
        assert np.all(agent.bridge.history()["y"] == real), name
        finals[name] = _distance([_hand(agent, agent.internal.state)], TRAINED_TARGET)[0]
    agent, _, net = trained_agents["trained"]
    assert np.abs(agent.bridge.history()["tau"]).max() > 0     # motor commands were issued
    assert finals["trained"] < COVERT_FINAL_M
    assert finals["control"] > 0.9
    real = agent.bridge.state.copy()
    _reach(agent, net, "execute", TRAINED_START, TRAINED_TARGET, 0)
    assert not np.array_equal(agent.bridge.state, real)       # the check can see a change


@pytest.mark.cython
def test_the_loaded_attractor_runs_free_in_the_agent_as_in_its_rig(trained_agents):
    """The attractor readout loaded into the agent, run free for an (F0, decay), follows the
    analytic force about as well as the trained attractor's own rig does, and close to the
    rig's own record; the control agent's zero-weight readout does not follow it."""
    from analysis.experiments.attractor import ATTRACTOR_SIZES, trained_attractor
    from analysis.metrics.higher_order import block_nrmse
    from circuits.observation import ObservationConfig

    attractor = trained_attractor(0, ObservationConfig(), ATTRACTOR_SIZES.quick)
    t = 0.01 * np.arange(ATTRACTOR_STEPS)
    err = {"agent": [], "rig": [], "agent_vs_rig": [], "control": []}
    for f0, decay, label in ATTRACTOR_TRIALS:
        analytic = HigherOrderForce(f0, decay, "left").magnitude(t)
        rig = attractor.record(f0, decay, label, ATTRACTOR_STEPS, key=("test-agent",))
        mine = _free_attractor(*trained_agents["trained"], f0, decay, label, 0)
        control = _free_attractor(*trained_agents["control"], f0, decay, label, 0)
        for key, desired, produced in (("agent", analytic, mine), ("rig", analytic, rig),
                                       ("agent_vs_rig", rig, mine),
                                       ("control", analytic, control)):
            err[key].append(block_nrmse(desired, produced))
    m = {k: float(np.mean(v)) for k, v in err.items()}
    assert m["agent"] < min(m["rig"] + ATTRACTOR_EXCESS, ATTRACTOR_NRMSE), m
    assert m["agent_vs_rig"] < AGENT_VS_RIG_NRMSE, m
    assert m["control"] > CONTROL_NRMSE, m


def test_the_rig_records_the_attractor_liquid_of_each_reach_alone():
    """``AgentRig(record_attractor=True)`` monitors the agent's attractor liquid only (its
    Subgroup of the merged liquid, a fixed name), and every reach starts from the stored, empty
    monitor: the same reach twice records the same spikes, not twice as many (numpy target, the
    untrained agent: its liquid spikes without a trained part)."""
    from analysis.experiments.agent import AgentRig

    agent = build_agent(QUICK, rng=0)
    rig = AgentRig(agent, record_attractor=True)
    mon = rig.attractor_spikes
    assert mon.name == "agent_attractor_spikes" and mon in rig.network.objects
    assert mon.source is agent.group("attractor")
    force = HigherOrderForce(20.0, 3.0, "left")
    records = []
    for _ in range(2):
        rig.reach(START, TARGET, force, 20, 0)
        records.append((np.asarray(mon.i[:]).copy(), np.asarray(mon.t[:]).copy()))
    (i, t), (i2, t2) = records
    assert len(i) > 0 and i.min() >= 0 and i.max() < agent.higher_order.attractor.size
    np.testing.assert_array_equal(i, i2)
    np.testing.assert_array_equal(t, t2)
    with pytest.raises(ConfigError, match=r"AgentRig.record_attractor"):
        AgentRig(agent, record_attractor="yes")       # refused before anything is built

"""The standalone engine: the seam's refusals, and a reaching trial against the runtime engine.

Each build runs under ``cpp_standalone`` (a C++ compiler is needed; a warm project directory
recompiles nothing) and gives the device back at its end. The runtime side of a comparison runs
first (its objects must be created on the runtime device). The reaching comparisons run it on the
Cython target, whose floating point is the standalone build's: with exploration off the liquid is
deterministic, so the two engines' trials agree spike for spike; the arm differs only by its
integrator (rk4 every step against solve_ivp every period). The reward and Fig 17 comparisons
(deterministic inputs, agreement to 1e-9) run their runtime side on the numpy target: what they
compare is the coupling (Python operations against Brian2 code), and on Cython their 34 code
objects, which no other test compiles, cost about 1.5 min of a cold cache's CPU time.
"""

import dataclasses

import brian2
import numpy as np
import pytest
from brian2 import Network, NetworkOperation, NeuronGroup, StateMonitor, ms

from analysis.experiments.reaching import (SIZES, ReachingExperiment, quick_config,
                                           reaching_experiment, train_and_follow)
from circuits.distance import distance_training_signals
from circuits.reaching import build_reaching_circuit, start_state
from spiking_obs.engine import StandaloneBuild, check_engine, coupling, network_operations
from spiking_obs.errors import ConfigError, EngineError
from spiking_obs.motor.trajectories import TrainingBlock
from spiking_obs.runtime import rng_for, set_target

IDEAL = np.zeros((4, 4))          # the gating of a trained policy: the arm really moves
for _feature, _actor in ((0, 3), (1, 2), (2, 0), (3, 1)):
    IDEAL[_feature, _actor] = 2.0
    IDEAL[_feature ^ 1, _actor] = -2.0
POINTS = np.array([(0.0, 1.0), (0.3, 1.2), (-0.1, 1.3)])


def _config():
    training = quick_config()
    return dataclasses.replace(training, rules=dataclasses.replace(training.rules,
                                                                   follow_timeout=0.6))


def _readout(n):
    """A fixed (random, unfitted) distance readout: the trial needs no distance training."""
    rng = np.random.default_rng(4)
    return rng.normal(0.0, 0.03, (n, 2)), np.array([0.1, -0.05])


def test_seam_and_refusals():
    assert check_engine(None) == "runtime"
    with pytest.raises(ConfigError, match="engine"):
        check_engine("gpu")
    with pytest.raises(EngineError, match="no coupling for engine 'standalone'"):
        coupling("no-such-circuit", "standalone")
    with pytest.raises(ConfigError, match="--engine standalone"):
        set_target("cpp_standalone")
    with StandaloneBuild("test-refusal") as build:
        group = NeuronGroup(1, "v : 1", name="test_refusal_group")
        op = NetworkOperation(lambda: None, dt=1 * ms, name="test_refusal_op")
        assert network_operations([group, op]) == ["test_refusal_op"]
        with pytest.raises(EngineError, match="test_refusal_op.*drop them silently"):
            build.build(Network(group, op), 10 * ms)
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"


@pytest.mark.cython
def test_one_trial_agrees_with_the_runtime_engine():
    """Fixed readout and policy, exploration off: the hand path, the actors' outputs, the torque
    and the trial's bookkeeping of the two engines agree; then training trials run and learn."""
    config = _config()
    circuit = build_reaching_circuit(config.circuit, seed=0)
    actors = StateMonitor(circuit.actor_critic.actor, "output", record=True,
                          clock=circuit.clock, when="start", order=1, name="test_actor_monitor")
    runtime = ReachingExperiment(config, circuit=circuit, monitors=[actors])
    weights, bias = _readout(runtime.distance.n_neurons)
    runtime._install_readout(weights, bias)
    runtime.set_actor_weights(IDEAL)
    ref = runtime.follow(POINTS)
    ref_out = np.asarray(actors.output).T
    ref_tau = runtime.bridge.history()["tau"]
    del runtime, circuit, actors    # alive, they would rename the build's code objects
    with reaching_experiment(config, seed=0, engine="standalone") as exp:
        assert exp.build.timings["build_s"] > 0
        exp._install_readout(weights, bias)
        exp.set_actor_weights(IDEAL)
        got = exp.follow(POINTS)
        out, tau = exp.loop.actor_outputs(), exp.loop.torques()
        assert len(got["hand"]) == len(ref["hand"]) > 50
        assert np.max(np.hypot(*(got["hand"] - ref["hand"]).T)) <= 1e-6
        assert np.array_equal(out, ref_out)
        assert ref_out.any()                               # the actors acted
        assert np.max(np.abs(tau[:len(ref_tau)] - ref_tau)) <= 1e-5
        assert np.array_equal(got["target"], ref["target"])
        assert got["timeouts"] == ref["timeouts"]
        assert got["block_lengths"] == ref["block_lengths"]
        # training trials: exploration draws differ between engines (statistics, not spikes)
        block = TrainingBlock(index=1, start=np.array(POINTS[0]), targets=POINTS[1:2])
        before = exp.circuit.critic_weights
        results = [exp.run_trial(block) for _ in range(3)]
        assert len(exp.movement.path) >= exp.config.settle_periods
        assert not np.array_equal(exp.circuit.critic_weights, before)   # TD learned, carried
        assert isinstance(results[0], bool)
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"


def _force_reaches(policy, force, n):
    """``policy.reach`` (the runtime :class:`LearnedPolicy` or the standalone experiment) from
    the module's first point to its second, under ``force`` and under none."""
    return [policy.reach(POINTS[0], POINTS[1], f, n) for f in (force, None)]


def _numpy_force_reach(circuit, force, n):
    """The reach with the actors silent, in NumPy: the arm (solve_ivp over each period) under
    the force's field of the primitives (HigherOrderForce.torque) and the force law's hand
    damper, from rest at the first point; the states and the torques, one a control period."""
    arm, cfg = circuit.arm, circuit.config
    onset, dt = cfg.settle_periods, cfg.control_period_s
    y = start_state(circuit, POINTS[0])
    states, torques = [y], []
    for j in range(onset + n):
        jac = arm.jacobian(y[:2])
        tau = -cfg.endpoint_damping * jac.T @ (jac @ y[2:])
        if j >= onset:
            tau = force.torque(circuit.primitives, y[:2], (j - onset) * dt, tau)
        torques.append(tau)
        y = arm.step(y, tau, dt)
        states.append(y)
    return np.array(states), np.array(torques)


@pytest.mark.cython
def test_a_reach_under_a_force_agrees_with_the_runtime_engine():
    """LearnedPolicy.reach's fixed-length reach under a higher-order force (the runtime
    DemonstratingController) and StandaloneReachingExperiment.reach, with the same fixed readout
    and policy, exploration off (no random draw matters): the same states. The force bends the
    reach; no force (None, F0 = 0) is the standalone engine's own follow() of the target over
    every period that ran; with the actors silent the torque is the force's field of the
    primitives and the hand damper evaluated in NumPy at the loop's postures, and the reach the
    NumPy arm's; a recorded profile of the same force gives the same reach."""
    from analysis.experiments.demonstrations import LearnedPolicy
    from spiking_obs.motor.force import ForceProfile, HigherOrderForce

    config, n = _config(), 60
    force = HigherOrderForce(12.0, 3.0, "left")
    runtime = ReachingExperiment(config, seed=0)
    weights, bias = _readout(runtime.distance.n_neurons)
    runtime._install_readout(weights, bias)
    runtime.set_actor_weights(IDEAL)
    ref = _force_reaches(LearnedPolicy(runtime), force, n)
    del runtime
    with reaching_experiment(config, seed=0, engine="standalone") as exp:
        exp._install_readout(weights, bias)
        exp.set_actor_weights(IDEAL)
        got = _force_reaches(exp, force, n)
        zero = exp.reach(POINTS[0], POINTS[1], HigherOrderForce(0.0, 3.0, "left"), n)
        followed = exp.follow([POINTS[1]], POINTS[0])["hand"][exp.config.settle_periods:]
        profile = ForceProfile(force.magnitude(0.01 * np.arange(n + 1)), "left")
        recorded = exp.reach(POINTS[0], POINTS[1], profile, n)
        exp.set_actor_weights(np.zeros((4, 4)))
        silent = exp.reach(POINTS[0], POINTS[1], HigherOrderForce(20.0, 2.0, "up"), n)
        silent_states, silent_tau = exp.loop.arm_states(), exp.loop.torques()
        numpy_states, numpy_tau = _numpy_force_reach(exp.circuit, HigherOrderForce(
            20.0, 2.0, "up"), n)
    for (t, states, hand), (ref_t, ref_states, ref_hand) in zip(got, ref):
        assert states.shape == ref_states.shape == (n + 1, 4)
        assert np.array_equal(t, ref_t) and np.max(np.abs(states - ref_states)) <= 1e-6
        assert np.max(np.hypot(*(hand - ref_hand).T)) <= 1e-6
    assert np.max(np.hypot(*(got[0][2] - got[1][2]).T)) > 0.05           # the force bends it
    assert np.array_equal(zero[1], got[1][1])
    m = min(len(followed), n + 1)
    assert m > 30 and np.array_equal(followed[:m], got[1][2][:m])
    assert np.max(np.abs(recorded[1] - got[0][1])) <= 1e-9
    assert np.max(np.abs(silent_tau - numpy_tau)) <= 1e-6
    assert np.max(np.abs(silent_tau[exp.config.settle_periods:])) > 1.0   # the force acted
    assert np.max(np.abs(silent_states - numpy_states)) <= 1e-6
    assert np.ptp(silent[2][:, 1]) > 0.05                                 # pushed up


@pytest.mark.cython
def test_distance_liquid_agrees_with_the_runtime_engine():
    """fig15's runs (the distance mode: hand and target signals into the liquid, arm frozen):
    the liquid has no noise, so the same signals give the same liquid states and, with a readout
    installed, the same output of the Brian2 readout units on both engines, also for a replay
    that follows a distance run (the standalone run plays that run's signals again first)."""
    config = _config()
    hand, target = distance_training_signals(0.8, np.random.default_rng(3), period=0.01)
    n = 50                              # a distance run on the first 0.5 s, the replay on the rest
    runtime = ReachingExperiment(config, seed=0)
    weights, bias = _readout(runtime.distance.n_neurons)
    runtime._install_readout(weights, bias)
    ref_first = runtime._distance_states(hand[:n], target[:n])
    ref_online = runtime.replay_distance(hand[n:], target[n:])   # continues from that run's state
    ref_states = np.array(runtime.controller.states)
    del runtime
    with reaching_experiment(config, seed=0, engine="standalone") as exp:
        exp._install_readout(weights, bias)
        first = exp._distance_states(hand[:n], target[:n])
        online = exp.replay_distance(hand[n:], target[n:])      # plays the first run again first
        states = np.asarray(exp.loop.states.trace).T[n:len(hand)]
    assert np.max(np.abs(first - ref_first)) <= 1e-9
    assert online.shape == ref_online.shape == (len(hand) - n, 2)
    assert states.shape == ref_states.shape and ref_states.max() > 0.5     # the liquid fired
    assert np.max(np.abs(states - ref_states)) <= 1e-9
    assert np.max(np.abs(online - ref_online)) <= 1e-9
    assert np.ptp(ref_online[:, 0]) > 0.05                                # the readout moved


def test_quick_fig16_on_the_standalone_engine():
    """fig16's experiment → summarize → plot on the standalone engine, at a reduced size (2 s of
    distance training, at most 6 training trials): every stage runs as Brian2 code."""
    from analysis.figures import fig16

    sizes = dataclasses.replace(SIZES.quick, training=dataclasses.replace(
        quick_config(), distance_training=2.0, max_trials=6))
    result = train_and_follow(0, sizes, engine="standalone")
    metrics = fig16.summarize(result)
    assert result["experiment"].engine == "standalone"
    assert result["report"].trials == 6
    assert metrics["n_trajectories"] == 4
    assert np.isfinite(metrics["error_mean_pct"])
    assert result["policy"]["actor_weights"].shape == (4, 4)
    assert metrics["follow_simulated_s"] > 0
    fig16.plot(result, metrics)
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"


def test_cli_engine_options(tmp_path, capsys):
    """Unsupported engines and cpp_standalone as a target are refused in one line (exit 2)."""
    from spiking_obs.runner.cli import main

    for argv in (["reproduce", "fig12", "--engine", "standalone", "--out", str(tmp_path)],
                 ["sweep", "fig12", "--engine", "standalone", "--out", str(tmp_path)]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "fig12" in err[0] and "standalone" in err[0]
    assert main(["reproduce", "fig16", "--target", "cpp_standalone", "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--engine standalone" in err[0]
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for fig in ("fig11", "fig15", "fig16", "fig17"):
        assert "[engine: runtime, standalone]" in next(l for l in out.splitlines()
                                                      if l.startswith(fig))
    assert "[engine: runtime only]" in next(l for l in out.splitlines() if l.startswith("fig12"))
    for fig in ("fig18", "fig19", "fig20"):      # the policy's reaches and the executions
        assert ("[engine: runtime, standalone (standalone: the trained policy's reaches; the "
                "executions on the agent;") in next(l for l in out.splitlines()
                                                    if l.startswith(fig))


def _deterministic_reward_config():
    """Events drive their inputs at every step (rate · dt = 2 > rand()), nothing fires between
    events, and the actors decide on ``u > θ`` (temperature ~0): no random draw matters."""
    from brian2 import Hz

    from circuits.reward import RewardConfig

    return dataclasses.replace(RewardConfig(), event_rate=20000 * Hz, baseline_rate=0 * Hz,
                               input_weight=0.5 * brian2.nA, actor_temperature=1e-9,
                               critic_learning_rate=0.18)


def test_reward_trials_agree_with_the_runtime_engine():
    """fig11's trial logic as Brian2 code: with deterministic inputs three learning trials give
    the runtime engine's per-block history (features, P, δ, rewards, outputs, the actors'
    drive, probability and actions) and its learned weights."""
    from brian2 import SpikeMonitor

    from circuits.reward import TrialConfig, build_reward_pathway
    from circuits.reward_loop import build_reward_loop

    config, trial = _deterministic_reward_config(), TrialConfig(n_blocks=5)
    trials = [trial.trial() for _ in range(3)]
    actor_w = np.array([[1.0, 0.0, 0.0, 0.6], [0.0, 1.0, 0.0, 0.6], [0.0, 0.0, 1.0, 0.6]])
    pathway = build_reward_pathway(config, rng=0)
    pathway.set_weights(actor=actor_w)       # actors that act on some blocks, not on others
    net = Network(pathway.objects, name="fig11_network")
    net.run(pathway.queue(trials), namespace={})
    ref, ref_critic, ref_actor = pathway.history, pathway.critic_weights, pathway.actor_weights
    del pathway, net
    with StandaloneBuild(f"reward-{config.n_events * config.column.size}") as build:
        pathway = build_reward_pathway(config, rng=0)
        pathway.set_weights(actor=actor_w)
        loop = build_reward_loop(pathway, slots=15)         # fig11's build (256 slots)
        monitor = SpikeMonitor(pathway.substrate.neurons, name="reward_column_spikes")
        build.build(Network(*loop.objects, monitor, name="fig11_network"),
                    loop.duration(loop.slots))
        build.run(loop.run_args(trials, seed=1))
        got = loop.history(15, 5)
        critic, actor = pathway.critic_weights, pathway.actor_weights
    assert set(got) == set(ref) - {"learned"}
    for key, values in got.items():
        assert values.shape == ref[key].shape, key
        assert np.allclose(values, ref[key], rtol=0, atol=1e-9), key
    assert ref["reward"][:, 3].min() == 1.0 and ref["prediction"][-1, 2, 0] > 0.05  # it learned
    assert ref["actions"].any() and not ref["actions"].all()
    assert np.allclose(critic, ref_critic, rtol=0, atol=1e-9)
    assert np.allclose(actor, ref_actor, rtol=0, atol=1e-9)
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"


def test_small_fig11_on_the_standalone_engine():
    """fig11's experiment → summarize → plot on the standalone engine at a reduced size (one
    seed, 3 calibration blocks, 4 training trials): the calibration, training and probe runs of
    one build, the readout fitted and the weights carried between them."""
    from analysis.experiments.reward import SIZES as REWARD_SIZES
    from analysis.experiments.reward import train_critics
    from analysis.figures import fig11

    sizes = dataclasses.replace(REWARD_SIZES.quick, n_trials=4, snapshots=(1, 2, 3, 4),
                                calibration_blocks=5)
    result = train_critics(0, sizes, engine="standalone")
    run = result["runs"][0]
    assert run["output"].shape == (4, sizes.n_blocks)
    assert np.all(run["readout_r2"] > 0.9)                  # the calibration fit the columns
    assert run["reward"][:, 3].min() == 1.0 and run["probe_reward"][3] == 1.0
    assert run["prediction"][-1, 2] > run["prediction"][0, 2]          # the critic learned
    assert run["omit_delta"][3] < 0 and run["omit_delta"][3] < run["probe_delta"][3]   # the dip
    assert len(run["raster_i"]) > 0 and run["raster_t"].max() < 0.5
    metrics = fig11.summarize(result)
    assert np.isfinite(metrics["omission_delta_at_reward"]["mean"])
    fig11.plot(result)
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"


def _deterministic_fig17_configs():
    """Every Poisson input of the Fig 17 rig either fires at every step (rate · dt ≥ 1 > rand())
    or never (rate 0), the liquids have no noise: no random draw matters, on either engine."""
    from brian2 import Hz, nA

    from circuits.dorsal import DorsalConfig
    from circuits.higher_order import HigherOrderConfig
    from spiking_obs.substrate.encoders import GridInputConfig

    config = HigherOrderConfig(start_rate=20000 * Hz, base_rate=0 * Hz, label_rate=20000 * Hz,
                               input_weight=0.1 * nA)
    dorsal = DorsalConfig(grid=GridInputConfig(bounds=((-1.2, 1.2), (0.3, 1.8)),
                                               rate_in=20000 * Hz, rate_out=0 * Hz),
                          input_weight=0.4 * nA)
    return config, dorsal


def _fig17_forced(rig):
    """A teacher-forced trial: its ``(states, traces)`` and the readout fitted on it."""
    from circuits.higher_order import attractor_target, fit_attractor_readout
    from spiking_obs.motor.force import HigherOrderForce

    _, st, tr = rig.run_trial(HigherOrderForce(15.0, 4.5, rig.config.direction), closed=False,
                              object_label=1)
    return st, tr, fit_attractor_readout([st["attractor"]],
                                         [attractor_target(tr["teacher"], 4.5, rig.config)])


def _fig17_free(rig, readout):
    """A free-running trial with ``readout`` installed (potentials from a keyed generator): the
    liquid states from this trial's spikes alone and the unit's traces."""
    from spiking_obs.motor.force import HigherOrderForce

    rig.set_readout(readout)
    t0, _, tr = rig.run_trial(HigherOrderForce(16.0, 6.0, rig.config.direction), closed=True,
                              object_label=2, reset_rng=rng_for(0, "test", "free"))
    return {name: _this_trial(rig.spikes, rig.circuit.substrate[name], t0, rig.trial)
            for name in ("attractor", "planner")}, tr


def _fig17_watch(rig):
    """The dorsal stream watching a hand that crosses nine cells of its grid: its states."""
    hand = np.linspace((-1.1, 0.4), (1.1, 1.7), rig.n)
    t0, _, _ = rig.run_trial(None, closed=True, watch=(None, hand))
    return {"dorsal": _this_trial(rig.dspikes, rig.dorsal.liquid, t0, rig.trial)}, {}


def _this_trial(monitor, handle, t0, trial):
    """Liquid states from the spikes of one trial alone."""
    from spiking_obs.substrate.readouts import liquid_states

    i, t = handle.spikes(monitor)
    sel = np.asarray(t >= t0)
    assert sel.any()
    return liquid_states(i[sel], t[sel], handle.size, t0 + trial, t_start=t0)[1]


def _agree(got, ref):
    (st, tr), (ref_st, ref_tr) = got, ref
    assert set(st) == set(ref_st) and set(tr) == set(ref_tr)
    for name in st:
        assert st[name].shape == ref_st[name].shape == (30, 125), name
        assert np.max(np.abs(st[name] - ref_st[name])) <= 1e-9, name
    for key in tr:
        assert np.max(np.abs(tr[key] - ref_tr[key])) <= 1e-9, key


def test_fig17_trials_agree_with_the_runtime_engine():
    """Fig 17's rigs with deterministic inputs, on both engines: a teacher-forced trial, a
    free-running trial with the readout fitted on it installed, and the dorsal stream watching a
    hand path give the same liquid states and readout unit traces (the potentials, rates,
    teacher, readout weights and the watched grid rates all reach the C++ program through
    run_args). The runtime engine carries refractoriness and spikes in flight from one trial
    into the next (a standalone run starts from the built state), so each of its trials
    compared here is the first of a fresh rig. The builds are the small fig17 test's."""
    from analysis.experiments.higher_order import Rig
    from analysis.experiments.higher_order_standalone import StandaloneRig

    config, dorsal = _deterministic_fig17_configs()
    rig = Rig(0, 0.3, config, dorsal_config=False)
    *ref_forced, ref_readout = _fig17_forced(rig)
    del rig                              # alive, it would rename the build's code objects
    rig = Rig(0, 0.3, config, dorsal_config=False)
    ref_free = _fig17_free(rig, ref_readout)
    del rig
    rig = Rig(0, 0.3, config=False, dorsal_config=dorsal)
    ref_watch = _fig17_watch(rig)
    del rig
    with StandaloneRig(0, 0.3, config, dorsal_config=False) as rig:
        *forced, readout = _fig17_forced(rig)
        free = _fig17_free(rig, readout)
        assert rig.build.timings["runs"] == 2
    with StandaloneRig(0, 0.3, config=False, dorsal_config=dorsal) as rig:
        watch = _fig17_watch(rig)
    _agree(forced, ref_forced)
    assert np.max(np.abs(readout.weights - ref_readout.weights)) <= 1e-9
    _agree(free, ref_free)
    _agree(watch, ref_watch)
    states, traces = ref_free
    assert not np.allclose(ref_forced[0]["attractor"], states["attractor"])
    assert np.ptp(traces["out"]) > 0.05 and traces["drive"][-1] != traces["teacher"][-1]
    dorsal_states = ref_watch[0]["dorsal"]
    assert dorsal_states.mean() > 0.05 and np.ptp(dorsal_states.mean(1)) > 0.05   # it watched
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"


def test_small_fig17_on_the_standalone_engine():
    """fig17's experiment → summarize → plot on the standalone engine at a reduced size (0.3 s
    trials, one training start under every label, one held-out start, four demonstrations for
    each readout): the two builds (the circuit, the dorsal stream) run every stage, and the
    metrics are fig17's contract."""
    from analysis.experiments.higher_order import HigherOrderSizes, simulate
    from analysis.figures import fig17

    from test_fig17 import CONTRACT, PLANNER_CONTROLS   # fig17's contract (tests/integration)

    sizes = HigherOrderSizes(trial_s=0.3, train_f0=(10.0,), train_decay=(3.0,),
                             test=((9.0, 3.0),), n_demos=4, n_dorsal_demos=4, n_test_demos=2,
                             n_guesses=1)
    result = simulate(0, sizes, engine="standalone")
    metrics = fig17.summarize(result)
    assert set(CONTRACT) <= set(metrics) and set(PLANNER_CONTROLS) <= set(metrics)
    assert metrics["readout_nrmse"] < 0.5          # the fitted readout follows the teacher
    assert result["free"].shape == result["desired"].shape == (1, 3)
    assert len(result["rows"]) == 4 and result["rows"][0][1].shape == (30, 125)
    assert all(10.0 < metrics["liquid_rate_hz"][k] < 100.0
               for k in ("attractor", "planner", "dorsal"))   # every liquid ran and fired
    assert result["dorsal_estimate"].shape == (4, 2)     # every demonstration, cross-validated
    fig17.plot(result)
    assert type(brian2.get_device()).__name__ == "RuntimeDevice"

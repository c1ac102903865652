"""Real-time factor of the whole agent, closed loop (every pathway, the arm through the bridge).

Builds :func:`circuits.agent.build_agent` at the paper's sizes (or ``--quick``), gives it a fixed
readout and policy that move the arm (the benchmark measures cost, not skill), and times

* the **cold compile**: the build and first ``run()`` with an empty private Cython cache
  (``--cold``; otherwise the shared cache, and the number is the warm start-up);
* the **RTF** of ``--seconds`` of closed-loop execution (the arm moves) and of covert observation
  (the arm frozen, the internal copy moves) once everything is compiled (simulated seconds per
  wall second, the ``run()`` call's start-up included; "steady" leaves out that start-up,
  timed as a one-step run just before), and the process CPU time (less moved by other jobs);
* then, in a **separate** run per mode, Brian2's profile's top entries: profiling times every
  object at every step (two clock reads each), which slows the run by 15–35 %, so the timed run
  is not profiled;
* with ``--trained``, the same RTFs, in the same process right after, of the agent carrying its
  trained parts (:func:`analysis.experiments.agent.trained_agent`: Fig 16's policy and the
  attractor readout of Figs 18–20, trained first if this process has not; with ``--quick`` the
  quick policy, ~25 s of training in all). That agent is a different size (the policy's distance
  liquid, the attractor's 5 × 5 × 5 liquids), so a third row times that same network unloaded
  (the fixed policy above, the attractor's readout zero): trained against unloaded is the cost
  of carrying the trained parts, unloaded against untrained the cost of the larger sizes.

``run()`` is timed inside :func:`spiking_obs.runtime.frozen_gc`, as the package's experiments
run it (``--no-frozen-gc``: without, i.e. with Brian2's full ``gc.collect()`` at every start).

``--engine standalone`` or ``both`` times instead Figs 19/20's executions (issue 22): the same
fixed-length reaches (``settle`` + 150 control periods each, with a higher-order force, the
attractor live) on the rig of :func:`analysis.experiments.agent.agent_rig` (``--trained``: the
trained agent; else the untrained agent of the size with the fixed policy above), timed
reach by reach on the runtime engine (``AgentRig.reach``) and on the standalone engine
(``StandaloneAgentRig.reach``: one ``device.run`` each), interleaved, in the same process, with
the standalone build's seconds (``--cold``: an empty private project directory) and the ratio
beside the issue's target (agent RTF >= 8 on standalone), then the same reaches as covert
rehearsals (``AgentRig.observe`` / ``StandaloneAgentRig.observe``: the executing plant still,
the internal copy moving; on the standalone engine the build's arm is the copy).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_agent.py [--target cython|numpy] [--cold]
        [--seconds S] [--repeats N] [--profile-seconds S] [--quick]
        [--modes execute observe] [--top N] [--no-frozen-gc] [--trained]
        [--engine runtime|standalone|both]

Run it against another checkout with ``PYTHONPATH=<checkout>`` (it uses only ``build_agent``,
``execute``, ``observe`` and ``finish``), back to back on the same machine, and compare ratios:
on a shared machine the load moves every absolute number.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time

import numpy as np


def _load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def _timed_run(net, duration, frozen: bool) -> tuple[float, float]:
    """Wall and process CPU time (s) of ``net.run(duration)``; ``frozen``: inside
    :func:`spiking_obs.runtime.frozen_gc`, as the package's experiments run."""
    from spiking_obs.runtime import frozen_gc

    with frozen_gc() if frozen else contextlib.nullcontext():
        t0, c0 = time.perf_counter(), time.process_time()
        net.run(duration, namespace={})
        return time.perf_counter() - t0, time.process_time() - c0


def _size(agent) -> tuple[int, int, int]:
    """(Brian2 objects, neurons in NeuronGroups, synapses)."""
    from brian2 import NeuronGroup, Synapses

    objs = agent.objects
    neurons = sum(len(o) for o in objs if isinstance(o, NeuronGroup))
    synapses = sum(len(o) for o in objs if isinstance(o, Synapses))
    return len(objs), neurons, synapses


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="cython", choices=("cython", "numpy"))
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--cold", action="store_true",
                        help="compile into an empty private cache (times the cold compile)")
    parser.add_argument("--quick", action="store_true", help="the test suite's small sizes")
    parser.add_argument("--modes", nargs="+", default=["execute", "observe"],
                        choices=("execute", "observe"))
    parser.add_argument("--top", type=int, default=12)
    parser.add_argument("--repeats", type=int, default=1,
                        help="timed runs per mode (each --seconds long)")
    parser.add_argument("--profile-seconds", type=float, default=2.0,
                        help="simulated seconds of the separate profiled run per mode (0: none)")
    parser.add_argument("--no-frozen-gc", dest="frozen_gc", action="store_false",
                        help="time run() without spiking_obs.runtime.frozen_gc (its full "
                             "gc.collect() at every start)")
    parser.add_argument("--trained", action="store_true",
                        help="then time the agent with its trained parts too (trains them "
                             "first: Fig 16's policy, the attractor; use with --quick)")
    parser.add_argument("--engine", default="runtime", choices=("runtime", "standalone", "both"),
                        help="runtime: the untrained agent's modes (above); standalone, both: "
                             "Figs 19/20's executions on both engines (the RTF ratio)")
    args = parser.parse_args(argv)
    if args.engine != "runtime":
        from benchmarks.bench_agent_engines import bench_engines

        bench_engines(args)
        return

    from brian2 import prefs

    from circuits.agent import AgentConfig, build_agent

    prefs.codegen.target = args.target
    if args.cold:
        prefs.codegen.runtime.cython.cache_dir = tempfile.mkdtemp(prefix="bench_agent_cython_")
    config = AgentConfig.quick() if args.quick else AgentConfig()
    print(f"load average at start: {_load()}")
    t0 = time.perf_counter()
    agent = build_agent(config, rng=0)
    _fixed_policy(agent)
    _bench(agent, time.perf_counter() - t0, "untrained", args)
    if args.trained:
        from analysis.experiments.agent import trained_agent

        from analysis.experiments.attractor import ATTRACTOR_SIZES, trained_attractor
        from analysis.experiments.demonstrations import trained_policy
        from circuits.observation import ObservationConfig

        t0 = time.perf_counter()     # the training (as trained_agent would do it), timed apart
        trained_policy(0, args.quick)
        trained_attractor(0, ObservationConfig(),
                          ATTRACTOR_SIZES.quick if args.quick else ATTRACTOR_SIZES.paper)
        print(f"[trained] policy and attractor trained in {time.perf_counter() - t0:.1f} s")
        for label, on in (("trained size, unloaded", False), ("trained", True)):
            t0 = time.perf_counter()     # from the store: built (and loaded)
            agent = trained_agent(0, args.quick, policy=on, attractor=on)
            if not on:
                _fixed_policy(agent)
            _bench(agent, time.perf_counter() - t0, label, args)


def _fixed_policy(agent) -> None:
    """A fixed readout and policy that move the arm (+x): the untrained agent's."""
    from circuits.reaching import BIAS_FEATURE, PRIMITIVES

    circuit = agent.reaching
    n = circuit.distance.n_neurons
    w = np.random.default_rng(0).normal(0.0, 0.01, size=(n, 2))
    circuit.distance.set_weights(w, np.array([0.25, 0.15]))
    actors = circuit.actor_critic.actor_matrix
    actors[:] = 0.0
    actors[BIAS_FEATURE, PRIMITIVES.index("right")] = 1.0
    circuit.actor_critic.set_weights(actor=actors)


def _bench(agent, build_s: float, label: str, args) -> None:
    """Compile (first run), then time each mode of ``agent`` (``label``: which agent)."""
    from brian2 import Network, ms, profiling_summary, second

    net = Network(agent.objects, name=f"bench_agent_{label.replace(' ', '_').replace(',', '')}"
                                      f"_network")
    agent.execute((0.0, 1.1), [(0.3, 1.2)])
    t0 = time.perf_counter()
    net.run(20 * ms, namespace={})
    first_s = time.perf_counter() - t0
    agent.finish()
    n_obj, n_neurons, n_syn = _size(agent)
    print(f"[{label}] target {args.target}, {'quick' if args.quick else 'paper'} sizes, {n_obj} "
          f"Brian2 objects, {n_neurons} neurons in NeuronGroups, {n_syn} synapses")
    print(f"[{label}] build {build_s:.1f} s + first run (20 ms) {first_s:.1f} s = "
          f"{build_s + first_s:.1f} s{' (cold compile: both compile)' if args.cold else ''}")
    for mode in args.modes:
        for _ in range(args.repeats):
            getattr(agent, mode)((0.0, 1.1), [(0.3, 1.2)])
            start, _ = _timed_run(net, 0.1 * ms, args.frozen_gc)   # one step: run()'s start-up
            load = _load()
            wall, cpu = _timed_run(net, args.seconds * second, args.frozen_gc)
            agent.finish()
            print(f"[{label}] {mode}: {args.seconds:g} s simulated in {wall:.2f} s wall: "
                  f"RTF {args.seconds / wall:.2f}, steady {args.seconds / (wall - start):.2f} "
                  f"(run() start-up {start:.2f} s; CPU time {cpu:.2f} s: RTF "
                  f"{args.seconds / cpu:.2f}; load average {load} -> {_load()})")
        if args.profile_seconds > 0:
            # profiling times every object (two clock reads each per step): a separate run, so
            # that it does not slow the timed one
            getattr(agent, mode)((0.0, 1.1), [(0.3, 1.2)])
            t0 = time.perf_counter()
            net.run(args.profile_seconds * second, namespace={}, profile=True)
            wall = time.perf_counter() - t0
            agent.finish()
            print(f"[{label}] {mode}, profiled ({args.profile_seconds:g} s simulated, RTF "
                  f"{args.profile_seconds / wall:.2f} with profiling):")
            print(profiling_summary(net, show=args.top))


if __name__ == "__main__":
    main()

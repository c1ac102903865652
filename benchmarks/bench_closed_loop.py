"""Real-time factor of the closed reaching loop (distance LSM + actors + critic + arm via ArmBridge).

Builds the reaching network of :mod:`circuits.reaching` at its default size (200-neuron liquid),
trains the distance readout briefly, sets a policy, and times ``follow`` on a few trajectories:
simulated seconds per wall second (RTF), with the arm stepped by ``solve_ivp`` every 10 ms.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_closed_loop.py [--target cython|numpy]
        [--trajectories N] [--compare-bridge] [--floor]

Prints the RTF (timed without profiling) beside the targets (RTF >= 5, the bridge <= 15 % of the
profile), the load average (the machine may be shared: compare runs by ratio, on the same machine
state), and Brian2's ``profiling_summary`` of the last trajectory followed once more with
profiling on, as µs per 0.1 ms step per object, with the part of the wall time that no object
accounts for (Brian2's scheduling loop, the profiler's timer calls and ``run()``'s setup).
``--compare-bridge`` also times the arm bridge alone on the distance liquid in its two forms: a
network operation called every 0.1 ms step that acts every 100th (``defaultclock`` and a step
counter), against one on a 10 ms clock of its own. ``--floor`` times the distance liquid alone
(one clock) and with an empty operation on a 10 ms clock: what the loop costs without the arm,
the actor-critic and the readout. The first Cython run compiles (~1–2 min, cached afterwards);
the timing excludes the warm-up run.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

TARGET_RTF = 5.0
TARGET_BRIDGE_SHARE = 15.0   # % of the objects' time in Brian2's profiling summary


def _time_runs(net, seconds: float, repeats: int) -> tuple[float, float]:
    """Median wall and process CPU seconds of ``repeats`` runs of ``seconds`` each."""
    from brian2 import second

    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        net.run(seconds * second, namespace={})
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu))


def compare_bridge(seconds: float = 3.0, repeats: int = 3) -> None:
    """Time the bridge's two forms on the same liquid (arm frozen, zero torque); print µs/step."""
    from brian2 import Clock, Network, defaultclock, ms, second

    from circuits.distance import DistanceConfig, build_distance_circuit
    from spiking_obs.motor.coupling import ArmBridge
    from spiking_obs.motor.arm import TwoLinkArm

    circuit = build_distance_circuit(DistanceConfig(), rng=0)
    write = [lambda t, y: circuit.set_positions((0.0, 1.0), (0.2, 1.2))]
    zero = lambda t, y: np.zeros(2)  # noqa: E731
    variants = {   # a fresh bridge per run (a simulated object cannot be added again)
        "every step (defaultclock, counter)": lambda: ArmBridge(
            TwoLinkArm(), torque=zero, outputs=write, name="bench_bridge_step"),
        "own 10 ms clock": lambda: ArmBridge(
            TwoLinkArm(), torque=zero, outputs=write,
            clock=Clock(dt=10 * ms, name="bench_bridge_clock"), name="bench_bridge_clocked"),
    }
    net = Network(*circuit.objects, name="bench_bridge_network")
    times = {k: [] for k in variants}
    for rep in range(repeats + 1):           # the first round is the warm-up (compilation)
        for k, make in variants.items():
            bridge = make()
            net.add(bridge.operation)
            t0, c0 = time.perf_counter(), time.process_time()
            net.run((0.1 if rep == 0 else seconds) * second, namespace={})
            if rep:
                times[k].append((time.perf_counter() - t0, time.process_time() - c0))
            net.remove(bridge.operation)
    steps = seconds / float(defaultclock.dt / second)
    for k, ts in times.items():
        wall, cpu = np.median(ts, axis=0)
        print(f"bridge {k}: {1e6 * wall / steps:.1f} us per step (CPU time {1e6 * cpu / steps:.1f};"
              f" median of {repeats})")


def loop_floor(seconds: float = 2.0, repeats: int = 3) -> None:
    """Time the distance liquid alone, then with an empty operation on a second (10 ms) clock."""
    from brian2 import Clock, Network, NetworkOperation, defaultclock, ms, second

    from circuits.distance import DistanceConfig, build_distance_circuit

    steps = seconds / float(defaultclock.dt / second)
    for label, extra in (("distance liquid alone (one clock)", ()),
                         ("+ an empty operation on a 10 ms clock", (NetworkOperation(
                             lambda: None, clock=Clock(dt=10 * ms, name="bench_floor_clock"),
                             name="bench_floor_op"),))):
        circuit = build_distance_circuit(DistanceConfig(), rng=0)
        circuit.set_positions((0.0, 1.0), (0.2, 1.2))
        for obj in (circuit.readout, circuit.readout_synapses):
            obj.active = False                # the liquid's own objects only
        net = Network(*circuit.objects, *extra, name="bench_floor_network")
        net.run(1 * ms, namespace={})         # warm-up (compilation)
        wall, cpu = _time_runs(net, seconds, repeats)
        print(f"floor: {label}: {1e6 * wall / steps:.1f} us per step, RTF {seconds / wall:.2f} "
              f"(CPU time: {1e6 * cpu / steps:.1f} us per step, RTF {seconds / cpu:.2f}; "
              f"median of {repeats})")


def print_profile(network, simulated_s: float, wall_s: float, show: int = 12) -> float:
    """Brian2's profile of the last run as µs per 0.1 ms step per object; returns the bridge's %."""
    info = [(name, float(t)) for name, t in network.profiling_info]
    total = sum(t for _, t in info)
    steps = simulated_s / 1e-4
    print(f"Brian2 profiling summary of the last trajectory ({simulated_s:.2f} s simulated)")
    for name, t in info[:show]:
        print(f"  {name:56s} {t:6.2f} s {100 * t / total:6.2f} % {1e6 * t / steps:6.2f} us/step")
    rest = wall_s - total
    print(f"  {'(not in the profile: loop, timer calls, run() setup)':56s} {rest:6.2f} s "
          f"{'':8s} {1e6 * rest / steps:6.2f} us/step")
    return 100 * sum(t for name, t in info if name == "reaching_arm") / total


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="cython", choices=("cython", "numpy"))
    parser.add_argument("--trajectories", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--compare-bridge", action="store_true")
    parser.add_argument("--floor", action="store_true")
    args = parser.parse_args(argv)

    import brian2

    from analysis.experiments.reaching import ReachingExperiment
    from circuits.reaching import ReachingConfig
    from spiking_obs.runtime import set_target
    from spiking_obs.motor.trajectories import random_test_trajectories

    set_target(args.target)
    brian2.defaultclock.dt = 0.1 * brian2.ms
    brian2.seed(args.seed)
    t0 = time.perf_counter()
    session = ReachingExperiment(ReachingConfig(distance_training=3.0), seed=args.seed)
    session.train_distance()  # also the warm-up (compilation)
    build = time.perf_counter() - t0
    ideal = np.zeros((4, 4))  # the gating a trained actor shows, so the arm really moves
    for feature, actor in ((0, 3), (1, 2), (2, 0), (3, 1)):
        ideal[feature, actor] = 2.0
        ideal[feature ^ 1, actor] = -2.0
    session.circuit.set_actor_weights(ideal)
    trajs = random_test_trajectories(args.trajectories, np.random.default_rng(args.seed))
    load = os.getloadavg()[0]
    sim0, wall0, cpu0 = session.simulated_s, session.wall_s, time.process_time()
    for tr in trajs:
        session.follow(tr)
    sim = session.simulated_s - sim0
    wall = session.wall_s - wall0
    cpu = time.process_time() - cpu0
    # the profile: the last trajectory once more, not timed above (profiling adds two timer calls
    # per object and step)
    sim_last, wall_last = session.simulated_s, session.wall_s
    session.follow(trajs[-1], profile=True)
    share = print_profile(session.network, session.simulated_s - sim_last,
                          session.wall_s - wall_last)
    n_obj = len(session.network.objects)
    print(f"target={args.target} neurons={session.distance.n_neurons} objects={n_obj} "
          f"build+warm-up={build:.1f} s load average={load:.2f} (before) "
          f"{os.getloadavg()[0]:.2f} (after)")
    print(f"closed loop: {sim:.2f} s simulated in {wall:.2f} s wall -> RTF {sim / wall:.2f} "
          f"({1e6 * wall / (sim / 1e-4):.1f} us per 0.1 ms step; process CPU time: RTF "
          f"{sim / cpu:.2f}); target RTF >= {TARGET_RTF:g}")
    print(f"bridge (reaching_arm): {share:.1f} % of the profile; target <= "
          f"{TARGET_BRIDGE_SHARE:g} %")
    if args.compare_bridge:
        compare_bridge()
    if args.floor:
        loop_floor()


if __name__ == "__main__":
    main()

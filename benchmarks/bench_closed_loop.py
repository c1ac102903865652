"""Real-time factor of the closed reaching loop on the runtime and the standalone engine.

Builds the reaching network of :mod:`circuits.reaching` at its default size (200-neuron liquid),
trains the distance readout briefly, sets a policy, and times ``follow`` on a few trajectories:
simulated seconds per wall second (RTF). ``--engine runtime`` (default): the arm stepped by
``solve_ivp`` every 10 ms from the ArmBridge network operation; ``--engine standalone``: the whole
loop as Brian2 code under ``cpp_standalone`` (:mod:`circuits.reaching_loop`), one
``device.run`` per trajectory, every run's start-up and result writing counted; ``--engine both``
runs both in one process (runtime first) and prints them side by side with their ratio.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_closed_loop.py [--engine runtime|standalone|both]
        [--target cython|numpy] [--trajectories N] [--compare-bridge] [--floor]

Prints the RTF in wall and in CPU time (this process and the compiled program; less affected by
other jobs on a shared machine), the bare distance liquid's RTF on each engine, the load average
(compare runs by ratio, on the same machine state), and for the standalone engine the cold build
(an empty project directory unless ``--standalone-dir``), the warm rebuild (the same directory,
a second build in the process), the per-trial overhead (``device.run`` minus its simulation
loop) and the loop's RTF alone, beside the targets of issue #22 (RTF >= 15 and >= 4x the
runtime engine, cold build <= 60 s, warm <= 5 s, overhead <= 0.1 s). For the runtime engine,
Brian2's ``profiling_summary`` of the last trajectory followed once more with profiling on
(``--no-profile``: skipped), as µs per 0.1 ms step per object, with the part of the wall time that
no object accounts for. ``--compare-bridge`` also times the arm bridge alone on the distance
liquid in its two forms (a counting operation on ``defaultclock`` against one on a 10 ms clock);
``--floor`` times the distance liquid alone and with an empty operation on a 10 ms clock. The
first Cython run compiles (~1–2 min, cached afterwards); the timing excludes the warm-up run.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

TARGET_RTF = 5.0
TARGET_BRIDGE_SHARE = 15.0   # % of the objects' time in Brian2's profiling summary
# the standalone engine (issue #22): RTF, ratio to the runtime engine, builds, per-trial overhead
TARGET_STANDALONE_RTF = 15.0
TARGET_RATIO = 4.0
TARGET_COLD_BUILD = 60.0
TARGET_WARM_BUILD = 5.0
TARGET_OVERHEAD = 0.1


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


def _bare_liquid():
    """The distance liquid at its default size with its readout off (the liquid's own objects)."""
    from circuits.distance import DistanceConfig, build_distance_circuit

    circuit = build_distance_circuit(DistanceConfig(), rng=0)
    circuit.set_positions((0.0, 1.0), (0.2, 1.2))
    for obj in (circuit.readout, circuit.readout_synapses):
        obj.active = False
    return circuit


def loop_floor(seconds: float = 2.0, repeats: int = 3) -> None:
    """Time the distance liquid alone, then with an empty operation on a second (10 ms) clock."""
    from brian2 import Clock, Network, NetworkOperation, defaultclock, ms, second

    steps = seconds / float(defaultclock.dt / second)
    for label, extra in (("distance liquid alone (one clock)", ()),
                         ("+ an empty operation on a 10 ms clock", (NetworkOperation(
                             lambda: None, clock=Clock(dt=10 * ms, name="bench_floor_clock"),
                             name="bench_floor_op"),))):
        net = Network(*_bare_liquid().objects, *extra, name="bench_floor_network")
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


IDEAL = np.zeros((4, 4))  # the gating a trained actor shows, so the arm really moves
for _feature, _actor in ((0, 3), (1, 2), (2, 0), (3, 1)):
    IDEAL[_feature, _actor] = 2.0
    IDEAL[_feature ^ 1, _actor] = -2.0


def _follow_all(session, trajs) -> dict:
    """Follow every trajectory; simulated, wall and CPU seconds (this process and its children,
    the standalone engine's compiled program)."""
    sim0, wall0 = session.simulated_s, session.wall_s
    cpu0, kids0 = time.process_time(), _children_cpu()
    for tr in trajs:
        session.follow(tr)
    return {"sim": session.simulated_s - sim0, "wall": session.wall_s - wall0,
            "cpu": time.process_time() - cpu0 + _children_cpu() - kids0}


def _children_cpu() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def runtime_closed_loop(args, trajs) -> dict:
    """The runtime engine (ArmBridge, solve_ivp): RTF of following ``trajs``, its profile."""
    from analysis.experiments.reaching import ReachingExperiment, ReachingTraining

    t0 = time.perf_counter()
    session = ReachingExperiment(ReachingTraining(distance_training=3.0), seed=args.seed)
    session.train_distance()  # also the warm-up (compilation)
    build = time.perf_counter() - t0
    session.set_actor_weights(IDEAL)
    timed = _follow_all(session, trajs)
    out = {"build": build, "objects": len(session.network.objects),
           "neurons": session.distance.n_neurons, **timed}
    if args.profile:
        # the last trajectory once more, not timed above (profiling adds two timer calls per
        # object and step)
        sim_last, wall_last = session.simulated_s, session.wall_s
        session.follow(trajs[-1], profile=True)
        out["bridge_share"] = print_profile(session.network, session.simulated_s - sim_last,
                                            session.wall_s - wall_last)
    return out


def standalone_closed_loop(args, trajs) -> dict:
    """The standalone engine: a cold build (empty project directory), RTF of following ``trajs``
    (every ``device.run`` counted), the per-trial overhead, then a warm rebuild (same directory)."""
    import tempfile

    from analysis.experiments.reaching import ReachingTraining
    from analysis.experiments.reaching_standalone import StandaloneReachingExperiment

    directory = args.standalone_dir or tempfile.mkdtemp(prefix="bench-standalone-")
    config = ReachingTraining(distance_training=3.0)
    t0 = time.perf_counter()
    with StandaloneReachingExperiment(config, seed=args.seed, directory=directory) as session:
        cold = session.build.timings["build_s"], session.build.timings["build_cpu_s"]
        session.train_distance()
        build = time.perf_counter() - t0
        session.set_actor_weights(IDEAL)
        n0 = len(session.run_loop_s)
        timed = _follow_all(session, trajs)
        loop = np.array(session.run_loop_s[n0:])
        out = {"build": build, "cold_build": cold, "objects": len(session.network.objects),
               "neurons": session.distance.n_neurons, "loop_s": float(loop.sum()),
               "overhead": np.array(session.run_overhead_s[n0:]),
               "overhead_cpu": np.array(session.run_cpu_s[n0:]) - loop, **timed}
    with StandaloneReachingExperiment(config, seed=args.seed, directory=directory) as again:
        out["warm_build"] = again.build.timings["build_s"], again.build.timings["build_cpu_s"]
    return out


def standalone_floor(seconds: float = 2.0, repeats: int = 3) -> dict:
    """The distance liquid alone under cpp_standalone (its own build): RTF of the loop."""
    import tempfile

    import brian2
    from brian2 import Network, second

    from spiking_obs.engine import StandaloneBuild

    with StandaloneBuild("bench-liquid", directory=tempfile.mkdtemp(prefix="bench-liquid-")) \
            as build:
        build.build(Network(*_bare_liquid().objects, name="bench_floor_network"), seconds * second)
        walls, loops = [], []
        for _ in range(repeats):
            walls.append(build.run())
            loops.append(float(brian2.device._last_run_time))
    return {"rtf_wall": seconds / float(np.median(walls)),
            "rtf_loop": seconds / float(np.median(loops))}


def runtime_floor(seconds: float = 2.0, repeats: int = 3) -> float:
    """The distance liquid alone on one clock, runtime engine: RTF (wall)."""
    from brian2 import Network, ms

    net = Network(*_bare_liquid().objects, name="bench_floor_network")
    net.run(1 * ms, namespace={})
    wall, _ = _time_runs(net, seconds, repeats)
    return seconds / wall


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="cython", choices=("cython", "numpy"))
    parser.add_argument("--engine", default="runtime", choices=("runtime", "standalone", "both"))
    parser.add_argument("--trajectories", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-profile", dest="profile", action="store_false",
                        help="runtime engine: skip the profiled extra trajectory")
    parser.add_argument("--standalone-dir", default=None,
                        help="standalone project directory (default: a fresh one: a cold build)")
    parser.add_argument("--compare-bridge", action="store_true")
    parser.add_argument("--floor", action="store_true")
    args = parser.parse_args(argv)

    import brian2

    from spiking_obs.motor.trajectories import random_test_trajectories
    from spiking_obs.runtime import set_target

    set_target(args.target)
    brian2.defaultclock.dt = 0.1 * brian2.ms
    brian2.seed(args.seed)
    trajs = random_test_trajectories(args.trajectories, np.random.default_rng(args.seed))
    engines = ("runtime", "standalone") if args.engine == "both" else (args.engine,)
    load = os.getloadavg()[0]
    results, floors = {}, {}
    if "runtime" in engines:
        results["runtime"] = runtime_closed_loop(args, trajs)
        floors["runtime"] = runtime_floor()
    if "standalone" in engines:
        results["standalone"] = standalone_closed_loop(args, trajs)
        floors["standalone"] = standalone_floor()
    print(f"load average {load:.2f} (before) {os.getloadavg()[0]:.2f} (after); "
          f"target={args.target} (runtime engine); {args.trajectories} trajectories, seed "
          f"{args.seed}")
    for name, r in results.items():
        print(f"{name:10s} closed loop: {r['sim']:.2f} s simulated in {r['wall']:.2f} s wall -> "
              f"RTF {r['sim'] / r['wall']:.2f} (CPU time: RTF {r['sim'] / r['cpu']:.2f}); "
              f"bare distance liquid RTF "
              + (f"{floors[name]:.2f}" if name == "runtime" else
                 f"{floors[name]['rtf_wall']:.2f} (loop alone {floors[name]['rtf_loop']:.2f})")
              + f"; neurons={r['neurons']} objects={r['objects']} build+warm-up="
              f"{r['build']:.1f} s")
    if "runtime" in results and "bridge_share" in results["runtime"]:
        print(f"runtime bridge (reaching_arm): {results['runtime']['bridge_share']:.1f} % of "
              f"the profile; target <= {TARGET_BRIDGE_SHARE:g} %")
    if "standalone" in results:
        r = results["standalone"]
        rtf = r["sim"] / r["wall"]
        print(f"standalone: loop alone RTF {r['sim'] / r['loop_s']:.2f}; cold build "
              f"{r['cold_build'][0]:.1f} s (CPU {r['cold_build'][1]:.1f} s; target <= "
              f"{TARGET_COLD_BUILD:g}), warm rebuild {r['warm_build'][0]:.1f} s (CPU "
              f"{r['warm_build'][1]:.1f} s; target <= {TARGET_WARM_BUILD:g}); per-trial overhead "
              f"(device.run minus the loop) wall {np.mean(r['overhead']):.3f} s "
              f"[{np.min(r['overhead']):.3f}-{np.max(r['overhead']):.3f}], CPU "
              f"{np.mean(r['overhead_cpu']):.3f} s (target <= {TARGET_OVERHEAD:g}); "
              f"RTF {rtf:.2f} (target >= {TARGET_STANDALONE_RTF:g})")
        if "runtime" in results:
            q = results["runtime"]
            print(f"standalone / runtime: RTF {rtf / (q['sim'] / q['wall']):.2f}x wall, "
                  f"{(r['sim'] / r['cpu']) / (q['sim'] / q['cpu']):.2f}x CPU time "
                  f"(target >= {TARGET_RATIO:g}x); bare liquid "
                  f"{floors['standalone']['rtf_wall'] / floors['runtime']:.2f}x")
    if "runtime" in results:
        q = results["runtime"]
        print(f"runtime closed loop RTF {q['sim'] / q['wall']:.2f}; target RTF >= "
              f"{TARGET_RTF:g} ({1e6 * q['wall'] / (q['sim'] / 1e-4):.1f} us per 0.1 ms step)")
    if args.compare_bridge:
        compare_bridge()
    if args.floor:
        loop_floor()


if __name__ == "__main__":
    main()

"""``bench_agent.py --engine standalone|both``: Figs 19/20's executions on both engines.

The same fixed-length reaches (the demonstration set's four, each with a force: the attractor
live, ``settle`` + 150 control periods) on the runtime rig (:class:`analysis.experiments.agent.
AgentRig`) and its standalone build (:class:`analysis.experiments.agent_standalone.
StandaloneAgentRig`), timed reach by reach and interleaved in one process, so that the ratio
compares the engines under the same load. RTF: simulated seconds over wall seconds of the reach
call (the runtime's restore and ``run()`` start-up, the standalone's program start and result
files included); "loop": over the standalone simulation loop's own CPU seconds alone. Both
modes are timed: executing (:meth:`~analysis.experiments.agent.AgentRig.reach`) and observing
(:meth:`~analysis.experiments.agent.AgentRig.observe`: covert, the executing plant still and the
internal copy moving; on the standalone engine the build's arm is the copy).
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np

#: The issue's target: the agent's RTF on the standalone engine, executing and observing.
TARGET_RTF = 8.0

N_PERIODS = 150


def _load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def _runtime_rig(args):
    """The rig to time: the store's trained one (``--trained``), else the untrained agent of
    the size with the benchmark's fixed policy."""
    from analysis.experiments.agent import AgentRig, agent_rig
    from circuits.agent import AgentConfig, build_agent

    if args.trained:
        return agent_rig(0, args.quick)
    from benchmarks.bench_agent import _fixed_policy

    agent = build_agent(AgentConfig.quick() if args.quick else AgentConfig(), rng=0)
    _fixed_policy(agent)
    return AgentRig(agent)


def _reaches():
    """(start, target, force, object label) of the demonstration set, one force each."""
    from analysis.experiments.observation import DEMONSTRATION_REACHES
    from spiking_obs.motor.force import HigherOrderForce

    pairs = ((25.0, 4.0), (15.0, 2.0), (35.0, 6.0), (25.0, 3.0))
    return [(s, t, HigherOrderForce(f0, k, dirs[0]), i % 4)
            for i, ((s, t, dirs), (f0, k)) in enumerate(zip(DEMONSTRATION_REACHES, pairs))]


def _timed(rig, reach, mode: str = "reach") -> tuple[float, object]:
    """Wall seconds of one execution (``mode="reach"``) or covert rehearsal (``"observe"``)."""
    start, target, force, label = reach
    t0 = time.perf_counter()
    out = getattr(rig, mode)(start, target, force, N_PERIODS, label)
    return time.perf_counter() - t0, out


#: What is timed: the rig's method and what it is (executions; covert rehearsals, the
#: executing plant still and the internal copy moving).
MODES = {"reach": "executing", "observe": "observing"}


def _round(engines, reaches, mode: str) -> tuple[dict, float, str]:
    """One round of ``reaches`` on every engine, interleaved: wall seconds per engine, the
    standalone loop's own seconds, the load at the start."""
    walls = {name: 0.0 for name in engines}
    loop, load = 0.0, _load()
    for reach in reaches:
        for name, rig in engines.items():
            walls[name] += _timed(rig, reach, mode)[0]
            if name == "standalone":
                loop += rig.build.last_loop_s
    return walls, loop, load


def bench_engines(args) -> None:
    """Build both rigs, then ``args.repeats`` rounds of the reaches on each engine."""
    import brian2

    from analysis.experiments.agent_standalone import StandaloneAgentRig

    brian2.prefs.codegen.target = args.target
    print(f"load average at start: {_load()}")
    t0 = time.perf_counter()
    runtime = _runtime_rig(args)
    print(f"runtime rig ({'trained' if args.trained else 'untrained, fixed policy'}, "
          f"{'quick' if args.quick else 'paper'} sizes) in {time.perf_counter() - t0:.1f} s")
    directory = tempfile.mkdtemp(prefix="bench_agent_standalone_") if args.cold else None
    standalone = StandaloneAgentRig(runtime, directory=directory)
    tm = standalone.build.timings
    print(f"standalone build {standalone.build.name}: {tm['build_s']:.1f} s wall, "
          f"{tm['build_cpu_s']:.1f} s CPU{' (cold: empty project directory)' if args.cold else ''}")
    reaches = _reaches()
    dt = runtime.agent.config.reaching.control_period_s
    sim = (runtime.agent.config.reaching.settle_periods + N_PERIODS + 1) * dt
    engines = {"standalone": standalone} if args.engine == "standalone" else {
        "runtime": runtime, "standalone": standalone}
    for rig in engines.values():        # the first reach of each compiles or starts: untimed
        for mode in MODES:
            _timed(rig, reaches[0], mode)
    rtf = {}
    for mode, what in MODES.items():
        ratios = []
        for r in range(max(1, args.repeats)):
            walls, loop, load = _round(engines, reaches, mode)
            total = sim * len(reaches)
            line = ", ".join(f"{name} RTF {total / w:.2f} ({w / len(reaches):.3f} s a reach)"
                             for name, w in walls.items())
            print(f"{what}, round {r + 1}: {len(reaches)} reaches of {sim:.2f} s: {line}; "
                  f"standalone loop RTF {total / loop:.1f} (load {load} -> {_load()})")
            if "runtime" in walls:
                ratios.append(walls["runtime"] / walls["standalone"])
        rtf[what] = sim * len(reaches) / walls["standalone"]
        if ratios:
            print(f"{what}: standalone / runtime speed, per round: "
                  f"{', '.join(f'{x:.1f}x' for x in ratios)} (median {np.median(ratios):.1f}x)")
    for what, value in rtf.items():
        verdict = "meets" if value >= TARGET_RTF else "misses"
        print(f"standalone {what} RTF {value:.2f} (last round) {verdict} the target "
              f"{TARGET_RTF:g}")
    standalone.close()

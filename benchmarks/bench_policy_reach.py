"""Per-reach cost of the trained reaching policy on the runtime and the standalone engine.

Trains seed ``--seed``'s quick policy (Fig 16 ``--quick``, on the runtime engine), builds it on the
standalone engine (:meth:`analysis.experiments.demonstrations.LearnedPolicy.on_standalone`) and
times the same reaches on both, interleaved in one process (the standalone build is released, so
both engines live at once): the 4 demonstration reaches of Figs 18–20, each without a force and
with two forces, 150 control periods from onset. Prints per round and engine the wall and CPU
seconds per reach (CPU: this process and the compiled program), the load average, the ratios,
and how far the two engines' reaches lie apart (max hand distance over the reach, final errors).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_policy_reach.py [--seed 0] [--rounds 2]

Compare runs by ratio, on the same machine state: on a shared machine the wall times wait for a
core (docs/performance.md §8).
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np


def _cpu_s() -> float:
    own, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _reaches() -> list:
    from analysis.experiments.observation import DEMONSTRATION_REACHES
    from spiking_obs.motor.force import HigherOrderForce

    return [(start, target, force) for start, target, dirs in DEMONSTRATION_REACHES
            for force in (HigherOrderForce(8.0, 4.0, dirs[0]), None,
                          HigherOrderForce(14.0, 2.0, dirs[-1]))]


def _timed(policy, reaches) -> tuple:
    """The reaches on ``policy``, their wall and CPU seconds each."""
    from analysis.experiments.demonstrations import reach_key

    out, walls, cpus = [], [], []
    for start, target, force in reaches:
        wall, cpu = time.perf_counter(), _cpu_s()
        out.append(policy.reach(start, target, force, 150, key=reach_key(start, target, force)))
        walls.append(time.perf_counter() - wall)
        cpus.append(_cpu_s() - cpu)
    return out, np.array(walls), np.array(cpus)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    import brian2

    from analysis.experiments.demonstrations import trained_policy

    brian2.prefs.codegen.target = "cython"
    start = time.perf_counter()
    runtime = trained_policy(args.seed, True)
    print(f"training {time.perf_counter() - start:.1f} s, load {os.getloadavg()[0]:.2f}")
    start = time.perf_counter()
    standalone = runtime.on_standalone()
    print(f"standalone build {time.perf_counter() - start:.1f} s wall "
          f"({standalone.experiment.build.timings['build_cpu_s']:.1f} s CPU)")
    reaches, means, paths = _reaches(), {"runtime": [], "standalone": []}, {}
    for r in range(args.rounds):
        for name, policy in (("runtime", runtime), ("standalone", standalone)):
            paths[name], wall, cpu = _timed(policy, reaches)
            means[name].append((wall.mean(), cpu.mean()))
            print(f"round {r} {name:10s} wall/reach {wall.mean():.3f} s ({wall.min():.3f}–"
                  f"{wall.max():.3f}), CPU/reach {cpu.mean():.3f} s, load "
                  f"{os.getloadavg()[0]:.2f}")
    rt, sa = (np.mean(means[k], axis=0) for k in ("runtime", "standalone"))
    print(f"runtime / standalone: wall {rt[0] / sa[0]:.1f}x, CPU {rt[1] / sa[1]:.1f}x; the "
          f"program {np.mean(standalone.experiment.run_cpu_s):.3f} s CPU a run, its loop "
          f"{np.mean(standalone.experiment.run_loop_s):.3f} s")
    gaps = [np.max(np.hypot(*(a[2] - b[2]).T)) for a, b in zip(paths["standalone"],
                                                               paths["runtime"])]
    ends = np.array([[np.linalg.norm(p[2][-1] - target) for p in (b, a)] for (_, target, _), a, b
                     in zip(reaches, paths["standalone"], paths["runtime"])])
    print(f"the engines' reaches apart (max hand distance): {np.min(gaps):.4f}–{np.max(gaps):.4f}"
          f" m; final error runtime {ends[:, 0].mean():.4f} ± {ends[:, 0].std(ddof=1):.4f} m, "
          f"standalone {ends[:, 1].mean():.4f} ± {ends[:, 1].std(ddof=1):.4f} m")
    standalone.close()


if __name__ == "__main__":
    main()

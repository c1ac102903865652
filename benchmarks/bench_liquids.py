"""Real-time factor and cold-compile time of the spiking substrate (a script, not a test).

Cases
-----
``one_liquid``
    One 125-neuron liquid (5×5×5, dynamic synapses) driven by 20 Poisson inputs.
``agent_merged``
    The full agent's size: six liquids of 125–200 neurons, two 10×10 liquid columns, 140 Poisson
    inputs (events, two population codes, a 5×5 grid, drive), nine linear readout units reading
    every liquid neuron's ``trace`` through one summed-variable ``Synapses``, and a network
    operation every 10 ms (on the default clock, with a step counter) writing the population
    codes — all built with one :class:`~spiking_obs.substrate.liquid.SubstrateBuilder`.
``agent_separate``
    The same neurons, synapses and inputs, but every liquid and column built as its own substrate
    (own neuron group, synapses, input group, input synapses, readout synapses): what the merge saves.

For each case: the cold time of the first ``run()`` (code generation + Cython compilation into a
fresh, empty cache directory, so no earlier run helps), then the warm real-time factor RTF =
simulated time / wall time of a longer run of the compiled network.

Usage::

    .venv/bin/python benchmarks/bench_liquids.py            # 2 s simulated per case
    .venv/bin/python benchmarks/bench_liquids.py --quick    # 0.5 s simulated per case
    .venv/bin/python benchmarks/bench_liquids.py --target numpy --cases one_liquid
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import brian2
import numpy as np
from brian2 import Hz, Network, NeuronGroup, Synapses, defaultclock, ms, nA, network_operation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from spiking_obs.substrate.encoders import (GridInputConfig, PoissonEventConfig,  # noqa: E402
                                  PopulationCodeConfig)
from spiking_obs.substrate.liquid import ColumnConfig, LiquidConfig, SubstrateBuilder  # noqa: E402

SHAPES = [(5, 5, 5), (5, 5, 5), (5, 5, 6), (5, 5, 7), (5, 5, 8), (5, 5, 8)]  # 125 … 200
N_READOUT = 9


def _declare_inputs(b, suffix=""):
    b.add_poisson_events(f"events{suffix}", 20, PoissonEventConfig())
    b.add_population_code(f"arm{suffix}", PopulationCodeConfig(n_dims=2, n_per_dim=10))
    b.add_population_code(f"hand{suffix}", PopulationCodeConfig(n_dims=2, n_per_dim=10))
    b.add_grid_input(f"grid{suffix}", GridInputConfig())
    b.add_poisson_events(f"drive{suffix}", 55, PoissonEventConfig(rate_on=20 * Hz,
                                                                   rate_off=20 * Hz))


def _readout(prefix, sources):
    """Nine linear units summing ``w · trace`` of every neuron of ``sources`` (one Synapses each)."""
    k = len(sources)
    eqs = "\n".join(f"y_{s} : 1" for s in range(k)) + "\ny = " + " + ".join(
        f"y_{s}" for s in range(k)) + " : 1"
    out = NeuronGroup(N_READOUT, eqs, name=f"{prefix}_readout", namespace={})
    syns = []
    for s, group in enumerate(sources):
        syn = Synapses(group, out, f"w : 1\ny_{s}_post = w * trace_pre : 1 (summed)",
                       name=f"{prefix}_readsyn{s}", namespace={})
        syn.connect()
        syn.w = np.random.default_rng(s).normal(0, 0.01, size=len(syn))
        syns.append(syn)
    return [out, *syns]


def _bridge(handles, name):
    """A network operation on the default clock acting every 100th step (10 ms)."""
    state = {"step": 0}
    rng = np.random.default_rng(0)

    @network_operation(when="start", name=name)
    def bridge():
        state["step"] += 1
        if state["step"] % 100:
            return
        for h in handles:
            h.set_values(rng.uniform(0, 1, size=2))

    return bridge


def build_one_liquid():
    b = SubstrateBuilder("bench1", rng=0)
    b.add_liquid("liq", LiquidConfig(shape=(5, 5, 5)))
    b.add_poisson_events("drive", 20, PoissonEventConfig(rate_on=20 * Hz, rate_off=20 * Hz))
    b.connect("drive", "liq", p=0.2)
    sub = b.build()
    return sub.objects, len(sub.neurons)


def build_agent_merged():
    b = SubstrateBuilder("benchm", rng=0)
    for k, shape in enumerate(SHAPES):
        b.add_liquid(f"liq{k}", LiquidConfig(shape=shape))
    b.add_column("col0", ColumnConfig())
    b.add_column("col1", ColumnConfig())
    _declare_inputs(b)
    b.connect("events", "col0", layer=0, p=0.6, weight=12 * nA, source_index=range(10))
    b.connect("events", "col1", layer=0, p=0.6, weight=12 * nA, source_index=range(10, 20))
    for k in range(6):
        b.connect(("arm", "hand", "grid", "drive")[k % 4], f"liq{k}", p=0.2)
    sub = b.build()
    objs = sub.objects + _readout("benchm", [sub.neurons])
    objs.append(_bridge([sub.input("arm"), sub.input("hand")], "benchm_bridge"))
    return objs, len(sub.neurons)


def build_agent_separate():
    objs, subs, n = [], [], 0
    for k, shape in enumerate(SHAPES):
        b = SubstrateBuilder(f"benchs{k}", rng=k)
        b.add_liquid("liq", LiquidConfig(shape=shape))
        kind = ("arm", "hand", "grid", "drive")[k % 4]
        if kind in ("arm", "hand"):
            b.add_population_code(kind, PopulationCodeConfig(n_dims=2, n_per_dim=10))
        elif kind == "grid":
            b.add_grid_input(kind, GridInputConfig())
        else:
            b.add_poisson_events(kind, 55, PoissonEventConfig(rate_on=20 * Hz, rate_off=20 * Hz))
        b.connect(kind, "liq", p=0.2)
        subs.append(b.build())
    for c in range(2):
        b = SubstrateBuilder(f"benchsc{c}", rng=10 + c)
        b.add_column("col", ColumnConfig())
        b.add_poisson_events("events", 10, PoissonEventConfig())
        b.connect("events", "col", layer=0, p=0.6, weight=12 * nA)
        subs.append(b.build())
    for s in subs:
        objs += s.objects
        n += len(s.neurons)
    objs += _readout("benchs", [s.neurons for s in subs])
    pops = [s.input(k) for s in subs for k in ("arm", "hand") if k in s.input_handles]
    objs.append(_bridge(pops, "benchs_bridge"))
    return objs, n


CASES = {"one_liquid": build_one_liquid, "agent_merged": build_agent_merged,
         "agent_separate": build_agent_separate}


def measure(case: str, target: str, duration, cache_root: Path) -> dict:
    brian2.prefs.reset_to_defaults()
    brian2.prefs.codegen.target = target
    cache = cache_root / case
    cache.mkdir(parents=True, exist_ok=True)
    brian2.prefs.codegen.runtime.cython.cache_dir = str(cache)
    defaultclock.dt = 0.1 * ms
    brian2.seed(1)
    objs, n_neurons = CASES[case]()
    net = Network(objs, name=f"net_{case}")
    # start the event windows of the event inputs so the liquids and columns are active
    for o in objs:
        if hasattr(o, "event_stop"):
            o.event_start = 0 * ms
            o.event_stop = 1e6 * ms
    n_syn = sum(len(o) for o in objs if isinstance(o, Synapses))
    t0 = time.perf_counter()
    net.run(1 * ms, namespace={})
    cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    net.run(duration, namespace={})
    wall = time.perf_counter() - t0
    return {"case": case, "objects": len(objs), "neurons": n_neurons, "synapses": n_syn,
            "cold_s": cold, "rtf": float(duration / brian2.second) / wall, "wall_s": wall}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="0.5 s simulated per case")
    parser.add_argument("--target", default="cython", choices=["cython", "numpy"])
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--cache-dir", default=None,
                        help="keep the Cython caches here (not wiped): a second call then measures "
                             "the start with a warm cache instead of the cold compile")
    args = parser.parse_args(argv)
    duration = (0.5 if args.quick else 2.0) * brian2.second
    keep = args.cache_dir is not None
    root = Path(args.cache_dir) if keep else Path(tempfile.mkdtemp(prefix="bench_liquids_cache_"))
    rows = []
    try:
        for case in args.cases:
            r = measure(case, args.target, duration, root)
            rows.append(r)
            print(f"  done {case}: {r}", file=sys.stderr, flush=True)
    finally:
        if not keep:
            shutil.rmtree(root, ignore_errors=True)
    first = "first run() (empty cache dir: cold compile)" if not keep else \
        f"first run() with cache dir {root} (cold if it was empty)"
    print(f"\ntarget={args.target}, dt=0.1 ms, warm run of {float(duration / brian2.second):g} s "
          f"simulated; start = {first}")
    print("| case | Brian2 objects | neurons | synapses | start (s) | RTF (sim/wall) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['case']} | {r['objects']} | {r['neurons']} | {r['synapses']} | "
              f"{r['cold_s']:.1f} | {r['rtf']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

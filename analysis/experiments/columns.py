"""The liquid-column experiment of Fig 7: an event travelling up four ten-layer columns.

Four liquid columns (ten layers of ten LIF neurons, static synapses with 5 ms of delay per layer,
docs/model.md §3) are built in one merged substrate. Each column has its own Poisson event source
(five neurons, 100 Hz while the event is on, 2 Hz otherwise); the four "stereotypical" events
differ in onset and duration. :func:`run_columns` owns the ``Network`` and runs one trial per
``run()``.
"""

from __future__ import annotations

from dataclasses import dataclass

from brian2 import Hz, Network, ms, nA

from spiking_obs.runner.progress import progress
from spiking_obs.substrate.encoders import PoissonEventConfig
from spiking_obs.substrate.liquid import ColumnConfig, SubstrateBuilder

from .sizes import SizeTable

__all__ = ["N_COLUMNS", "N_LAYERS", "WIDTH", "N_SOURCES", "LAYER_DELAY_MS", "EVENTS_MS",
           "TRIAL_MS", "BIN_MS", "INPUT_WEIGHT_NA", "INPUT_P", "ColumnSizes", "SIZES",
           "build_columns", "run_columns"]

N_COLUMNS = 4
N_LAYERS = 10
WIDTH = 10
N_SOURCES = 5
LAYER_DELAY_MS = 5.0
# (onset after the trial start, duration) of the four stereotypical events, ms
EVENTS_MS = ((20.0, 10.0), (40.0, 20.0), (60.0, 5.0), (80.0, 40.0))
TRIAL_MS = 220.0
BIN_MS = 1.0
# below the 18 nA of Maass's inputs: one baseline spike (0.9 mV) cannot fire a column neuron
# (1.5-2 mV below threshold), two or three coincident event spikes do
INPUT_WEIGHT_NA = 12.0
# each layer-1 neuron hears three of the five sources, so baseline coincidences stay private
INPUT_P = 0.6


@dataclass(frozen=True)
class ColumnSizes:
    """Trials (each shows the four events once)."""

    n_trials: int


SIZES = SizeTable(paper=ColumnSizes(n_trials=20), quick=ColumnSizes(n_trials=2))


def build_columns(rng):
    """Four 10-layer columns and one event source per column, in one substrate."""
    b = SubstrateBuilder("fig07", rng=rng)
    cfg = ColumnConfig(n_layers=N_LAYERS, width=WIDTH, layer_delay=LAYER_DELAY_MS * ms)
    ev = PoissonEventConfig(rate_on=100 * Hz, rate_off=2 * Hz)
    for c in range(N_COLUMNS):
        b.add_column(f"col{c}", cfg)
        b.add_poisson_events(f"event{c}", N_SOURCES, ev)
        b.connect(f"event{c}", f"col{c}", layer=0, p=INPUT_P, weight=INPUT_WEIGHT_NA * nA)
    return b.build()


def run_columns(sizes: ColumnSizes, rng) -> dict:
    """Run ``sizes.n_trials`` trials; return the substrate, its spike monitor and the sizes."""
    sub = build_columns(rng)
    mon = sub.spike_monitor()
    net = Network(sub.objects, mon, name="fig07_net")
    trial = TRIAL_MS * ms
    with progress(total=sizes.n_trials, desc="fig07 trials", unit="trial") as bar:
        for k in range(sizes.n_trials):
            t0 = k * trial
            for c, (onset, dur) in enumerate(EVENTS_MS):
                sub.input(f"event{c}").set_event(t0 + onset * ms, t0 + (onset + dur) * ms)
            net.run(trial, namespace={})
            bar.advance(simulated_s=float(trial))
    return {"sizes": sizes, "substrate": sub, "monitor": mon,
            "spikes": {f"col{c}": sub[f"col{c}"].spikes(mon) for c in range(N_COLUMNS)}}

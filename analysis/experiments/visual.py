"""The ventral-stream experiment: synthetic object images through Gabor grids and a liquid.

Images (:mod:`spiking_obs.substrate.images`) are sharpened, filtered by four Gabor quadrature
pairs, pooled on four 5×5 grids of Poisson neurons that drive a 125-neuron liquid
(:func:`circuits.visual.build_ventral_stream`). Every image is shown for one presentation window
followed by a blank gap (every input at the same baseline rate), all inside **one** ``run()``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from brian2 import Network, ms, second

from circuits.visual import VentralNetworkConfig, build_ventral_stream, gabor_grids, grid_rates
from spiking_obs.runner.progress import progress
from spiking_obs.substrate.images import make_object_images

from .sizes import SizeTable

__all__ = ["GAP_MS", "VisualSizes", "SIZES", "show_images"]

#: The blank after each image (ms).
GAP_MS = 150


@dataclass(frozen=True)
class VisualSizes:
    """Images per class; how long each image is shown and the window of the liquid state read
    for it (ms, from the image's onset)."""

    n_per_class: int
    presentation_ms: float
    state_window_ms: float


SIZES = SizeTable(paper=VisualSizes(n_per_class=30, presentation_ms=150, state_window_ms=100),
                  quick=VisualSizes(n_per_class=10, presentation_ms=100, state_window_ms=60))


def show_images(sizes: VisualSizes, rng) -> dict:
    """Generate the images, show them to the ventral stream in one run; return the liquid's and
    the input neurons' spikes and the data. ``rng(*key)`` is the run's generator factory."""
    config = VentralNetworkConfig(presentation=sizes.presentation_ms * ms, gap=GAP_MS * ms,
                                  state_window=sizes.state_window_ms * ms)
    data = make_object_images(sizes.n_per_class, rng=rng("visual", "images"))
    train, test = data.split(0.3, rng=rng("visual", "split"))
    images = np.concatenate([train.images, test.images])
    grids = gabor_grids(images, config.front)
    rates = grid_rates(grids, config.front)

    stream = build_ventral_stream(config, rng=rng("visual", "network"))
    monitor = stream.substrate.spike_monitor("liquid_spikes", liquid="liquid")
    input_monitor = stream.substrate.input_spike_monitor("input_spikes")
    duration = stream.schedule(rates)
    _run_with_progress(Network(stream.objects, monitor, input_monitor), duration, len(images),
                       float(config.period))
    input_i, input_t = stream.gabor.spikes(input_monitor)
    return {"config": config, "data": data, "train": train, "test": test, "images": images,
            "labels": np.concatenate([train.labels, test.labels]), "grids": grids,
            "rates": rates, "duration": duration, "n_liquid": stream.liquid.size,
            "spike_i": np.asarray(monitor.i[:]), "spike_t": monitor.t[:],
            "input_i": np.asarray(input_i), "input_t": input_t, "n_inputs": stream.gabor.size}


def _run_with_progress(net, duration, n_images: int, period_s: float) -> None:
    """One ``run()`` with a progress bar counting the images shown (Brian2's report hook)."""
    with progress(total=n_images, desc="visual images", unit="image") as bar:
        def report(elapsed, completed, start, length):
            done = min(n_images, int(completed * n_images + 1e-9))
            if done > bar.count:
                bar.advance(done - bar.count, simulated_s=(done - bar.count) * period_s)

        net.run(duration, namespace={}, report=report, report_period=1 * second)

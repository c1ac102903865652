"""Ventral visual stream: object class from images through Gabor grids and a liquid (paper §4.3).

Experiment: :func:`analysis.experiments.visual.show_images` (every image shown, then a blank, in
one ``run()``). Figure: example images and their Gabor energy grids, the liquid raster, the
confusion matrix, the class read after the image has gone. Metrics
(:func:`analysis.metrics.visual.ventral_readouts`): held-out accuracy of a ridge readout of the
liquid states while shown (and of the input rates alone), and in the blank after the image of the
liquid against the input neurons' spikes filtered alike; ``accuracy_*_after_offset`` use the
window 100–150 ms after the offset.
"""

from __future__ import annotations

import numpy as np
from brian2 import ms

from analysis.experiments.visual import SIZES, show_images
from analysis.metrics.visual import ventral_readouts
from analysis.plots.state import plot_ventral
from spiking_obs.runner.reproduce import Outcome, reproduction

PAPER = {"claim": "the readout outputs a different class label for each object type "
                  "(no number given)"}


def simulate(ctx) -> dict:
    return show_images(SIZES.pick(ctx.quick), ctx.rng)


def summarize(result) -> dict:
    return ventral_readouts(result)["metrics"]


def plot(result, readouts=None):
    return plot_ventral(result, ventral_readouts(result) if readouts is None else readouts)


@reproduction("visual", "Ventral stream: object class from Gabor grids and a liquid", order=30,
              headline=("accuracy", "accuracy_liquid_after_offset", "accuracy_raw_after_offset"))
def run(ctx) -> Outcome:
    result = simulate(ctx)
    readouts = ventral_readouts(result)
    config = result["config"]
    params = {"classes": result["data"].class_names, "image_shape": config.front.image_shape,
              "orientations_rad": config.front.orientations, "grid": config.front.grid,
              "presentation": str(config.presentation), "gap": str(config.gap),
              "state_window": str(config.state_window),
              "raw_readout": "input neurons' spikes through the same 30-ms state filter",
              "liquid_shape": config.liquid.shape, "input_p": config.input_p,
              "input_weight": str(config.input_weight), "readout_alpha": config.readout_alpha}
    arrays = {"images": result["images"], "labels": result["labels"], "grids": result["grids"],
              "rates_Hz": result["rates"], "states": readouts["states"],
              "predicted": readouts["predicted"], "confusion": readouts["confusion"],
              "spike_i": result["spike_i"],
              "spike_t_s": np.asarray(result["spike_t"] / ms) / 1000.0}
    return Outcome(figure=plot(result, readouts), metrics=readouts["metrics"], paper=PAPER,
                   params=params, arrays=arrays)

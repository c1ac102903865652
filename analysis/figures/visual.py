"""Ventral visual stream: object class from images through Gabor grids and a liquid (paper §4.3).

Experiment (:func:`analysis.experiments.visual.show_images`): synthetic object images are
sharpened with a Laplacian, filtered by four Gabor quadrature pairs (0, π/4, π/2, 3π/4), pooled on
four 5×5 grids of Poisson neurons (rates by Gabor energy) that drive a 125-neuron liquid. Every
image is shown for one presentation window followed by a blank gap, all inside **one** ``run()``;
a one-vs-rest ridge readout of the per-image liquid states gives the class.

Metrics (:func:`analysis.metrics.visual.ventral_readouts`): held-out accuracy (and chance level),
training accuracy, the confusion matrix, and the accuracy of the same readout on the input rates
alone; and, in the blank after the image, a readout of the liquid against the same readout of the
input neurons' spikes filtered like the liquid's (30 ms). The keys
``accuracy_liquid_after_offset`` / ``accuracy_raw_after_offset`` use the window 100–150 ms after
the offset; ``after_offset_accuracy`` lists every window. What the liquid adds here is that it
ignores the uninformative baseline, not a memory longer than its state filter: with a truly silent
(0 Hz) blank the input's own trace classifies as well.
"""

from __future__ import annotations

import numpy as np
from brian2 import ms

from analysis.experiments.visual import SIZES, show_images
from analysis.metrics.visual import ventral_readouts
from analysis.plots.state import plot_ventral
from spiking_obs.runner.reproduce import Outcome, reproduction

__all__ = ["PAPER", "simulate", "summarize", "plot", "run"]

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

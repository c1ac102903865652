"""Ventral visual stream: object class from images through Gabor grids and a liquid (paper §4.3).

Synthetic object images (:mod:`spiking_obs.substrate.images`) are sharpened with a Laplacian, filtered by
four Gabor quadrature pairs (0, π/4, π/2, 3π/4), pooled on four 5×5 grids of Poisson neurons
(rates by Gabor energy) that drive a 125-neuron liquid. Every image is shown for one presentation
window followed by a blank gap (every input at the same baseline rate), all inside **one**
``run()``; a one-vs-rest ridge readout of the per-image liquid states gives the class.

Metrics: held-out accuracy (and chance level), training accuracy, the confusion matrix, and the
accuracy of the same readout on the input rates alone. While the image is shown the input rates
classify as well as the liquid, so that says nothing about what the liquid adds. The blank does:
there every input fires at the same 2 Hz baseline, which carries nothing about the image that has
gone. The liquid does not fire on that baseline, so its state keeps the fading trace of its
response to the image; the input neurons keep firing, and the same filter's trace of their spikes
is buried in baseline spikes. A readout of the liquid is compared with the same readout of the
input neurons' spikes, filtered exactly like the liquid's (30 ms), in windows after the offset.
The keys ``accuracy_liquid_after_offset`` / ``accuracy_raw_after_offset`` use the window
100–150 ms after the offset; ``after_offset_accuracy`` lists every window. What the liquid adds
here is that it ignores the uninformative baseline, not a memory longer than its state filter:
with a truly silent (0 Hz) blank the input's own trace classifies as well.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from brian2 import Network, ms, second

from analysis.plots.rasters import plot_raster
from analysis.plots.state import plot_confusion, plot_energy_grids
from circuits.visual import (VentralClassifier, VentralNetworkConfig, build_ventral_stream,
                             confusion_matrix, gabor_grids, grid_rates, presentation_states)
from spiking_obs.substrate.images import make_object_images
from spiking_obs.runner.progress import progress
from spiking_obs.runner.reproduce import Outcome, reproduction

#: The blank after each image (ms).
GAP_MS = 150
#: Windows after the image's offset (ms) in which the class is read from the liquid and the input.
AFTER_OFFSET_MS = ((0, 50), (50, 100), (100, 150))
#: The window of the keys ``accuracy_*_after_offset``.
MEMORY_WINDOW_MS = (100, 150)


def simulate(ctx) -> dict:
    """Generate the images, show them to the ventral stream in one run, return spikes and data."""
    n_per_class = 10 if ctx.quick else 30
    presentation = 100 * ms if ctx.quick else 150 * ms
    config = VentralNetworkConfig(presentation=presentation, gap=GAP_MS * ms,
                                  state_window=60 * ms if ctx.quick else 100 * ms)
    data = make_object_images(n_per_class, rng=ctx.rng("visual", "images"))
    train, test = data.split(0.3, rng=ctx.rng("visual", "split"))
    images = np.concatenate([train.images, test.images])
    grids = gabor_grids(images, config.front)
    rates = grid_rates(grids, config.front)

    stream = build_ventral_stream(config, rng=ctx.rng("visual", "network"))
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


def _held_out_accuracy(states, sim) -> float:
    n_tr = len(sim["train"])
    clf = VentralClassifier(sim["config"].readout_alpha).fit(states[:n_tr], sim["train"].labels)
    return clf.accuracy(states[n_tr:], sim["test"].labels)


def after_offset_accuracy(sim) -> dict:
    """Held-out accuracy of the liquid and of the filtered input spikes per after-offset window."""
    config, n_images = sim["config"], len(sim["images"])
    sources = {"liquid": (sim["spike_i"], sim["spike_t"], sim["n_liquid"]),
               "raw": (sim["input_i"], sim["input_t"], sim["n_inputs"])}
    out = {}
    for a, b in AFTER_OFFSET_MS:
        window = (config.presentation + a * ms, config.presentation + b * ms)
        out[(a, b)] = {name: _held_out_accuracy(
            presentation_states(i, t, n, n_images, config, window=window), sim)
            for name, (i, t, n) in sources.items()}
    return out


def summarize(sim) -> dict:
    """The readouts: while shown (liquid, input rates) and after the offset (liquid, input)."""
    config, train, test = sim["config"], sim["train"], sim["test"]
    n_tr = len(train)
    states = presentation_states(sim["spike_i"], sim["spike_t"], sim["n_liquid"],
                                 len(sim["images"]), config)
    clf = VentralClassifier(config.readout_alpha).fit(states[:n_tr], train.labels)
    predicted = clf.predict(states[n_tr:])
    confusion = confusion_matrix(test.labels, predicted, sim["data"].n_classes)
    rates_only = VentralClassifier(config.readout_alpha).fit(sim["rates"][:n_tr], train.labels)
    after = after_offset_accuracy(sim)
    metrics = {
        "accuracy": float(np.mean(predicted == test.labels)),
        "chance": 1.0 / sim["data"].n_classes,
        "train_accuracy": clf.accuracy(states[:n_tr], train.labels),
        "input_rates_accuracy": rates_only.accuracy(sim["rates"][n_tr:], test.labels),
        "accuracy_liquid_after_offset": after[MEMORY_WINDOW_MS]["liquid"],
        "accuracy_raw_after_offset": after[MEMORY_WINDOW_MS]["raw"],
        "after_offset_window_ms": list(MEMORY_WINDOW_MS),
        "after_offset_accuracy": {f"{a}-{b}ms": v for (a, b), v in after.items()},
        "confusion": confusion.tolist(),
        "n_train": n_tr,
        "n_test": len(test),
        "liquid_rate_Hz": float(len(sim["spike_i"]) / sim["n_liquid"] / float(sim["duration"])),
        "simulated_s": float(sim["duration"]),
    }
    return {"metrics": metrics, "states": states, "predicted": predicted, "confusion": confusion,
            "after": after}


def plot(sim, summary):
    """Example images and energy grids; raster with the images shaded; confusion; memory."""
    config, data, train = sim["config"], sim["data"], sim["train"]
    fig = plt.figure(figsize=(15, 8), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1, 1.3])
    ax_img = top.subplots(1, data.n_classes + len(config.front.orientations))
    for k in range(data.n_classes):
        first = int(np.flatnonzero(train.labels == k)[0])
        ax_img[k].imshow(train.images[first], cmap="gray")
        ax_img[k].set_title(data.class_names[k], fontsize="small")
        ax_img[k].set_xticks([])
        ax_img[k].set_yticks([])
    plot_energy_grids(sim["grids"][0], config.front.orientations, axes=ax_img[data.n_classes:])
    top.suptitle("example images; Gabor energy grids of the first "
                 f"({data.class_names[sim['labels'][0]]})")
    ax_raster, ax_conf, ax_mem = bottom.subplots(1, 3, width_ratios=[2, 1, 1])
    period_ms, shown_ms = float(config.period / ms), float(config.presentation / ms)
    keep = np.asarray(sim["spike_t"] / ms) < 6 * period_ms
    plot_raster(sim["spike_i"][keep], sim["spike_t"][keep], ax=ax_raster, ms=1)
    for k in range(6):
        ax_raster.axvspan(k * period_ms, k * period_ms + shown_ms, color="tab:cyan", alpha=0.15,
                          lw=0)
    ax_raster.set_ylabel("liquid neuron")
    ax_raster.set_title("liquid raster, first 6 images (shaded: image shown)")
    accuracy = summary["metrics"]["accuracy"]
    plot_confusion(summary["confusion"], data.class_names, ax=ax_conf)
    ax_conf.set_title(f"held-out accuracy {100 * accuracy:.0f} % (chance "
                      f"{100 / data.n_classes:.0f} %)")
    _plot_memory(summary["after"], 1.0 / data.n_classes, ax_mem)
    return fig


def _plot_memory(after: dict, chance: float, ax) -> None:
    centres = [0.5 * (a + b) for a, b in after]
    for name, style, label in (("liquid", "o-", "liquid"),
                               ("raw", "s--", "input spikes, same filter")):
        ax.plot(centres, [after[w][name] for w in after], style, label=label)
    ax.axhline(chance, color="0.6", lw=0.8, ls=":", label="chance")
    ax.set_xlabel("window centre after the image's offset (ms)")
    ax.set_ylabel("held-out accuracy")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize="small")
    ax.set_title("the class after the image has gone")


@reproduction("visual", "Ventral stream: object class from Gabor grids and a liquid", order=30,
              headline=("accuracy", "accuracy_liquid_after_offset", "accuracy_raw_after_offset"))
def run(ctx) -> Outcome:
    sim = simulate(ctx)
    summary = summarize(sim)
    config = sim["config"]
    paper = {"claim": "the readout outputs a different class label for each object type "
                      "(no number given)"}
    params = {"classes": sim["data"].class_names, "image_shape": config.front.image_shape,
              "orientations_rad": config.front.orientations, "grid": config.front.grid,
              "presentation": str(config.presentation), "gap": str(config.gap),
              "state_window": str(config.state_window),
              "raw_readout": "input neurons' spikes through the same 30-ms state filter",
              "liquid_shape": config.liquid.shape, "input_p": config.input_p,
              "input_weight": str(config.input_weight), "readout_alpha": config.readout_alpha}
    arrays = {"images": sim["images"], "labels": sim["labels"], "grids": sim["grids"],
              "rates_Hz": sim["rates"], "states": summary["states"],
              "predicted": summary["predicted"], "confusion": summary["confusion"],
              "spike_i": sim["spike_i"], "spike_t_s": np.asarray(sim["spike_t"] / ms) / 1000.0}
    return Outcome(figure=plot(sim, summary), metrics=summary["metrics"], paper=paper,
                   params=params, arrays=arrays)

"""Metrics of the ventral-stream experiment: held-out class accuracy while shown and after.

While the image is shown the input rates classify as well as the liquid, so that says nothing
about what the liquid adds. The blank does: there every input fires at the same 2 Hz baseline,
which carries nothing about the image that has gone. The liquid does not fire on that baseline, so
its state keeps the fading trace of its response to the image; the input neurons keep firing, and
the same filter's trace of their spikes is buried in baseline spikes. A readout of the liquid is
compared with the same readout of the input neurons' spikes, filtered exactly like the liquid's
(30 ms), in windows after the offset.
"""

from __future__ import annotations

import numpy as np
from brian2 import ms

from circuits.visual import VentralClassifier, confusion_matrix, presentation_states

__all__ = ["AFTER_OFFSET_MS", "MEMORY_WINDOW_MS", "after_offset_accuracy", "ventral_readouts"]

#: Windows after the image's offset (ms) in which the class is read from the liquid and the input.
AFTER_OFFSET_MS = ((0, 50), (50, 100), (100, 150))
#: The window of the keys ``accuracy_*_after_offset``.
MEMORY_WINDOW_MS = (100, 150)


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


def ventral_readouts(sim) -> dict:
    """The readouts: while shown (liquid, input rates) and after the offset (liquid, input).

    Returns ``metrics`` (the figure's json) and ``states``, ``predicted``, ``confusion``,
    ``after`` (accuracy per window)."""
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

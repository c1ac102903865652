"""The higher-order control experiment (paper §4.6, §5.6, Fig 17; protocol in docs/higher_order.md).

One seed, all in one ``Network`` (:class:`Rig`) holding the higher-order circuit
(:mod:`circuits.higher_order`) and/or the dorsal stream (:mod:`circuits.dorsal`):

1. **Attractor training** (teacher forcing, :func:`train_attractor`): trials with start forces
   ``F0`` and decay rates ``k`` on a grid; the analog input is the expected force
   ``F0 exp(−k t)``, the start train fires at a rate ∝ ``F0``. A ridge readout of the attractor
   liquid learns the force and is installed in Brian2.
2. **Held-out start values** (:func:`probe_attractor`), each run twice: teacher-forced and free
   running, the readout fed back as the analog input.
3. **Demonstrations**: curved reaches = a straight reach by the NumPy reference controller plus a
   higher-order force ``(F0, k, d)``
   (:func:`analysis.experiments.demonstrations.make_demonstrations`), toward one of four
   objects. Each demonstration is watched in one trial (:func:`watch_demonstrations`): the SOM
   label of the demonstrator's hand (81 labels) enters the planning liquid, its hand enters the
   dorsal grid, the attractor runs free with a random guess of the parameters. The planning
   liquid's MLP readout learns the demonstrator's ``(F0, k)`` (:func:`score_planner`); the
   dorsal stream's ridge readout of the whole watched path learns its start-force vector
   ``F0·d`` (:func:`score_dorsal`). Both are cross-validated over folds of held-out
   demonstrations against a readout trained on shuffled targets (and the dorsal one against the
   same readout of the raw grid and of the grid's trains).

Both engines run it (``simulate(..., engine=)``, :func:`make_rig`): the runtime :class:`Rig` writes
the watched demonstration from a network operation and the trials' inputs from Python; the
standalone rig (:class:`analysis.experiments.higher_order_standalone.StandaloneRig`) builds each
network once and passes them to one ``device.run`` per trial.
"""

from __future__ import annotations

from dataclasses import dataclass

import brian2
import numpy as np
from brian2 import Network, NetworkOperation, SpikeMonitor, StateMonitor, ms, second

from analysis.experiments.demonstrations import make_demonstrations
from analysis.experiments.sizes import SizeTable
from analysis.metrics.liquids import active_fraction, mean_rate_hz
from circuits.dorsal import (
    DorsalConfig,
    build_dorsal_stream,
    raw_grid_features,
)
from circuits.higher_order import (
    TRACE_SCALE,
    HigherOrderConfig,
    attractor_target,
    build_higher_order_circuit,
    fit_attractor_readout,
    fit_planner_readout,
    fit_planner_sequence_readout,
    planner_features,
    planner_sequence_features,
)
from circuits.state_estimation import SymbolicMap, SymbolicMapConfig
from spiking_obs.motor.force import (
    DIRECTIONS,
    HigherOrderForce,
    ReferenceReachConfig,
    demonstrate,
    sample_forces,
)
from spiking_obs.engine import Closing, coupling, register
from spiking_obs.errors import ConfigError
from spiking_obs.motor.primitives import fit_primitives
from spiking_obs.runner.progress import run_report
from spiking_obs.runtime import frozen_gc, rng_for
from spiking_obs.substrate.equations import LIFConfig
from spiking_obs.substrate.readouts import block_average, liquid_states_from_monitor

__all__ = ["START", "RATE_LIQUIDS", "OBJECT_TARGETS", "CONTROL", "CIRCUIT_KEY", "FIG17_CIRCUIT",
           "HigherOrderSizes",
           "SIZES", "Rig", "make_rig", "train_attractor", "probe_attractor", "watch_demonstrations", "score_planner",
           "score_dorsal", "simulate", "straight_reaches"]

#: Hand start (m) of every demonstration, and the object (class k) at each target.
START = (0.0, 0.9)
OBJECT_TARGETS = ((-0.6, 1.4), (0.6, 1.4), (-0.7, 0.9), (0.7, 0.9))

#: The liquids whose rates fig17 reports (rows of ``liquid_rates``: Hz, active fraction).
RATE_LIQUIDS = ("attractor", "planner", "dorsal")

#: The control period: the watcher writes the demonstration, monitors sample, every 10 ms.
CONTROL = 10 * ms

#: The key (after the seed) of the generator the rig's higher-order circuit is drawn from: the
#: structure of Figs 17–20's attractor, which an agent must share to load its readout
#: (:func:`analysis.experiments.agent.trained_agent`).
CIRCUIT_KEY = ("fig17", "circuit")

#: Fig 17's higher-order circuit: the circuit's defaults with the free-running loop's gain at
#: 0.9 (:attr:`~circuits.higher_order.HigherOrderConfig.loop_gain`; the default stays 1). At
#: gain 1 the loop decayed more slowly than desired for every held-out start, most for the
#: fastest decay (14 N, 5 /s: the worst start on every seed); a gain 0.9 adds
#: ``(1 − 0.9) / τ_readout`` = 1 /s to every decay (docs/higher_order.md §5, issue #24 §4:
#: measured over paper seeds 0–4). Teacher forcing, hence the fitted readout, does not depend on
#: it. Only Fig 17 uses this: Figs 18–20's attractors keep their measured configurations.
FIG17_CIRCUIT = HigherOrderConfig(loop_gain=0.9)


@dataclass(frozen=True)
class HigherOrderSizes:
    """Sizes of one run: trial length (s), the attractor's training grid and held-out
    ``(F0, k)`` starts, demonstrations for the planner and the dorsal stream, held-out ones, and
    random guesses per watched demonstration."""

    trial_s: float
    train_f0: tuple
    train_decay: tuple
    test: tuple
    n_demos: int
    n_dorsal_demos: int
    n_test_demos: int
    n_guesses: int


SIZES = SizeTable(
    paper=HigherOrderSizes(trial_s=1.5, train_f0=(5.0, 8.5, 12.0, 15.5, 19.0),
                           train_decay=(1.5, 2.5, 4.0, 6.0),
                           test=((7.0, 2.0), (10.0, 3.5), (14.0, 5.0), (17.0, 3.0)),
                           n_demos=48, n_dorsal_demos=32, n_test_demos=6, n_guesses=2),
    quick=HigherOrderSizes(trial_s=1.0, train_f0=(6.0, 12.0, 18.0), train_decay=(2.0, 4.5),
                           test=((9.0, 3.0), (15.0, 2.5)), n_demos=24, n_dorsal_demos=16,
                           n_test_demos=4, n_guesses=1))


def _demonstrations(n: int, rng: np.random.Generator, prims, config: ReferenceReachConfig,
                    f0_range=(5.0, 18.0), decay_range=(1.5, 6.0), objects=(1,),
                    directions=DIRECTIONS) -> list:
    """``n`` demonstrations from :data:`START`: forces from :func:`sample_forces` along
    ``directions``, toward the objects ``objects`` in turn (default the one object of class 1:
    the readouts learn one object's behaviours; more objects need more demonstrations)."""
    forces = sample_forces(n, rng, f0_range=f0_range, decay_range=decay_range,
                           directions=directions)
    labels = [objects[k % len(objects)] for k in range(n)]
    return make_demonstrations(prims, forces, [(START, OBJECT_TARGETS[o], o) for o in labels],
                               config)


class _Watcher:
    """The experiment's input bridge: every 10 ms it writes the demonstration being watched (its
    SOM label into the planner's population code, its hand into the dorsal grid)."""

    def __init__(self, circuit, dorsal):
        self.circuit, self.dorsal = circuit, dorsal
        self.labels = self.hand = None
        self.t0 = 0.0

    def watch(self, labels, hand, t0) -> None:
        self.labels, self.hand, self.t0 = labels, hand, float(t0 / second)

    def stop(self) -> None:
        self.labels = self.hand = None
        if self.circuit is not None:
            self.circuit.set_som_label(None)
        if self.dorsal is not None:
            self.dorsal.set_hand(None)

    def __call__(self, t):
        if self.hand is None:
            return
        k = min(int(round((float(t / second) - self.t0) / float(CONTROL / second))),
                len(self.hand) - 1)
        if self.circuit is not None and self.labels is not None:
            self.circuit.set_som_label(int(self.labels[k]))
        if self.dorsal is not None:
            self.dorsal.set_hand(self.hand[k])


@register("higher_order", "runtime")
class Rig(Closing):
    """The experiment's one ``Network``: the higher-order circuit and/or the dorsal stream, spike
    monitors on both, the readout unit's monitor and the watcher (a 10 ms network operation).
    The runtime engine's rig; :class:`analysis.experiments.higher_order_standalone.StandaloneRig`
    is the standalone one (:func:`make_rig` picks). Use it as a context manager (or call
    :meth:`close`): the standalone rig holds a build until then.

    Parameters
    ----------
    seed : int
        Seeds Brian2 and every structure.
    trial_s : float
        Length of a trial (s).
    config, dorsal_config : optional
        ``None`` for the default; pass ``False`` to leave that part out.
    """

    engine = "runtime"

    def __init__(self, seed: int, trial_s: float, config=None, dorsal_config=None):
        objs = self._build_parts(seed, trial_s, config, dorsal_config)
        self.watcher = _Watcher(self.circuit, self.dorsal)
        op = NetworkOperation(lambda t: self.watcher(t), dt=CONTROL, when="start",
                              name="fig17_watcher")
        self.net = Network(*objs, op, name="fig17_net")

    def _build_parts(self, seed, trial_s, config, dorsal_config) -> list:
        """The circuit and/or the dorsal stream and their monitors; returns their objects."""
        brian2.seed(int(seed))
        self.seed = int(seed)
        self.trial = trial_s * second
        self.n = int(round(trial_s / float(CONTROL / second)))
        objs = []
        self.circuit = self.dorsal = self.spikes = self.dspikes = None
        #: the dorsal liquid's rates (Hz) in the first watched trial (watch_demonstrations)
        self.first_watch_rates = None
        if config is not False:
            self.config = HigherOrderConfig() if config is None else config
            self.circuit = build_higher_order_circuit(self.config,
                                                      rng=rng_for(self.seed, *CIRCUIT_KEY))
            self.spikes = SpikeMonitor(self.circuit.substrate.neurons, name="fig17_spikes")
            self.unit = StateMonitor(self.circuit.unit, ["out", "drive", "teacher"], record=0,
                                     dt=CONTROL, name="fig17_unit")
            objs += [*self.circuit.objects, self.spikes, self.unit]
        if dorsal_config is not False:
            self.dorsal = build_dorsal_stream(dorsal_config,
                                              rng=rng_for(self.seed, "fig17", "dorsal"))
            self.dspikes = SpikeMonitor(self.dorsal.substrate.neurons, name="fig17_dorsal_spikes")
            objs += [*self.dorsal.objects, self.dspikes]
        self._reset_rng = rng_for(self.seed, "fig17", "reset")
        return objs

    @property
    def t(self):
        """The network time at the end of the last trial."""
        return self.net.t

    def set_readout(self, readout) -> None:
        """Install a fitted attractor readout for the following trials."""
        self.circuit.set_weights(readout)

    def run_trial(self, force=None, closed=False, object_label=None, watch=None, duration=None,
                  reset_rng=None):
        """One trial (``duration`` s, default the rig's trial): fresh liquids, the circuit set for
        ``force`` (teacher forcing or free running), optionally watching ``watch = (labels,
        hand)``. Returns ``(t0, states, traces)``: liquid states (10 ms samples) per liquid name,
        the unit's traces. ``reset_rng``: the generator of the fresh liquids' potentials (default
        the rig's own, drawn from in trial order; a keyed one makes the trial independent of
        what ran before)."""
        trial = self.trial if duration is None else duration * second
        n = int(round(float(trial / CONTROL)))
        parts = [p for p in (self.circuit, self.dorsal) if p is not None]
        for p in parts:
            p.substrate.reset_state(self._reset_rng if reset_rng is None else reset_rng)
        t0 = self.net.t
        if self.circuit is not None:
            self.circuit.start_trial(force, t0, closed=closed, object_label=object_label)
        if watch is not None:
            self.watcher.watch(*watch, t0)
        with frozen_gc():
            self.net.run(trial, namespace={}, **run_report())
        self.watcher.stop()
        return (t0, *self._read_trial(t0, self.net.t, n, self.spikes, self.dspikes))

    def _read_trial(self, t0, t_stop, n: int, spikes, dspikes) -> tuple:
        """The trial's liquid states per liquid name (from the spike records ``spikes`` of the
        circuit, ``dspikes`` of the dorsal stream: the monitors, whose earlier trials' spikes
        still add their decaying tails to the first samples) and the unit's traces."""
        states, traces = {}, {}
        if self.circuit is not None:
            for name in ("attractor", "planner"):
                states[name] = liquid_states_from_monitor(
                    spikes, t_stop=t_stop, neurons=self.circuit.substrate[name], t_start=t0)[1]
            traces = {k: np.asarray(getattr(self.unit, k)[0][-n:])
                      for k in ("out", "drive", "teacher")}
        if self.dorsal is not None:
            states["dorsal"] = liquid_states_from_monitor(
                dspikes, t_stop=t_stop, neurons=self.dorsal.liquid, t_start=t0)[1]
        return states, traces


def make_rig(seed: int, trial_s: float, config=None, dorsal_config=None,
             engine: str | None = None):
    """The rig of ``engine`` (:mod:`spiking_obs.engine`'s, default ``"runtime"``): :class:`Rig`
    or :class:`~analysis.experiments.higher_order_standalone.StandaloneRig`, the same
    parameters and methods."""
    import analysis.experiments.higher_order_standalone  # noqa: F401  (registers "standalone")

    return coupling("higher_order", engine)(seed, trial_s, config, dorsal_config)


def train_attractor(rig: Rig, f0s, decays, labels=None) -> None:
    """Teacher-forced trials on the grid ``f0s × decays``, each under every object label of
    ``labels`` (default every class); fit the ridge readout and install it in Brian2.

    The object label is a nuisance input to the attractor: a label never seen in training
    shifts the readout, and the free-running loop then runs away to the clip.
    """
    c = rig.config
    labels = range(c.n_classes) if labels is None else labels
    x, y = [], []
    for f0 in f0s:
        for k in decays:
            for label in labels:
                _, st, tr = rig.run_trial(HigherOrderForce(f0, k, c.direction), closed=False,
                                          object_label=int(label))
                x.append(st["attractor"])
                y.append(attractor_target(tr["teacher"], k, c))
    rig.set_readout(fit_attractor_readout(x, y, alpha=c.ridge_alpha))


def probe_attractor(rig: Rig, tests, duration=None) -> dict:
    """Each held-out ``(F0, k)`` teacher-forced, then free running (``duration`` s, default the
    rig's trial): per-block arrays (normalised force), the free-running drive, the raster of the
    first free-running trial."""
    out = {k: [] for k in ("desired", "forced", "free", "free_drive")}
    for j, (f0, k) in enumerate(tests):
        force = HigherOrderForce(f0, k, rig.config.direction)
        _, _, tr = rig.run_trial(force, closed=False, object_label=0, duration=duration)
        out["desired"].append(block_average(tr["teacher"], drop_partial=True))
        out["forced"].append(block_average(tr["out"], drop_partial=True))
        t0, _, tr = rig.run_trial(force, closed=True, object_label=0, duration=duration)
        out["free"].append(block_average(tr["out"], drop_partial=True))
        out["free_drive"].append(tr["drive"])
        if j == 0:
            sel = np.asarray(rig.spikes.t[:] >= t0)
            out["raster_i"] = np.asarray(rig.spikes.i[:])[sel]
            out["raster_t"] = np.asarray((rig.spikes.t[:][sel] - t0) / second)
            span = float(rig.t / second) - float(t0 / second)
            out["liquid_rates"] = [_rates(rig.spikes, rig.circuit.substrate[name], t0, span)
                                   for name in ("attractor", "planner")]
    res = {k: np.asarray(v) for k, v in out.items()}
    res["test_forces"] = np.array(tests, dtype=float)
    res["attractor_start"] = rig.circuit.attractor.start
    res["attractor_size"] = rig.circuit.attractor.size
    return res


def _rates(monitor, handle, t0, span: float) -> tuple:
    """Mean rate (Hz) and active fraction of one liquid from ``t0`` over ``span`` s."""
    i, t = handle.spikes(monitor)
    t = np.asarray((t - t0) / second)
    return (mean_rate_hz(i, t, handle.size, 0.0, span),
            active_fraction(i, t, handle.size, 0.0, span))


def watch_demonstrations(rig: Rig, demos, som=None, n_guesses: int = 1) -> list:
    """One trial per demonstration (and guess): the planner sees its SOM labels with the
    attractor running free on a random guess, the dorsal grid its hand. Returns rows
    ``(demo index, planner states or None, dorsal states or None)``."""
    c = rig.circuit and rig.config
    guess_rng = rng_for(rig.seed, "fig17", "guesses")
    rows = []
    for i, demo in enumerate(demos):
        hand = demo.hand[:rig.n]
        labels = som.label(hand) if som is not None else None
        for _ in range(n_guesses if c else 1):
            guess = HigherOrderForce(float(guess_rng.uniform(5.0, 18.0)),
                                     float(guess_rng.uniform(*c.decay_range)),
                                     c.direction) if c else None
            t0, st, _ = rig.run_trial(guess, closed=True, object_label=demo.object_label,
                                      watch=(labels, hand))
            if not rows and rig.dorsal is not None:      # the first watched trial's rates
                rig.first_watch_rates = _rates(rig.dspikes, rig.dorsal.liquid, t0,
                                               float(rig.trial / second))
            rows.append((i, st.get("planner"), st.get("dorsal")))
    return rows


def _split(rows, test_ids, seed):
    train = [r for r in rows if r[0] not in test_ids]
    test = [r for r in rows if r[0] in test_ids]
    perm = rng_for(int(seed), "fig17", "shuffle").permutation(len(train))
    return train, test, perm


#: Ridge penalty of the label-sequence control (its features, a SOM node's row and column, lie
#: in [0, 1]; the liquid's and the input trains' are 30 ms traces, up to ~3).
LABEL_ALPHA = 0.1

#: Time constant (s) of the liquid state's filter (the substrate's ``LIFConfig.tau_state``,
#: docs/model.md §3), for the input-train control.
STATE_TAU_S = float(LIFConfig().tau_state / second)


def _label_nodes(labels, side: int, who: str) -> np.ndarray:
    """The (row, column) of every SOM label, each normalised to [0, 1] (``(n, 2)``)."""
    lab = np.asarray(labels)
    if lab.ndim != 1 or lab.size == 0 or not np.issubdtype(lab.dtype, np.integer) \
            or lab.min() < 0 or lab.max() >= side ** 2:
        raise ConfigError(f"{who}.labels: expected a 1-D sequence of SOM labels in "
                          f"[0, {side ** 2}), got {labels!r}")
    return np.stack([lab // side, lab % side], axis=-1) / max(side - 1, 1)


def label_sequence_features(labels, side: int, samples_per_block: int = 10) -> np.ndarray:
    """The SOM label sequence itself as a readout's features: the label's node row and column
    (each normalised to [0, 1], as the planner's population code encodes them) averaged over
    every 100 ms block, concatenated (``(n_blocks · 2,)``). What a readout of the labels alone
    recovers is the upper bound of any readout of the planning liquid, which sees them only
    through Poisson trains and its own noise."""
    rc = _label_nodes(labels, side, "label_sequence_features")
    return block_average(rc, samples_per_block, drop_partial=True).ravel()


def input_train_features(labels, config: HigherOrderConfig, rng: np.random.Generator,
                         samples_per_block: int = 10) -> np.ndarray:
    """The planner's SOM input trains without the liquid: Poisson trains at the eq-12 rates of
    the label sequence (10 ms bins), filtered like a liquid state (30 ms exponential trace),
    averaged over every 100 ms block, concatenated (``(n_blocks · 2 · n_per_dim,)``). A readout
    of these is the dorsal stream's raw-grid control for the planner: what the input code
    carries before the liquid."""
    from spiking_obs.substrate.encoders import population_rates

    rc = _label_nodes(labels, config.som_side, "input_train_features")
    rates = population_rates(rc, config.n_per_dim, rng=rng)           # Hz, (n_samples, rows)
    trace = _state_trace(rng.poisson(rates * float(CONTROL / second)))
    return block_average(trace, samples_per_block, drop_partial=True).ravel()


def score_planner(demos, rows, folds, config: HigherOrderConfig, seed: int,
                  sequence_alpha: float = 10.0, labels=None) -> dict:
    """The planner's readouts of the demonstrator's ``(F0, k)``, cross-validated: for each fold
    of ``folds`` (sets of demonstration indices), readouts trained on the other demonstrations
    (and on their shuffled targets) estimate the fold's demonstrations.

    * ``planner_estimate``: the paper's readout, an MLP trained at every 100 ms block on the
      states of every block up to that moment (:func:`~circuits.higher_order.planner_features`)
      to give ``(F0, k)``; a demonstration's estimate is its output at the last block, which has
      seen every label (the mean over its guesses);
    * ``planner_sequence_estimate``: a ridge readout (α = ``sequence_alpha``) of the whole
      movement's block means (:func:`~circuits.higher_order.planner_sequence_features`), one row
      per watched movement, as the observation experiment reads its planner;
    * with ``labels`` (each demonstration's SOM labels, one per 10 ms), two controls without
      the liquid, ridge readouts of the same folds: ``planner_labels_estimate`` of the label
      sequence itself (:func:`label_sequence_features`, α = :data:`LABEL_ALPHA`: the upper
      bound) and ``planner_input_estimate`` of the SOM input trains
      (:func:`input_train_features`, α = ``sequence_alpha``).

    Returns truth and estimates in N and 1/s for every demonstration of the folds, in order
    (``planner_ids``)."""
    c = config
    norm = np.array([[c.normalise_f0(d.force.f0), c.normalise_decay(d.force.decay)]
                     for d in demos])
    lo, hi = c.decay_range
    scale, offset = np.array([c.force_scale, hi - lo]), np.array([0.0, lo])
    ids = sorted(set().union(*folds))
    kinds = ("", "_sequence") + (() if labels is None else ("_labels", "_input"))
    est = {f"{kind}{tag}": {} for kind in kinds for tag in ("", "_shuffled")}
    controls = {}
    if labels is not None:
        gen = rng_for(int(seed), "fig17", "input-trains")
        controls = {"_labels": (np.array([label_sequence_features(lab, c.som_side)
                                          for lab in labels]), LABEL_ALPHA),
                    "_input": (np.array([input_train_features(lab, c, gen) for lab in labels]),
                               sequence_alpha)}
    for fold in folds:
        train, test, perm = _split(rows, fold, seed)
        feats = [planner_features(r[1]) for r in train]
        nb = feats[0].shape[0]
        x = np.concatenate(feats)
        seq = np.array([planner_sequence_features(r[1]) for r in train])
        for tag, idx in (("", [r[0] for r in train]), ("_shuffled", [train[p][0] for p in perm])):
            ro = fit_planner_readout(x, np.repeat(norm[idx], nb, axis=0), seed=int(seed))
            ridge = fit_planner_sequence_readout(seq, norm[idx], alpha=sequence_alpha)
            for r in test:
                est[tag].setdefault(r[0], []).append(
                    ro.predict(planner_features(r[1])[-1:] / TRACE_SCALE)[0])
                est[f"_sequence{tag}"].setdefault(r[0], []).append(
                    ridge.predict(planner_sequence_features(r[1])[None])[0])
            train_ids = sorted({r[0] for r in train})
            y = norm[train_ids] if tag == "" else norm[idx][
                [[r[0] for r in train].index(i) for i in train_ids]]
            for kind, (feats_c, a) in controls.items():
                ro_c = fit_planner_sequence_readout(feats_c[train_ids], y, alpha=a)
                for i in sorted(fold):
                    est[f"{kind}{tag}"][i] = [ro_c.predict(feats_c[i][None])[0]]
    out = {"planner_truth": norm[ids] * scale + offset, "planner_ids": np.array(ids)}
    for key, by_demo in est.items():
        e = np.array([np.mean(by_demo[i], axis=0) for i in ids])
        kind = next((k for k in kinds[1:] if key.startswith(k)), "")
        tag = key[len(kind):]
        out[f"planner{kind}_estimate{tag}"] = np.clip(e, 0, 1) * scale + offset
    return out


#: Ridge penalty of the dorsal readouts of a whole watched path (liquid, raw grid, grid trains:
#: the same readout on each). Offline at paper size, seeds 0–4, α 1 and 10 gave the liquid the
#: same error (4.30, 4.32 N on the last fold) and the raw grid its best (docs/higher_order.md §4).
DORSAL_ALPHA = 1.0


def _state_trace(counts) -> np.ndarray:
    """Spike counts per 10 ms sample ``(n_samples, rows)`` filtered as a liquid state is (the
    exponential trace of :data:`STATE_TAU_S`, sampled every control period)."""
    counts = np.asarray(counts, float)
    decay = np.exp(-float(CONTROL / second) / STATE_TAU_S)
    trace = np.zeros_like(counts)
    for k in range(len(counts)):
        trace[k] = (trace[k - 1] * decay if k else 0.0) + counts[k]
    return trace


def score_dorsal(demos, rows, folds, force_scale: float, seed: int, n: int,
                 alpha: float = DORSAL_ALPHA) -> dict:
    """The dorsal stream's readout of each demonstration's start-force vector ``F0·d`` (N),
    cross-validated: for each fold of ``folds`` (sets of demonstration indices) a ridge readout
    (α = ``alpha``) trained on the other demonstrations estimates the fold's.

    The readout sees the whole watched path: the mean liquid state of every 100 ms block,
    concatenated (:func:`~circuits.higher_order.planner_sequence_features`, one row per watched
    demonstration, as the planner's sequence readout) — the paper's readout "trained for every
    label presented to the circuit up to that moment", read at the last block. Controls, the same
    readout on the same folds: ``_shuffled`` (targets permuted across the training
    demonstrations), ``_raw_grid`` (the grid's noise-free rates, as spike counts per 10 ms
    filtered as the liquid state is: what the liquid's input carries) and ``_grid_trains`` (the
    grid's Poisson trains at those rates, filtered alike: the input as the liquid receives it).
    ``n``: samples per watched trial. Returns ``dorsal_truth`` and ``dorsal_estimate{tag}``
    ``(n_demos, 2)`` for the folds' demonstrations in order (``dorsal_ids``)."""
    dt = float(CONTROL / second)
    gen = rng_for(int(seed), "fig17", "dorsal-grid-trains")
    grid = [raw_grid_features(demos[r[0]].hand[:n]) * dt for r in rows]
    feats = {"": [r[2] for r in rows],
             "_raw_grid": [_state_trace(g) for g in grid],
             "_grid_trains": [_state_trace(gen.poisson(g)) for g in grid]}
    feats = {k: np.array([planner_sequence_features(f) for f in v]) for k, v in feats.items()}
    vec = np.array([demos[r[0]].force.f0 * demos[r[0]].force.unit_vector for r in rows])
    row_of = {r[0]: j for j, r in enumerate(rows)}
    ids = sorted(set().union(*folds))
    est = {}
    for fold in folds:
        train, test, perm = _split(rows, fold, seed)
        tr = [row_of[r[0]] for r in train]
        te = [row_of[r[0]] for r in test]
        for tag, x, y in (("", feats[""], vec[tr]), ("_shuffled", feats[""], vec[tr][perm]),
                          ("_raw_grid", feats["_raw_grid"], vec[tr]),
                          ("_grid_trains", feats["_grid_trains"], vec[tr])):
            ro = fit_planner_sequence_readout(x[tr], y / force_scale, alpha=alpha)
            for j, e in zip(te, ro.predict(x[te])):
                est.setdefault(tag, {})[rows[j][0]] = e * force_scale
    out = {"dorsal_truth": vec[[row_of[i] for i in ids]], "dorsal_ids": np.array(ids)}
    for tag, by_demo in est.items():
        out[f"dorsal_estimate{tag}"] = np.array([by_demo[i] for i in ids])
    return out


def simulate(seed: int, sizes: HigherOrderSizes, config: HigherOrderConfig | None = None,
             dorsal_config: DorsalConfig | None = None, engine: str | None = None) -> dict:
    """Run the Fig 17 experiment for one seed and return its arrays (see the module docstring)
    on ``engine`` (:mod:`spiking_obs.engine`'s, default ``"runtime"``; :func:`make_rig`).

    Returns
    -------
    dict
        ``test_forces`` (n, 2) F0, k; ``desired``/``forced``/``free`` (n, n_blocks) normalised
        force per 100 ms block (desired, teacher-forced readout, free-running readout);
        ``free_drive`` (n, n_samples) the analog input while free running; ``demos``; planner and
        dorsal truths and held-out estimates; the raster of the first free-running trial;
        ``straight``: :func:`straight_reaches` of the demonstrations.
    """
    config = FIG17_CIRCUIT if config is None else config
    dorsal_config = DorsalConfig() if dorsal_config is None else dorsal_config
    with make_rig(seed, sizes.trial_s, config, dorsal_config=False, engine=engine) as rig:
        train_attractor(rig, sizes.train_f0, sizes.train_decay)
        result = probe_attractor(rig, sizes.test)
        prims = fit_primitives(rng=rng_for(int(seed), "fig17", "primitives"), n_samples=1000,
                               n_test=200)
        reach = ReferenceReachConfig(duration=sizes.trial_s)
        # the planner belongs to its circuit's primitive: its demonstrations bend along it
        demos = _demonstrations(sizes.n_demos, rng_for(int(seed), "fig17", "demos"), prims,
                                reach, decay_range=config.decay_range,
                                directions=(config.direction,))
        som = SymbolicMap(SymbolicMapConfig(n_labels=config.som_side ** 2),
                          rng=rng_for(int(seed), "fig17", "som")).fit(
            np.concatenate([d.hand for d in demos]))
        rows = watch_demonstrations(rig, demos, som, sizes.n_guesses)
        labels = [som.label(d.hand[:rig.n]) for d in demos]
    folds = [set(range(k, min(k + sizes.n_test_demos, len(demos))))
             for k in range(0, len(demos), sizes.n_test_demos)]
    result.update(score_planner(demos, rows, folds, config, seed, labels=labels))
    # the dorsal stream sees demonstrations along every primitive
    with make_rig(seed, sizes.trial_s, config=False, dorsal_config=dorsal_config,
                  engine=engine) as rig_d:
        dorsal_demos = _demonstrations(sizes.n_dorsal_demos,
                                       rng_for(int(seed), "fig17", "dorsal_demos"), prims, reach,
                                       decay_range=config.decay_range)
        d_rows = watch_demonstrations(rig_d, dorsal_demos)
    result["liquid_rates"] = np.vstack([result["liquid_rates"], [rig_d.first_watch_rates]])
    d_folds = [set(range(k, min(k + sizes.n_test_demos, len(dorsal_demos))))
               for k in range(0, len(dorsal_demos), sizes.n_test_demos)]
    result.update(score_dorsal(dorsal_demos, d_rows, d_folds, dorsal_config.force_scale, seed,
                               rig_d.n))
    result["demos"] = demos + dorsal_demos
    result["rows"] = rows      # (demo, planner states, dorsal states) per trial; not saved
    result["test_demo_ids"] = result["planner_ids"]
    result["straight"] = straight_reaches(prims, result["demos"], reach)
    return result


def straight_reaches(prims, demos, reach: ReferenceReachConfig) -> dict:
    """Per object label, the reference controller's reach to that object with no extra force
    (the straight reach each demonstration bends away from)."""
    return {d.object_label: demonstrate(prims, d.start, d.target,
                                        HigherOrderForce(0.0, 1.0, "up"), reach)
            for d in demos}



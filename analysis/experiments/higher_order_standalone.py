"""The Fig 17 rig on the standalone engine: one ``cpp_standalone`` build, one run per trial.

:class:`StandaloneRig` is :class:`~analysis.experiments.higher_order.Rig` (the same circuits,
monitors, methods and protocol: :func:`~analysis.experiments.higher_order.simulate` runs on
either) with the runtime rig's Python parts moved out of the run:

* the watcher (a network operation) becomes :mod:`circuits.higher_order_loop`: the watched
  demonstration's rates, one row per control period, computed in Python before the run (the
  SOM code's eq-12 noise drawn from the input's generator in the order the watcher draws it);
* what Python writes between trials on the runtime engine (the liquids' fresh potentials, the
  start-force, decay and object rates, the readout unit's teacher and mode, the fitted readout
  weights) becomes the run's ``run_args``, with a seed for the run's ``rand()``.

The network is built and compiled once (:class:`spiking_obs.engine.StandaloneBuild`); every
trial is a ``device.run(run_args=...)`` of the same program, from ``t = 0`` (the runtime engine's
trials follow one another in network time; the teacher's onset is the trial's start in both).
Differences by design: the Poisson draws come from another stream (each run reseeds ``rand()``
from the rig's seed and the run's index), and each run starts from the built state of the
synapses and currents, which is the state ``Substrate.reset_state`` gives (the runtime engine
resets them before every trial too).
"""

from __future__ import annotations

import numpy as np
from brian2 import Hz, Network, defaultclock, mV, second

from circuits.higher_order_loop import build_watch_loop
from spiking_obs.engine import StandaloneBuild, register
from spiking_obs.errors import ConfigError
from spiking_obs.runner.progress import run_report
from spiking_obs.runtime import rng_for

from .higher_order import CONTROL, Rig

__all__ = ["StandaloneRig", "TAIL_S"]

#: How far back (s) earlier runs' spikes are kept for a trial's liquid states: their tails decay
#: by exp(-1 s / 30 ms) ≈ 3e-15 over it.
TAIL_S = 1.0


class _SpikeRecord:
    """Spikes (``i``, ``t`` as a Quantity) of a monitor's ``source``: what
    :func:`~spiking_obs.substrate.readouts.liquid_states_from_monitor` reads of a monitor."""

    def __init__(self, source, i, t_s):
        self.source, self.i, self._t = source, np.asarray(i), np.asarray(t_s, dtype=float)

    @property
    def t(self):
        return self._t * second

    @property
    def latest(self) -> float:
        """The last spike's time (s; -inf without spikes)."""
        return float(self._t.max()) if self._t.size else -np.inf

    def shifted(self, by_s: float) -> _SpikeRecord:
        return _SpikeRecord(self.source, self.i, self._t + by_s)

    @classmethod
    def join(cls, source, records) -> _SpikeRecord:
        return cls(source, np.concatenate([r.i for r in records]),
                   np.concatenate([r._t for r in records]))


@register("higher_order", "standalone")
class StandaloneRig(Rig):
    """The Fig 17 rig built once under ``cpp_standalone`` (parameters as
    :class:`~analysis.experiments.higher_order.Rig`; ``directory``: the project directory,
    default a slot of :func:`spiking_obs.engine.standalone_directory`). Use it as a context
    manager (or call :meth:`close`): it holds Brian2's device until then.

    Attributes
    ----------
    build : spiking_obs.engine.StandaloneBuild
        Its ``timings`` hold the build's and the last run's seconds.
    loop : circuits.higher_order_loop.WatchLoop
    """

    engine = "standalone"

    def __init__(self, seed: int, trial_s: float, config=None, dorsal_config=None,
                 directory: str | None = None):
        kind = "+".join(k for k, v in (("circuit", config), ("dorsal", dorsal_config))
                        if v is not False)
        n = int(round(trial_s / float(CONTROL / second)))
        self.build = StandaloneBuild(f"fig17-{kind or 'empty'}-{n}", directory=directory)
        try:
            self._build(seed, trial_s, config, dorsal_config)
        except BaseException:
            self.build.close()
            raise

    def _build(self, seed, trial_s, config, dorsal_config) -> None:
        objs = self._build_parts(seed, trial_s, config, dorsal_config)
        watched = {}
        if self.circuit is not None:
            watched["som"] = self.circuit.som_input
        if self.dorsal is not None:
            watched["grid"] = self.dorsal.grid
        self.loop = build_watch_loop(watched, self.n, period=CONTROL, prefix="fig17_loop")
        # the built state is a reset one: every run starts there (its potentials: run_args)
        for p in self._parts():
            p.substrate.reset_state(rng_for(self.seed, "fig17", "built-state"))
        self.net = Network(*objs, *self.loop.objects, name="fig17_net")
        self._seeds = rng_for(self.seed, "fig17", "brian2", "runs")
        self._carried: dict = {}
        # the readout's two variables, taken once: a run_args key is a variable view, and a
        # second view of the same variable is a new key (so set_readout can be called again)
        self._readout_keys = None if self.circuit is None else (
            self.circuit.readout_synapses.w_ro, self.circuit.unit.out_bias)
        self._history: dict = {}
        self.build.build(self.net, self.trial)

    def _parts(self) -> list:
        return [p for p in (self.circuit, self.dorsal) if p is not None]

    @property
    def t(self):
        """The end of the last trial (every run starts at ``t = 0`` and lasts a trial)."""
        return self.trial

    def close(self) -> None:
        """Give Brian2's device back (read what you need first: the monitors are unusable
        afterwards)."""
        self.build.close()

    def set_readout(self, readout) -> None:
        """Carry a fitted attractor readout into the following runs."""
        c = self.circuit
        w, bias = c.readout_values(readout)
        w_key, bias_key = self._readout_keys
        self._carried[w_key] = w
        self._carried[bias_key] = bias
        c.fitted = True

    def run_trial(self, force=None, closed=False, object_label=None, watch=None, duration=None,
                  reset_rng=None):
        """As :meth:`Rig.run_trial` (``duration``: the rig's trial only, the build's length);
        ``t0`` is always 0 s."""
        if duration is not None and abs(float(duration) - float(self.trial / second)) > float(
                defaultclock.dt / second) / 2:
            raise ConfigError(f"StandaloneRig.run_trial.duration: the build runs trials of "
                              f"{float(self.trial / second)} s; got {duration!r} (build a rig of "
                              f"that trial length)")
        rng = self._reset_rng if reset_rng is None else reset_rng
        args = {p.substrate.neurons.v: p.substrate.reset_potentials(rng) * mV
                for p in self._parts()}
        t0 = 0 * second
        if self.circuit is not None:
            args.update(self._circuit_args(force, t0, closed, object_label))
        args.update(self.loop.run_args(self._watched_rates(watch),
                                       seed=int(self._seeds.integers(2**31))))
        self.build.run({**self._carried, **args})
        report = run_report().get("report")
        if report is not None:      # the run's simulated seconds, as Brian2 reports a runtime run
            report(self.build.timings["run_s"] * second, 1.0, 0 * second, self.trial)
        recent = {k: self._recent(k, m) for k, m in (("spikes", self.spikes),
                                                      ("dspikes", self.dspikes)) if m is not None}
        return (t0, *self._read_trial(t0, self.trial, self.n, recent.get("spikes"),
                                      recent.get("dspikes")))

    def _recent(self, key: str, monitor) -> _SpikeRecord:
        """This run's spikes of ``monitor`` and those of the runs before it within
        :data:`TAIL_S`, shifted to the times they had before this run's start (the runtime
        engine's liquid states see the earlier trials' spikes in its one monitor)."""
        now = _SpikeRecord(monitor.source, np.asarray(monitor.i[:]),
                           np.asarray(monitor.t[:] / second))
        trial = float(self.trial / second)
        shifted = [r.shifted(-trial) for r in self._history.get(key, [])]
        kept = [r for r in shifted if r.latest > -TAIL_S]
        self._history[key] = [*kept, now]
        return _SpikeRecord.join(monitor.source, [*kept, now])

    def _circuit_args(self, force, t0, closed: bool, object_label) -> dict:
        """The circuit's inputs and readout unit for one trial (:meth:`start_trial`'s writes)."""
        c = self.circuit
        inputs = c.substrate.inputs
        rates = np.zeros(len(inputs))
        start, decay = c.start_rates(force.f0, force.decay)
        for handle, r in ((c.start_input, start), (c.decay_input, decay),
                          (c.object_input, c.object_rates(object_label))):
            rates[handle.start:handle.stop] = r
        args = {inputs.rate_base: rates * Hz}     # the SOM rows: the loop writes them
        for name, value in c.unit_values(force, t0, closed=closed).items():
            args[getattr(c.unit, name)] = value
        return args

    def _watched_rates(self, watch) -> dict:
        """Per watched input, its rates (Hz) in each control period of the run: the watcher's
        writes for ``watch = (labels, hand)`` (``None``: the inputs at rest)."""
        c, d, n = self.circuit, self.dorsal, self.n
        labels, hand = (None, None) if watch is None else watch
        rates = {}
        if c is not None:
            if labels is None or hand is None:
                rates["som"] = np.zeros((n, c.som_input.size))
            else:       # the watcher's sample index, period by period (its noise in that order)
                k = np.minimum(np.arange(n), len(hand) - 1)
                rates["som"] = np.array([c.som_input.rates_for(c.som_values(int(labels[j])))
                                         for j in k])
        if d is not None:
            if hand is None:
                rates["grid"] = np.tile(d.grid.rates_for(None), (n, 1))
            else:
                k = np.minimum(np.arange(n), len(hand) - 1)
                rates["grid"] = np.array([d.grid.rates_for(np.asarray(hand[j], float))
                                          for j in k])
        return rates

"""The watched inputs of Fig 17 as Brian2 code: the standalone engine's coupling of
:mod:`circuits.higher_order` and :mod:`circuits.dorsal`.

On the runtime engine a Python network operation (the experiment's watcher) writes, every control
period, the demonstration being watched into the circuits: the SOM label of the demonstrator's
hand into the planner's eq-12 population code (:meth:`HigherOrderCircuit.set_som_label`) and the
hand into the dorsal grid (:meth:`DorsalStream.set_hand`). Here the same rates are a
``TimedArray`` per watched input, one row per control period, computed in Python before the run
(the population code's noise drawn from the input's own generator, in the order the watcher
draws it) and passed in ``run_args``; synapses from a one-element loop group copy the period's
rates into the inputs' ``rate_base`` at every step (``start`` slot), as the watcher writes them.
A run that watches nothing plays the inputs' rest rates (the code silenced, every grid cell at
``rate_out``).

``{prefix}`` (``NeuronGroup``, one element)
    reseeds ``rand()`` at a run's first step from ``trial_seed`` (a ``run_args`` value: the
    compiled seed is the same in every run).
``{prefix}_{input}`` (loop → the input's rows of the merged input group)
    ``rate_base_post = {prefix}_{input}_rates(t, row)``.
"""

from __future__ import annotations

import numpy as np
from brian2 import Hz, NeuronGroup, Synapses, TimedArray

from spiking_obs.config import check_int
from spiking_obs.engine import reseed_function
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import connect

__all__ = ["WatchLoop", "build_watch_loop"]

_LOOP_MODEL = """
ticks : 1
trial_seed : 1
fn_out : 1
"""
_LOOP_CODE = """
fn_out = reseed_random(trial_seed, int(ticks < 0.5))
ticks = ticks + 1
"""


class WatchLoop:
    """The built Brian2 inputs of the watched demonstrations (:func:`build_watch_loop`).

    Attributes
    ----------
    group : brian2.NeuronGroup
        The loop (``trial_seed``).
    arrays : dict
        Per watched input (its name in ``inputs``), the ``TimedArray`` of its rates (Hz,
        ``(n_samples, rows)``).
    n_samples : int
        Control periods a run's rates hold.
    objects : list
        Every Brian2 object of the loop, for a ``Network``.
    """

    def __init__(self, group, arrays, synapses, sizes, n_samples):
        self.group, self.arrays, self.synapses = group, arrays, synapses
        self._sizes, self.n_samples = sizes, n_samples

    @property
    def objects(self) -> list:
        return [self.group, *self.synapses]

    def run_args(self, rates: dict, *, seed: int) -> dict:
        """``run_args`` of one run: each watched input's rates (Hz, ``(n_samples, rows)``, an
        array per name of :attr:`arrays`) and the seed of the run's ``rand()``."""
        if set(rates) != set(self.arrays):
            raise ConfigError(f"WatchLoop.run_args.rates: expected rates for {sorted(self.arrays)},"
                              f" got {sorted(rates)}")
        args = {self.group.trial_seed: float(seed)}
        for name, r in rates.items():
            r = np.asarray(r, dtype=float)
            shape = (self.n_samples, self._sizes[name])
            if r.shape != shape or not np.all(np.isfinite(r)) or np.any(r < 0):
                raise ConfigError(f"WatchLoop.run_args.rates[{name!r}]: expected finite rates "
                                  f">= 0 (Hz) of shape {shape}, got shape {r.shape}")
            args[self.arrays[name]] = np.ascontiguousarray(r) * Hz
        return args


def build_watch_loop(inputs: dict, n_samples: int, *, period, prefix: str = "watch_loop"
                     ) -> WatchLoop:
    """Build the loop that plays the watched inputs ``inputs`` (name → input handle of a merged
    input group: ``circuit.som_input``, ``dorsal.grid``) from ``TimedArray`` s of ``n_samples``
    rows, one per control ``period`` (never runs anything).

    The arrays' length is in the build's code, so it is the longest run's (a trial of the rig).
    """
    n = check_int("build_watch_loop", "n_samples", n_samples, minimum=1)
    if not inputs:
        raise ConfigError("build_watch_loop.inputs: expected at least one watched input, got none")
    group = NeuronGroup(1, _LOOP_MODEL, name=prefix,
                        namespace={"reseed_random": reseed_function()})
    group.run_regularly(_LOOP_CODE, when="start", order=-1, name=f"{prefix}_code")
    arrays, synapses, sizes = {}, [], {}
    for name, handle in inputs.items():
        ta_name = f"{prefix}_{name}_rates"
        arrays[name] = TimedArray(np.zeros((n, handle.size)) * Hz, dt=period, name=ta_name)
        sizes[name] = handle.size
        syn = Synapses(group, handle.group, "row : integer (constant)", name=f"{prefix}_{name}",
                       namespace={ta_name: arrays[name]})
        rows = np.arange(handle.start, handle.stop, dtype=np.int32)
        connect(syn, i=np.zeros_like(rows), j=rows)
        syn.row = np.arange(handle.size)
        syn.run_regularly(f"rate_base_post = {ta_name}(t, row)", when="start", order=0,
                          name=f"{prefix}_{name}_code")
        synapses.append(syn)
    return WatchLoop(group, arrays, synapses, sizes, n)

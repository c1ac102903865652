"""Experiments: everything that owns a Brian2 ``Network``, a protocol, sizes or a cache.

One module per experiment (``reward``, ``columns``, ``primitives``, ``state_estimation``,
``reaching``, ``higher_order``, ``observation``, ``demonstrations``, ``visual``); sizes follow one
convention (:mod:`analysis.experiments.sizes`) and every value computed once and reused lives in
the one store (:mod:`analysis.experiments.store`). Figures call experiments; circuits never run.
"""

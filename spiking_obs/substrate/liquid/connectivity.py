"""Pure structure of a liquid, numpy only: grid positions, lambda connectivity, dynamic-synapse draws."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from brian2 import (
    amp,
    second,
)

from spiking_obs.substrate.equations import (
    CONNECTION_TYPES,
    DynamicSynapseConfig,
    draw_amplitudes,
    draw_positive,
)


def grid_positions(shape: Sequence[int]) -> np.ndarray:
    """Integer grid coordinates of a liquid, shape ``(prod(shape), 3)``, C order."""
    a, b, c = (int(s) for s in shape)
    g = np.indices((a, b, c)).reshape(3, -1).T
    return g.astype(float)


def lambda_connectivity(positions: np.ndarray, is_exc: np.ndarray, config: DynamicSynapseConfig,
                        rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw connections with probability ``C_type exp(-(d/λ)^2)``.

    Returns ``(pre, post, type_index)`` (local indices; ``type_index`` into
    :data:`~spiking_obs.substrate.equations.CONNECTION_TYPES`), ordered by pre then post.
    """
    pos = np.asarray(positions, dtype=float)
    exc = np.asarray(is_exc, dtype=bool)
    d2 = np.sum((pos[:, None, :] - pos[None, :, :]) ** 2, axis=-1)
    # type index: 0 ee, 1 ei, 2 ie, 3 ii  (pre inhibitory → +2, post inhibitory → +1)
    tidx = 2 * (~exc)[:, None].astype(int) + (~exc)[None, :].astype(int)
    c = np.array([getattr(config, t).c for t in CONNECTION_TYPES])[tidx]
    p = c * np.exp(-d2 / config.lam ** 2)
    if not config.autapses:
        np.fill_diagonal(p, 0.0)
    draw = rng.random(p.shape) < p
    pre, post = np.nonzero(draw)
    return pre, post, tidx[pre, post]


def draw_dynamic_synapses(pre_exc: np.ndarray, type_index: np.ndarray,
                          config: DynamicSynapseConfig, rng: np.random.Generator
                          ) -> dict[str, np.ndarray]:
    """Per-synapse A (A), U, D (s), F (s), delay (s), exc_syn for the given connection types."""
    n = len(type_index)
    out = {k: np.zeros(n) for k in ("A", "U", "D", "F", "delay")}
    for t, name in enumerate(CONNECTION_TYPES):
        sel = np.flatnonzero(type_index == t)
        if not len(sel):
            continue
        tc = getattr(config, name)
        m = len(sel)
        out["U"][sel] = draw_positive(rng, tc.U, config.parameter_cv, m, upper=1.0)
        out["D"][sel] = draw_positive(rng, float(tc.D / second), config.parameter_cv, m)
        out["F"][sel] = draw_positive(rng, float(tc.F / second), config.parameter_cv, m)
        out["A"][sel] = config.weight_scale * draw_amplitudes(rng, float(tc.A / amp),
                                                              config.amplitude_cv, m)
        out["delay"][sel] = float(tc.delay / second)
    out["exc_syn"] = np.asarray(pre_exc, dtype=float)
    return out



"""What a run records for export, gathered without the figure modules' help.

``reproduce --export nwb`` opens a :func:`session` around the run. While it is open, the engine's
own pieces report to it, so every figure that runs a spiking network is exported the same way:

- a root :class:`~spiking_obs.substrate.liquid.Substrate` adds one ``SpikeMonitor`` on its neurons
  to its :attr:`~spiking_obs.substrate.liquid.Substrate.objects` (so whichever ``Network`` holds
  the substrate records it);
- every :class:`~spiking_obs.motor.coupling.ArmBridge` hands over its history before a reset;
- every :class:`~spiking_obs.learning.actor_critic.ActorCritic` notes each block end (time, reward,
  whether the episode ends).

Outside a session nothing is recorded and nothing is added: runs without ``--export`` are
unchanged. :meth:`Session.recordings` turns what was gathered into the mapping
:func:`spiking_obs.runner.export.write_nwb` writes. This module has no dependency beyond NumPy
and Brian2; the NWB side is in :mod:`spiking_obs.runner.export`.
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Iterator
from typing import Any

import numpy as np

__all__ = ["Session", "session", "active"]

_ACTIVE: list[Session] = []
_NUMBERS = itertools.count()


class Session:
    """The substrates, arm histories and block ends of one run (see the module docstring)."""

    def __init__(self):
        self.number = next(_NUMBERS)    # this process's sessions in turn (the store's key)
        self.substrates: list[tuple[Any, Any]] = []    # (substrate, its SpikeMonitor)
        self.arm: list[dict[str, np.ndarray]] = []     # history chunks of every bridge
        self.bridges: list[Any] = []
        self.blocks: dict[str, list[tuple[float, float, bool]]] = {}  # prefix -> (t, reward, last)

    def monitor_for(self, substrate) -> Any:
        """The export ``SpikeMonitor`` of ``substrate`` (made on first use)."""
        from brian2 import SpikeMonitor

        for sub, mon in self.substrates:
            if sub is substrate:
                return mon
        mon = SpikeMonitor(substrate.neurons,
                           name=f"{substrate.prefix}_export_spikes_{len(self.substrates)}")
        self.substrates.append((substrate, mon))
        return mon

    def add_bridge(self, bridge) -> None:
        """Remember an arm bridge (its history is read at the end, or before each reset)."""
        self.bridges.append(bridge)

    def keep_arm(self, history: dict[str, np.ndarray]) -> None:
        """Keep one chunk of an arm's history (``t``, ``y``, ``hand``)."""
        if len(history["t"]):
            self.arm.append(history)

    def block_end(self, prefix: str, t: float, reward: float, last: bool) -> None:
        """Note that a block of actor-critic ``prefix`` ends at ``t`` (s) with ``reward``."""
        self.blocks.setdefault(prefix, []).append((float(t), float(reward), bool(last)))

    def recordings(self) -> dict:
        """``{"spikes", "units", "spatial", "traces", "intervals"}`` of everything gathered."""
        from spiking_obs.runner.export import arm_recordings, merge_recordings, substrate_recordings

        parts, seen = [], {}
        for sub, mon in self.substrates:  # a prefix built twice (copies of a bank): name them apart
            k = seen[sub.prefix] = seen.get(sub.prefix, -1) + 1
            name = sub.prefix if k == 0 else f"{sub.prefix}#{k}"
            parts.append(substrate_recordings(sub, mon, pathway=sub.prefix, prefix=f"{name}."))
        chunks = self.arm + [b.history() for b in self.bridges if len(b.history()["t"])]
        if chunks:
            t = np.concatenate([c["t"] for c in chunks])
            order = np.argsort(t, kind="stable")
            parts.append(arm_recordings(t[order], np.concatenate([c["y"] for c in chunks])[order],
                                        np.concatenate([c["hand"] for c in chunks])[order]))
        intervals = {}
        for prefix, ends in self.blocks.items():
            intervals.update(_block_intervals(prefix, ends, len(self.blocks) > 1))
        if intervals:
            parts.append({"intervals": intervals})
        return merge_recordings(*parts)


def _block_intervals(prefix: str, ends: list[tuple[float, float, bool]], named: bool) -> dict:
    """Blocks (one per block end), rewards (blocks with a non-zero reward) and trials (episodes
    closed by a ``last`` block) as interval tables.

    A block runs from the previous block end to its own end. The first block, and a block after
    the network's time went back (``restore``), have no previous end: they start one typical
    block duration (the median of the others) before they end."""
    t = np.array([e[0] for e in ends])
    reward = np.array([e[1] for e in ends])
    last = np.array([e[2] for e in ends])
    previous = np.r_[-np.inf, t[:-1]]
    known = previous < t
    typical = float(np.median((t - previous)[known & np.isfinite(previous)])) if np.any(
        known & np.isfinite(previous)) else 0.01
    start = np.where(known & np.isfinite(previous), previous, np.maximum(t - typical, 0.0))
    start = np.minimum(start, t - 1e-9)          # every interval ends after it starts
    episode_start = np.r_[True, last[:-1]] | ~(known & np.isfinite(previous))
    trial_of = np.cumsum(episode_start) - 1
    key = (lambda n: f"{prefix}_{n}") if named else (lambda n: n)
    out = {key("blocks"): {"start_time": start, "stop_time": t, "reward": reward,
                           "trial": trial_of}}
    rewarded = reward != 0
    if rewarded.any():
        out[key("rewards")] = {"start_time": start[rewarded], "stop_time": t[rewarded],
                               "reward": reward[rewarded]}
    if last.any():
        n = int(trial_of[last].max()) + 1
        first = np.array([start[trial_of == k].min() for k in range(n)])
        stop = np.array([t[(trial_of == k) & last].max() if ((trial_of == k) & last).any()
                         else t[trial_of == k].max() for k in range(n)])
        total = np.array([reward[trial_of == k].sum() for k in range(n)])
        out["trials" if not named else key("trials")] = {"start_time": first, "stop_time": stop,
                                                         "total_reward": total}
    return out


def active() -> Session | None:
    """The open :class:`Session`, or ``None`` (nothing is recorded)."""
    return _ACTIVE[-1] if _ACTIVE else None


@contextlib.contextmanager
def session() -> Iterator[Session]:
    """Open a recording :class:`Session` for the block (``reproduce --export nwb`` does this)."""
    rec = Session()
    _ACTIVE.append(rec)
    try:
        yield rec
    finally:
        _ACTIVE.remove(rec)

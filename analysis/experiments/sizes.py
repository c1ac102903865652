"""One convention for "paper size or quick": every experiment names its sizes in a :class:`SizeTable`.

An experiment defines a frozen dataclass of its sizes and one table of them::

    SIZES = SizeTable(paper=ObservationSizes(n_demos=8, ...),
                      quick=ObservationSizes(n_demos=1, ...),
                      sweep=ObservationSizes(n_demos=4, ...))   # optional

and a figure picks ``SIZES.pick(ctx.quick)`` (``sweep=True`` for a figure that sweeps conditions,
such as Fig 20). ``paper`` is the paper's size (``spiking-obs reproduce``), ``quick`` the reduced
size of ``--quick`` (CI and the default notebooks), ``sweep`` the per-condition size of a figure
that runs many conditions (defaults to ``paper``; ``quick`` stays ``quick``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generic, TypeVar

__all__ = ["SizeTable"]

T = TypeVar("T")


@dataclass(frozen=True)
class SizeTable(Generic[T]):
    """The sizes of one experiment at paper size, at ``--quick`` size and per swept condition."""

    paper: T
    quick: T
    sweep: T | None = None

    def pick(self, quick: bool, *, sweep: bool = False) -> T:
        """The quick sizes if ``quick``, else the sweep sizes if ``sweep`` (and given), else the
        paper's."""
        if quick:
            return self.quick
        if sweep and self.sweep is not None:
            return self.sweep
        return self.paper

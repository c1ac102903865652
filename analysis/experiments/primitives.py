"""The motor-primitive experiments: the basis torque fields (Fig 5) and the fitted primitives and
the arm driven by them (Fig 10). No Brian2 network: the fields, fits and the arm are NumPy.

Fig 10 runs the cross-validated search of the basis' interpretations
(:func:`spiking_obs.motor.primitives.search_basis`), the fit of the default basis beside the basis
read literally (equilibria on the whole torus, ``W`` =
:data:`~spiking_obs.motor.primitives.WIDTH_LITERAL`), a denser 5×5 grid and the literal joint-space
domain; then the hand driven by one primitive at a time from rest, on the default arm and on an
arm with end-point viscosity.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from analysis.plots.fields import joint_grid
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.primitives import (TORUS, WIDTH_LITERAL, BasisFields, SamplingDomain,
                                          drive_arm, fit_primitives, movement_direction_errors,
                                          search_basis)

from .sizes import SizeTable

__all__ = ["PrimitiveSizes", "SIZES", "START_HAND", "ENDPOINT_DAMPING", "SNAPSHOT_ACTIVATION",
           "MOVE_DURATION", "basis_fields", "fit_and_drive"]

START_HAND = (0.8, 0.4)
"""Where the hand starts in the snapshots (m), low in the workspace so "up" has room."""
ENDPOINT_DAMPING = 6.0
"""End-point viscosity (N·s/m) of the second arm the hand-direction error is measured on."""
SNAPSHOT_ACTIVATION = 3.0
"""Activation of "up" in the snapshots (~3 N)."""
MOVE_DURATION = 0.3
"""Seconds of driving from rest for the hand-direction error."""


@dataclass(frozen=True)
class PrimitiveSizes:
    """Fig 5's quiver points per joint; Fig 10's fit / held-out / search points, movement starts,
    snapshot seconds, and its drawn fields' spacing (m) and joint grid points."""

    quiver_points: int
    n_fit: int
    n_test: int
    n_search: int
    n_starts: int
    snapshot_s: float
    force_spacing: float
    torque_points: int

    def fit_sizes(self) -> dict:
        """The sizes Fig 10 records in its params."""
        return {k: getattr(self, k) for k in ("n_fit", "n_test", "n_search", "n_starts",
                                               "snapshot_s")}


SIZES = SizeTable(
    paper=PrimitiveSizes(quiver_points=21, n_fit=4000, n_test=4000, n_search=3000, n_starts=60,
                         snapshot_s=1.2, force_spacing=0.12, torque_points=25),
    quick=PrimitiveSizes(quiver_points=13, n_fit=600, n_test=600, n_search=1200, n_starts=8,
                         snapshot_s=1.2, force_spacing=0.15, torque_points=17))


def basis_fields(sizes: PrimitiveSizes) -> dict:
    """Fig 5: the default basis' 18 fields on a joint grid, ``torque`` (n_fields, n, n, 2) N·m."""
    basis = BasisFields()
    q = joint_grid(sizes.quiver_points)
    return {"basis": basis, "q": q, "torque": np.moveaxis(basis.torques(q), -2, 0)}


def _workspace_grid(domain, spacing):
    ws = domain.workspace
    xs = np.arange(-ws.r_max, ws.r_max + 1e-9, spacing)
    ys = np.arange(ws.y_min, ws.r_max + 1e-9, spacing)
    xy = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    return xy[ws.contains(xy)]


def fit_and_drive(sizes: PrimitiveSizes, rng) -> dict:
    """Fig 10: the search, the fits, the movements and the "up" fields drawn.

    ``rng(*key) -> numpy.random.Generator`` is the run's generator factory.
    """
    arm = TwoLinkArm()
    domain = SamplingDomain()
    search = search_basis(arm, rng=rng("search"), n_samples=sizes.n_search)

    def fit(basis, dom=domain, key="fit"):
        return fit_primitives(arm, basis, dom, n_samples=sizes.n_fit, n_test=sizes.n_test,
                              rng=rng(key, basis.grid))

    prims = fit(BasisFields())
    before = fit(BasisFields(box=TORUS, width=WIDTH_LITERAL), key="before")
    dense = fit(BasisFields(grid=5))
    joint = fit(BasisFields(box=TORUS, width=WIDTH_LITERAL), SamplingDomain(kind="joint"),
                key="joint")
    starts = domain.sample(arm, sizes.n_starts, rng("starts"))
    viscous = TwoLinkArm(endpoint_damping=ENDPOINT_DAMPING)
    moves = {name: movement_direction_errors(p, starts, duration=MOVE_DURATION)
             for name, p in (("cv", prims), ("before", before),
                             ("viscous", dataclasses.replace(prims, arm=viscous)))}

    q0 = arm.inverse_kinematics(START_HAND)
    t, ys = drive_arm(prims, np.r_[q0, 0.0, 0.0], [SNAPSHOT_ACTIVATION, 0, 0, 0],
                      duration=sizes.snapshot_s)
    elbows, hands = arm.joint_positions(ys[:, :2])
    xy = _workspace_grid(domain, sizes.force_spacing)
    qg = joint_grid(sizes.torque_points)
    drawn = {"force_xy": xy, "force_up": prims.force_field("up", arm.inverse_kinematics(xy)),
             "torque_q": qg, "torque_up": prims.torque_field("up", qg)}
    return dict(sizes=sizes, arm=arm, domain=domain, search=search, prims=prims, before=before,
                dense=dense, joint=joint, starts=starts, moves=moves, t=t, states=ys,
                elbows=elbows, hands=hands, drawn=drawn)

"""Plots of the motor primitives: torque fields over joint space, force fields over the workspace,
and the arm itself (Figs 5 and 10).

Every function takes arrays, ``ax=None`` and ``**kwds`` passed on to the matplotlib call, and
returns the Axes. Joint space follows the paper's Fig. 5: the x axis is the elbow angle ``q2``, the
y axis the shoulder angle ``q1``, both in rad. The workspace is the horizontal plane in metres with
the shoulder at the origin.
"""

from __future__ import annotations

import numpy as np

from analysis.plots.common import get_axes, merged

__all__ = ["joint_grid", "plot_torque_field", "plot_force_field", "plot_joint_box", "plot_arm",
           "plot_arm_snapshots", "JOINT_LABELS"]

JOINT_LABELS = ("elbow angle q2 (rad)", "shoulder angle q1 (rad)")


def joint_grid(n: int = 15, low: float = -np.pi, high: float = np.pi) -> np.ndarray:
    """An ``(n, n, 2)`` grid of joint configurations ``(q1, q2)`` (rad); index ``[i, j]`` is
    shoulder level ``i``, elbow level ``j``."""
    levels = np.linspace(low, high, n)
    return np.stack(np.meshgrid(levels, levels, indexing="ij"), -1)


def plot_torque_field(q, tau, ax=None, *, normalise: bool = False, labels: bool = True,
                      colour_by_magnitude: bool = False, **kwds):
    """Quiver plot of a torque field over joint space.

    Parameters
    ----------
    q : array_like (..., 2)
        Joint configurations ``(q1, q2)`` (rad).
    tau : array_like (..., 2)
        Torques (N·m) at ``q``, shoulder then elbow.
    ax : matplotlib Axes, optional
    normalise : bool
        Draw unit arrows (direction only), useful where magnitudes span decades.
    labels : bool
        Label the axes (elbow angle on x, shoulder angle on y).
    colour_by_magnitude : bool
        Colour each arrow by its magnitude |τ| (N·m), before any normalisation.
    **kwds
        Passed to :meth:`matplotlib.axes.Axes.quiver`.
    """
    ax = get_axes(ax)
    q = np.asarray(q, dtype=float).reshape(-1, 2)
    t = np.asarray(tau, dtype=float).reshape(-1, 2)
    norm = np.linalg.norm(t, axis=-1, keepdims=True)
    if normalise:
        t = np.divide(t, norm, out=np.zeros_like(t), where=norm > 0)
    # x: elbow (q2, tau2), y: shoulder (q1, tau1)
    args = (q[:, 1], q[:, 0], t[:, 1], t[:, 0]) + ((norm[:, 0],) if colour_by_magnitude else ())
    ax.quiver(*args, **merged(dict(angles="xy", pivot="mid"), kwds))
    ax.set_aspect("equal")
    if labels:
        ax.set_xlabel(JOINT_LABELS[0])
        ax.set_ylabel(JOINT_LABELS[1])
    return ax


def plot_joint_box(box, ax=None, **kwds):
    """Outline a joint-space box ``((q1_lo, q1_hi), (q2_lo, q2_hi))`` (rad) on a torque-field plot.

    A box that crosses the ±π seam of a joint is drawn as its pieces inside [-π, π].
    ``**kwds`` go to ``Axes.plot`` (default: a thin black line).
    """
    ax = get_axes(ax)
    (a1, b1), (a2, b2) = np.asarray(box, dtype=float)

    def pieces(lo, hi):
        shift = 2 * np.pi * np.floor((lo + np.pi) / (2 * np.pi))
        lo, hi = lo - shift, hi - shift  # lo in [-π, π)
        return [(lo, min(hi, np.pi))] + ([(-np.pi, hi - 2 * np.pi)] if hi > np.pi else [])

    style = merged(dict(color="k", lw=0.8), kwds)
    for lo1, hi1 in pieces(a1, b1):
        for lo2, hi2 in pieces(a2, b2):  # x: elbow, y: shoulder
            ax.plot([lo2, hi2, hi2, lo2, lo2], [lo1, lo1, hi1, hi1, lo1], **style)
    return ax


def plot_force_field(xy, force, ax=None, *, normalise: bool = False, labels: bool = True, **kwds):
    """Quiver plot of end-point forces over the workspace.

    Parameters
    ----------
    xy : array_like (..., 2)
        Hand positions (m).
    force : array_like (..., 2)
        End-point forces (N); non-finite entries (singular configurations) are skipped.
    ax, normalise, labels, **kwds
        As :func:`plot_torque_field`; ``**kwds`` go to ``Axes.quiver``.
    """
    ax = get_axes(ax)
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    f = np.asarray(force, dtype=float).reshape(-1, 2)
    ok = np.all(np.isfinite(f), axis=-1) & np.all(np.isfinite(p), axis=-1)
    p, f = p[ok], f[ok]
    if normalise:
        norm = np.linalg.norm(f, axis=-1, keepdims=True)
        f = np.divide(f, norm, out=np.zeros_like(f), where=norm > 0)
    ax.quiver(p[:, 0], p[:, 1], f[:, 0], f[:, 1], **merged(dict(angles="xy", pivot="mid"), kwds))
    ax.set_aspect("equal")
    if labels:
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    return ax


def plot_arm(elbow, hand, ax=None, *, labels: bool = True, **kwds):
    """Draw the arm as two links, shoulder (origin) → elbow → hand.

    Parameters
    ----------
    elbow, hand : array_like (2,)
        Elbow and hand positions (m), e.g. from :meth:`TwoLinkArm.joint_positions`.
    ax : matplotlib Axes, optional
    labels : bool
        Label the axes in metres.
    **kwds
        Passed to ``Axes.plot`` (default: black line with round joints).
    """
    ax = get_axes(ax)
    pts = np.array([[0.0, 0.0], np.asarray(elbow, float), np.asarray(hand, float)])
    ax.plot(pts[:, 0], pts[:, 1], **merged(dict(color="k", marker="o", lw=2, ms=4), kwds))
    ax.set_aspect("equal")
    if labels:
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    return ax


def plot_arm_snapshots(elbows, hands, ax=None, *, path: bool = True, **kwds):
    """Several arm postures on one Axes, fading from light (first) to dark (last).

    Parameters
    ----------
    elbows, hands : array_like (n, 2)
        Elbow and hand positions (m) of each snapshot.
    path : bool
        Also draw the hand's path through the snapshots.
    **kwds
        Passed to :func:`plot_arm` for every posture.
    """
    ax = get_axes(ax)
    elbows = np.asarray(elbows, dtype=float).reshape(-1, 2)
    hands = np.asarray(hands, dtype=float).reshape(-1, 2)
    n = len(hands)
    for i, (e, h) in enumerate(zip(elbows, hands)):
        shade = 0.75 * (1 - (i + 1) / n)
        plot_arm(e, h, ax=ax, **merged(dict(color=(shade, shade, shade)), kwds))
    if path and n > 1:
        ax.plot(hands[:, 0], hands[:, 1], color="tab:red", lw=1, ls="--")
    return ax

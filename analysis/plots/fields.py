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
           "plot_arm_snapshots", "plot_basis_fields", "plot_up_primitive", "JOINT_LABELS"]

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


def _torus_axes(ax) -> None:
    ax.set_xlim(-np.pi, np.pi)
    ax.set_ylim(-np.pi, np.pi)


def plot_basis_fields(res: dict):
    """Fig 5: the discrete and rotational fields, each placed by its equilibrium (shoulder level
    top to bottom, elbow level left to right), one arrow scale for all; the joint box outlined."""
    import matplotlib.pyplot as plt

    basis, q, tau = res["basis"], res["q"], res["torque"]
    fig = plt.figure(figsize=(13, 6.2), layout="constrained")
    blocks = fig.subfigures(1, 2, wspace=0.04)
    scale = 0.9 * np.linalg.norm(tau, axis=-1).max() * q.shape[0]
    g = basis.grid
    for block, kind, title in ((blocks[0], "discrete", "discrete (convergent) fields"),
                               (blocks[1], "rotational", "rotational fields")):
        axes = block.subplots(g, g, sharex=True, sharey=True)
        block.suptitle(title)
        offset = 0 if kind == "discrete" else basis.n_centres
        for c in range(basis.n_centres):
            i_sh, i_el = divmod(c, g)
            ax = axes[g - 1 - i_sh, i_el]
            plot_torque_field(q, tau[offset + c], ax=ax, labels=False, scale=scale, width=0.006)
            q0 = basis.centres[c]
            ax.plot(q0[1], q0[0], "o", color="tab:red", ms=3)
            plot_joint_box(basis.box, ax=ax, color="tab:red", lw=0.6)
            _torus_axes(ax)
            ax.set_xticks([-np.pi, 0, np.pi], ["-π", "0", "π"])
            ax.set_yticks([-np.pi, 0, np.pi], ["-π", "0", "π"])
        block.supxlabel("elbow angle q2 (rad)")
        block.supylabel("shoulder angle q1 (rad)")
    return fig


def plot_up_primitive(res: dict, metrics: dict, activation: float, damping: float):
    """Fig 10: "up"'s end-point force field and torque field (grey: held-out configurations;
    red: the equilibria and their box); three snapshots of the arm driven by "up" alone."""
    import matplotlib.pyplot as plt

    prims, drawn = res["prims"], res["drawn"]
    fig = plt.figure(figsize=(12, 9), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.15, 1], hspace=0.05)
    ax_f, ax_t = top.subplots(1, 2)
    plot_force_field(drawn["force_xy"], drawn["force_up"], ax=ax_f, color="tab:blue", scale=18,
                     width=0.004)
    ax_f.plot(0, 0, "ks")
    before, err = metrics["error_deg_default_before"]["up"], metrics["angular_error_deg"]["up"]
    ax_f.set_title(f"'up' end-point force field: mean error {err:.1f}° "
                   f"(literal basis {before:.1f}°)")
    ax_t.plot(prims.test_q[:, 1], prims.test_q[:, 0], ".", color="0.8", ms=2, zorder=0)
    plot_torque_field(drawn["torque_q"], drawn["torque_up"], ax=ax_t, normalise=True,
                      colour_by_magnitude=True, cmap="viridis", scale=30, width=0.004)
    plot_joint_box(prims.basis.box, ax=ax_t, color="tab:red", lw=1)
    c = prims.basis.centres
    ax_t.plot(c[:, 1], c[:, 0], "o", color="tab:red", ms=4)
    _torus_axes(ax_t)
    ax_t.set_title("'up' torque field (direction; colour |τ| in N·m; red: equilibria)")
    top.colorbar(ax_t.collections[-1], ax=ax_t, label="|τ| (N·m)", shrink=0.8)

    t, elbows, hands = res["t"], res["elbows"], res["hands"]
    snaps = bottom.subplots(1, 3, sharex=True, sharey=True)
    for ax, k in zip(snaps, np.linspace(0, len(t) - 1, 4).astype(int)[1:]):
        shown = np.linspace(0, k, 4).astype(int)
        plot_arm_snapshots(elbows[shown], hands[shown], ax=ax, path=False)
        ax.plot(hands[: k + 1, 0], hands[: k + 1, 1], color="tab:red", lw=1, ls="--")
        ax.set_title(f"t = {t[k]:.2f} s")
        ax.set_xlim(-0.6, 2.0)
        ax.set_ylim(-0.3, 2.0)
    hd = metrics["hand_direction_error_deg_cv"]["up"]
    hv = metrics["hand_direction_error_deg_endpoint_viscosity"]["up"]
    bottom.suptitle(f"arm driven by 'up' alone (activation {activation:g}); mean "
                    f"hand-direction error {hd:.1f}° over {len(res['starts'])} starts "
                    f"({hv:.1f}° with end-point viscosity {damping:g} N·s/m)")
    return fig

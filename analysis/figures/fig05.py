"""Fig. 5: the nine discrete (convergent) and nine rotational basis torque fields over [-π, π]².

Each subplot is one field ``τ_i(q) = K Δ exp(−ΔᵀWΔ)`` (eq 6), drawn as a quiver over joint space
with the elbow angle on x and the shoulder angle on y, as in the paper; subplots are placed by their
equilibrium (shoulder level top to bottom, elbow level left to right). The basis is the default
one: equilibria on a 3×3 grid over the task workspace's joint box (outlined), ``W`` a quarter of
the literal width, both chosen by cross-validation (docs/primitives.md); the paper's figure spreads
them over the whole torus (``BasisFields(box=TORUS, width=WIDTH_LITERAL)``).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from analysis.plots.fields import joint_grid, plot_joint_box, plot_torque_field
from spiking_obs.motor.primitives import BasisFields, wrap_angle
from spiking_obs.runner.reproduce import Outcome, reproduction


@reproduction("fig05", "Basis torque fields: 9 discrete and 9 rotational (eqs 5-6)", order=5,
              headline=(("n_fields", "=="), ("n_discrete", "=="), ("n_rotational", "=="),
                        "discrete_convergent_fraction"))
def run(ctx) -> Outcome:
    basis = BasisFields()
    n = 13 if ctx.quick else 21
    q = joint_grid(n)
    tau = np.moveaxis(basis.torques(q), -2, 0)  # (n_fields, n, n, 2)
    mags = np.linalg.norm(tau, axis=-1)

    # checks that the fields are what their kind says, measured on the drawn grid
    d = np.moveaxis(wrap_angle(q[..., None, :] - basis.equilibria), -2, 0)
    radial = np.einsum("fabi,fabi->fab", tau, d)
    off_eq = np.linalg.norm(d, axis=-1) > 1e-9
    disc = np.array([k == "discrete" for k in basis.kinds])
    convergent = float(np.mean(radial[disc][off_eq[disc]] < 0))
    rot_radial = float(np.max(np.abs(radial[~disc])))

    fig = plt.figure(figsize=(13, 6.2), layout="constrained")
    blocks = fig.subfigures(1, 2, wspace=0.04)
    scale = 0.9 * mags.max() * n  # one arrow scale for all 18 fields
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
            ax.set_xlim(-np.pi, np.pi)
            ax.set_ylim(-np.pi, np.pi)
            ax.set_xticks([-np.pi, 0, np.pi], ["-π", "0", "π"])
            ax.set_yticks([-np.pi, 0, np.pi], ["-π", "0", "π"])
        block.supxlabel("elbow angle q2 (rad)")
        block.supylabel("shoulder angle q1 (rad)")

    metrics = {
        "n_fields": basis.n_fields,
        "n_discrete": int(disc.sum()),
        "n_rotational": int((~disc).sum()),
        "max_abs_torque_discrete_Nm": float(mags[disc].max()),
        "max_abs_torque_rotational_Nm": float(mags[~disc].max()),
        "discrete_convergent_fraction": convergent,
        "rotational_max_radial_component": rot_radial,
    }
    paper = {"n_fields": 18, "n_discrete": 9, "n_rotational": 9}
    params = {"grid": basis.grid, "k_discrete": basis.k_discrete,
              "k_rotational": basis.k_rotational, "width": basis.width, "box": basis.box,
              "quiver_points": n}
    arrays = {"q": q, "torque": tau, "equilibria": basis.equilibria,
              "is_discrete": disc}
    return Outcome(figure=fig, metrics=metrics, paper=paper, params=params, arrays=arrays)

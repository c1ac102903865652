"""Fig. 5: the nine discrete (convergent) and nine rotational basis torque fields over [-π, π]².

Each subplot is one field ``τ_i(q) = K Δ exp(−ΔᵀWΔ)`` (eq 6) over joint space (elbow angle on x,
shoulder on y), placed by its equilibrium. The basis is the default one: equilibria on a 3×3 grid
over the task workspace's joint box (outlined), ``W`` a quarter of the literal width, both chosen by
cross-validation (docs/primitives.md); the paper spreads them over the whole torus. Experiment:
:func:`analysis.experiments.primitives.basis_fields`.
"""

from __future__ import annotations

from analysis.experiments.primitives import SIZES, basis_fields
from analysis.metrics.primitives import basis_field_metrics
from analysis.plots.fields import plot_basis_fields
from spiking_obs.runner.reproduce import Outcome, reproduction

PAPER = {"n_fields": 18, "n_discrete": 9, "n_rotational": 9}


def simulate(ctx) -> dict:
    return basis_fields(SIZES.pick(ctx.quick))


def summarize(result) -> dict:
    return basis_field_metrics(result)


def plot(result):
    return plot_basis_fields(result)


@reproduction("fig05", "Basis torque fields: 9 discrete and 9 rotational (eqs 5-6)", order=5,
              headline=(("n_fields", "=="), ("n_discrete", "=="), ("n_rotational", "=="),
                        "discrete_convergent_fraction"))
def run(ctx) -> Outcome:
    result = simulate(ctx)
    basis = result["basis"]
    params = {"grid": basis.grid, "k_discrete": basis.k_discrete,
              "k_rotational": basis.k_rotational, "width": basis.width, "box": basis.box,
              "quiver_points": result["q"].shape[0]}
    arrays = {"q": result["q"], "torque": result["torque"], "equilibria": basis.equilibria,
              "is_discrete": [k == "discrete" for k in basis.kinds]}
    return Outcome(figure=plot(result), metrics=summarize(result), paper=PAPER, params=params,
                   arrays=arrays)

"""The state-estimation experiments of Figs 12–14: forward model, observation model, SOMs.

Every model is trained on the agent's own reaches
(:func:`circuits.state_estimation.reach_movements`) and tested on held-out ones; ``rng(*key)`` is the run's generator factory
(:meth:`spiking_obs.runner.reproduce.RunContext.rng`). Nothing here runs a Brian2 network.
"""

from __future__ import annotations

from dataclasses import dataclass

from circuits.state_estimation import (ForwardModel, ForwardModelConfig, ObservationModel,
                                       ObservationModelConfig, SymbolicMap, SymbolicMapConfig,
                                       curved_reach, reach_movements)

from .sizes import SizeTable

__all__ = ["StateSizes", "SIZES", "forward_model", "observation_models", "symbolic_maps"]


@dataclass(frozen=True)
class StateSizes:
    """Training and held-out reaches, and the SOMs' training iterations (Fig 14)."""

    n_train: int
    n_test: int
    som_iterations: int


SIZES = SizeTable(paper=StateSizes(n_train=200, n_test=50, som_iterations=20000),
                  quick=StateSizes(n_train=60, n_test=20, som_iterations=5000))


def _reaches(sizes: StateSizes, rng, fig: str):
    return (reach_movements(sizes.n_train, rng(fig, "train")),
            reach_movements(sizes.n_test, rng(fig, "test")))


def forward_model(sizes: StateSizes, rng, config: ForwardModelConfig) -> dict:
    """Fig 12: the forward model fitted on the training reaches, its held-out predictions."""
    train, test = _reaches(sizes, rng, "fig12")
    model = ForwardModel(config, rng=rng("fig12", "model")).fit(train.flat_q())
    return {"sizes": sizes, "config": config, "train": train, "test": test,
            "predicted": model.predict(test.q)}             # (n_test, n_steps, 2)


def observation_models(sizes: StateSizes, rng, levels) -> dict:
    """Fig 13: per noise σ, an observation model; the perceived curved demonstration and
    held-out reaches."""
    train, test = _reaches(sizes, rng, "fig13")
    demo = curved_reach()
    perceived, heldout = {}, {}
    for sigma in levels:
        model = ObservationModel(ObservationModelConfig(noise_sd=sigma),
                                 rng=rng("fig13", "model", sigma)).fit(train.flat_xy())
        perceived[sigma] = model.observe(demo.xy[0])
        heldout[sigma] = model.observe(test.flat_xy())
    return {"sizes": sizes, "levels": levels, "test": test, "demonstrated": demo.xy[0],
            "perceived": perceived, "heldout": heldout}


def symbolic_maps(sizes: StateSizes, rng, map_sizes, levels) -> dict:
    """Fig 14: SOMs of ``map_sizes`` labels on the forward model's estimates along the training
    reaches; the labels of held-out reaches executed (forward model) and observed (per σ)."""
    train, test = _reaches(sizes, rng, "fig14")
    forward = ForwardModel(rng=rng("fig14", "forward")).fit(train.flat_q())
    fm_train = forward.predict(train.flat_q())
    executed = forward.predict(test.flat_q())
    observed = {sigma: ObservationModel(ObservationModelConfig(noise_sd=sigma),
                                        rng=rng("fig14", "observation", sigma))
                .fit(train.flat_xy()).observe(test.flat_xy()) for sigma in levels}
    maps = {n: SymbolicMap(SymbolicMapConfig(n_labels=n, n_iterations=sizes.som_iterations),
                           rng=rng("fig14", "som", n)).fit(fm_train) for n in map_sizes}
    return {"sizes": sizes, "levels": levels, "training_xy": fm_train, "executed": executed,
            "observed": observed, "maps": maps}

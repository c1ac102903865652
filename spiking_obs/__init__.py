"""spiking_obs — a Brian2 implementation of the Hourdakis & Trahanias model of observational learning.

Layout: ``spiking_obs`` is the engine — ``substrate`` (neuron and synapse equations, liquids,
encoders, readouts), ``motor`` (the arm, primitives, the Brian2↔arm bridge, trajectories, the
higher-order force), ``learning`` (the actor-critic and its NumPy reference) and ``runner`` (the
figure registry, results, sweeps, export, CLI); ``circuits`` holds the paper's pathways;
``analysis`` holds the experiments, metrics, plots and one thin module per reproduced figure.
"""

__version__ = "0.1.0"

"""spiking_obs — a Brian2 implementation of the Hourdakis & Trahanias model of observational learning.

Layout: ``spiking_obs`` is the engine (plant, neuron/synapse models, liquids, encoders, readouts,
the Brian2↔arm bridge, config, results, CLI); ``circuits`` holds the paper's pathways; ``analysis``
holds plots, metrics and one module per reproduced figure.
"""

__version__ = "0.1.0"

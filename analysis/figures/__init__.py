"""One module per reproduced figure; each registers itself with ``spiking_obs.runner.reproduce``."""

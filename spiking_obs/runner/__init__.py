"""Running and sharing: the figure registry, results, settings, sweeps, summaries, export, the
notebook gallery, progress bars and the command line. Never imports ``analysis`` or ``circuits``."""

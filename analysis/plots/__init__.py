"""Plots: arrays in, matplotlib Axes out (``axes=None`` makes one); one module per pathway."""

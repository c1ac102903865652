"""Metrics: pure functions of an experiment's arrays, named as the figures' json names them."""

"""The arm the agent moves: a two-link planar arm integrated with ``scipy.integrate.solve_ivp``."""

from .arm import DEFAULT_DAMPING, TwoLinkArm

__all__ = ["TwoLinkArm", "DEFAULT_DAMPING"]

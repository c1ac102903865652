"""Exceptions raised by spiking_obs.

Every error derives from :class:`SpikingObsError` *and* from the builtin it specialises, so callers
can catch either ``SpikingObsError`` or, say, ``ValueError`` (the Nengo convention).
"""


class SpikingObsError(Exception):
    """Base class of every error raised by this package."""


class ConfigError(SpikingObsError, ValueError):
    """A configuration value is missing, unknown, of the wrong unit or out of range.

    The message names the field (``LiquidConfig.tau_mem``), the value received and what is accepted.
    """


class PlantError(SpikingObsError, ValueError):
    """The arm received a non-finite torque or state, or its integration diverged."""


class UnreachableTargetError(PlantError):
    """A Cartesian target lies outside the arm's reachable annulus."""


class EngineError(SpikingObsError, RuntimeError):
    """An engine cannot run what it was given (a network operation under ``cpp_standalone``, a
    figure or circuit without a coupling for the engine)."""


class ReproductionError(SpikingObsError, RuntimeError):
    """A figure/experiment reproduction could not be run (unknown id, unwritable output, ...)."""

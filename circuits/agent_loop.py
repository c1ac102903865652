"""The agent's execution as Brian2 code: the standalone engine's coupling of :mod:`circuits.agent`.

On the runtime engine the agent's one arm bridge (a Python network operation) runs
:class:`~circuits.agent.AgentController`: the reaching controller's period and torque, and, in a
movement started with a force, at movement onset (the end of ``settle``) the attractor set free
(:meth:`~circuits.higher_order.HigherOrderCircuit.start_trial` with ``closed=True``: the start,
decay and object trains' rates, the readout unit's start value and loop) and from then on its
readout force along the force's direction. Here the same execution is Brian2 objects of the
agent's own circuits (:func:`~circuits.agent.build_agent`'s), so that it runs under
``cpp_standalone``:

``reaching_loop`` and the rest of :func:`circuits.reaching_loop.build_reaching_loop`
    the arm, the trial state and the reaching torque, built with ``higher_order=``: the unit's
    force ``force_scale · clip(out, 0, 1.5)`` (N) adds to the activation of primitive
    ``force_dir`` from onset when ``ho_on`` (eq 8's linear sum, as the controller adds it);
    the loop's monitor records it (``ho_force``).
``{prefix}_loop_inputs`` (:func:`circuits.higher_order_loop.build_watch_loop`)
    the start-force, decay and object trains' rates, one row per control period: their rest
    rates before onset, the force's from onset (:meth:`AgentLoop.execution_args`).
``{prefix}_loop_onset`` (on the readout unit, ``start`` slot, control clock)
    at the onset period, ``out`` set to the start value (the unit's ``f0_teach``), and the loop
    closed from onset on (``closed = 1``; before it ``0``, the teacher silent: the drive is 0
    as on the runtime engine before the attractor starts).

What the runtime controller also does every period and this coupling does not, because none of
it reaches the arm in an execution: the proprioceptive code's rates and the planner's SOM code
(Python state estimation), the ventral presenter (a network operation; it presents nothing in an
execution). Those inputs stay at their built rates here.

Covert observation uses the same coupling: the loop's one Brian2 arm is then the internal copy
(the encoders read it, the motor command drives it) and the executing plant is not in the build
(:meth:`analysis.experiments.agent_standalone.StandaloneAgentRig.observe` holds its state and
labels the copy's recorded path after the run).
"""

from __future__ import annotations

import numpy as np
from brian2 import Hz, NetworkOperation, second

from spiking_obs.config import check_instance, check_int
from spiking_obs.errors import ConfigError
from spiking_obs.motor.force import DIRECTIONS, HigherOrderForce

from .agent import Agent
from .higher_order_loop import build_watch_loop
from .reaching_loop import build_reaching_loop

__all__ = ["AgentLoop", "build_agent_loop", "ATTRACTOR_INPUTS", "NEVER_S"]

#: The attractor's inputs an execution sets at onset (names of the circuit's input handles).
ATTRACTOR_INPUTS = ("start", "decay", "object")

#: The readout unit's ``onset`` (s) in a run without a force: the attractor never starts.
NEVER_S = 1e9


class AgentLoop:
    """The built Brian2 coupling of an agent's execution (see the module docstring).

    Attributes
    ----------
    agent : circuits.agent.Agent
    reaching : circuits.reaching_loop.ReachingLoop
    inputs : circuits.higher_order_loop.WatchLoop
    objects : list
        Every Brian2 object of the agent (less its network operations) and of the coupling.
    """

    def __init__(self, agent: Agent, reaching, inputs, onset_code):
        self.agent, self.reaching, self.inputs = agent, reaching, inputs
        self._onset_code = onset_code

    @property
    def objects(self) -> list:
        own = [o for o in self.agent.objects if not isinstance(o, NetworkOperation)]
        return [*own, *self.reaching.objects, *self.inputs.objects]

    def execution_args(self, force: HigherOrderForce | None, object_label: int | None, *,
                       rest: dict, onset_period: int, seed: int) -> dict:
        """``run_args`` of the attractor's part of one execution (the reaching part:
        :meth:`~circuits.reaching_loop.ReachingLoop.trial_args`, ``force_args``).

        ``force``: its ``(F0, decay)`` (inside what the attractor codes) start the attractor at
        control period ``onset_period`` (from the run's start), told ``object_label``, and its
        readout force pushes along ``force.direction``; ``None``: the attractor is not engaged
        (inputs at ``rest``, no force). ``rest``: each of :data:`ATTRACTOR_INPUTS`' rates (Hz)
        before onset (the built state's). ``seed``: the run's ``rand()`` (the reaching loop's
        seed: both reseed at ``t = 0``)."""
        check_int("AgentLoop.execution_args", "onset_period", onset_period, minimum=0)
        if force is not None and not isinstance(force, HigherOrderForce):
            raise ConfigError(f"AgentLoop.execution_args.force: expected a HigherOrderForce or "
                              f"None, got {force!r}")
        if set(rest) != set(ATTRACTOR_INPUTS):
            raise ConfigError(f"AgentLoop.execution_args.rest: expected rates for "
                              f"{list(ATTRACTOR_INPUTS)}, got {sorted(rest)}")
        c, n = self.agent.higher_order, self.inputs.n_samples
        rates = {name: np.tile(np.asarray(r, float), (n, 1)) for name, r in rest.items()}
        period = self.agent.config.reaching.control_period_s
        on, direction, f0n, decay, onset = 0.0, 0.0, 0.0, 0.0 * Hz, NEVER_S * second
        if force is not None:
            start, decay_rates = c.start_rates(force.f0, force.decay)
            values = c.unit_values(force, onset_period * period * second, closed=True)
            for name, r in (("start", start), ("decay", decay_rates),
                            ("object", c.object_rates(object_label))):
                rates[name][onset_period:] = r
            on, direction = 1.0, float(DIRECTIONS.index(force.direction))
            f0n, decay, onset = values["f0_teach"], values["decay_teach"], values["onset"]
        unit, g = c.unit, self.reaching.group
        args = {g.ho_on: on, g.ho_dir: direction, unit.f0_teach: f0n, unit.decay_teach: decay,
                unit.onset: onset}
        args.update(self.inputs.run_args(rates, seed=seed))
        return args

    def applied_force(self, onset_period: int, n: int) -> np.ndarray:
        """The attractor force (N) the torque applied in each of the ``n`` control periods from
        ``onset_period`` (the monitor samples at a period's start what the previous period's
        torque code computed)."""
        values = np.asarray(self.reaching.monitor.ho_force[0], dtype=float)
        return values[onset_period + 1:onset_period + 1 + n].copy()


def build_agent_loop(agent: Agent, *, slots: int, rules=None, prefix: str = "agent") -> AgentLoop:
    """Build the Brian2 coupling of ``agent``'s execution (never runs anything).

    Parameters
    ----------
    agent : circuits.agent.Agent
        Built by :func:`~circuits.agent.build_agent` (under the device that will run it).
    slots : int
        Control periods the longest run lasts (the TimedArrays' fixed length).
    rules : optional
        The movement rules (:func:`circuits.reaching_loop.build_reaching_loop`).
    prefix : str
        Prefix of the coupling's own object names (fixed).
    """
    check_instance("build_agent_loop", "agent", agent, Agent)
    n = check_int("build_agent_loop", "slots", slots, minimum=1)
    c = agent.higher_order
    reaching = build_reaching_loop(agent.reaching, slots=n, rules=rules, higher_order=c)
    period = agent.config.reaching.control_period_s
    handles = {"start": c.start_input, "decay": c.decay_input, "object": c.object_input}
    inputs = build_watch_loop(handles, n, period=period * second,
                              prefix=f"{prefix}_loop_inputs")
    # the controller's _start_force: at the onset tick the unit starts at its start value and
    # its loop closes (t and onset take multiples of the control period: half of one separates)
    half = f"{0.5 * period!r}*second"
    code = c.unit.run_regularly(f"closed = int(t > onset - {half})\n"
                                f"out = out + int(abs(t - onset) < {half})*(f0_teach - out)",
                                clock=agent.reaching.clock, when="start", order=-2,
                                name=f"{prefix}_loop_onset")
    return AgentLoop(agent, reaching, inputs, code)

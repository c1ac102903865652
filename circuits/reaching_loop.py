"""Closed-loop reaching as Brian2 code: the standalone engine's coupling of :mod:`circuits.reaching`.

The runtime engine couples the reaching circuit to the arm through a Python network operation
(:class:`~circuits.reaching.ReachingController` in an :class:`~spiking_obs.motor.coupling.ArmBridge`).
Here the same coupling is Brian2 objects, so that the whole loop runs under ``cpp_standalone``:

``reaching_loop`` (one-element ``NeuronGroup``)
    the arm (:mod:`spiking_obs.motor.brian2_plant`, ``rk4`` every step) and the trial state of
    :class:`~circuits.reaching.Movement` (target index ``k``, period counters, ``hold``, ``d0``,
    ``done``, ``success``, ``timeouts``). Its code on the control clock does, in the ``start``
    slot, what :meth:`ReachingController.on_period` does (which target is shown, reached, failed,
    block ends and the reward, the encoders' normalised positions), and in the ``groups`` slot,
    after the actors, what :meth:`ReachingController.torque` does (the active primitives scaled by
    the readout along their axis, and the hand damper), held over the period. A trial that is
    decided ends the run (``stop_run``, :func:`spiking_obs.engine.stop_function`).

    A demonstration's reach (:class:`~circuits.reaching.DemonstratingController` on the runtime
    engine) is the follow mode with ``fixed_length`` set (reaching the target ends the block,
    not the run: the target stays shown) plus a higher-order force from movement onset: in
    control period ``k`` after the end of ``settle`` the magnitude
    ``force_f0 · exp(−force_decay · (k · period − force_onset))`` (N, 0 before ``force_onset``)
    plus ``reaching_force_profile[k]`` (a recorded :class:`~spiking_obs.motor.force.ForceProfile`,
    N) is added to the activation of primitive ``force_dir``: the torque is the primitives' field
    of the policy's activations plus the force's (eq 8's linear sum), held over the period.
    All of them are run inputs (:meth:`ReachingLoop.force_args`); zero force is today's follow.
``reaching_loop_encoders`` (loop → liquid, writing ``I_ext``)
    :meth:`DistanceCircuit.set_positions`: the eight analog inputs' gains per neuron.
``reaching_loop_critic_flags``, ``reaching_loop_actor_flags`` (summed)
    :meth:`ActorCritic.end_block`: ``block_end``, ``last`` and the critic's ``reward`` of the
    period, written just before the actor-critic's code.
``reaching_loop_monitor``, ``reaching_loop_actor_monitor``, ``reaching_loop_states``
    per control period: the hand and the arm's state, the target shown, block and movement
    ends, the torque, the actors' outputs, and the liquid state (the distance readout's training
    samples).

The trial's targets, the distance-training signals, the start state and the modes are inputs of
a run (:meth:`ReachingLoop.trial_args`), so one build serves every trial. Only the runtime engine
carries the liquid's state from one trial to the next; here every run starts from the built
state (the readout settles within ``settle``).
"""

from __future__ import annotations

import numpy as np
from brian2 import StateMonitor, Synapses, TimedArray, amp, linked_var, second

from spiking_obs.config import check_instance
from spiking_obs.engine import reseed_function, stop_function
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import connect
from spiking_obs.motor.brian2_plant import build_plant, set_state, torque_code
from spiking_obs.motor.force import ForceProfile, HigherOrderForce
from spiking_obs.motor.trajectories import DEFAULT_WORKSPACE

from .higher_order import DRIVE_CLIP
from .reaching import _AXIS, REST_HAND, Movement, MovementRules, ReachingCircuit

__all__ = ["MODES", "RULES", "ReachingLoop", "build_reaching_loop", "rule_values"]

#: The loop's ``mode`` values.
MODES = {"idle": 0, "distance": 1, "train": 2, "follow": 3}

#: Order of the torque code in the ``groups`` slot (after the actors and their synapses) and of
#: the plant's state update (after the torque).
TORQUE_ORDER = 20
PLANT_ORDER = 30

_LOOP_MODEL = """
mode : 1
n_targets : 1
n_signal : 1
max_ticks : 1
trial_seed : 1
ticks : 1
k : 1
periods : 1
move_periods : 1
block_periods : 1
hold : 1
d0 : 1
done : 1
success : 1
timeouts : 1
target_x : 1
target_y : 1
u_hx : 1
u_hy : 1
u_tx : 1
u_ty : 1
block_flag : 1
last_flag : 1
reward_flag : 1
block_len : 1
move_len : 1
fn_out : 1
act0 : 1 (linked)
act1 : 1 (linked)
act2 : 1 (linked)
act3 : 1 (linked)
ro_x : 1 (linked)
ro_y : 1 (linked)
settle_periods : 1 (shared, constant)
per_block : 1 (shared, constant)
period_s : 1 (shared, constant)
train_tol : 1 (shared, constant)
follow_tol : 1 (shared, constant)
hold_periods : 1 (shared, constant)
train_timeout : 1 (shared, constant)
follow_timeout : 1 (shared, constant)
runaway : 1 (shared, constant)
ws_rmin : 1 (shared, constant)
ws_rmax : 1 (shared, constant)
ws_ymin : 1 (shared, constant)
bx0 : 1 (shared, constant)
bx1 : 1 (shared, constant)
by0 : 1 (shared, constant)
by1 : 1 (shared, constant)
gain : 1 (shared, constant)
cap : 1 (shared, constant)
force_D : 1 (shared, constant)
fixed_length : 1
force_f0 : 1
force_decay : 1
force_onset : 1
force_dir : 1
"""

# what ReachingController.on_period does, in the same order (see its code for the rules)
_TRIAL_CODE = """
fn_out = reseed_random(trial_seed, int(ticks < 0.5))
is_dist = int(abs(mode - 1) < 0.5)
is_train = int(abs(mode - 2) < 0.5)
moving = int(mode > 1.5)
live = int(mode > 0.5)*(1 - done)
index = is_dist*periods + (1 - is_dist)*k
target_x = reaching_targets_x(index*second)
target_y = reaching_targets_y(index*second)
src_x = is_dist*reaching_signal_x(index*second) + (1 - is_dist)*hand_x
src_y = is_dist*reaching_signal_y(index*second) + (1 - is_dist)*hand_y
u_hx = clip((src_x - bx0)/(bx1 - bx0), 0, 1)
u_hy = clip((src_y - by0)/(by1 - by0), 0, 1)
u_tx = clip((target_x - bx0)/(bx1 - bx0), 0, 1)
u_ty = clip((target_y - by0)/(by1 - by0), 0, 1)
periods = periods + live
move_periods = move_periods + live*moving
acting = live*moving*int(periods > settle_periods + 0.5)
first_now = acting*int(periods < settle_periods + 1.5)
block_periods = block_periods + acting
dist = sqrt((target_x - hand_x)**2 + (target_y - hand_y)**2)
radius = sqrt(hand_x**2 + hand_y**2)
tol = is_train*train_tol + (1 - is_train)*follow_tol
hold = acting*int(dist < tol)*(hold + 1) + (1 - acting)*hold
reached = acting*int(hold > is_train + (1 - is_train)*hold_periods - 0.5)
outside = int(radius < ws_rmin or radius > ws_rmax or hand_y < ws_ymin)
failed = acting*is_train*(1 - reached)*int(move_periods*period_s >= train_timeout or dist > d0 + runaway or outside > 0.5)
timed_out = acting*(1 - is_train)*(1 - reached)*int(move_periods*period_s >= follow_timeout)
timeouts = timeouts + timed_out
reached = int(reached + timed_out > 0.5)
ended = acting*int(first_now + reached + failed + int(block_periods > per_block - 0.5) > 0.5)
at_last = int(k > n_targets - 1.5)
final = ended*reached*at_last*(1 - fixed_length)
terminal = int(final + ended*failed > 0.5)
block_flag = ended
last_flag = terminal
reward_flag = final
block_len = ended*(1 - first_now)*block_periods
move_len = ended*reached*move_periods
block_periods = block_periods*(1 - ended)
success = int(success + final > 0.5)
done = int(done + terminal + is_dist*int(periods > n_signal + 0.5) + int(ticks > max_ticks - 1.5) > 0.5)
restart = ended*reached*(1 - terminal)
advance = restart*(1 - fixed_length*at_last)
k = k + advance
move_periods = move_periods*(1 - restart)
hold = hold*(1 - restart)
next_x = reaching_targets_x(k*second)
next_y = reaching_targets_y(k*second)
d0 = advance*sqrt((next_x - hand_x)**2 + (next_y - hand_y)**2) + (1 - advance)*d0
fn_out = stop_run(done)
ticks = ticks + 1
"""

_ENCODER_MODEL = """
g_hx : amp (constant)
g_hxi : amp (constant)
g_hy : amp (constant)
g_hyi : amp (constant)
g_tx : amp (constant)
g_txi : amp (constant)
g_ty : amp (constant)
g_tyi : amp (constant)
"""
# DistanceCircuit.set_positions: written in the start slot, after the trial code, as the runtime
# bridge writes it (a summed variable would run on the liquid's clock, after its state update)
_ENCODER_CODE = ("I_ext_post = g_hx*u_hx_pre + g_hxi*(1 - u_hx_pre) + g_hy*u_hy_pre"
                 " + g_hyi*(1 - u_hy_pre) + g_tx*u_tx_pre + g_txi*(1 - u_tx_pre)"
                 " + g_ty*u_ty_pre + g_tyi*(1 - u_ty_pre)")
#: The encoder synapses' gains, in the column order of DistanceCircuit.input_gains.
_GAINS = ("g_hx", "g_hxi", "g_hy", "g_hyi", "g_tx", "g_txi", "g_ty", "g_tyi")

_MONITORED = ["hand_x", "hand_y", "k", "block_len", "move_len", "tau1", "tau2", "timeouts",
              "done", "q1", "q2", "w1", "w2"]

# DemonstratingController.torque's higher-order force, in the torque code before the policy's
# activations: period ``force_k`` from movement onset (the end of settle) applies the magnitude
# of time ``force_k * period_s`` (N), the analytic ``force_f0 exp(-force_decay (t - onset))``
# plus a recorded profile's value (one a control period), on primitive ``force_dir``
_FORCE_CODE = """
is_follow = int(abs(mode - 3) < 0.5)
force_k = periods - 1 - settle_periods
force_t = force_k*period_s - force_onset
force_analytic = force_f0*exp(-force_decay*clip(force_t, 0, inf))*int(force_t >= 0)
force_recorded = reaching_force_profile(clip(force_k, 0, inf)*second)
force_mag = is_follow*int(force_k > -0.5)*(force_analytic + force_recorded)
"""

# The agent's execution (build_reaching_loop(higher_order=...)): the attractor's readout force
# ``force_scale · clip(out, 0, DRIVE_CLIP)`` (N, read from its unit) adds to the activation of
# primitive ``ho_dir`` from movement onset when ``ho_on`` (what AgentController.torque adds)
_HO_MODEL = """
ho_out : 1 (linked)
ho_on : 1
ho_dir : 1
ho_force : 1
ho_scale : 1 (shared, constant)
ho_clip : 1 (shared, constant)
"""
_HO_FORCE_CODE = """
ho_force = ho_on*is_follow*int(force_k > -0.5)*ho_scale*clip(ho_out, 0, ho_clip)
"""


class ReachingLoop:
    """The built Brian2 coupling (see the module docstring); :func:`build_reaching_loop`.

    Attributes
    ----------
    circuit : ReachingCircuit
    group : brian2.NeuronGroup
        ``reaching_loop``: the plant and the trial state.
    slots : int
        Length of the target and signal arrays of a run (the most targets or signal samples).
    objects : list
        Every Brian2 object of the coupling (add them with ``circuit.objects`` to the Network).
    """

    def __init__(self, circuit, group, arrays, synapses, monitor, actor_monitor, states, slots):
        self.circuit = circuit
        self.group = group
        self.arrays = arrays
        self.synapses = synapses
        self.monitor = monitor
        self.actor_monitor = actor_monitor
        self.states = states
        self.slots = slots

    @property
    def objects(self) -> list:
        return [self.group, *self.synapses, self.monitor, self.actor_monitor, self.states]

    def _padded(self, values, what: str) -> np.ndarray:
        v = np.asarray(values, dtype=float).reshape(-1, 2)
        if len(v) > self.slots:
            raise ConfigError(f"ReachingLoop.{what}: {len(v)} rows, the build holds "
                              f"{self.slots}; build with more slots")
        out = np.empty((self.slots, 2))
        out[:len(v)] = v
        out[len(v):] = v[-1]
        return out

    def trial_args(self, mode: str, *, start_state, targets, signal=None, seed: int = 0,
                   d0: float = 0.0) -> dict:
        """``run_args`` of one run: ``mode`` (:data:`MODES`), the arm's start state, the targets
        (N, 2) m (the distance mode: the signal's targets), the distance mode's hand signal,
        the seed of the run's ``rand()`` and the first movement's ``d0`` (m)."""
        if mode not in MODES:
            raise ConfigError(f"ReachingLoop.trial_args.mode: expected one of {list(MODES)}, "
                              f"got {mode!r}")
        g = self.group
        tgt = self._padded(targets, "targets")
        sig = self._padded(tgt if signal is None else signal, "signal")
        args = {g.mode: float(MODES[mode]), g.n_targets: float(len(np.reshape(targets, (-1, 2)))),
                g.n_signal: float(len(np.reshape(targets, (-1, 2)))),
                g.trial_seed: float(seed), g.d0: float(d0)}
        for key, value in zip((g.q1, g.q2, g.w1, g.w2), np.asarray(start_state, float).tolist()):
            args[key] = value
        for name, values in (("targets_x", tgt[:, 0]), ("targets_y", tgt[:, 1]),
                             ("signal_x", sig[:, 0]), ("signal_y", sig[:, 1])):
            args[self.arrays[name]] = np.ascontiguousarray(values)
        return args

    def force_args(self, force, *, fixed_length: bool = True) -> dict:
        """``run_args`` of a reach under ``force`` (what :class:`~circuits.reaching.
        DemonstratingController` adds): a :class:`~spiking_obs.motor.force.HigherOrderForce`
        (``force_f0`` N, ``force_decay`` 1/s, ``force_onset`` s, as Brian2 code), a
        :class:`~spiking_obs.motor.force.ForceProfile` (its magnitude sampled once a control
        period from movement onset, N, into the ``reaching_force_profile`` TimedArray; beyond the
        build's slots its last value holds) or ``None`` (no force); ``force_dir`` is the index
        of its direction in :data:`~spiking_obs.motor.force.DIRECTIONS`. ``fixed_length``: the
        run does not end when the hand reaches the target (the demonstration's reach)."""
        g = self.group
        profile = np.zeros(self.slots)
        f0 = decay = onset = direction = 0.0
        if isinstance(force, ForceProfile):
            profile = np.asarray(force.magnitude(self.circuit.config.control_period_s
                                                 * np.arange(self.slots)), dtype=float)
            direction = float(force.index)
        elif isinstance(force, HigherOrderForce):
            f0, decay, onset, direction = force.f0, force.decay, force.onset, float(force.index)
        elif force is not None:
            raise ConfigError(f"ReachingLoop.force_args.force: expected a HigherOrderForce, a "
                              f"ForceProfile or None, got {force!r}")
        return {g.fixed_length: float(bool(fixed_length)), g.force_f0: float(f0),
                g.force_decay: float(decay), g.force_onset: float(onset),
                g.force_dir: direction, self.arrays["force_profile"]: profile}

    def arm_states(self) -> np.ndarray:
        """The arm's state ``(q1, q2, q̇1, q̇2)`` (rad, rad/s) at the start of every control
        period of the run, ``(n, 4)``."""
        mon = self.monitor
        return np.stack([mon.q1[0], mon.q2[0], mon.w1[0], mon.w2[0]], 1)

    def movement(self, mode: str, targets) -> Movement:
        """The run's :class:`~circuits.reaching.Movement`, from the monitors (train, follow)."""
        mon = self.monitor
        n = len(mon.t)
        hand = np.stack([mon.hand_x[0], mon.hand_y[0]], 1)
        k_shown = np.asarray(mon.k[0])
        m = Movement(mode=mode, targets=np.asarray(targets, float))
        # the monitor samples after the trial code: row j shows what happened at tick j; the
        # path and target index are those the trial code saw (before the block's advance)
        block_len = np.asarray(mon.block_len[0])
        move_len = np.asarray(mon.move_len[0])
        ended_advance = np.r_[0, np.diff(k_shown)]
        m.path = list(hand[:n])
        m.times = list(np.asarray(mon.t / second))
        m.shown = list((k_shown - ended_advance).astype(int))
        m.block_lengths = [int(round(b)) for b in block_len if b > 0.5]
        period = self.circuit.config.control_period_s
        m.move_times = [float(v) * period for v in np.rint(move_len) if v > 0.5]
        m.k = int(round(k_shown[-1])) if n else 0
        m.success = bool(self.group.success[0] > 0.5)
        m.timeouts = int(round(float(self.group.timeouts[0])))
        m.periods = n
        return m

    def actor_outputs(self) -> np.ndarray:
        """The actors' outputs at every control period of the run, ``(n, 4)``."""
        return np.asarray(self.actor_monitor.output).T.copy()

    def torques(self) -> np.ndarray:
        """The torque (N·m) applied over each control period of the run, ``(n, 2)``: row ``j``
        is the torque decided in period ``j`` (sampled at the start of period ``j + 1``)."""
        mon = self.monitor
        return np.stack([mon.tau1[0], mon.tau2[0]], 1)[1:]


#: The movement rules the trial code reads (attributes of ``rules``).
RULES = ("train_tolerance", "movement_timeout", "runaway", "follow_tolerance", "follow_hold",
         "follow_timeout")


def rule_values(rules, period_s: float) -> dict:
    """The loop's constants of the movement rules ``rules`` (anything with :data:`RULES`)."""
    missing = [n for n in RULES if not hasattr(rules, n)]
    if missing:
        raise ConfigError(f"build_reaching_loop.rules: expected the movement rules {RULES}, "
                          f"{rules!r} lacks {missing}")
    return {"train_tol": rules.train_tolerance, "follow_tol": rules.follow_tolerance,
            "hold_periods": max(1, int(round(rules.follow_hold / period_s))),
            "train_timeout": rules.movement_timeout, "follow_timeout": rules.follow_timeout,
            "runaway": rules.runaway}


def _constants(circuit: ReachingCircuit, rules) -> dict:
    cfg = circuit.config
    ws = DEFAULT_WORKSPACE
    (x0, x1), (y0, y1) = cfg.distance.bounds
    return {"settle_periods": cfg.settle_periods, "per_block": cfg.periods_per_block,
            "period_s": cfg.control_period_s, **rule_values(rules, cfg.control_period_s),
            "ws_rmin": ws.r_min, "ws_rmax": ws.r_max,
            "ws_ymin": ws.y_min, "bx0": x0, "bx1": x1, "by0": y0, "by1": y1,
            "gain": cfg.gain, "cap": cfg.distance.feature_scale,
            "force_D": cfg.endpoint_damping}


def build_reaching_loop(circuit: ReachingCircuit, *, slots: int, rules=None,
                        higher_order=None) -> ReachingLoop:
    """Build the Brian2 coupling of ``circuit`` (never runs anything).

    Parameters
    ----------
    circuit : ReachingCircuit
    slots : int
        The most targets of a trial and samples of a distance-training signal a run may have
        (the TimedArrays' fixed length).
    rules : optional
        The movement rules (:data:`RULES`: tolerances, timeouts, the runaway distance), as the
        controller reads them; default ``MovementRules()`` (the controller's default). They are variables of the loop, so
        another set reuses the build (``run_args`` of :func:`rule_values`).
    higher_order : circuits.higher_order.HigherOrderCircuit, optional
        The agent's attractor (:mod:`circuits.agent_loop`): its readout force
        (``force_scale · clip(out, 0, DRIVE_CLIP)``, N) adds to the activation of primitive
        ``ho_dir`` from movement onset in runs with ``ho_on = 1``, and the monitor records it
        (``ho_force``). Default ``None``: no such term (the reaching loop's code unchanged).
    """
    check_instance("build_reaching_loop", "circuit", circuit, ReachingCircuit)
    clock = circuit.clock
    distance, ac = circuit.distance, circuit.actor_critic
    arrays = {name: TimedArray(np.zeros(slots), dt=1 * second, name=f"reaching_{name}")
              for name in ("targets_x", "targets_y", "signal_x", "signal_y", "force_profile")}
    namespace = {f"reaching_{name}": ta for name, ta in arrays.items()}
    namespace.update(stop_run=stop_function(), reseed_random=reseed_function())
    ho = higher_order is not None
    group = build_plant(circuit.arm, circuit.primitives, name="reaching_loop",
                        model=_LOOP_MODEL + (_HO_MODEL if ho else ""), namespace=namespace,
                        order=PLANT_ORDER)
    for key, value in _constants(circuit, MovementRules() if rules is None else rules).items():
        setattr(group, key, value)
    group.max_ticks = 1e12               # a run's own limit (run_args); distance: its signal
    for k in range(4):
        setattr(group, f"act{k}", linked_var(ac.actor, "output", index=np.array([k])))
    group.ro_x = linked_var(distance.readout, "out", index=np.array([0]))
    group.ro_y = linked_var(distance.readout, "out", index=np.array([2]))
    if ho:
        group.ho_out = linked_var(higher_order.unit, "out", index=np.array([0]))
        group.ho_scale = higher_order.config.force_scale
        group.ho_clip = DRIVE_CLIP
    group.run_regularly(_TRIAL_CODE, clock=clock, when="start", order=0,
                        name="reaching_loop_trial")
    ro = {0: "ro_x", 1: "ro_y"}
    activations = [f"moving_now*gain*act{k}*clip(abs({ro[axis]}), 0, cap)"
                   f" + force_mag*int(abs(force_dir - {k}) < 0.5)"
                   + (f" + ho_force*int(abs(ho_dir - {k}) < 0.5)" if ho else "")
                   for k, axis in enumerate(_AXIS)]
    group.run_regularly("moving_now = int(mode > 1.5)" + _FORCE_CODE
                        + (_HO_FORCE_CODE if ho else "")
                        + torque_code(circuit.primitives, activations,
                                      damping="moving_now*force_D"),
                        clock=clock, when="groups", order=TORQUE_ORDER,
                        name="reaching_loop_torque")
    set_state(group, np.r_[circuit.arm.inverse_kinematics(np.asarray(REST_HAND, float)), 0.0, 0.0])
    names, gains = distance.input_gains
    liquid = distance.liquid.group
    enc = Synapses(group, liquid, _ENCODER_MODEL, clock=clock, name="reaching_loop_encoders",
                   namespace={})
    connect(enc, i=np.zeros(len(liquid), dtype=np.int32),
            j=np.arange(len(liquid), dtype=np.int32))
    for col, gname in enumerate(_GAINS):
        setattr(enc, gname, gains[:, col] * amp)
    enc.run_regularly(_ENCODER_CODE, clock=clock, when="start", order=2,
                      name="reaching_loop_encoders_code")
    critic_flags = Synapses(group, ac.critic, "block_end_post = block_flag_pre : 1 (summed)\n"
                            "last_post = last_flag_pre : 1 (summed)\n"
                            "reward_post = reward_flag_pre : 1 (summed)", clock=clock,
                            name="reaching_loop_critic_flags", namespace={})
    connect(critic_flags, i=np.zeros(len(ac.critic), dtype=np.int32),
            j=np.arange(len(ac.critic), dtype=np.int32))
    actor_flags = Synapses(group, ac.actor, "block_end_post = block_flag_pre : 1 (summed)\n"
                           "last_post = last_flag_pre : 1 (summed)", clock=clock,
                           name="reaching_loop_actor_flags", namespace={})
    connect(actor_flags, i=np.zeros(len(ac.actor), dtype=np.int32),
            j=np.arange(len(ac.actor), dtype=np.int32))
    monitor = StateMonitor(group, _MONITORED + (["ho_force"] if ho else []), record=0,
                           clock=clock, when="start", order=1,
                           name="reaching_loop_monitor")
    actor_monitor = StateMonitor(ac.actor, "output", record=True, clock=clock, when="start",
                                 order=1, name="reaching_loop_actor_monitor")
    states = StateMonitor(liquid, "trace", record=True, clock=clock, when="start", order=-1,
                          name="reaching_loop_states")
    return ReachingLoop(circuit, group, arrays, [enc, critic_flags, actor_flags], monitor,
                        actor_monitor, states, slots)

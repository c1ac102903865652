"""The reward pathway's trial logic as Brian2 code: the standalone engine's coupling of :mod:`circuits.reward`.

On the runtime engine the trial logic of :class:`~circuits.reward.RewardPathway` is a Python
network operation (``reward_learning``): which events are on in each block, the reward of each
block, when a block and a trial end. Here the same logic is Brian2 objects, so that the pathway
runs under ``cpp_standalone``:

``reward_loop`` (``NeuronGroup``, one element per event input)
    the trial state: the control period within the block, the block (of the run, and within its
    trial), and per element whether its event is on in the current block and its window. Its code
    on the control clock (``start`` slot) does what ``RewardPathway._tick`` does: a run begins a
    trial at its first control period (the actor-critic's built state is
    :meth:`~spiking_obs.learning.actor_critic.ActorCritic.begin_episode`'s), every
    ``samples_per_block`` periods the block ends with the block's reward (``last`` at a trial's
    last block, the next trial begins with the next block), and a block's events open their
    window ``[t, t + event_duration)``. The run ends one period after its last block
    (``stop_run``), the period the runtime engine's log reads the block's values in.
``reward_loop_windows`` (loop → the event inputs, writing ``event_start``, ``event_stop``)
    :meth:`PoissonEventInput.set_event` / ``clear_events``.
``reward_loop_critic_flags``, ``reward_loop_actor_flags`` (summed)
    :meth:`ActorCritic.end_block`: ``block_end``, ``last`` and the critic's ``reward``.
``reward_loop_critic_monitor``, ``reward_loop_actor_monitor``, ``reward_loop_x_monitor``
    per control period (``start`` slot, before the trial code): the values
    ``RewardPathway.history`` logs, read at the period after each block end (the actions at the
    block end's own period, as the runtime engine reads them).

The events and rewards of every block of a run are ``TimedArray`` inputs of the run
(:meth:`RewardLoop.run_args`), with the learning flag and the run's seed, so one build serves
the calibration, the training and the probe runs. A trial's reward here is an array (a callable
reward, the closed loop, needs the runtime engine). Each run starts from the built state of the
columns (the runtime engine carries it from the previous run).
"""

from __future__ import annotations

import numpy as np
from brian2 import NeuronGroup, StateMonitor, Synapses, TimedArray, second

from spiking_obs.engine import reseed_function, stop_function
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import connect

from .reward import RewardPathway, Trial

__all__ = ["RewardLoop", "build_reward_loop", "SLOT_QUANTUM"]

_LOOP_MODEL = """
ticks : 1
period : 1
block : 1
trial_block : 1
active : 1
on : 1
window_start : second
window_stop : second
block_flag : 1
last_flag : 1
reward_flag : 1
fn_out : 1
n_blocks : 1
trial_blocks : 1
event_len : second
trial_seed : 1
samples_per_block : 1 (shared, constant)
"""

# RewardPathway._tick, for a run whose trials all have trial_blocks blocks
_LOOP_CODE = """
fn_out = reseed_random(trial_seed, int(ticks < 0.5))
starting = int(ticks < 0.5)*int(n_blocks > 0.5)
period = (1 - starting)*(period + active)
ended = active*int(period > samples_per_block - 0.5)
block_flag = ended
reward_flag = ended*reward_rewards(block*second)
last_flag = ended*int(trial_block > trial_blocks - 1.5)
period = period*(1 - ended)
block = block + ended
trial_block = (trial_block + ended)*(1 - last_flag)
finished = ended*int(block > n_blocks - 0.5)
active = clip(starting + active - active*finished, 0, 1)
begin = clip(starting + ended, 0, 1)
on = begin*active*reward_events(block*second, i) + (1 - begin)*on*active
window_start = begin*t + (1 - begin)*window_start
window_stop = begin*(t + event_len) + (1 - begin)*window_stop
fn_out = stop_run(int(ticks > n_blocks*samples_per_block + 0.5))
ticks = ticks + 1
"""

_WINDOW_CODE = """
event_start_post = on_pre*window_start_pre
event_stop_post = on_pre*window_stop_pre
"""

#: The critic's and the actors' values the history logs (``RewardPathway.history``).
CRITIC_LOGGED = ("value", "delta", "reward", "output")
ACTOR_LOGGED = ("value", "output", "probability")


class RewardLoop:
    """The built Brian2 trial logic of a :class:`~circuits.reward.RewardPathway`
    (:func:`build_reward_loop`).

    Attributes
    ----------
    pathway : RewardPathway
    group : brian2.NeuronGroup
        ``reward_loop``.
    slots : int
        The most blocks a run may have (the length of the event and reward arrays).
    objects : list
        The pathway's Brian2 objects without its network operation, and the loop's.
    """

    def __init__(self, pathway, group, arrays, synapses, monitors, slots):
        self.pathway = pathway
        self.group = group
        self.arrays = arrays
        self.synapses = synapses
        self.monitors = monitors
        self.slots = slots

    @property
    def objects(self) -> list:
        pathway = [o for o in self.pathway.objects if o is not self.pathway.operation]
        return [*pathway, self.group, *self.synapses, *self.monitors.values()]

    def duration(self, n_blocks: int):
        """The simulated time a run of ``n_blocks`` blocks lasts (it ends one control period
        after its last block ends)."""
        cfg = self.pathway.config
        return (n_blocks * cfg.samples_per_block + 2) * cfg.sample_interval

    def run_args(self, trials, *, seed: int) -> dict:
        """``run_args`` of a run of ``trials`` (:class:`~circuits.reward.Trial`, back to back:
        the same number of blocks, the same ``learn`` and ``event_duration``, array rewards)."""
        cfg = self.pathway.config
        trials = list(trials)
        if not trials or not all(isinstance(t, Trial) for t in trials):
            raise ConfigError(f"RewardLoop.run_args: expected Trial objects, got {trials!r}")
        n = {t.n_blocks for t in trials}
        learn = {bool(t.learn) for t in trials}
        duration = {None if t.event_duration is None else float(t.event_duration / second)
                    for t in trials}
        if len(n) != 1 or len(learn) != 1 or len(duration) != 1 \
                or any(callable(t.reward) for t in trials):
            raise ConfigError("RewardLoop.run_args: the trials of one standalone run must share "
                              "n_blocks, learn and event_duration and have array rewards (a "
                              "callable reward needs engine='runtime')")
        events = np.concatenate([np.asarray(t.events, dtype=float) for t in trials])
        rewards = []
        for t in trials:
            r = np.asarray(t.reward, dtype=float)
            if r.ndim == 2 and not np.allclose(r, r[:, :1]):
                raise ConfigError("RewardLoop.run_args: one reward for every critic (a reward "
                                  "per critic needs engine='runtime')")
            rewards.append(r.reshape(t.n_blocks, -1)[:, 0])
        rewards = np.concatenate(rewards)
        if events.shape != (len(rewards), cfg.n_events) or len(rewards) > self.slots:
            raise ConfigError(f"RewardLoop.run_args: {len(rewards)} blocks of "
                              f"{events.shape[1]} events; the build holds {self.slots} blocks of "
                              f"{cfg.n_events}")
        block = float(cfg.block_duration / second)
        event_len = duration.pop()
        event_len = block if event_len is None else min(event_len, block)
        ev = np.zeros((self.slots, cfg.n_events))
        ev[:len(events)] = events
        rw = np.zeros(self.slots)
        rw[:len(rewards)] = rewards
        g, ac = self.group, self.pathway.actor_critic
        args = {g.n_blocks: float(len(rewards)), g.trial_blocks: float(n.pop()),
                g.event_len: event_len * second, g.trial_seed: float(seed),
                self.arrays["events"]: ev, self.arrays["rewards"]: rw}
        learning = float(learn.pop())
        for unit in ac.groups:
            args[unit.learn] = learning
        return args

    def history(self, n_blocks: int, trial_blocks: int) -> dict[str, np.ndarray]:
        """The run's per-block records, as ``RewardPathway.history`` gives them:
        ``(n_trials, trial_blocks, …)``."""
        spb = self.pathway.config.samples_per_block
        ends = spb * np.arange(1, n_blocks + 1)          # the block ends' control periods
        mon = self.monitors
        n_rec = len(mon["critic"].t)
        if n_rec < ends[-1] + 2:
            raise ConfigError(f"RewardLoop.history: the run recorded {n_rec} control periods, "
                              f"{ends[-1] + 2} expected")
        crit = {name: np.asarray(getattr(mon["critic"], name)).T for name in CRITIC_LOGGED}
        act = {name: np.asarray(getattr(mon["actor"], name)).T for name in ACTOR_LOGGED}
        x = np.asarray(mon["x"].x_prev).T
        after = ends + 1
        out = {"features": x[after], "prediction": crit["value"][after],
               "delta": crit["delta"][after], "reward": crit["reward"][after],
               "output": crit["output"][after], "actor_drive": act["value"][after],
               "actions": act["output"][ends], "probability": act["probability"][after]}
        shape = (n_blocks // trial_blocks, trial_blocks)
        return {k: v.reshape(*shape, *v.shape[1:]) for k, v in out.items()}


#: The loop's event and reward arrays hold a multiple of this many blocks: their length is in
#: the build's code, so the quick and the paper-size fig11 (50 and 180 blocks) share one build.
SLOT_QUANTUM = 256


def build_reward_loop(pathway: RewardPathway, *, slots: int) -> RewardLoop:
    """Build the Brian2 trial logic of ``pathway`` (never runs anything).

    ``slots``: the most blocks a run may have (rounded up to a multiple of
    :data:`SLOT_QUANTUM`; :attr:`RewardLoop.slots` is the rounded value). The actor-critic is put in the state an episode
    begins in (:meth:`~spiking_obs.learning.actor_critic.ActorCritic.begin_episode`, exploring):
    every run starts from it.
    """
    if not isinstance(pathway, RewardPathway):
        raise ConfigError(f"build_reward_loop.pathway: expected a RewardPathway, got {pathway!r}")
    cfg, ac, clock = pathway.config, pathway.actor_critic, pathway.clock
    slots = SLOT_QUANTUM * max(1, -(-int(slots) // SLOT_QUANTUM))
    arrays = {"events": TimedArray(np.zeros((slots, cfg.n_events)), dt=1 * second,
                                   name="reward_events"),
              "rewards": TimedArray(np.zeros(slots), dt=1 * second, name="reward_rewards")}
    namespace = {"reward_events": arrays["events"], "reward_rewards": arrays["rewards"],
                 "stop_run": stop_function(), "reseed_random": reseed_function()}
    group = NeuronGroup(cfg.n_events, _LOOP_MODEL, clock=clock, name="reward_loop",
                        namespace=namespace)
    group.samples_per_block = cfg.samples_per_block
    group.run_regularly(_LOOP_CODE, clock=clock, when="start", order=0, name="reward_loop_code")
    inputs = pathway.event_inputs[0].group
    pre = np.concatenate([np.full(h.stop - h.start, k) for k, h in
                          enumerate(pathway.event_inputs)])
    post = np.concatenate([np.arange(h.start, h.stop) for h in pathway.event_inputs])
    windows = Synapses(group, inputs, clock=clock, name="reward_loop_windows", namespace={})
    connect(windows, i=pre.astype(np.int32), j=post.astype(np.int32))
    windows.run_regularly(_WINDOW_CODE, clock=clock, when="start", order=1,
                          name="reward_loop_windows_code")
    critic_flags = Synapses(group, ac.critic, "block_end_post = block_flag_pre : 1 (summed)\n"
                            "last_post = last_flag_pre : 1 (summed)\n"
                            "reward_post = reward_flag_pre : 1 (summed)", clock=clock,
                            name="reward_loop_critic_flags", namespace={})
    connect(critic_flags, i=np.zeros(len(ac.critic), dtype=np.int32),
            j=np.arange(len(ac.critic), dtype=np.int32))
    synapses = [windows, critic_flags]
    if ac.actor is not None:
        actor_flags = Synapses(group, ac.actor, "block_end_post = block_flag_pre : 1 (summed)\n"
                               "last_post = last_flag_pre : 1 (summed)", clock=clock,
                               name="reward_loop_actor_flags", namespace={})
        connect(actor_flags, i=np.zeros(len(ac.actor), dtype=np.int32),
                j=np.arange(len(ac.actor), dtype=np.int32))
        synapses.append(actor_flags)
    # x_prev of the synapses onto critic 0, in feature order (the history's features)
    ci, cj = np.asarray(ac.critic_weights.i[:]), np.asarray(ac.critic_weights.j[:])
    onto_first = np.flatnonzero(cj == 0)
    onto_first = onto_first[np.argsort(ci[onto_first])]
    monitors = {
        "critic": StateMonitor(ac.critic, list(CRITIC_LOGGED), record=True, clock=clock,
                               when="start", order=-1, name="reward_loop_critic_monitor"),
        "actor": StateMonitor(ac.actor, list(ACTOR_LOGGED), record=True, clock=clock,
                              when="start", order=-1, name="reward_loop_actor_monitor"),
        "x": StateMonitor(ac.critic_weights, "x_prev", record=onto_first, clock=clock,
                          when="start", order=-1, name="reward_loop_x_monitor")}
    ac.begin_episode(learn=False, explore=True)
    # the network operation this loop replaces is never part of a network: mark it as taken so
    # that Brian2 does not warn when it is deleted (adding it to a network stays refused)
    pathway.operation._network = group.name
    return RewardLoop(pathway, group, arrays, synapses, monitors, slots)

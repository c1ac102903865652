"""Why the reaching paths loop: the force law with the true distance (a script, not a test).

A NumPy simulation of the force law of :mod:`circuits.reaching` without the liquid: every 10 ms
control period the actors gate the primitives by the sign of the distance along their axis (the
ideal policy, what the hand-set weights +2/−2 give) and each active primitive is scaled by
``gain · min(|d_axis|, feature_scale)``; the hand follows a trajectory with the protocol of
``ReachingExperiment.follow`` (then ``ReachingSession.follow``) (100 ms settle, within ``tolerance`` for ``hold``, ``timeout`` per
point). The distance the law sees is the true one, optionally delayed, low-passed and noised (a
model of the distance readout), and optionally given a derivative (braking) term ``d + kd·ḋ``.

Each variant changes one factor of the baseline. Printed per variant: the median path ratio
(hand path length / trajectory length), the mean distance of the hand samples to the trajectory's
polyline (cm), the fraction of points reached and the mean time per trajectory. The measured
tables are in ``docs/primitives.md`` §3.

Usage::

    .venv/bin/python benchmarks/force_law_study.py             # 8 trajectories, all variants
    .venv/bin/python benchmarks/force_law_study.py --n 20 --delay 0.05
"""

from __future__ import annotations

import argparse
import math
from collections import deque

import numpy as np

from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.primitives import TORUS, WIDTH_LITERAL, BasisFields, fit_primitives
from spiking_obs.runtime import rng_for
from spiking_obs.motor.trajectories import random_test_trajectories

#: each primitive's axis in (dx, dy) and the sign of the distance that turns it on
AXIS = np.array([1, 1, 0, 0])
SIGN = np.array([1, -1, -1, 1])  # up, down, left, right
PERIOD = 0.01


def _length(path) -> float:
    return float(np.hypot(*np.diff(np.asarray(path), axis=0).T).sum())


def _polyline_deviation(hand, points) -> float:
    """Mean distance (m) of the hand samples to the polyline through ``points``."""
    a, b = points[:-1][None], points[1:][None]
    x = hand[:, None]
    ab = b - a
    t = np.clip(((x - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    return float(np.min(np.linalg.norm(x - (a + t[..., None] * ab), axis=-1), axis=1).mean())


class Readout:
    """The distance as the force law sees it: delayed, low-passed, noised, biased (an error that
    depends on the target: drawn per point, sd ``bias`` m per axis), with a derivative."""

    def __init__(self, delay=0.0, tau=0.0, noise=0.0, kd=0.0, bias=0.0, rng=None):
        self.n_delay = int(round(delay / PERIOD))
        self.keep = math.exp(-PERIOD / tau) if tau > 0 else 0.0
        self.noise, self.kd, self.bias, self.rng = noise, kd, bias, rng
        self.buffer, self.state, self.previous = deque(), None, None
        self.offsets = {}

    def __call__(self, d_true, point: int = 0):
        if self.bias and point not in self.offsets:
            self.offsets[point] = self.rng.normal(0.0, self.bias, 2)
        self.buffer.append(np.asarray(d_true, float) + self.offsets.get(point, 0.0))
        d = self.buffer[0] if len(self.buffer) > self.n_delay else self.buffer[-1]
        if len(self.buffer) > self.n_delay:
            self.buffer.popleft()
        self.state = d if self.state is None else self.keep * self.state + (1 - self.keep) * d
        d = self.state + (self.rng.normal(0.0, self.noise, 2) if self.noise else 0.0)
        rate = np.zeros(2) if self.previous is None else (d - self.previous) / PERIOD
        self.previous = d
        return d + self.kd * rate


def follow(points, prims, arm, readout, *, gain=35.0, feature_scale=0.5, tolerance=0.03,
           hold=0.05, timeout=1.5, settle=0.1):
    """Follow ``points`` from ``points[0]``; returns the hand path (m) and the timeouts."""
    pts = np.asarray(points, float)
    y = np.r_[arm.inverse_kinematics(pts[0]), 0.0, 0.0]
    path, timeouts, k, held, calls, moving = [], 0, 1, 0, 0, 0
    n_settle, n_hold = int(round(settle / PERIOD)), max(1, int(round(hold / PERIOD)))
    while k < len(pts):
        hand = arm.forward_kinematics(y[:2])
        path.append(hand)
        d_true = pts[k] - hand
        d = readout(d_true, k)
        calls, moving = calls + 1, moving + 1
        act = np.zeros(4)
        if calls > n_settle:
            held = held + 1 if np.hypot(*d_true) < tolerance else 0
            if held >= n_hold or moving * PERIOD >= timeout:
                timeouts += held < n_hold
                k, moving, held = k + 1, 0, 0
                if k == len(pts):
                    break
            on = SIGN * d[AXIS] > 0
            act = gain * on * np.minimum(np.abs(d[AXIS]), feature_scale)
        y = arm.step(y, prims.torque(y[:2], act), PERIOD)
    path.append(arm.forward_kinematics(y[:2]))
    return np.array(path), timeouts


def evaluate(trajectories, prims, arm, readout_kw, **law):
    ratios, devs, missed, times, points = [], [], 0, [], 0
    for i, tr in enumerate(trajectories):
        readout = Readout(**readout_kw, rng=np.random.default_rng(i))
        hand, timeouts = follow(tr, prims, arm, readout, **law)
        ratios.append(_length(hand) / _length(tr))
        devs.append(_polyline_deviation(hand, tr))
        missed += timeouts
        points += len(tr) - 1
        times.append(len(hand) * PERIOD)
    return dict(ratio=float(np.median(ratios)), dev_cm=100 * float(np.mean(devs)),
                reached=1 - missed / points, seconds=float(np.mean(times)))


def variants(delay, tau, noise):
    """(name, arm kwargs, readout kwargs, law kwargs, literal primitives?)"""
    r = dict(delay=delay, tau=tau, noise=noise)
    yield "baseline", {}, r, {}, False
    yield "literal primitives (before the CV search)", {}, r, {}, True
    yield "true distance, no lag", {}, {}, {}, False
    for b in (8, 12):
        yield f"joint damping B = {b}", dict(damping=b), r, {}, False
    for g in (20, 60):
        yield f"gain {g} N/m", {}, r, dict(gain=g), False
    yield "feature_scale 0.2 m", {}, r, dict(feature_scale=0.2), False
    yield "derivative kd = 0.1 s", {}, dict(r, kd=0.1), {}, False
    for dmp in (3, 6, 10):
        yield f"end-point viscosity D = {dmp} N·s/m", dict(endpoint_damping=dmp), r, {}, False
    yield "D = 6, B = 2", dict(endpoint_damping=6, damping=2), r, {}, False
    yield "D = 8, gain 60", dict(endpoint_damping=8), r, dict(gain=60), False
    yield "readout bias 2 cm", {}, dict(r, bias=0.02), {}, False
    yield "readout bias 2 cm, D = 6", dict(endpoint_damping=6), dict(r, bias=0.02), {}, False


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=8, help="test trajectories (8)")
    ap.add_argument("--delay", type=float, default=0.03, help="readout delay, s (0.03)")
    ap.add_argument("--tau", type=float, default=0.02, help="readout low-pass, s (0.02)")
    ap.add_argument("--noise", type=float, default=0.02, help="readout noise sd, m (0.02)")
    ap.add_argument("--only", nargs="*", help="run the variants whose names contain these")
    args = ap.parse_args(argv)
    trajectories = random_test_trajectories(args.n, np.random.default_rng(123))
    print(f"{'variant':42s} {'ratio':>6s} {'dev cm':>7s} {'reached':>8s} {'s/traj':>7s}")
    for name, arm_kw, readout_kw, law, literal in variants(args.delay, args.tau, args.noise):
        if args.only and not any(o in name for o in args.only):
            continue
        arm = TwoLinkArm(**arm_kw)
        basis = BasisFields(box=TORUS, width=WIDTH_LITERAL) if literal else BasisFields()
        prims = fit_primitives(arm, basis, rng=rng_for(0, "reaching", "primitives"))
        r = evaluate(trajectories, prims, arm, readout_kw, **law)
        print(f"{name:42s} {r['ratio']:6.2f} {r['dev_cm']:7.2f} {r['reached']:8.3f} "
              f"{r['seconds']:7.1f}", flush=True)


if __name__ == "__main__":
    main()

"""The arm and the primitives' torque as Brian2 code (the standalone engine's plant).

:class:`~spiking_obs.motor.arm.TwoLinkArm` integrated by ``solve_ivp`` is Python, which
``cpp_standalone`` cannot run. Here the same plant is a one-element ``NeuronGroup`` whose
equations are the arm's (``M(q) q̈ + C(q, q̇) q̇ + B q̇ + Jᵀ D J q̇ = τ``, the Spong closed form
of :mod:`spiking_obs.motor.arm`), integrated by ``rk4`` on the simulation clock, with the torque
``tau1, tau2`` (N·m) a variable held between writes (the zero-order hold of the runtime bridge).
:func:`torque_code` is :meth:`PrimitiveSet.torque <spiking_obs.motor.primitives.PrimitiveSet.torque>`
as Brian2 statements (the basis fields of eq 5–6, Gaussians in joint space, weighted by the fit's
``alpha`` of eq 8 and by four activations), plus an optional hand-space damper held over the period
(the reaching force law's ``−Jᵀ D J q̇``).

Every number of the arm and of the fit is a ``(shared, constant)`` variable of the group, not a
literal in the code, so another arm or another fit (another seed) reuses the compiled code: under
``cpp_standalone`` they can be passed to ``device.run(run_args=...)``.

Units: SI floats, dimensionless in Brian2 (angles in rad, speeds in rad/s, torques in N·m); the
time derivatives carry ``/second``.

Variables of the group
----------------------
``q1, q2`` (rad), ``w1, w2`` (rad/s)
    joint angles and speeds (the state ``y = (q1, q2, q̇1, q̇2)`` of :class:`TwoLinkArm`).
``tau1, tau2`` (N·m)
    the torque applied now; written by the caller's code (e.g. :func:`torque_code` on a control
    clock).
``hand_x, hand_y`` (m)
    the hand (subexpressions, forward kinematics).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from brian2 import NeuronGroup

from spiking_obs.config import check_instance
from spiking_obs.errors import ConfigError
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.primitives import PrimitiveSet

__all__ = ["PLANT_EQUATIONS", "plant_values", "primitive_variables", "primitive_values",
           "torque_code", "build_plant", "set_state", "state_of"]

PLANT_EQUATIONS = """
dq1/dt = w1/second : 1
dq2/dt = w2/second : 1
dw1/dt = (arm_m22*arm_r1 - arm_m12*arm_r2)/arm_det/second : 1
dw2/dt = (arm_m11*arm_r2 - arm_m12*arm_r1)/arm_det/second : 1
arm_m11 = arm_a + 2*arm_c*cos(q2) : 1
arm_m12 = arm_d + arm_c*cos(q2) : 1
arm_m22 = arm_d : 1
arm_det = arm_m11*arm_m22 - arm_m12*arm_m12 : 1
arm_h = -arm_c*sin(q2) : 1
arm_j11 = -arm_l1*sin(q1) - arm_l2*sin(q1 + q2) : 1
arm_j12 = -arm_l2*sin(q1 + q2) : 1
arm_j21 = arm_l1*cos(q1) + arm_l2*cos(q1 + q2) : 1
arm_j22 = arm_l2*cos(q1 + q2) : 1
arm_vx = arm_j11*w1 + arm_j12*w2 : 1
arm_vy = arm_j21*w1 + arm_j22*w2 : 1
arm_r1 = tau1 - arm_h*(2*w1*w2 + w2*w2) - arm_b11*w1 - arm_b12*w2 - arm_D*(arm_j11*arm_vx + arm_j21*arm_vy) : 1
arm_r2 = tau2 + arm_h*w1*w1 - arm_b21*w1 - arm_b22*w2 - arm_D*(arm_j12*arm_vx + arm_j22*arm_vy) : 1
hand_x = arm_l1*cos(q1) + arm_l2*cos(q1 + q2) : 1
hand_y = arm_l1*sin(q1) + arm_l2*sin(q1 + q2) : 1
tau1 : 1
tau2 : 1
arm_a : 1 (shared, constant)
arm_c : 1 (shared, constant)
arm_d : 1 (shared, constant)
arm_l1 : 1 (shared, constant)
arm_l2 : 1 (shared, constant)
arm_b11 : 1 (shared, constant)
arm_b12 : 1 (shared, constant)
arm_b21 : 1 (shared, constant)
arm_b22 : 1 (shared, constant)
arm_D : 1 (shared, constant)
"""
"""The arm's equations (Brian2), the same closed form as :meth:`TwoLinkArm.dynamics`."""


def plant_values(arm: TwoLinkArm) -> dict[str, float]:
    """The constants of :data:`PLANT_EQUATIONS` for ``arm`` (SI floats)."""
    check_instance("plant_values", "arm", arm, TwoLinkArm)
    b = arm.damping
    return {"arm_a": arm._a, "arm_c": arm._c, "arm_d": arm._d, "arm_l1": arm.l1,
            "arm_l2": arm.l2, "arm_b11": float(b[0, 0]), "arm_b12": float(b[0, 1]),
            "arm_b21": float(b[1, 0]), "arm_b22": float(b[1, 1]),
            "arm_D": arm.endpoint_damping}


def _check_primitives(primitives) -> PrimitiveSet:
    check_instance("torque_code", "primitives", primitives, PrimitiveSet)
    return primitives


def primitive_variables(primitives: PrimitiveSet) -> str:
    """Model lines declaring the fit's constants: the centres ``prim_c1_<c>``, ``prim_c2_<c>``
    (rad), the width ``prim_w11, prim_w12, prim_w22`` (rad⁻²), the stiffnesses ``prim_kd<ij>``,
    ``prim_kr<ij>`` (N·m/rad) and ``prim_alpha_<k>_<f>`` (eq 8)."""
    p = _check_primitives(primitives)
    names = [name for name, _ in _primitive_items(p)]
    return "\n".join(f"{n} : 1 (shared, constant)" for n in names) + "\n"


def _primitive_items(p: PrimitiveSet):
    basis = p.basis
    for c, (c1, c2) in enumerate(basis.centres.tolist()):
        yield f"prim_c1_{c}", c1
        yield f"prim_c2_{c}", c2
    w = basis._w
    yield "prim_w11", float(w[0, 0])
    yield "prim_w12", float(w[0, 1] + w[1, 0])
    yield "prim_w22", float(w[1, 1])
    for kind, k in (("kd", basis._kd), ("kr", basis._kr)):
        for i in range(2):
            for j in range(2):
                yield f"prim_{kind}{i}{j}", float(k[i, j])
    for k in range(p.alpha.shape[0]):
        for f in range(p.alpha.shape[1]):
            yield f"prim_alpha_{k}_{f}", float(p.alpha[k, f])


def primitive_values(primitives: PrimitiveSet) -> dict[str, float]:
    """The values of :func:`primitive_variables` for ``primitives``."""
    return dict(_primitive_items(_check_primitives(primitives)))


def torque_code(primitives: PrimitiveSet, activations: Sequence[str], *,
                damping: str | None = None) -> str:
    """Brian2 statements setting ``tau1, tau2`` to the primitives' torque at ``(q1, q2)``.

    ``tau = Σ_k a_k Σ_i α_ki τ_i(q)`` with the basis fields ``τ_i`` of eq 6 (a discrete and a
    rotational field per centre), i.e. :meth:`PrimitiveSet.torque`; with ``damping`` also
    ``− D Jᵀ J q̇``, the hand-space damper of the reaching force law.

    Parameters
    ----------
    primitives : PrimitiveSet
        Sets the number of centres and primitives (the values are variables, see
        :func:`primitive_values`).
    activations : sequence of str
        One Brian2 expression per primitive, in ``primitives.names`` order (dimensionless).
    damping : str, optional
        A Brian2 expression for ``D`` (N·s/m); None: no damper.

    Returns
    -------
    str
        Abstract code for a ``run_regularly`` of a group with :data:`PLANT_EQUATIONS` and
        :func:`primitive_variables`.
    """
    p = _check_primitives(primitives)
    n_k, n_f = p.alpha.shape
    if len(activations) != n_k or not all(isinstance(a, str) for a in activations):
        raise ConfigError(f"torque_code.activations: expected {n_k} Brian2 expressions (one per "
                          f"primitive {p.names}), got {activations!r}")
    nc = p.basis.n_centres
    lines = [f"prim_a{k} = {a}" for k, a in enumerate(activations)]
    t1, t2 = [], []
    for c in range(nc):
        lines += [
            f"prim_d1 = (q1 - prim_c1_{c} + pi) % (2*pi) - pi",
            f"prim_d2 = (q2 - prim_c2_{c} + pi) % (2*pi) - pi",
            "prim_g = exp(-(prim_w11*prim_d1*prim_d1 + prim_w12*prim_d1*prim_d2"
            " + prim_w22*prim_d2*prim_d2))",
            f"prim_gd1_{c} = prim_g*prim_d1",
            f"prim_gd2_{c} = prim_g*prim_d2",
            "prim_sd_{c} = {s}".format(c=c, s=" + ".join(
                f"prim_a{k}*prim_alpha_{k}_{c}" for k in range(n_k))),
            "prim_sr_{c} = {s}".format(c=c, s=" + ".join(
                f"prim_a{k}*prim_alpha_{k}_{nc + c}" for k in range(n_k))),
        ]
        for i, acc in ((0, t1), (1, t2)):
            acc.append(f"prim_sd_{c}*(prim_kd{i}0*prim_gd1_{c} + prim_kd{i}1*prim_gd2_{c})"
                       f" + prim_sr_{c}*(prim_kr{i}0*prim_gd1_{c} + prim_kr{i}1*prim_gd2_{c})")
    damper1 = damper2 = ""
    if damping is not None:
        damper1 = f" - ({damping})*(arm_j11*arm_vx + arm_j21*arm_vy)"
        damper2 = f" - ({damping})*(arm_j12*arm_vx + arm_j22*arm_vy)"
    lines.append("tau1 = " + " + ".join(t1) + damper1)
    lines.append("tau2 = " + " + ".join(t2) + damper2)
    return "\n".join(lines) + "\n"


def build_plant(arm: TwoLinkArm, primitives: PrimitiveSet | None = None, *, name: str,
                model: str = "", namespace: dict | None = None, order: int = 0,
                clock=None, y0=None) -> NeuronGroup:
    """The one-element plant group: :data:`PLANT_EQUATIONS` (``rk4``), the fit's constants when
    ``primitives`` is given, and the caller's extra ``model`` lines.

    Parameters
    ----------
    arm : TwoLinkArm
    primitives : PrimitiveSet, optional
        Declare and set the constants :func:`torque_code` reads.
    name : str
        Fixed Brian2 name (automatic names recompile).
    model : str
        More model lines (the caller's trial variables, linked variables, ...).
    namespace : dict, optional
        The group's namespace (functions, TimedArrays); default empty.
    order : int
        Brian2 ``order`` of the state update in the ``groups`` slot: place it after the code
        that writes the torque of a step.
    clock : brian2.Clock, optional
        The integration clock (default ``defaultclock``).
    y0 : array_like (4,), optional
        Initial state ``(q1, q2, q̇1, q̇2)``; default ``(0, π/2, 0, 0)`` as the bridge's.
    """
    values = plant_values(arm)
    equations = PLANT_EQUATIONS + model
    if primitives is not None:
        equations += primitive_variables(primitives)
        values.update(primitive_values(primitives))
    group = NeuronGroup(1, equations, method="rk4", name=name, order=order, clock=clock,
                        namespace={} if namespace is None else dict(namespace))
    for key, value in values.items():
        setattr(group, key, value)
    set_state(group, np.array([0.0, np.pi / 2, 0.0, 0.0]) if y0 is None else y0)
    return group


def set_state(group: NeuronGroup, y) -> None:
    """Write the state ``y = (q1, q2, q̇1, q̇2)`` into the plant ``group``."""
    y = np.asarray(y, dtype=float).reshape(-1)
    if y.shape != (4,) or not np.all(np.isfinite(y)):
        raise ConfigError(f"set_state.y: expected 4 finite values (q1, q2, dq1, dq2), got {y!r}")
    for key, value in zip(("q1", "q2", "w1", "w2"), y.tolist()):
        setattr(group, key, value)


def state_of(group: NeuronGroup) -> np.ndarray:
    """The plant's state ``(q1, q2, q̇1, q̇2)`` now."""
    return np.array([float(group.variables[k].get_value()[0]) for k in ("q1", "q2", "w1", "w2")])

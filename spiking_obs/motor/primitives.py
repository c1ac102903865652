"""Force-field motor primitives (docs/model.md §2; paper §4.1, eqs 5–8, §5.1).

Basis torque fields over joint space are combined by least squares into four higher-order
primitives whose end-point forces point **up**, **down**, **left** and **right** everywhere in the
workspace. Activating primitive ``k`` with a scalar ``a_k`` applies the joint torque
``a_k Σ_i α_ki τ_i(q)``; the agent's final torque is the sum over the active primitives.

Basis fields (eqs 5, 6), ``Δ = wrap(q − q0)`` with each component wrapped to [-π, π)::

    G(q, q0) = −exp(−Δᵀ W Δ)                         (Gaussian potential)
    τ(q)     = K Δ exp(−Δᵀ W Δ)                      (N·m)

with ``K_discrete = diag(−0.672, −0.908)`` (convergent: the torque pulls towards ``q0``) and
``K_rotational = [[0, 1], [−1, 0]]`` (a curl about ``q0``), one of each at every equilibrium of an
``n × n`` grid (9 + 9 fields for the paper's ``n = 3``).

End-point force (eq 7): ``φ(q) = (J(q)ᵀ)⁻¹ τ(q)`` (N), undefined where ``|sin q2|`` is small.

Fit (eq 8): at ``N`` sampled configurations stack the basis forces into ``Φ`` (2N × n_fields) and
the desired unit force ``P`` (2N); ``α = lstsq(Φ, P)``. Because the fit is linear in ``P``,
``α_down = −α_up`` and ``α_left = −α_right`` exactly: opposite primitives have the same errors.

Interpretations, and the defaults chosen
----------------------------------------
The paper gives the stiffnesses but neither the width ``W`` of the Gaussian, nor where the
equilibria lie, nor where the fit is asked to hold. These are chosen by a cross-validated search
(:func:`search_basis`; the table of its results is in ``docs/primitives.md``): held-out errors on
the task workspace, with the 9 + 9 fields and ``K`` kept. The defaults are its winner:

* equilibria on a 3×3 grid over :data:`WORKSPACE_BOX`, the joint-space box of the task
  workspace's configurations (elbow-up branch), instead of evenly over the torus (:data:`TORUS`);
* ``W`` = :data:`WIDTH` = :data:`WIDTH_LITERAL` / 4 (fields twice as wide as the literal reading);
* the fit samples the task workspace itself (:class:`SamplingDomain`, no margin around it).

Outside the fitted domain the fields are unconstrained (the torque grows to several N·m on the far
side of the torus), so a primitive driven without a target accelerates the arm once the hand
leaves the workspace. Under one primitive the hand does not move exactly along the force: it
accelerates along ``Λ(q)⁻¹ F``, the arm's anisotropic mobility, and joint damping bends it again
(:func:`movement_direction_errors`); an end-point viscosity in the plant
(``TwoLinkArm(endpoint_damping=...)``) lets it move closer to the force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from spiking_obs.config import (
    check_choice,
    check_int,
    check_number,
    choice,
    nested,
    number,
    validate_fields,
)
from spiking_obs.errors import ConfigError
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.motor.trajectories import DEFAULT_WORKSPACE, Workspace

__all__ = ["K_DISCRETE", "K_ROTATIONAL", "WIDTH", "WIDTH_LITERAL", "TORUS", "WORKSPACE_BOX",
           "PRIMITIVE_DIRECTIONS", "PRIMITIVES", "BasisFields", "SamplingDomain", "PrimitiveSet",
           "wrap_angle", "torque_to_force", "fit_primitives", "angular_deviation_deg", "drive_arm",
           "movement_direction_errors", "joint_box", "grown_domain", "BasisSearch", "search_basis"]

K_DISCRETE = ((-0.672, 0.0), (0.0, -0.908))
"""Stiffness of the discrete (convergent) basis fields (N·m/rad), paper Fig. 5."""
K_ROTATIONAL = ((0.0, 1.0), (-1.0, 0.0))
"""Stiffness of the rotational (curl) basis fields (N·m/rad), paper Fig. 5."""
WIDTH_LITERAL = ((0.672, 0.0), (0.0, 0.908))
"""The width ``W`` (rad⁻²) read off the paper (the discrete stiffness reused as the Gaussian's
width, docs/model.md §2)."""
WIDTH = ((0.168, 0.0), (0.0, 0.227))
"""Default width ``W`` of the Gaussian potential (rad⁻²): :data:`WIDTH_LITERAL` / 4, fields twice
as wide, chosen by cross-validation (:func:`search_basis`, docs/primitives.md)."""
TORUS = ((-math.pi, math.pi), (-math.pi, math.pi))
"""The whole joint space as a :class:`BasisFields` box (rad): equilibria evenly on the torus."""
WORKSPACE_BOX = ((0.734, 3.917), (-2.532, -1.110))
"""The joint-space box (rad) of the task workspace's configurations, :func:`joint_box` of
:data:`~spiking_obs.motor.trajectories.DEFAULT_WORKSPACE` on the elbow-up branch (rounded to mrad):
the default :class:`BasisFields` box, chosen by cross-validation."""
PRIMITIVE_DIRECTIONS = {"up": (0.0, 1.0), "down": (0.0, -1.0), "left": (-1.0, 0.0),
                        "right": (1.0, 0.0)}
"""The four higher-order primitives and their unit end-point force directions."""
PRIMITIVES = tuple(PRIMITIVE_DIRECTIONS)
"""The primitives' names in actor order (the one tuple every circuit uses)."""


def wrap_angle(a):
    """Wrap angles (rad) to [-π, π)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def _matrix(owner: str, name: str, value, *, symmetric_psd: bool = False) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{owner}.{name}: expected a 2x2 matrix, got {value!r}") from None
    if arr.shape != (2, 2) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{owner}.{name}: expected a finite 2x2 matrix, got {value!r}")
    if symmetric_psd and (not np.allclose(arr, arr.T)
                          or np.linalg.eigvalsh(arr).min() <= 0):
        raise ConfigError(f"{owner}.{name}: must be symmetric positive definite (rad^-2), "
                          f"got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _box(value) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.empty(0)
    if (arr.shape != (2, 2) or not np.all(np.isfinite(arr)) or np.any(arr[:, 1] <= arr[:, 0])
            or np.any(arr[:, 1] - arr[:, 0] > 2.0 * math.pi + 1e-12)):
        raise ConfigError(f"BasisFields.box: expected ((q1_lo, q1_hi), (q2_lo, q2_hi)) in rad "
                          f"with lo < hi and each range at most 2π, got {value!r}")
    return arr


@dataclass(frozen=True)
class BasisFields:
    """The basis torque fields: a discrete and a rotational field at each grid equilibrium.

    Parameters
    ----------
    grid : int
        Equilibria per joint; ``grid²`` centres, ``2·grid²`` fields (18 for the paper's 3).
    k_discrete, k_rotational : 2x2 array_like
        Stiffness matrices (N·m/rad) of the two kinds (paper values by default).
    width : 2x2 array_like
        Width ``W`` (rad⁻²) of the Gaussian potential, symmetric positive definite. Default
        :data:`WIDTH`, a quarter of the literal :data:`WIDTH_LITERAL` (chosen by cross-validation).
    box : ((float, float), (float, float))
        The joint-space box ``((q1_lo, q1_hi), (q2_lo, q2_hi))`` (rad) the equilibria cover: each
        joint's range is cut into ``grid`` equal cells and an equilibrium sits at the centre of
        each. Default :data:`WORKSPACE_BOX`, the configurations of the task workspace (chosen by
        cross-validation, :func:`search_basis`); :data:`TORUS` spreads them evenly over all of
        joint space (``{−2π/3, 0, 2π/3}`` for ``grid = 3``), the layout of the paper's Fig. 5.
        ``q1_hi`` may exceed π (a box across the ±π seam); equilibria are wrapped to [-π, π).

    Attributes
    ----------
    centres : ndarray (grid², 2)
        Equilibria ``q0 = (q1, q2)`` (rad), shoulder index slowest.
    kinds : tuple of str
        ``"discrete"`` for the first ``grid²`` fields, ``"rotational"`` for the rest.

    Examples
    --------
    >>> basis = BasisFields()
    >>> basis.n_fields
    18
    >>> basis.torques([[0.1, 0.2], [1.0, -2.0]]).shape
    (2, 18, 2)
    """

    grid: int = 3
    k_discrete: tuple = K_DISCRETE
    k_rotational: tuple = K_ROTATIONAL
    width: tuple = WIDTH
    box: tuple = WORKSPACE_BOX
    _kd: np.ndarray = field(init=False, repr=False, compare=False)
    _kr: np.ndarray = field(init=False, repr=False, compare=False)
    _w: np.ndarray = field(init=False, repr=False, compare=False)
    centres: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_int(self, "grid", self.grid, minimum=1)
        kd = _matrix("BasisFields", "k_discrete", self.k_discrete)
        kr = _matrix("BasisFields", "k_rotational", self.k_rotational)
        w = _matrix("BasisFields", "width", self.width, symmetric_psd=True)
        n = self.grid
        box = _box(self.box)
        cells = (np.arange(n) + 0.5) / n
        levels = [wrap_angle(box[j, 0] + (box[j, 1] - box[j, 0]) * cells) for j in range(2)]
        centres = np.stack(np.meshgrid(*levels, indexing="ij"), -1).reshape(-1, 2)
        centres.setflags(write=False)
        for name, val in (("_kd", kd), ("_kr", kr), ("_w", w), ("centres", centres)):
            object.__setattr__(self, name, val)

    @property
    def n_centres(self) -> int:
        """Number of equilibria, ``grid²``."""
        return self.grid * self.grid

    @property
    def n_fields(self) -> int:
        """Number of basis fields, ``2·grid²``."""
        return 2 * self.n_centres

    @property
    def kinds(self) -> tuple[str, ...]:
        return ("discrete",) * self.n_centres + ("rotational",) * self.n_centres

    @property
    def equilibria(self) -> np.ndarray:
        """Equilibrium of every field (rad), shape ``(n_fields, 2)``."""
        return np.concatenate([self.centres, self.centres])

    def _offsets(self, q):
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (2,):
            raise ConfigError(f"BasisFields: q must have a last axis of 2 (q1, q2 in rad), "
                              f"got shape {q.shape}")
        d = wrap_angle(q[..., None, :] - self.centres)  # (..., n_centres, 2)
        w = self._w
        quad = (w[0, 0] * d[..., 0] ** 2 + (w[0, 1] + w[1, 0]) * d[..., 0] * d[..., 1]
                + w[1, 1] * d[..., 1] ** 2)
        return d, np.exp(-quad)

    def potentials(self, q) -> np.ndarray:
        """Gaussian potentials ``G(q, q0) = −exp(−ΔᵀWΔ)`` (eq 5), shape ``(..., n_centres)``."""
        return -self._offsets(q)[1]

    def torques(self, q) -> np.ndarray:
        """Torque of every basis field at ``q`` (eq 6), N·m, shape ``(..., n_fields, 2)``.

        Parameters
        ----------
        q : array_like (..., 2)
            Joint angles (rad); any leading shape.

        Raises
        ------
        ConfigError
            ``q`` without a last axis of 2, or not finite.
        """
        d, g = self._offsets(q)
        if not np.all(np.isfinite(d)):
            raise ConfigError(f"BasisFields.torques: q must be finite joint angles (rad), got "
                              f"{np.asarray(q, dtype=float).tolist()}")
        gd = d * g[..., None]
        disc = gd @ self._kd.T
        rot = gd @ self._kr.T
        return np.concatenate([disc, rot], axis=-2)


def torque_to_force(arm: TwoLinkArm, q, tau, *, min_abs_sin_q2: float = 0.05):
    """End-point force ``φ = (Jᵀ)⁻¹ τ`` (eq 7) of joint torques ``tau`` at configurations ``q``.

    Parameters
    ----------
    arm : TwoLinkArm
    q : array_like (..., 2)
        Joint angles (rad).
    tau : array_like (..., 2) or (..., F, 2)
        Torques (N·m); a middle axis of ``F`` fields per configuration is allowed.
    min_abs_sin_q2 : float
        Configurations with ``|sin q2|`` below this are near-singular (arm stretched or folded):
        the force there is not defined and is returned as NaN.

    Returns
    -------
    force : ndarray, shape of ``tau``
        End-point forces (N); NaN at near-singular configurations.
    valid : ndarray of bool, shape ``(...)``
        Where the force is defined.
    """
    q = np.asarray(q, dtype=float)
    tau = np.asarray(tau, dtype=float)
    valid = np.abs(np.sin(q[..., 1])) >= min_abs_sin_q2
    J = arm.jacobian(q)
    # inverse of Jᵀ in closed form: (Jᵀ)⁻¹ = adj(Jᵀ) / det J
    det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
    safe = np.where(valid, det, 1.0)
    inv = np.stack([np.stack([J[..., 1, 1], -J[..., 1, 0]], -1),
                    np.stack([-J[..., 0, 1], J[..., 0, 0]], -1)], -2) / safe[..., None, None]
    if tau.ndim == q.ndim + 1:  # (..., F, 2)
        force = np.einsum("...ij,...fj->...fi", inv, tau)
    else:
        force = np.einsum("...ij,...j->...i", inv, tau)
    force[~valid] = np.nan
    return force, valid


def angular_deviation_deg(vectors, direction) -> np.ndarray:
    """Angle (degrees, in [0, 180]) between each vector ``(..., 2)`` and ``direction`` (2,)."""
    v = np.asarray(vectors, dtype=float)
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    cos = (v @ d) / np.linalg.norm(v, axis=-1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@dataclass(frozen=True)
class SamplingDomain:
    """Which joint configurations the least-squares fit (and its held-out test) samples.

    Parameters
    ----------
    kind : {"workspace", "joint"}
        ``"workspace"`` (default): hand positions drawn uniformly (by area) in ``workspace`` and
        turned into joint angles on one elbow branch; ``"joint"``: ``q`` uniform in [-π, π]².
    workspace : Workspace
        The annulus sector of hand positions (m); default the task's
        :data:`spiking_obs.motor.trajectories.DEFAULT_WORKSPACE` (0.6 ≤ r ≤ 1.7 m, y ≥ 0.3 m).
    elbow_up : bool
        Elbow branch for ``"workspace"`` (``True``: ``q2 ≤ 0``, the default of
        :meth:`TwoLinkArm.inverse_kinematics`); ``None`` mixes both branches at random.
    min_abs_sin_q2 : float
        Samples with ``|sin q2|`` below this are rejected (near-singular; eq 7 undefined).
    """

    kind: str = choice("workspace", ("workspace", "joint"))
    workspace: Workspace = nested(Workspace, lambda: DEFAULT_WORKSPACE)  # noqa: RUF009
    elbow_up: bool | None = choice(True, (True, False, None))
    min_abs_sin_q2: float = number(0.2, low=0.0, high=1.0, high_open=True)

    def __post_init__(self):
        validate_fields(self)

    def sample(self, arm: TwoLinkArm, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` joint configurations (rad), shape ``(n, 2)``, drawn with ``rng``."""
        n = check_int("SamplingDomain.sample", "n", n, minimum=1)
        out, have = [], 0
        for _ in range(1000):
            if self.kind == "joint":
                q = rng.uniform(-math.pi, math.pi, (2 * n, 2))
            else:
                ws = self.workspace
                r_hi = min(ws.r_max, arm.reachable_radii[1])
                xy = rng.uniform([-r_hi, ws.y_min], [r_hi, r_hi], (4 * n, 2))
                r = np.hypot(xy[:, 0], xy[:, 1])
                xy = xy[ws.contains(xy) & (r >= arm.reachable_radii[0]) & (r <= r_hi)]
                if self.elbow_up is None:
                    up = rng.random(len(xy)) < 0.5
                    q = np.where(up[:, None], arm.inverse_kinematics(xy, elbow_up=True),
                                 arm.inverse_kinematics(xy, elbow_up=False))
                else:
                    q = arm.inverse_kinematics(xy, elbow_up=self.elbow_up)
            q = q[np.abs(np.sin(q[:, 1])) >= self.min_abs_sin_q2]
            out.append(q)
            have += len(q)
            if have >= n:
                return np.concatenate(out)[:n]
        raise ConfigError(f"SamplingDomain: could not draw {n} configurations from {self} "
                          "(the domain is (nearly) empty or all near-singular)")


@dataclass(frozen=True, eq=False)
class PrimitiveSet:
    """Four fitted higher-order primitives (immutable). Build with :func:`fit_primitives`.

    Attributes
    ----------
    arm : TwoLinkArm
    basis : BasisFields
    domain : SamplingDomain
    names : tuple of str
        ``("up", "down", "left", "right")``.
    directions : ndarray (4, 2)
        Unit end-point force direction of each primitive.
    alpha : ndarray (4, n_fields)
        Least-squares weights of the basis fields (eq 8), dimensionless (N of force per N·m of
        basis torque mapped through ``(Jᵀ)⁻¹``).
    test_q : ndarray (n_test, 2)
        The held-out configurations (rad) the fit errors are measured on.
    """

    arm: TwoLinkArm
    basis: BasisFields
    domain: SamplingDomain
    names: tuple
    directions: np.ndarray
    alpha: np.ndarray
    test_q: np.ndarray
    _per_centre: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        nc = self.basis.n_centres
        kd, kr = self.basis._kd, self.basis._kr
        # per primitive k and centre c, the 2x2 map Δ_c -> torque / g_c:
        # α_k,c K_discrete + α_k,nc+c K_rotational, so torque() needs one contraction
        per = (self.alpha[:, :nc, None, None] * kd + self.alpha[:, nc:, None, None] * kr)
        per.setflags(write=False)
        object.__setattr__(self, "_per_centre", per)  # (4, n_centres, 2, 2)
        # the same as one (4, 2·2nc) matrix acting on the features (g·Δ1, g·Δ2) of all centres
        lin = np.concatenate([per[:, :, :, 0], per[:, :, :, 1]], axis=1)  # (4, 2nc, 2): [c|c], i
        lin = np.ascontiguousarray(lin.transpose(0, 2, 1).reshape(len(self.names), -1))
        c = self.basis.centres
        w = self.basis._w
        object.__setattr__(self, "_lin", lin)
        object.__setattr__(self, "_nfeat", 2 * nc)
        object.__setattr__(self, "_c1", tuple(c[:, 0].tolist()))
        object.__setattr__(self, "_c2", tuple(c[:, 1].tolist()))
        object.__setattr__(self, "_w", (float(w[0, 0]), float(w[0, 1] + w[1, 0]), float(w[1, 1])))

    def index(self, name: str) -> int:
        """Row of primitive ``name`` in :attr:`alpha`."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ConfigError(f"PrimitiveSet: unknown primitive {name!r}; known: "
                              f"{list(self.names)}") from None

    def torque(self, q, activations) -> np.ndarray:
        """Joint torque ``Σ_k a_k Σ_i α_ki τ_i(q)`` (N·m), shape ``(2,)``, at one configuration.

        Parameters
        ----------
        q : array_like (2,)
            Joint angles (rad).
        activations : array_like (4,)
            Activation of each primitive, in :attr:`names` order (dimensionless; ``a = 1`` gives
            ~1 N of end-point force inside the fitted domain).

        Raises
        ------
        ConfigError
            Activations not four finite numbers.
        """
        a = np.asarray(activations, dtype=float)
        if a.shape != (len(self.names),) or not all(map(math.isfinite, a.tolist())):
            raise ConfigError(f"PrimitiveSet.torque: activations must be {len(self.names)} finite "
                              f"numbers ({', '.join(self.names)}), got {activations!r}")
        # one configuration: the offsets in float math (the same IEEE operations as NumPy's
        # elementwise ones), the Gaussians and the sums in NumPy
        q1, q2 = np.asarray(q, dtype=float).reshape(2).tolist()
        pi, two_pi = math.pi, 2.0 * math.pi
        d1 = [(q1 - c + pi) % two_pi - pi for c in self._c1]
        d2 = [(q2 - c + pi) % two_pi - pi for c in self._c2]
        w11, w12, w22 = self._w
        g = np.exp([-(w11 * x * x + w12 * x * y + w22 * y * y) for x, y in zip(d1, d2)]).tolist()
        feat = np.array([gk * x for gk, x in zip(g, d1)] + [gk * y for gk, y in zip(g, d2)])
        return (a @ self._lin).reshape(2, self._nfeat) @ feat

    def torque_field(self, name: str, q) -> np.ndarray:
        """Torque (N·m) of primitive ``name`` alone (activation 1), shape ``(..., 2)``."""
        return np.einsum("...fi,f->...i", self.basis.torques(q), self.alpha[self.index(name)])

    def force_field(self, name: str, q, *, min_abs_sin_q2: float | None = None) -> np.ndarray:
        """End-point force (N) of primitive ``name`` at ``q``, ``(..., 2)``; NaN where singular."""
        m = self.domain.min_abs_sin_q2 if min_abs_sin_q2 is None else min_abs_sin_q2
        return torque_to_force(self.arm, q, self.torque_field(name, q), min_abs_sin_q2=m)[0]

    def angular_errors(self, q=None) -> dict[str, np.ndarray]:
        """Per primitive, the angle (deg) between its force and its direction at each of ``q``.

        ``q`` defaults to the held-out :attr:`test_q`; near-singular points are dropped.
        """
        q = self.test_q if q is None else np.asarray(q, dtype=float)
        out = {}
        for name, d in zip(self.names, self.directions):
            f = self.force_field(name, q)
            ok = np.all(np.isfinite(f), axis=-1)
            out[name] = angular_deviation_deg(f[ok], d)
        return out

    def angular_error_deg(self, q=None) -> dict[str, float]:
        """Mean angular error (deg) of each primitive's force field, on held-out points.

        The paper's fit error (§5.1: "the extent to which the directions of the forces in a field
        deviate from the direction defined by the primitive"; up 2, left 7, right 2, down 5).
        """
        return {k: float(np.mean(v)) for k, v in self.angular_errors(q).items()}


def fit_primitives(arm: TwoLinkArm | None = None, basis: BasisFields | None = None,
                   domain: SamplingDomain | None = None, *, n_samples: int = 2000,
                   n_test: int = 2000, rng: np.random.Generator, directions=None) -> PrimitiveSet:
    """Fit the higher-order primitives by least squares (eq 8).

    Parameters
    ----------
    arm : TwoLinkArm, optional
        The plant (default ``TwoLinkArm()``).
    basis : BasisFields, optional
        The basis (default :class:`BasisFields`: 3×3 grid, 18 fields).
    domain : SamplingDomain, optional
        Where to sample (default: the task workspace, elbow-up branch).
    n_samples : int
        Configurations in the fit (``Φ`` has ``2·n_samples`` rows).
    n_test : int
        Held-out configurations, drawn after the fit samples, for
        :meth:`PrimitiveSet.angular_error_deg`.
    rng : numpy.random.Generator
        The random source (e.g. ``ctx.rng("primitives")``).
    directions : mapping name -> (2,), optional
        Desired unit force directions; default :data:`PRIMITIVE_DIRECTIONS` (up, down, left,
        right). Vectors are normalised.

    Returns
    -------
    PrimitiveSet

    Examples
    --------
    >>> import numpy as np
    >>> prims = fit_primitives(rng=np.random.default_rng(0), n_samples=500, n_test=500)
    >>> prims.names
    ('up', 'down', 'left', 'right')
    >>> prims.torque([0.5, -1.5], [1.0, 0.0, 0.0, 0.0]).shape
    (2,)
    """
    arm = TwoLinkArm() if arm is None else arm
    basis = BasisFields() if basis is None else basis
    domain = SamplingDomain() if domain is None else domain
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"fit_primitives.rng: expected a numpy Generator, got {rng!r}")
    n_samples = check_int("fit_primitives", "n_samples", n_samples, minimum=1)
    n_test = check_int("fit_primitives", "n_test", n_test, minimum=1)
    directions = PRIMITIVE_DIRECTIONS if directions is None else dict(directions)
    names = tuple(directions)
    dirs = np.array([directions[k] for k in names], dtype=float)
    if dirs.ndim != 2 or dirs.shape[1] != 2 or not np.all(np.isfinite(dirs)) \
            or np.any(np.linalg.norm(dirs, axis=1) == 0):
        raise ConfigError(f"fit_primitives.directions: expected non-zero 2-vectors, "
                          f"got {directions!r}")
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)

    q = domain.sample(arm, n_samples, rng)
    test_q = domain.sample(arm, n_test, rng)
    return _fit_on(arm, basis, domain, q, test_q, names, dirs)


def _one_blas_thread():
    """One BLAS thread for the small least squares here: on a shared machine threads cost
    100x (a 2000 × 18 lstsq: ~2 ms on one thread, ~0.2 s on two busy cores)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


def _fit_on(arm, basis, domain, q, test_q, names, dirs) -> PrimitiveSet:
    """Least squares (eq 8) on the configurations ``q``; ``test_q`` is only stored."""
    forces, valid = torque_to_force(arm, q, basis.torques(q), min_abs_sin_q2=domain.min_abs_sin_q2)
    forces = forces[valid]  # (N, F, 2)
    n = len(forces)
    if 2 * n < basis.n_fields:
        raise ConfigError(f"fit_primitives.n_samples: {n} usable samples give {2 * n} equations "
                          f"for {basis.n_fields} unknowns; draw more")
    phi = forces.transpose(0, 2, 1).reshape(2 * n, basis.n_fields)  # rows x0, y0, x1, y1, ...
    targets = np.tile(dirs, (1, n)).reshape(len(names), 2 * n).T  # (2N, 4)
    with _one_blas_thread():
        alpha, *_ = np.linalg.lstsq(phi, targets, rcond=None)
    alpha = np.ascontiguousarray(alpha.T)
    test_q = np.array(test_q, dtype=float)
    for arr in (alpha, dirs, test_q):
        arr.setflags(write=False)
    return PrimitiveSet(arm=arm, basis=basis, domain=domain, names=names, directions=dirs,
                        alpha=alpha, test_q=test_q)


def drive_arm(prims: PrimitiveSet, y0, activations, *, duration: float = 0.3,
              dt: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Drive ``prims.arm`` with constant primitive activations (open loop, torque re-evaluated
    every ``dt`` from the current posture and held over the period).

    Parameters
    ----------
    prims : PrimitiveSet
    y0 : array_like (4,)
        Initial state ``(q1, q2, q̇1, q̇2)`` (rad, rad/s).
    activations : array_like (4,)
        Activation of each primitive, in ``prims.names`` order.
    duration, dt : float
        Simulated time and control period (s).

    Returns
    -------
    t : ndarray (n + 1,)
        Times (s), from 0.
    states : ndarray (n + 1, 4)
        The arm state at each time.
    """
    duration = check_number("drive_arm", "duration", duration, low=0.0, low_open=True)
    dt = check_number("drive_arm", "dt", dt, low=0.0, low_open=True)
    n = max(1, int(round(duration / dt)))
    states = np.empty((n + 1, 4))
    states[0] = y = np.asarray(y0, dtype=float)
    for i in range(n):
        y = prims.arm.step(y, prims.torque(y[:2], activations), dt)
        states[i + 1] = y
    return dt * np.arange(n + 1), states


def movement_direction_errors(prims: PrimitiveSet, starts, *, activation: float = 1.0,
                              duration: float = 0.3, dt: float = 0.01) -> dict[str, np.ndarray]:
    """Angle (deg) between the hand's displacement and each primitive's direction.

    The arm starts at rest at each configuration of ``starts`` (``(n, 2)``, rad) and is driven by
    one primitive alone at ``activation`` for ``duration`` s. The angle is larger than the force
    field's own error: the hand accelerates along ``Λ(q)⁻¹ F`` (the arm's mobility, anisotropic),
    not along ``F``, and joint damping bends it again.

    Returns
    -------
    dict name -> ndarray (n,)
    """
    starts = np.asarray(starts, dtype=float).reshape(-1, 2)
    out = {}
    for k, (name, d) in enumerate(zip(prims.names, prims.directions)):
        a = np.zeros(len(prims.names))
        a[k] = activation
        errs = np.empty(len(starts))
        for j, q0 in enumerate(starts):
            _, ys = drive_arm(prims, np.r_[q0, 0.0, 0.0], a, duration=duration, dt=dt)
            disp = prims.arm.forward_kinematics(ys[-1, :2]) - prims.arm.forward_kinematics(q0)
            errs[j] = angular_deviation_deg(disp, d)
        out[name] = errs
    return out


def joint_box(arm: TwoLinkArm, workspace: Workspace = DEFAULT_WORKSPACE, *,
              elbow_up: bool = True, spacing: float = 0.01) -> tuple:
    """The joint-space box ``((q1_lo, q1_hi), (q2_lo, q2_hi))`` (rad) of a workspace's hands.

    Hand positions on a square grid of ``spacing`` (m) inside ``workspace`` (and the arm's reach)
    are turned into joint angles on one elbow branch; the box is their extent, the shoulder
    angle measured around its circular mean (a box across the ±π seam is one box, ``q1_hi`` may
    exceed π).
    """
    spacing = check_number("joint_box", "spacing", spacing, low=0.0, low_open=True)
    r_lo, r_hi = arm.reachable_radii
    top = min(workspace.r_max, r_hi)
    xs = np.arange(-top, top + spacing / 2, spacing)
    ys = np.arange(workspace.y_min, top + spacing / 2, spacing)
    xy = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    r = np.hypot(xy[:, 0], xy[:, 1])
    xy = xy[workspace.contains(xy) & (r >= r_lo) & (r <= r_hi)]
    if len(xy) == 0:
        raise ConfigError(f"joint_box: no reachable hand position in {workspace}")
    q = arm.inverse_kinematics(xy, elbow_up=elbow_up)
    mid = float(np.angle(np.mean(np.exp(1j * q[:, 0]))))
    d1 = wrap_angle(q[:, 0] - mid)
    return ((mid + float(d1.min()), mid + float(d1.max())),
            (float(q[:, 1].min()), float(q[:, 1].max())))


@dataclass(frozen=True)
class BasisSearch:
    """Result of :func:`search_basis`.

    Attributes
    ----------
    rows : tuple of dict
        One per candidate: ``layout`` (``"torus"`` or ``"workspace"``), ``width_scale`` (``W`` =
        scale × :data:`WIDTH_LITERAL`), ``margin_m`` (the fit domain's growth, m), ``box`` (rad),
        ``error_deg`` (primitive → mean held-out error over the folds, deg), ``error_deg_sd``
        (primitive → sd over the folds) and ``mean_deg`` (mean over the primitives).
    best : int
        Index of the row with the smallest ``mean_deg``.
    """

    rows: tuple
    best: int
    grid: int = 3

    @property
    def best_row(self) -> dict:
        """The winning candidate's row."""
        return self.rows[self.best]

    def basis(self, row: int | None = None) -> BasisFields:
        """The :class:`BasisFields` of row ``row`` (default: the best)."""
        r = self.rows[self.best if row is None else row]
        return BasisFields(grid=self.grid, width=_scaled_width(r["width_scale"]), box=r["box"])

    def domain(self, row: int | None = None,
               workspace: Workspace = DEFAULT_WORKSPACE) -> SamplingDomain:
        """The fit :class:`SamplingDomain` of row ``row`` (``workspace`` grown by its margin)."""
        return grown_domain(workspace, self.rows[self.best if row is None else row]["margin_m"])


def _scaled_width(scale: float) -> tuple:
    return tuple(tuple(float(scale) * v for v in row) for row in WIDTH_LITERAL)


def grown_domain(workspace: Workspace, margin: float, **kwargs) -> SamplingDomain:
    """A workspace :class:`SamplingDomain` with the annulus sector grown by ``margin`` (m)."""
    margin = check_number("grown_domain", "margin", margin, low=0.0)
    if margin == 0:
        return SamplingDomain(workspace=workspace, **kwargs)
    ws = Workspace(r_min=max(0.0, workspace.r_min - margin), r_max=workspace.r_max + margin,
                   y_min=workspace.y_min - margin)
    return SamplingDomain(workspace=ws, **kwargs)


def _fold_errors(forces, fold, scored, dirs, n_folds) -> np.ndarray:
    """Held-out mean angular error (deg) per fold and direction, ``(n_folds, n_dirs)``.

    ``forces`` (N, F, 2) are the basis forces at the N points; fold ``k`` is fitted on the
    points of the other folds and scored on its own points where ``scored``.
    """
    n, n_fields = forces.shape[:2]
    phi = forces.transpose(0, 2, 1)  # (N, 2, F)
    out = np.empty((n_folds, len(dirs)))
    for k in range(n_folds):
        train = fold != k
        a = phi[train].reshape(-1, n_fields)
        t = np.tile(dirs, (1, int(train.sum()))).reshape(len(dirs), -1).T
        alpha = np.linalg.lstsq(a, t, rcond=None)[0]  # (F, n_dirs)
        pred = phi[(fold == k) & scored] @ alpha  # (n_test, 2, n_dirs)
        for j, d in enumerate(dirs):
            out[k, j] = angular_deviation_deg(pred[:, :, j], d).mean()
    return out


def search_basis(arm: TwoLinkArm | None = None, *, rng: np.random.Generator, grid: int = 3,
                 width_scales=(0.125, 0.25, 0.5, 1.0, 2.0), layouts=("torus", "workspace"),
                 margins=(0.0, 0.1, 0.2), workspace: Workspace = DEFAULT_WORKSPACE,
                 n_samples: int = 3000, n_folds: int = 5) -> BasisSearch:
    """Choose the basis' width, equilibrium grid and fit domain by k-fold cross-validation.

    The paper's ``2·grid²`` fields and stiffnesses are kept; the interpretations searched are

    * ``width_scales``: ``W`` = scale × :data:`WIDTH_LITERAL` (scale < 1: wider fields);
    * ``layouts``: equilibria evenly over the whole torus (``"torus"``, :data:`TORUS`) or over
      the joint box of the fit domain (``"workspace"``, :func:`joint_box`);
    * ``margins`` (m): the fit samples the task ``workspace`` grown by the margin, so that the
      fields also hold a little outside it, where the hand overshoots.

    For each margin, ``n_samples`` configurations of the grown domain are split at random into
    ``n_folds`` folds; every candidate with that margin uses the same points and folds. Each fold
    in turn is held out, the others are fitted (eq 8), and the held-out points whose hands lie in
    the task ``workspace`` are scored (mean angle between force and direction, as
    :meth:`PrimitiveSet.angular_error_deg`).

    Parameters
    ----------
    arm : TwoLinkArm, optional
        Default ``TwoLinkArm()``.
    rng : numpy.random.Generator
    grid : int
        Equilibria per joint (3: the paper's 9 + 9 fields).
    width_scales, layouts, margins
        The candidates (all combinations).
    workspace : Workspace
        Where the fields must hold (the task's by default).
    n_samples, n_folds : int
        Points per margin (3000) and folds (5).

    Returns
    -------
    BasisSearch
    """
    arm = TwoLinkArm() if arm is None else arm
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"search_basis.rng: expected a numpy Generator, got {rng!r}")
    grid = check_int("search_basis", "grid", grid, minimum=1)
    n_folds = check_int("search_basis", "n_folds", n_folds, minimum=2)
    n_samples = check_int("search_basis", "n_samples", n_samples, minimum=n_folds)
    for layout in layouts:
        check_choice("search_basis", "layouts", layout, ("torus", "workspace"))
    with _one_blas_thread():
        rows = _search_rows(arm, grid, width_scales, layouts, margins, workspace, n_samples,
                            n_folds, rng)
    best = int(np.argmin([r["mean_deg"] for r in rows]))
    return BasisSearch(rows=tuple(rows), best=best, grid=grid)


def _search_rows(arm, grid, width_scales, layouts, margins, workspace, n_samples, n_folds, rng):
    dirs = np.array(list(PRIMITIVE_DIRECTIONS.values()), dtype=float)
    rows = []
    for margin in margins:
        domain = grown_domain(workspace, margin)
        q = domain.sample(arm, n_samples, rng)
        scored = workspace.contains(arm.forward_kinematics(q))
        fold = rng.permutation(n_samples) % n_folds
        for layout in layouts:
            box = TORUS if layout == "torus" else joint_box(arm, domain.workspace)
            for scale in width_scales:
                basis = BasisFields(grid=grid, width=_scaled_width(scale), box=box)
                forces = torque_to_force(arm, q, basis.torques(q),
                                         min_abs_sin_q2=domain.min_abs_sin_q2)[0]
                errs = _fold_errors(forces, fold, scored, dirs, n_folds)
                rows.append({"layout": layout, "width_scale": float(scale),
                             "margin_m": float(margin), "box": box,
                             "error_deg": dict(zip(PRIMITIVE_DIRECTIONS, errs.mean(0).tolist())),
                             "error_deg_sd": dict(zip(PRIMITIVE_DIRECTIONS, errs.std(0).tolist())),
                             "mean_deg": float(errs.mean())})
    return rows

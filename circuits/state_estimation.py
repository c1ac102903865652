"""State-estimation pathway: proprioception, forward model, observation model, symbolic map.

Paper §4.4 and §5.3, docs/model.md §5. Four parts, each usable on its own:

:class:`ProprioceptionCode`
    The SI population code (eq 12, 10 neurons per joint) as rows of the substrate's merged Poisson
    input group (:func:`add_proprioception`) whose rates follow the arm's joint angles; plug
    :meth:`ProprioceptionCode.output` into :class:`spiking_obs.motor.coupling.ArmBridge` ``outputs``.
:class:`ForwardModel`
    SI → SPL: population-code rates of the joint angles → hand ``(x, y)`` (m), a feed-forward
    network with **two sigmoid (logistic) hidden layers** and a linear output unit per coordinate
    (scikit-learn ``MLPRegressor``), trained for **100 iterations** (epochs of Adam) on the rates
    of the agent's own movements. Interpretation: the paper's "two layers of sigmoidal activation
    neurons" are taken as two hidden layers; the output must be unbounded metres, so it is linear.
:class:`ObservationModel`
    A noisy allocentric view of the demonstrator's hand → the agent's egocentric frame, same kind
    of network, trained by back-propagation on noisy views (Gaussian, σ in metres).
:class:`SymbolicMap`
    A self-organising map (MiniSom) trained on forward-model end points of the agent's own reaches;
    outputs a discrete label (the winning node's index, ``row · side + column``).

Frames (docs/model.md §5 interpretation)
----------------------------------
The **egocentric** frame is the agent's body frame: shoulder at the origin, +y in front of it. The
demonstrator has the same arm and stands **facing the agent**: its shoulder sits at
``demonstrator_offset`` (m) in the agent's frame and its body is rotated by π. The scene is viewed
in this **allocentric** frame (the agent's world frame, which does not move with either arm), so a
demonstrator hand at ``p`` in the demonstrator's own body frame is seen at
``offset + R(π) p = offset − p``. The observation model must recover ``p``: the position the
*agent's* hand would take to make the same movement (the correspondence problem, paper §4.4).

Movements
---------
The agent's (and the demonstrator's) own movements are point-to-point reaches between random
targets of :data:`spiking_obs.motor.trajectories.DEFAULT_WORKSPACE`, hand paths straight in Cartesian
space with a minimum-jerk time course, converted to joint angles by
:meth:`TwoLinkArm.inverse_kinematics` (one elbow branch, ``q2 ≥ 0``), sampled every control period
(10 ms). They stand for the reaches of the execution phase, whose hand paths are close to straight.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spiking_obs.config import check_array, check_instance, check_int, check_number, check_sequence
from spiking_obs.config import integer, nested, number, validate_fields
from spiking_obs.substrate.encoders import (DEFAULT_DEV, PopulationCodeConfig, decode_population,
                                  population_rates)
from spiking_obs.errors import ConfigError
from spiking_obs.motor.arm import TwoLinkArm
from spiking_obs.runner.progress import progress
from spiking_obs.substrate.readouts import NotFittedError  # one 'not fitted' error for every model
from spiking_obs.runtime import rng_for
from spiking_obs.motor.trajectories import DEFAULT_WORKSPACE, Workspace

__all__ = ["JOINT_RANGE", "Movements", "reach_movements", "curved_reach", "ObservationFrame",
           "JointCodeConfig", "encode_joint_angles", "ForwardModelConfig", "ForwardModel",
           "ObservationModelConfig", "ObservationModel", "SymbolicMapConfig", "SymbolicMap",
           "label_agreement", "ProprioceptionCode", "add_proprioception", "NotFittedError"]

#: Range (rad) each joint angle is normalised from into [0, 1] for the population code: the joint
#: angles the agent's reaches use (shoulder −π/2…π, elbow 0…π for the ``q2 ≥ 0`` branch over the
#: default workspace, which needs shoulder −0.8…2.4 rad and elbow 1.1…2.8 rad). The full
#: ``[-π, π]`` range halves the code's resolution (forward-model RMSE 0.03 → 0.04 m).
JOINT_RANGE = ((-np.pi / 2, np.pi), (0.0, np.pi))


# --------------------------------------------------------------------------------- movements
@dataclass(frozen=True)
class Movements:
    """A set of sampled arm movements.

    Attributes
    ----------
    q : ndarray, shape (n_movements, n_steps, 2)
        Joint angles (rad).
    xy : ndarray, shape (n_movements, n_steps, 2)
        Hand positions (m) in the mover's own body frame.
    dt : float
        Sampling period (s).
    """

    q: np.ndarray
    xy: np.ndarray
    dt: float

    @property
    def n_movements(self) -> int:
        return int(self.q.shape[0])

    def flat_q(self) -> np.ndarray:
        """All samples' joint angles, shape (n_movements·n_steps, 2)."""
        return self.q.reshape(-1, 2)

    def flat_xy(self) -> np.ndarray:
        """All samples' hand positions, shape (n_movements·n_steps, 2)."""
        return self.xy.reshape(-1, 2)


def _minimum_jerk(n_steps: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n_steps)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _sample_workspace(n: int, workspace: Workspace, rng: np.random.Generator) -> np.ndarray:
    out = np.empty((0, 2))
    while out.shape[0] < n:
        r = np.sqrt(rng.uniform(workspace.r_min**2, workspace.r_max**2, size=4 * n))
        a = rng.uniform(0.0, np.pi, size=4 * n)
        p = np.stack([r * np.cos(a), r * np.sin(a)], -1)
        out = np.concatenate([out, p[workspace.contains(p)]])
    return out[:n]


def _path_to_movements(arm: TwoLinkArm, xy: np.ndarray, dt: float) -> Movements:
    q = arm.inverse_kinematics(xy, elbow_up=False)
    return Movements(q=q, xy=arm.forward_kinematics(q), dt=dt)


def reach_movements(n_movements: int, rng, *, arm: TwoLinkArm | None = None,
                    duration: float = 1.0, dt: float = 0.01,
                    workspace: Workspace = DEFAULT_WORKSPACE) -> Movements:
    """Random point-to-point reaches of a two-link arm (straight hand path, minimum-jerk timing).

    Parameters
    ----------
    n_movements : int
        Number of reaches.
    rng : int, SeedSequence or Generator
        Randomness (start and end targets); required (``None`` raises ``ConfigError``).
    arm : TwoLinkArm, optional
        The arm (default ``TwoLinkArm()``, 1 m links).
    duration, dt : float
        Reach duration and sampling period (s).
    workspace : Workspace
        Where start and end points are drawn (uniform over the annulus sector).

    Returns
    -------
    Movements
        ``n_steps = round(duration / dt) + 1`` samples per reach.
    """
    n = check_int("reach_movements", "n_movements", n_movements, minimum=1)
    duration = check_number("reach_movements", "duration", duration, low=0.0, low_open=True)
    dt = check_number("reach_movements", "dt", dt, low=0.0, low_open=True, high=duration)
    arm = TwoLinkArm() if arm is None else arm
    gen = rng_for(rng, "reaches", name="reach_movements.rng")
    ends = _sample_workspace(2 * n, workspace, gen).reshape(n, 2, 2)
    s = _minimum_jerk(int(round(duration / dt)) + 1)[None, :, None]
    xy = ends[:, :1] + s * (ends[:, 1:] - ends[:, :1])
    return _path_to_movements(arm, xy, dt)


def curved_reach(start=(-0.5, 1.0), end=(0.5, 1.0), bend: float = 0.35, *,
                 arm: TwoLinkArm | None = None, duration: float = 1.5,
                 dt: float = 0.01) -> Movements:
    """One curved reach (the demonstrated movement): a quadratic Bézier hand path.

    The control point lies ``bend`` metres from the start–end midpoint, along the left normal of
    the start→end direction; the timing is minimum-jerk.

    Returns
    -------
    Movements
        A single movement (``n_movements == 1``).
    """
    p0 = np.asarray(start, dtype=float)
    p2 = np.asarray(end, dtype=float)
    bend = check_number("curved_reach", "bend", bend)
    direction = p2 - p0
    length = np.hypot(*direction)
    if not length > 0:
        raise ConfigError(f"curved_reach: start and end must differ, got {start!r} and {end!r}")
    normal = np.array([-direction[1], direction[0]]) / length
    p1 = 0.5 * (p0 + p2) + bend * normal
    s = _minimum_jerk(int(round(duration / dt)) + 1)[:, None]
    xy = (1 - s) ** 2 * p0 + 2 * (1 - s) * s * p1 + s**2 * p2
    arm = TwoLinkArm() if arm is None else arm
    return _path_to_movements(arm, xy[None], dt)


# --------------------------------------------------------------------------------- frames
@dataclass(frozen=True)
class ObservationFrame:
    """Where the demonstrator stands, seen from the agent (see the module docstring).

    Attributes
    ----------
    demonstrator_offset : (float, float)
        The demonstrator's shoulder in the agent's (allocentric/world) frame, m. The default
        ``(0, 2.5)`` puts it 2.5 m in front of the agent, facing it.
    rotation : float
        The demonstrator's body orientation relative to the agent's, rad (π: facing the agent).
    """

    demonstrator_offset: tuple[float, float] = (0.0, 2.5)
    rotation: float = number(np.pi)

    def __post_init__(self):
        validate_fields(self)
        off = check_sequence(self, "demonstrator_offset", self.demonstrator_offset, 2)  # (x, y) m
        off = tuple(check_number(self, f"demonstrator_offset[{k}]", v) for k, v in enumerate(off))
        object.__setattr__(self, "demonstrator_offset", off)

    def _rot(self) -> np.ndarray:
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        return np.array([[c, -s], [s, c]])

    def to_allocentric(self, xy_demonstrator) -> np.ndarray:
        """Demonstrator-body coordinates (m, shape (..., 2)) → allocentric (scene) coordinates."""
        return np.asarray(xy_demonstrator, float) @ self._rot().T + np.asarray(
            self.demonstrator_offset)

    def to_egocentric(self, xy_allocentric) -> np.ndarray:
        """The exact inverse of :meth:`to_allocentric` (the map the observation model learns)."""
        return (np.asarray(xy_allocentric, float) - np.asarray(self.demonstrator_offset)) @ self._rot()


# --------------------------------------------------------------------------------- population code
@dataclass(frozen=True)
class JointCodeConfig:
    """The SI population code of the joint angles (eq 12).

    Attributes
    ----------
    n_per_dim : int
        Neurons per joint (paper: 10).
    dev : float
        Selectivity ``dev`` of eq 12 (Hz per unit of normalised distance), default the encoders'
        :data:`~spiking_obs.substrate.encoders.DEFAULT_DEV` (200 Hz).
    noise_sd : float
        Standard deviation of the rate noise (Hz); eq 12 gives a variance of 2.
    joint_range : ((float, float), (float, float))
        Angle range (rad) per joint mapped onto [0, 1].
    """

    n_per_dim: int = integer(10, minimum=2)
    dev: float = number(DEFAULT_DEV, low=0.0, low_open=True)
    noise_sd: float = number(float(np.sqrt(2.0)), low=0.0)
    joint_range: tuple = JOINT_RANGE

    def __post_init__(self):
        validate_fields(self)
        rng_ = check_array(self, "joint_range", self.joint_range, (2, 2))
        if np.any(rng_[:, 1] <= rng_[:, 0]):
            raise ConfigError(f"JointCodeConfig.joint_range: expected ((low1, high1), "
                              f"(low2, high2)) rad with low < high, got {self.joint_range!r}")
        object.__setattr__(self, "joint_range", tuple(map(tuple, rng_.tolist())))

    @property
    def n_neurons(self) -> int:
        """Neurons in all (2 joints × n_per_dim)."""
        return 2 * self.n_per_dim

    def encoder_config(self) -> PopulationCodeConfig:
        """The matching :class:`spiking_obs.substrate.encoders.PopulationCodeConfig` (a Brian2 input)."""
        return PopulationCodeConfig(n_dims=2, n_per_dim=self.n_per_dim, dev=self.dev,
                                    noise_sd=self.noise_sd)

    def normalise(self, q) -> np.ndarray:
        """Joint angles (rad, (..., 2)) → [0, 1]: wrapped (mod 2π), clipped to the range, scaled."""
        q = np.asarray(q, dtype=float)
        lo = np.array([r[0] for r in self.joint_range])
        hi = np.array([r[1] for r in self.joint_range])
        centre = 0.5 * (lo + hi)
        # Angles are periodic: bring them within π of the range's centre, then clip to the range
        # (an angle outside it is coded as the nearer end).
        wrapped = centre + np.mod(q - centre + np.pi, 2 * np.pi) - np.pi
        return np.clip((wrapped - lo) / (hi - lo), 0.0, 1.0)

    def denormalise(self, u) -> np.ndarray:
        """[0, 1] → joint angles (rad)."""
        lo = np.array([r[0] for r in self.joint_range])
        hi = np.array([r[1] for r in self.joint_range])
        return lo + np.asarray(u, dtype=float) * (hi - lo)


def _encoder_kwargs(config: JointCodeConfig) -> dict:
    return {"n_per_dim": config.n_per_dim, "noise_sd": config.noise_sd, "dev": config.dev}


def encode_joint_angles(q, config: JointCodeConfig = JointCodeConfig(), rng=None,
                        *, noise: bool = True) -> np.ndarray:
    """Population-code rates (Hz) of joint angles, eq 12: shape (..., 2·n_per_dim).

    Parameters
    ----------
    q : array_like (..., 2)
        Joint angles (rad).
    config : JointCodeConfig
    rng : int, SeedSequence or Generator
        Source of the rate noise; required when ``noise`` is true (``None`` raises
        ``ConfigError``), ignored otherwise.
    noise : bool
        ``False`` gives the noiseless mean rates.
    """
    q = _check_xy(q, "encode_joint_angles: q", "rad")
    check_instance("encode_joint_angles", "config", config, JointCodeConfig)
    gen = rng_for(rng, "popcode", name="encode_joint_angles.rng") if noise else None
    return population_rates(config.normalise(q), rng=gen, **_encoder_kwargs(config))


# --------------------------------------------------------------------------------- networks
def _check_xy(values, name: str, unit: str = "m") -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 2:
        raise ConfigError(f"{name}: expected an array of shape (..., 2) in {unit}, got shape "
                          f"{arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: contains NaN or inf values")
    return arr


def _check_hidden(owner, hidden) -> tuple[int, ...]:
    hidden = check_sequence(owner, "hidden", hidden)
    if len(hidden) == 0:
        raise ConfigError(f"{type(owner).__name__}.hidden: at least one hidden layer is needed")
    for k, h in enumerate(hidden):
        check_int(owner, f"hidden[{k}]", h, minimum=1)
    return hidden


def _make_mlp(config, seed: int):
    from sklearn.neural_network import MLPRegressor

    # A fixed budget of max_iter epochs (the paper's 100), never stopped early: n_iter_no_change
    # = max_iter.
    return MLPRegressor(hidden_layer_sizes=config.hidden, activation="logistic", solver="adam",
                        max_iter=config.max_iter, n_iter_no_change=config.max_iter,
                        learning_rate_init=config.learning_rate, alpha=config.alpha,
                        batch_size=200, random_state=seed)


def _mlp_predict(mlp, x: np.ndarray) -> np.ndarray:
    """``mlp.predict(x)`` for a fitted logistic/identity ``MLPRegressor``, by the same operations
    on its ``coefs_`` and ``intercepts_`` but without its input validation, which costs ~1 ms a
    call (the agent labels its posture every 10 ms)."""
    if mlp.activation != "logistic" or mlp.out_activation_ != "identity":
        return mlp.predict(x)
    from scipy.special import expit

    a = np.asarray(x, dtype=float)
    last = len(mlp.coefs_) - 1
    for k, (w, b) in enumerate(zip(mlp.coefs_, mlp.intercepts_)):
        a = a @ w
        a += b
        if k != last:
            expit(a, out=a)
    return a[:, 0] if a.shape[1] == 1 else a


def _fit_quietly(mlp, x, y, desc: str):
    """Train for exactly ``max_iter`` epochs of Adam, one ``partial_fit`` per epoch (progress bar).

    ``partial_fit`` keeps Adam's state between calls; a ``RandomState`` instance (not the int
    seed, which ``partial_fit`` would re-seed at every call) gives each epoch a new shuffle.
    """
    from threadpoolctl import threadpool_limits

    mlp.set_params(random_state=np.random.RandomState(mlp.random_state))
    # One BLAS thread: these matrices are small, and threads on a shared machine cost 10-20x.
    with threadpool_limits(limits=1), progress(total=mlp.max_iter, desc=desc, unit="epoch") as bar:
        for _ in range(mlp.max_iter):
            mlp.partial_fit(x, y)
            bar.advance()
    return mlp


class _Standardiser:
    def __init__(self, data: np.ndarray):
        self.mean = data.mean(axis=0)
        self.scale = data.std(axis=0)
        self.scale[self.scale == 0] = 1.0

    def __call__(self, data):
        return (data - self.mean) / self.scale

    def inverse(self, data):
        return data * self.scale + self.mean


@dataclass(frozen=True)
class ForwardModelConfig:
    """The forward model's network and its training.

    Attributes
    ----------
    code : JointCodeConfig
        The joint-angle population code the network reads.
    hidden : tuple of int
        Sizes of the sigmoid hidden layers (two: the paper's "two layers of sigmoidal neurons").
    max_iter : int
        Training iterations: epochs of Adam over the samples (minibatches of 200), paper: 100.
    alpha : float
        L2 penalty.
    learning_rate : float
        Adam's initial step size.
    """

    code: JointCodeConfig = nested(JointCodeConfig)  # noqa: RUF009 - a field()
    hidden: tuple[int, ...] = (30, 30)
    max_iter: int = integer(100, minimum=1)
    alpha: float = number(1e-4, low=0.0)
    learning_rate: float = number(0.01, low=0.0, low_open=True)

    def __post_init__(self):
        validate_fields(self)
        object.__setattr__(self, "hidden", _check_hidden(self, self.hidden))


class ForwardModel:
    """SI → SPL forward model: joint angles, via population codes, → hand position (m).

    Parameters
    ----------
    config : ForwardModelConfig
    rng : int, SeedSequence or Generator
        Seeds the rate noise and the network's initial weights; required (``None`` raises
        ``ConfigError``: training must repeat).

    Examples
    --------
    >>> fm = ForwardModel(rng=0).fit(reach_movements(40, rng=1).flat_q(), noise=True)  # doctest: +SKIP
    >>> fm.predict([[0.3, 1.2]])  # doctest: +SKIP
    """

    def __init__(self, config: ForwardModelConfig = ForwardModelConfig(), *, rng):
        check_instance("ForwardModel", "config", config, ForwardModelConfig)
        self.config = config
        self._rng = rng_for(rng, "forward-model", name="ForwardModel.rng")
        self._arm = TwoLinkArm()
        self._mlp = None

    def fit(self, q, xy=None, *, arm: TwoLinkArm | None = None) -> ForwardModel:
        """Train on joint angles ``q`` (rad, (n, 2)) and the true hand positions ``xy`` (m).

        ``xy`` defaults to the arm's forward kinematics of ``q`` (``arm`` default: 1 m links):
        during execution the agent sees where its hand went.
        """
        q = _check_xy(q, "ForwardModel.fit: q", "rad").reshape(-1, 2)
        if xy is None:
            xy = (arm or self._arm).forward_kinematics(q)
        xy = _check_xy(xy, "ForwardModel.fit: xy").reshape(-1, 2)
        if xy.shape != q.shape:
            raise ConfigError(f"ForwardModel.fit: q and xy must have the same number of samples, "
                              f"got {q.shape[0]} and {xy.shape[0]}")
        rates = encode_joint_angles(q, self.config.code, self._rng)
        self._x_scale = _Standardiser(rates)
        self._y_scale = _Standardiser(xy)
        seed = int(self._rng.integers(2**31 - 1))
        self._mlp = _fit_quietly(_make_mlp(self.config, seed),
                                 self._x_scale(rates), self._y_scale(xy), "forward model")
        return self

    def predict_rates(self, rates) -> np.ndarray:
        """Hand position (m, (..., 2)) from population-code rates (Hz, (..., 2·n_per_dim))."""
        if self._mlp is None:
            raise NotFittedError("ForwardModel.predict: call fit() first")
        rates = np.asarray(rates, dtype=float)
        n = self.config.code.n_neurons
        if rates.shape[-1] != n or not np.all(np.isfinite(rates)):
            raise ConfigError(f"ForwardModel.predict_rates: expected finite rates of shape "
                              f"(..., {n}) Hz, got shape {rates.shape}")
        flat = rates.reshape(-1, n)
        out = self._y_scale.inverse(_mlp_predict(self._mlp, self._x_scale(flat)).reshape(-1, 2))
        return out.reshape(rates.shape[:-1] + (2,))

    def predict(self, q, *, noise: bool = True) -> np.ndarray:
        """Hand position (m, (..., 2)) from joint angles (rad, (..., 2)), through noisy rates."""
        if self._mlp is None:
            raise NotFittedError("ForwardModel.predict: call fit() first")
        q = _check_xy(q, "ForwardModel.predict: q", "rad")
        return self.predict_rates(encode_joint_angles(q, self.config.code, self._rng, noise=noise))


@dataclass(frozen=True)
class ObservationModelConfig:
    """The observation model's frame, noise, network and training.

    Attributes
    ----------
    frame : ObservationFrame
        Where the demonstrator stands.
    noise_sd : float
        σ (m) of the Gaussian white noise on the perceived allocentric hand position.
    hidden : tuple of int
        Sigmoid hidden layer sizes.
    max_iter : int
        Training iterations (epochs of Adam back-propagation).
    alpha : float
        L2 penalty.
    learning_rate : float
        Adam's initial step size.
    """

    frame: ObservationFrame = nested(ObservationFrame)  # noqa: RUF009 - a field()
    noise_sd: float = number(0.005, low=0.0)
    hidden: tuple[int, ...] = (30, 30)
    max_iter: int = integer(100, minimum=1)
    alpha: float = number(1e-5, low=0.0)
    learning_rate: float = number(0.01, low=0.0, low_open=True)

    def __post_init__(self):
        validate_fields(self)
        object.__setattr__(self, "hidden", _check_hidden(self, self.hidden))


class ObservationModel:
    """Noisy allocentric view of the demonstrator's hand → the agent's egocentric frame (m).

    Parameters
    ----------
    config : ObservationModelConfig
    rng : int, SeedSequence or Generator
        Seeds the perception noise and the network's initial weights; required (``None`` raises
        ``ConfigError``).
    """

    def __init__(self, config: ObservationModelConfig = ObservationModelConfig(), *, rng):
        check_instance("ObservationModel", "config", config, ObservationModelConfig)
        self.config = config
        self._rng = rng_for(rng, "observation-model", name="ObservationModel.rng")
        self._mlp = None

    def perceive(self, xy_demonstrator, rng=None) -> np.ndarray:
        """What the agent sees: the allocentric hand position plus N(0, σ²) noise per axis (m).

        ``rng``: the generator of the noise (default: the model's own, which every view without
        one advances); a view with a generator of its own leaves the model's draws as they are.
        """
        xy = _check_xy(xy_demonstrator, "ObservationModel.perceive: xy_demonstrator")
        allo = self.config.frame.to_allocentric(xy)
        gen = self._rng if rng is None else rng_for(rng, "view", name="ObservationModel.rng")
        return allo + gen.normal(0.0, self.config.noise_sd, size=allo.shape)

    def fit(self, xy_demonstrator) -> ObservationModel:
        """Train on demonstrator hand positions in its own body frame (m, (n, 2)).

        The inputs are noisy allocentric views of them (:meth:`perceive`), the targets the
        positions themselves, i.e. the agent-frame (egocentric) movement.
        """
        target = _check_xy(xy_demonstrator, "ObservationModel.fit: xy_demonstrator").reshape(-1, 2)
        view = self.perceive(target)
        self._x_scale = _Standardiser(view)
        self._y_scale = _Standardiser(target)
        seed = int(self._rng.integers(2**31 - 1))
        self._mlp = _fit_quietly(_make_mlp(self.config, seed),
                                 self._x_scale(view), self._y_scale(target), "observation model")
        return self

    def predict(self, xy_allocentric) -> np.ndarray:
        """Egocentric estimate (m, (..., 2)) of perceived allocentric positions (m, (..., 2))."""
        if self._mlp is None:
            raise NotFittedError("ObservationModel.predict: call fit() first")
        view = _check_xy(xy_allocentric, "ObservationModel.predict: xy_allocentric")
        flat = view.reshape(-1, 2)
        out = self._y_scale.inverse(self._mlp.predict(self._x_scale(flat)).reshape(-1, 2))
        return out.reshape(view.shape)

    def observe(self, xy_demonstrator, rng=None) -> np.ndarray:
        """Perceive (with noise; ``rng`` as in :meth:`perceive`) and transform: the agent's
        estimate of the demonstrated movement."""
        return self.predict(self.perceive(xy_demonstrator, rng))


# --------------------------------------------------------------------------------- SOM
@dataclass(frozen=True)
class SymbolicMapConfig:
    """The self-organising map of the symbolic component.

    Attributes
    ----------
    n_labels : int
        Number of labels; must be a perfect square (paper: 25, 81, 144 → 5×5, 9×9, 12×12).
    sigma : float or None
        Initial neighbourhood radius (nodes); default ``max(1, side/8 + 0.5)`` (1.125, 1.625, 2
        for 5, 9, 12 a side: wider starts leave the map contracted after asymptotic decay).
    learning_rate : float
        Initial learning rate (MiniSom's asymptotic decay).
    n_iterations : int
        Training iterations (one random sample each).
    """

    n_labels: int = integer(81, minimum=1)
    sigma: float | None = number(None, low=0.0, low_open=True, optional=True)
    learning_rate: float = number(0.5, low=0.0, low_open=True)
    n_iterations: int = integer(10000, minimum=1)

    def __post_init__(self):
        validate_fields(self)
        side = int(round(np.sqrt(self.n_labels)))
        if side * side != self.n_labels:
            raise ConfigError(f"SymbolicMapConfig.n_labels: must be a perfect square (a side × "
                              f"side map), got {self.n_labels}")

    @property
    def side(self) -> int:
        return int(round(np.sqrt(self.n_labels)))


class SymbolicMap:
    """Self-organising map (MiniSom) turning hand positions (m) into discrete labels.

    Label = ``row · side + column`` of the winning node, in ``range(n_labels)``.

    Parameters
    ----------
    config : SymbolicMapConfig
    rng : int, SeedSequence or Generator
        Seeds MiniSom (initial weights and sample order); required (``None`` raises
        ``ConfigError``).
    """

    def __init__(self, config: SymbolicMapConfig = SymbolicMapConfig(), *, rng):
        check_instance("SymbolicMap", "config", config, SymbolicMapConfig)
        self.config = config
        self._rng = rng_for(rng, "som", name="SymbolicMap.rng")
        self._som = None

    def fit(self, xy) -> SymbolicMap:
        """Train on hand positions (m, (n, 2)) — forward-model end points of the agent's reaches."""
        from minisom import MiniSom

        data = _check_xy(xy, "SymbolicMap.fit: xy").reshape(-1, 2)
        if data.shape[0] < 2:
            raise ConfigError(f"SymbolicMap.fit: need at least 2 positions, got {data.shape[0]}")
        side = self.config.side
        sigma = self.config.sigma if self.config.sigma is not None else max(1.0, side / 8 + 0.5)
        som = MiniSom(side, side, 2, sigma=sigma, learning_rate=self.config.learning_rate,
                      random_seed=int(self._rng.integers(2**31 - 1)))
        som.pca_weights_init(data)  # an ordered start: fewer iterations to unfold
        som.train(data, self.config.n_iterations, random_order=True)
        self._som = som
        return self

    def _need_fit(self):
        if self._som is None:
            raise NotFittedError("SymbolicMap: call fit() first")

    @property
    def prototypes(self) -> np.ndarray:
        """The nodes' positions (m), shape (n_labels, 2), in label order."""
        self._need_fit()
        return self._som.get_weights().reshape(-1, 2)

    def label(self, xy) -> np.ndarray:
        """Label (int, shape (...)) of each hand position (m, (..., 2)): nearest prototype."""
        self._need_fit()
        pts = _check_xy(xy, "SymbolicMap.label: xy")
        flat = pts.reshape(-1, 2)
        d2 = ((flat[:, None, :] - self.prototypes[None]) ** 2).sum(-1)
        return d2.argmin(axis=1).reshape(pts.shape[:-1])

    def quantization_error(self, xy) -> float:
        """Mean distance (m) from each position to its label's prototype."""
        pts = _check_xy(xy, "SymbolicMap.quantization_error: xy").reshape(-1, 2)
        return float(np.linalg.norm(pts - self.prototypes[self.label(pts)], axis=1).mean())


def label_agreement(labels_a, labels_b) -> float:
    """Fraction of time steps at which two label sequences agree."""
    a, b = np.asarray(labels_a), np.asarray(labels_b)
    if a.shape != b.shape or a.size == 0:
        raise ConfigError(f"label_agreement: expected two non-empty label arrays of the same "
                          f"shape, got {a.shape} and {b.shape}")
    return float(np.mean(a == b))


# --------------------------------------------------------------------------------- Brian2 group
def add_proprioception(builder, name: str = "proprioception",
                       config: JointCodeConfig = JointCodeConfig()) -> None:
    """Declare the SI joint-angle population code (2 × n_per_dim Poisson rows) on a substrate.

    It joins the substrate's one merged input group (:class:`spiking_obs.substrate.liquid.SubstrateBuilder`);
    wrap the built handle with :class:`ProprioceptionCode` to drive it from the arm.
    """
    check_instance("add_proprioception", "config", config, JointCodeConfig)
    builder.add_population_code(name, config.encoder_config())


class ProprioceptionCode:
    """The SI population code as spiking Poisson neurons following the arm's joint angles.

    Parameters
    ----------
    handle : spiking_obs.substrate.encoders.PopulationCodeInput
        ``substrate.input(name)`` after :func:`add_proprioception`.
    config : JointCodeConfig
        The same config that declared it (joint ranges for the normalisation).

    Examples
    --------
    Drive it from the arm through the bridge: ``ArmBridge(arm, torque=..., outputs=[code.output])``.
    Row ``d · n_per_dim + k`` is joint ``d``'s neuron with tuning ``k / (n_per_dim − 1)``.
    """

    def __init__(self, handle, config: JointCodeConfig = JointCodeConfig()):
        check_instance("ProprioceptionCode", "config", config, JointCodeConfig)
        if getattr(handle, "size", None) != config.n_neurons:
            raise ConfigError(f"ProprioceptionCode.handle: expected a population-code input of "
                              f"{config.n_neurons} neurons, got {handle!r}")
        self.handle = handle
        self.config = config

    def set_joint_angles(self, q) -> np.ndarray:
        """Write the rates (Hz, eq 12 with fresh noise) of joint angles ``q`` (rad, (2,))."""
        q = _check_xy(np.asarray(q, dtype=float).reshape(-1), "ProprioceptionCode: q", "rad")
        return self.handle.set_values(self.config.normalise(q))

    def output(self, t, y) -> None:
        """``ArmBridge`` output: encode the state's joint angles ``y[:2]`` (called every 10 ms)."""
        self.set_joint_angles(np.asarray(y)[:2])

    def decode(self, rates) -> np.ndarray:
        """Joint angles (rad, (..., 2)) from rates (or spike counts scaled to Hz)."""
        u = decode_population(rates, self.config.n_per_dim, dev=self.config.dev)
        return self.config.denormalise(u)

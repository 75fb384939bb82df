"""Rigid-body dynamic model of a robot: the one wrapper around Pinocchio in rc2.

A :class:`RobotModel` is built from a robot's URDF (by robot name through
:func:`rc2_core.robots.load_robot_spec`, or from a URDF path) and speaks the course's names for the
joint-space dynamics

    M(q) qdd + C(q, qd) qd + g(q) = tau                                    (002 eq. (31))

with ``inertia(q) = M``, ``coriolis(q, qd) = C`` (the Christoffel factorisation, so that
``Mdot - 2 C`` is skew-symmetric, 002 eqs. (35)-(36) and section 5.9), ``gravity(q) = g`` (002 eq. (44))
and the linear parametrisation ``regressor(q, qd, qdd) @ parameters() = tau`` (002 eq. (52)).

Coordinates: ``q`` has one entry per degree of freedom, in the order of :attr:`RobotModel.joint_names`
(Pinocchio's depth-first order, which for a serial chain is the URDF order from base to tip).
Revolute joints give an angle [rad], prismatic joints a displacement [m]. URDF ``continuous`` joints
(Pinocchio stores them as (cos, sin)) are presented as a plain angle too, so ``nq == nv`` always and
``qd`` is the time derivative of ``q``. Every method takes and returns numpy float arrays and raises a
``ValueError`` naming the argument when a size is wrong or a value is not finite.

Frames are named as in the URDF (links and joints both give frames; see :attr:`RobotModel.frame_names`);
``frame=None`` means the robot's end-effector frame. Jacobians and frame accelerations are expressed in
world-aligned axes at the frame origin, linear rows first (Pinocchio's LOCAL_WORLD_ALIGNED).

References:
    002_115a9099085e86c9.txt eqs. (31) (dynamic model), (32)/(38) (kinetic energy), (35)-(36) and section 5.9
    (Christoffel symbols, skew-symmetry), (41)-(44) (potential energy, gravity), (52) (regressor),
    (175) (generalised momentum);
    001_2ecc37e68e51603c.txt eqs. (7), (14), (15) (the 2R model used as a test oracle).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from math import isfinite
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from rc2_core.robots import load_robot_spec

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

#: Number of dynamic parameters per body in :meth:`RobotModel.parameters`.
PARAMS_PER_BODY = 10

#: Names of the 10 dynamic parameters of one body, in Pinocchio's order (``Inertia.toDynamicParameters``):
#: mass [kg], first moments m*c [kg m] and the inertia tensor [kg m^2] about the joint-frame origin
#: (not about the CoM), all in the joint frame.
PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


# Cost of a call: the control loop calls the model several times per 1 kHz step, so the wrapper keeps its own
# work per call to one ``np.asarray`` + shape check + a finiteness test per argument. Pinocchio's Python
# algorithms (rnea, aba, crba, computeGeneralizedGravity, nonLinearEffects, computeCoriolisMatrix,
# computeFrameJacobian, computeJointTorqueRegressor, SE3.homogeneous) return *fresh* numpy arrays that own
# their memory (a by-value copy of the Eigen result, not a view of ``Data``), so they are returned as they
# are; crba's binding already fills the lower triangle (``make_symmetric``), so M needs no symmetrisation.
# Anything read from ``Data`` or from a Pinocchio object's attribute is copied. tests/unit/test_model_fastpath.py
# checks that no result is aliased to a later call.


def _mat(x: Any, rows: int, cols: int) -> FloatArray:
    """Fresh Pinocchio matrix -> (rows, cols) float array (its bindings return a 1-D array when a dimension is 1)."""
    m: FloatArray = x if x.ndim == 2 else x.reshape(rows, cols)
    return m


def _vout(x: Any, n: int) -> FloatArray:
    """Pinocchio vector -> (n,) float array (a copy: use it for vectors read out of Pinocchio objects)."""
    return np.array(x, dtype=float).reshape(n)


class UncheckedModel:
    """A :class:`RobotModel`'s operations without argument checks, for control loops (``model.unchecked``).

    Arguments must already be valid: float64 arrays of shape (n,), finite (validate them once at the boundary,
    e.g. where a node receives a message, or use the checked :class:`RobotModel` methods). Frames are given by
    index (``model.frame_id(name)``, resolved once); ``frame=None`` is the end-effector frame. Results are
    fresh arrays, as from the checked methods. Operations: ``inertia(q)``, ``coriolis(q, qd)``, ``gravity(q)``,
    ``nle(q, qd)``, ``inverse_dynamics(q, qd, qdd)``, ``forward_dynamics(q, qd, tau)``,
    ``regressor(q, qd, qdd)``, ``momentum(q, qd)``, ``fk(q, frame)``, ``jacobian(q, frame)``,
    ``jacobian_dot_qd(q, qd, frame)``, with the meaning of the :class:`RobotModel` methods of the same names.

    The per-call cost is Pinocchio's own plus one Python call: for models whose coordinates are Pinocchio's
    (no continuous joints) and with more than one DOF, the dynamics entries *are* Pinocchio's functions bound
    to the model's ``Model``/``Data`` (``functools.partial``) and the kinematic ones closures over them. Other
    models map q to (cos, sin) and reshape 1-DOF results first. Shares the ``Data`` of its :class:`RobotModel`
    (not thread-safe, as that one).
    """

    inertia: Any
    coriolis: Any
    gravity: Any
    nle: Any
    inverse_dynamics: Any
    forward_dynamics: Any
    regressor: Any
    momentum: Any
    fk: Any
    jacobian: Any
    jacobian_dot_qd: Any

    def __init__(self, owner: RobotModel) -> None:
        model, data = owner._model, owner._data
        n, npar, ee, zero = owner.nv, owner._n_params, owner._ee_id, owner._zero_v
        lwa = pin.LOCAL_WORLD_ALIGNED
        crba, fcj, fkin, ufp = pin.crba, pin.computeFrameJacobian, pin.forwardKinematics, pin.updateFramePlacement
        gfca = pin.getFrameClassicalAcceleration
        self.nv = n
        if owner._identity_map and n > 1:
            self.inertia = partial(crba, model, data)
            self.coriolis = partial(pin.computeCoriolisMatrix, model, data)
            self.gravity = partial(pin.computeGeneralizedGravity, model, data)
            self.nle = partial(pin.nonLinearEffects, model, data)
            self.inverse_dynamics = partial(pin.rnea, model, data)
            self.forward_dynamics = partial(pin.aba, model, data)
            self.regressor = partial(pin.computeJointTorqueRegressor, model, data)

            def momentum(q: FloatArray, qd: FloatArray) -> FloatArray:
                p: FloatArray = crba(model, data, q) @ qd
                return p

            def fk(q: FloatArray, frame: int | None = None) -> FloatArray:
                fkin(model, data, q)
                T: FloatArray = ufp(model, data, ee if frame is None else frame).homogeneous
                return T

            def jacobian(q: FloatArray, frame: int | None = None) -> FloatArray:
                J: FloatArray = fcj(model, data, q, ee if frame is None else frame, lwa)
                return J

            def jacobian_dot_qd(q: FloatArray, qd: FloatArray, frame: int | None = None) -> FloatArray:
                fkin(model, data, q, qd, zero)
                return np.array(gfca(model, data, ee if frame is None else frame, lwa).vector, dtype=float)
        else:  # coordinates mapped (continuous joints) or 1-DOF results reshaped
            cfg = owner._config_unchecked
            self.inertia = lambda q: _mat(crba(model, data, cfg(q)), n, n)
            self.coriolis = lambda q, qd: _mat(pin.computeCoriolisMatrix(model, data, cfg(q), qd), n, n)
            self.gravity = lambda q: pin.computeGeneralizedGravity(model, data, cfg(q))
            self.nle = lambda q, qd: pin.nonLinearEffects(model, data, cfg(q), qd)
            self.inverse_dynamics = lambda q, qd, qdd: pin.rnea(model, data, cfg(q), qd, qdd)
            self.forward_dynamics = lambda q, qd, tau: pin.aba(model, data, cfg(q), qd, tau)
            self.regressor = lambda q, qd, qdd: _mat(pin.computeJointTorqueRegressor(model, data, cfg(q), qd, qdd),
                                                     n, npar)

            def momentum(q: FloatArray, qd: FloatArray) -> FloatArray:
                p: FloatArray = _mat(crba(model, data, cfg(q)), n, n) @ qd
                return p

            def fk(q: FloatArray, frame: int | None = None) -> FloatArray:
                fkin(model, data, cfg(q))
                T: FloatArray = ufp(model, data, ee if frame is None else frame).homogeneous
                return T

            def jacobian(q: FloatArray, frame: int | None = None) -> FloatArray:
                return _mat(fcj(model, data, cfg(q), ee if frame is None else frame, lwa), 6, n)

            def jacobian_dot_qd(q: FloatArray, qd: FloatArray, frame: int | None = None) -> FloatArray:
                fkin(model, data, cfg(q), qd, zero)
                return np.array(gfca(model, data, ee if frame is None else frame, lwa).vector, dtype=float)
        self.momentum = momentum
        self.fk = fk
        self.jacobian = jacobian
        self.jacobian_dot_qd = jacobian_dot_qd


class RobotModel:
    """Joint-space dynamics, kinematics and regressor of one robot (Pinocchio underneath).

    Build one with :meth:`from_robot` (``RobotModel.from_robot("planar_2r")``) or from a URDF path.
    The object keeps a Pinocchio ``Model`` and ``Data``; it is not thread-safe (one per thread).
    Variants for controllers that believe a wrong model come from :meth:`with_payload`,
    :meth:`with_mass_scale` and :meth:`with_gravity`, which return new models and leave this one alone.

    Attributes:
        name: robot name (URDF robot name when built from a path).
        urdf_path: the URDF it was built from.
        nq: number of joint coordinates (== ``nv``; continuous joints count once, as an angle).
        nv: number of joint velocities (degrees of freedom).
        joint_names: names of the moving joints, the order of every q / qd / tau vector.
        ee_frame: name of the end-effector frame (the default ``frame``).
        effort_limit: (n,) joint effort limits from the URDF [N m or N].
        velocity_limit: (n,) joint velocity limits [rad/s or m/s].
        lower_limit: (n,) lower position limits [rad or m] (``-inf`` for continuous joints).
        upper_limit: (n,) upper position limits [rad or m] (``+inf`` for continuous joints).
        frame_names: names of all frames of the model.
    """

    def __init__(self, urdf_path: str | Path, ee_frame: str | None = None, *, name: str | None = None) -> None:
        """Load a URDF (fixed base).

        Args:
            urdf_path: path of the URDF file.
            ee_frame: end-effector frame name; ``None`` picks ``tip`` if the URDF has it, else the
                last frame.
            name: robot name; defaults to the URDF's robot name.

        Raises:
            ValueError: missing file, unparsable URDF, unknown ``ee_frame`` or an unsupported joint type.
        """
        path = Path(urdf_path)
        if not path.is_file():
            raise ValueError(f"URDF file not found: {path}")
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise ValueError(f"{path}: Pinocchio cannot load this URDF: {exc}") from exc
        self._setup(model, path.resolve(), ee_frame, name or str(model.name))

    @classmethod
    def from_robot(cls, robot: str | Path) -> RobotModel:
        """Build the model of a robot of ``config/robots`` by name (or of a ``.urdf`` path).

        The end-effector frame comes from the robot's YAML (``ee_frame``).

        Raises:
            ValueError: unknown robot (``rc2_core.robots.RobotConfigError``) or bad URDF.
        """
        robot = str(robot)
        if robot.endswith(".urdf"):
            return cls(robot)
        spec = load_robot_spec(robot)
        return cls(spec.urdf_path, spec.ee_frame, name=spec.name)

    # ------------------------------------------------------------------ construction helpers
    def _setup(self, model: Any, urdf_path: Path, ee_frame: str | None, name: str) -> None:
        self._model = model
        self._data = model.createData()
        self.name = name
        self.urdf_path = urdf_path
        self.nv = int(model.nv)
        self.nq = self.nv
        self.joint_names: list[str] = [str(n) for n in list(model.names)[1:]]
        self.frame_names: list[str] = [str(f.name) for f in model.frames]
        # Map our coordinates (one per dof) to Pinocchio's configuration vector.
        self._continuous: list[tuple[int, int]] = []  # (idx_q in pin config, idx_v in our q)
        lower = np.full(self.nv, -np.inf)
        upper = np.full(self.nv, np.inf)
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq == joint.nv:
                lower[joint.idx_v:joint.idx_v + joint.nv] = model.lowerPositionLimit[joint.idx_q:joint.idx_q + joint.nq]
                upper[joint.idx_v:joint.idx_v + joint.nv] = model.upperPositionLimit[joint.idx_q:joint.idx_q + joint.nq]
            elif joint.nq == 2 and joint.nv == 1:
                self._continuous.append((int(joint.idx_q), int(joint.idx_v)))
            else:
                raise ValueError(
                    f"{urdf_path}: joint '{model.names[j]}' ({joint.shortname()}) is not supported: "
                    "only revolute, continuous and prismatic joints"
                )
        self._plain = [(int(model.joints[j].idx_q), int(model.joints[j].idx_v))
                       for j in range(1, model.njoints) if model.joints[j].nq == model.joints[j].nv]
        self._identity_map = not self._continuous and all(iq == iv for iq, iv in self._plain)
        self._shape = (self.nv,)
        self._n_params = PARAMS_PER_BODY * (model.njoints - 1)
        self._zero_v: FloatArray = np.zeros(self.nv)
        self._zero_v.flags.writeable = False
        # Frame name -> index, first frame of that name (what Model.getFrameId(name) returns).
        self._frame_ids: dict[str, int] = {}
        for i, fname in enumerate(self.frame_names):
            self._frame_ids.setdefault(fname, i)
        self.lower_limit: FloatArray = lower
        self.upper_limit: FloatArray = upper
        self.effort_limit: FloatArray = np.array(model.effortLimit, dtype=float).copy()
        self.velocity_limit: FloatArray = np.array(model.velocityLimit, dtype=float).copy()
        if ee_frame is None:
            ee_frame = "tip" if "tip" in self.frame_names else self.frame_names[-1]
        self.ee_frame = ee_frame
        self._ee_id = self.frame_id(ee_frame)
        #: the same operations without argument checks, for control loops (see :class:`UncheckedModel`)
        self.unchecked = UncheckedModel(self)

    def _derived(self, model: Any) -> RobotModel:
        new = object.__new__(RobotModel)
        new._setup(model, self.urdf_path, self.ee_frame, self.name)
        return new

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, n={self.nv}, joints={self.joint_names}, ee_frame={self.ee_frame!r})"

    # ------------------------------------------------------------------ argument checks
    def _vec(self, x: ArrayLike, name: str, n: int | None = None) -> FloatArray:
        """``x`` as a float array of shape (n,) (``n`` = nv by default), checked finite; no copy if it already is one.

        The finiteness test is one sum (the cheapest test for the few entries of a joint vector): the sum of
        the entries is finite iff every entry is, unless it overflows (|sum| > ~1.8e308), and only then are
        the entries tested one by one.
        """
        arr = np.asarray(x, dtype=float)
        shape = self._shape if n is None else (n,)
        if arr.shape != shape:
            raise ValueError(f"{name}: expected shape ({shape[0]},) for {self.name} {self.joint_names}, "
                             f"got {arr.shape}")
        if not isfinite(sum(arr.tolist())) and not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: not finite: {arr}")
        return arr

    def _config(self, q: ArrayLike) -> FloatArray:
        """Our coordinates q (n,) -> Pinocchio configuration (model.nq,)."""
        return self._config_unchecked(self._vec(q, "q"))

    def _config_unchecked(self, qa: FloatArray) -> FloatArray:
        """Our coordinates (n,) -> Pinocchio configuration, without checks."""
        if self._identity_map:
            return qa
        qc = np.zeros(self._model.nq)
        for iq, iv in self._plain:
            qc[iq] = qa[iv]
        for iq, iv in self._continuous:
            qc[iq] = np.cos(qa[iv])
            qc[iq + 1] = np.sin(qa[iv])
        return qc

    def frame_id(self, frame: str | None = None) -> int:
        """Pinocchio index of a frame given by name (``None`` = end-effector frame).

        Raises:
            ValueError: unknown frame name (the message lists the known ones).
        """
        if frame is None:
            return self._ee_id if hasattr(self, "_ee_id") else self.frame_id(self.ee_frame)
        fid = self._frame_ids.get(frame)
        if fid is None:
            raise ValueError(f"unknown frame '{frame}' in {self.name}; frames: {', '.join(self.frame_names)}")
        return fid

    # ------------------------------------------------------------------ dynamics
    def inertia(self, q: ArrayLike) -> FloatArray:
        """Joint-space inertia matrix M(q), symmetric positive definite.

        Args:
            q: (n,) joint positions [rad or m].

        Returns:
            (n, n) M [kg m^2, kg m or kg per entry].

        References:
            002 eqs. (31)-(32) and section 5.3.1 (properties); Pinocchio CRBA.
        """
        return _mat(pin.crba(self._model, self._data, self._config(q)), self.nv, self.nv)

    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Coriolis/centrifugal matrix C(q, qd) (Christoffel symbols): Mdot - 2C is skew-symmetric.

        Args:
            q: (n,) joint positions. qd: (n,) joint velocities [rad/s or m/s].

        Returns:
            (n, n) C, so that C @ qd is the Coriolis/centrifugal torque [N m or N].

        References:
            002 eqs. (35)-(36) (Christoffel symbols) and section 5.9 (skew-symmetry).
        """
        v = self._vec(qd, "qd")
        return _mat(pin.computeCoriolisMatrix(self._model, self._data, self._config(q), v), self.nv, self.nv)

    def inertia_dot(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Time derivative of the inertia matrix along qd, Mdot(q, qd) = C + C^T.

        Args:
            q: (n,) joint positions. qd: (n,) joint velocities.

        Returns:
            (n, n) Mdot.

        References:
            002 section 5.9 (Mdot - 2C skew <=> Mdot = C + C^T).
        """
        C = self.coriolis(q, qd)
        return C + C.T

    def gravity(self, q: ArrayLike) -> FloatArray:
        """Gravity torque g(q) = dU/dq (the torque that holds the robot still), 002 eq. (44).

        Args:
            q: (n,) joint positions.

        Returns:
            (n,) g [N m or N].
        """
        g: FloatArray = pin.computeGeneralizedGravity(self._model, self._data, self._config(q))
        return g

    def nle(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Non-linear effects n(q, qd) = C(q, qd) qd + g(q).

        Returns:
            (n,) [N m or N].
        """
        v = self._vec(qd, "qd")
        n: FloatArray = pin.nonLinearEffects(self._model, self._data, self._config(q), v)
        return n

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Joint torques tau = M qdd + C qd + g (recursive Newton-Euler, no friction).

        Args:
            q, qd, qdd: (n,) joint positions, velocities, accelerations [rad/s^2 or m/s^2].

        Returns:
            (n,) tau [N m or N].

        References:
            002 eq. (31).
        """
        v = self._vec(qd, "qd")
        a = self._vec(qdd, "qdd")
        tau: FloatArray = pin.rnea(self._model, self._data, self._config(q), v, a)
        return tau

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """Joint accelerations qdd = M^-1 (tau - C qd - g) (articulated-body algorithm).

        Args:
            q, qd: (n,) joint state. tau: (n,) applied joint torques [N m or N] (include friction
                torque yourself, e.g. ``tau + Friction.torque(qd)``).

        Returns:
            (n,) qdd.
        """
        v = self._vec(qd, "qd")
        t = self._vec(tau, "tau")
        qdd: FloatArray = pin.aba(self._model, self._data, self._config(q), v, t)
        return qdd

    def momentum(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Generalised momentum p = M(q) qd (the quantity a momentum-observer residual tracks).

        Returns:
            (n,) p [N m s or N s].

        References:
            002 eqs. (175)-(177) (generalised momentum and its dynamics, used by the residual (178)).
        """
        return self.inertia(q) @ self._vec(qd, "qd")

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """Kinetic energy T = 1/2 qd^T M(q) qd [J] (002 eq. (38))."""
        v = self._vec(qd, "qd")
        return float(pin.computeKineticEnergy(self._model, self._data, self._config(q), v))

    def potential_energy(self, q: ArrayLike) -> float:
        """Gravitational potential energy U(q) = -sum m_i g0^T p_ci [J] (zero at world z = 0), 002 eqs. (41), (43)."""
        return float(pin.computePotentialEnergy(self._model, self._data, self._config(q)))

    # ------------------------------------------------------------------ kinematics
    def fk(self, q: ArrayLike, frame: str | None = None) -> FloatArray:
        """Pose of a frame in the world, T_world_frame.

        Args:
            q: (n,) joint positions.
            frame: frame name (``None`` = end-effector frame).

        Returns:
            (4, 4) homogeneous transform [m].
        """
        fid = self.frame_id(frame)
        pin.forwardKinematics(self._model, self._data, self._config(q))
        T: FloatArray = pin.updateFramePlacement(self._model, self._data, fid).homogeneous  # a fresh 4x4
        return T

    def jacobian(self, q: ArrayLike, frame: str | None = None) -> FloatArray:
        """Geometric Jacobian of a frame, world-aligned axes at the frame origin.

        Args:
            q: (n,) joint positions.
            frame: frame name (``None`` = end-effector frame).

        Returns:
            (6, n) J with [v; omega] = J qd: rows 0-2 linear velocity of the frame origin [m/s],
            rows 3-5 angular velocity [rad/s], both in world axes.
        """
        fid = self.frame_id(frame)
        J = pin.computeFrameJacobian(self._model, self._data, self._config(q), fid, pin.LOCAL_WORLD_ALIGNED)
        return _mat(J, 6, self.nv)

    def fk_jacobian(self, q: ArrayLike, frame: str | None = None) -> tuple[FloatArray, FloatArray]:
        """(:meth:`fk`, :meth:`jacobian`) of a frame from one forward-kinematics pass (for iterative IK).

        Returns:
            ((4, 4) T_world_frame, (6, n) J), as the two methods.
        """
        fid = self.frame_id(frame)
        J = pin.computeFrameJacobian(self._model, self._data, self._config(q), fid, pin.LOCAL_WORLD_ALIGNED)
        T: FloatArray = self._data.oMf[fid].homogeneous  # placed by computeFrameJacobian; a fresh 4x4
        return T, _mat(J, 6, self.nv)

    def jacobian_dot_qd(self, q: ArrayLike, qd: ArrayLike, frame: str | None = None) -> FloatArray:
        """The velocity-product term Jdot(q, qd) qd of a frame, as :meth:`jacobian` (world axes).

        It is the frame's acceleration when qdd = 0: xdd = J qdd + Jdot qd.

        Returns:
            (6,) [m/s^2 (rows 0-2); rad/s^2 (rows 3-5)].
        """
        fid = self.frame_id(frame)
        v = self._vec(qd, "qd")
        pin.forwardKinematics(self._model, self._data, self._config(q), v, self._zero_v)
        acc = pin.getFrameClassicalAcceleration(self._model, self._data, fid, pin.LOCAL_WORLD_ALIGNED)
        return np.array(acc.vector, dtype=float)  # [linear; angular]; copied: .vector is a view into acc

    # ------------------------------------------------------------------ linear parametrisation
    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Joint-torque regressor Y(q, qd, qdd) with Y @ parameters() == inverse_dynamics(q, qd, qdd).

        Args:
            q, qd, qdd: (n,) joint positions, velocities, accelerations.

        Returns:
            (n, 10 * n_bodies) Y; column block i belongs to the body moved by joint i (links attached by
            fixed joints are merged into it), columns in :data:`PARAMETER_NAMES` order.

        References:
            002 eqs. (50)-(52); Pinocchio computeJointTorqueRegressor.
        """
        v = self._vec(qd, "qd")
        a = self._vec(qdd, "qdd")
        Y = pin.computeJointTorqueRegressor(self._model, self._data, self._config(q), v, a)
        return _mat(Y, self.nv, self._n_params)

    def parameters(self) -> FloatArray:
        """Dynamic parameters matching :meth:`regressor`.

        Returns:
            (10 * n_bodies,) for each body moved by a joint (in :attr:`joint_names` order):
            [m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] in that joint's frame, the inertia
            taken about the joint-frame origin [kg, kg m, kg m^2].
        """
        inertias = self._model.inertias
        return np.concatenate([_vout(inertias[j].toDynamicParameters(), PARAMS_PER_BODY)
                               for j in range(1, self._model.njoints)])

    def link_masses(self) -> FloatArray:
        """(n_bodies,) mass of each body moved by a joint [kg] (fixed-joint links merged in)."""
        return np.array([float(self._model.inertias[j].mass) for j in range(1, self._model.njoints)])

    # ------------------------------------------------------------------ gravity-gradient bound
    def gravity_hessian_bound(self) -> FloatArray:
        """Entrywise bound B >= |∂g/∂q (q)| valid for every configuration (analytic, from the model's geometry).

        With U = -sum_i m_i g0^T p_i (002 eqs. (41)-(44)) the gradient ∂g/∂q is the Hessian of U. For two joints
        a, d on the chain of body i, a = d or a an ancestor of d (H is symmetric), the second derivative of the
        CoM position p_i is (z = world joint axis, o = a point on it)

        - a, d revolute: z_a x (z_d x (p_i - o_d)), norm <= |p_i - o_d|;
        - a revolute, d prismatic: z_a x z_d, norm <= 1;
        - a prismatic: 0 (a translation moves z_d, o_d and p_i together).

        Each is dotted with g0: |g0^T (z_a x v)| = |(g0 x z_a) . v| <= G_a |v| with G_a = |g0 x z_a| when z_a is
        fixed in the world (every revolute joint above a turns about a parallel axis), else |g0|. |p_i - o_d|
        is bounded by the triangle inequality along the chain: the joint-placement offsets after d, the full
        travel of every prismatic joint after d, and the CoM lever of body i. So
        |H_ad| <= sum_i m_i G_a w_iad = B_ad.

        Returns:
            (n, n) symmetric, non-negative B [N m/rad]; ``inf`` entries where a prismatic joint has no limit.

        References:
            002 eq. (76) (the bound α on ||∂g/∂q|| used by PD + gravity regulation and ILC, eqs. (78), (82)).
        """
        model = self._model
        nj = int(model.njoints)
        g0 = np.array(model.gravity.linear, dtype=float)
        data = model.createData()
        pin.computeJointJacobians(model, data, pin.neutral(model))
        revolute: dict[int, bool] = {}
        axis_world: dict[int, FloatArray] = {}
        for j in range(1, nj):
            Jj = np.array(pin.getJointJacobian(model, data, j, pin.WORLD), dtype=float).reshape(6, int(model.nv))
            col = Jj[:, int(model.joints[j].idx_v)]
            revolute[j] = bool(np.linalg.norm(col[3:]) > 1e-12)
            axis = col[3:] if revolute[j] else col[:3]
            axis_world[j] = axis / np.linalg.norm(axis)
        travel: dict[int, float] = {}
        for j in range(1, nj):
            if not revolute[j]:
                iq = int(model.joints[j].idx_q)
                travel[j] = float(max(abs(model.lowerPositionLimit[iq]), abs(model.upperPositionLimit[iq])))
        gnorm = float(np.linalg.norm(g0))
        # z_a keeps its world direction iff every revolute joint above a turns about an axis parallel to it
        # (those axes are then fixed too, by induction from the base, so checking them at q = 0 suffices)
        G: dict[int, float] = {}
        for a in range(1, nj):
            above = [int(k) for k in model.supports[a]][1:-1]
            fixed_axis = all(np.linalg.norm(np.cross(axis_world[k], axis_world[a])) <= 1e-12
                             for k in above if revolute[k])
            G[a] = float(np.linalg.norm(np.cross(g0, axis_world[a]))) if fixed_axis else gnorm
        B = np.zeros((self.nv, self.nv))
        for i in range(1, nj):
            m_i = float(model.inertias[i].mass)
            if m_i == 0.0:
                continue
            lever = float(np.linalg.norm(np.array(model.inertias[i].lever, dtype=float)))
            chain = [int(k) for k in model.supports[i]][1:]  # joints from the base to i
            for pa, a in enumerate(chain):
                if not revolute[a]:
                    continue
                for d in chain[pa:]:
                    if revolute[d]:
                        after = chain[chain.index(d) + 1:]
                        w = lever + sum(float(np.linalg.norm(model.jointPlacements[k].translation)) + travel.get(k, 0.0)
                                        for k in after)
                    else:
                        w = 1.0
                    ia, id_ = int(model.joints[a].idx_v), int(model.joints[d].idx_v)
                    B[ia, id_] += m_i * G[a] * w
                    if ia != id_:
                        B[id_, ia] += m_i * G[a] * w
        return B

    def gravity_gradient_bound(self) -> float:
        """Certified upper bound on α = max_q ||∂g/∂q||₂ (002 eq. (76)): ||B||₂ of :meth:`gravity_hessian_bound`.

        ``||H||₂ <= || |H| ||₂ <= ||B||₂`` for every q because the spectral norm of non-negative matrices is
        monotone in their entries (Perron-Frobenius). Exact for planar serial arms whose CoMs lie on the
        link lines (all bounds are reached together with the arm stretched horizontally).

        Returns:
            α bound [N m/rad] (``inf`` if a prismatic joint has no travel limit).
        """
        B = self.gravity_hessian_bound()
        if not np.all(np.isfinite(B)):
            return float("inf")
        return float(np.max(np.linalg.eigvalsh(B))) if B.size else 0.0

    # ------------------------------------------------------------------ altered models
    def with_payload(self, mass: float, frame: str | None = None, com: Sequence[float] = (0.0, 0.0, 0.0)) -> RobotModel:
        """A new model with a point-mass payload rigidly attached to a frame.

        Args:
            mass: payload mass [kg], >= 0.
            frame: frame it is attached to (``None`` = end-effector frame).
            com: (3,) payload position in that frame [m].

        Returns:
            A new :class:`RobotModel`; this one is unchanged.

        Raises:
            ValueError: negative or non-finite mass, unknown frame, com not a 3-vector.
        """
        if not np.isfinite(mass) or mass < 0:
            raise ValueError(f"payload mass must be finite and >= 0, got {mass}")
        c = self._vec(com, "com", 3)
        fid = self.frame_id(frame)
        model = self._model.copy()
        f = model.frames[fid]
        c_joint = f.placement.act(c)
        joint = int(f.parentJoint)
        if joint == 0:
            raise ValueError(f"frame '{model.frames[fid].name}' is fixed to the world: a payload there has no effect")
        model.inertias[joint] = model.inertias[joint] + pin.Inertia(float(mass), c_joint, np.zeros((3, 3)))
        return self._derived(model)

    def with_mass_scale(self, scale: float | Sequence[float]) -> RobotModel:
        """A new model whose body masses and inertias are multiplied by a factor (CoMs unchanged).

        Args:
            scale: one factor for all bodies, or one per body (``n_bodies`` = number of moving joints,
                body i is the one moved by joint i), each > 0.

        Returns:
            A new :class:`RobotModel`; this one is unchanged.

        Raises:
            ValueError: wrong number of factors or a factor <= 0.
        """
        nb = self._model.njoints - 1
        if np.ndim(scale) == 0:
            s = np.full(nb, float(scale))  # type: ignore[arg-type]
        else:
            s = self._vec(scale, "scale", nb)
        if not np.all(np.isfinite(s)) or np.any(s <= 0):
            raise ValueError(f"mass scale must be finite and > 0, got {scale}")
        model = self._model.copy()
        for j in range(1, model.njoints):
            old = model.inertias[j]
            k = float(s[j - 1])
            model.inertias[j] = pin.Inertia(old.mass * k, np.array(old.lever), np.array(old.inertia) * k)
        return self._derived(model)

    def with_gravity(self, gravity: Sequence[float]) -> RobotModel:
        """A new model with another gravity vector (world frame, default (0, 0, -9.81)) [m/s^2]."""
        g = self._vec(gravity, "gravity", 3)
        model = self._model.copy()
        model.gravity = pin.Motion(g, np.zeros(3))
        return self._derived(model)

    def with_body_inertia(self, body: int, mass: float, com: Sequence[float],
                          inertia: Sequence[Sequence[float]] | FloatArray) -> RobotModel:
        """A new model whose body ``body`` (moved by joint ``body``, 0-based) has other inertial data.

        Args:
            body: body index, 0 <= body < n_bodies.
            mass: mass [kg], >= 0.
            com: (3,) CoM in that joint's frame [m].
            inertia: (3, 3) inertia about the CoM in that joint's frame axes [kg m^2].

        Raises:
            ValueError: bad index, negative mass, bad shapes.
        """
        nb = self._model.njoints - 1
        if not 0 <= body < nb:
            raise ValueError(f"body must be in [0, {nb}), got {body}")
        if not np.isfinite(mass) or mass < 0:
            raise ValueError(f"mass must be finite and >= 0, got {mass}")
        c = self._vec(com, "com", 3)
        Ic = np.asarray(inertia, dtype=float)
        if Ic.shape != (3, 3) or not np.all(np.isfinite(Ic)):
            raise ValueError(f"inertia must be a finite 3x3 matrix, got shape {Ic.shape}")
        model = self._model.copy()
        model.inertias[body + 1] = pin.Inertia(float(mass), c, 0.5 * (Ic + Ic.T))
        return self._derived(model)

    @property
    def gravity_vector(self) -> FloatArray:
        """(3,) the model's gravity acceleration in the world frame [m/s^2]."""
        return np.array(self._model.gravity.linear, dtype=float)

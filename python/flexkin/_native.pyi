"""Type stubs and user documentation of the native module ``flexkin._native``.

Conventions for every function here:

- Units are SI: m, rad, s, kg, N, Pa; frequencies in Hz only where the name says so.
- Array arguments: numpy arrays must have dtype float64 (others raise :class:`DtypeError`, they
  are never cast silently); Python numbers, lists and tuples are converted with
  ``numpy.asarray(x, dtype=numpy.float64)``. Any memory layout is accepted (non-contiguous arrays
  are copied). NaN or infinity raises :class:`NonFiniteError`; a wrong shape raises
  :class:`ShapeError`. Every message names the argument.
- Results are new float64 arrays owned by the caller.
- Long loops run in Rust with the GIL released.
"""

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

__version__: str

class FlexkinError(Exception):
    """Root of every error raised by flexkin. Errors caused by a bad argument also derive from
    ``ValueError``."""

class InvalidParameterError(FlexkinError, ValueError):
    """A physical parameter or configuration value is invalid (non-finite, out of range,
    unknown name or key)."""

class ShapeError(FlexkinError, ValueError):
    """An array argument has the wrong shape; the message names the argument and the shape
    expected."""

class DtypeError(FlexkinError, ValueError, TypeError):
    """An array argument is not float64, or not an array of numbers at all."""

class NonFiniteError(FlexkinError, ValueError):
    """An input contains NaN or infinity; the message names the argument and the first bad flat
    index."""

class UnreachableError(FlexkinError, ValueError):
    """A requested TCP position is outside the workspace, or motor angles and deflections admit
    no assembly."""

class SingularError(FlexkinError, ValueError):
    """A configuration is singular within the tolerance (dimensionless measure below it)."""

class ConvergenceError(FlexkinError, RuntimeError):
    """An iterative solve (Newton on eq. 41, eigen solver) did not converge."""

class SimulationError(FlexkinError, RuntimeError):
    """The reference simulation failed while running (not a configuration error)."""

class Delta:
    """Delta robot geometry and kinematics, rigid and flexible (paper §3, eq. 33–34, 41–42).

    Frames (DESIGN.md §3): world z up, base centre at the origin. Arm ``i`` (0, 1, 2) lies in the
    vertical plane at angle ``beta[i]`` about z. The shoulder is at ``Rz(β_i)[a, 0, 0]``, the
    elbow at ``Rz(β_i)[a + L cos q_a, 0, −L sin q_a]``: a **positive motor angle moves the elbow
    down**, ``q_a = 0`` is the upper arm horizontal. The lower link base frame is
    ``T_0^{i4} = Rz(β_i) Ry(q_a + q_na) Rz(α)``; the tip deflection ``δ_i`` (m) is along its +z.
    The TCP ``p`` is the platform centre (m, world frame); the platform only translates.

    Every kinematic method is vectorised: array arguments have shape ``(3,)`` (one pose) or
    ``(N, 3)`` (N poses, one row each; ``(3,)`` arguments broadcast against them), and results
    have the same leading dimension (none for single poses). The first failing row raises, the
    message naming the method and the row.
    """

    def __init__(
        self,
        base_radius: float,
        upper_arm: float,
        lower_arm: float,
        platform_radius: float,
        beta: Sequence[float] | None = None,
        singular_tolerance: float = 1e-6,
    ) -> None:
        """A validated geometry.

        Args:
            base_radius: shoulder-axis distance ``a`` from the base centre, m, > 0.
            upper_arm: upper arm length ``L``, m, > 0.
            lower_arm: lower link length ``l_T``, m, > 0.
            platform_radius: platform-joint distance ``r`` from the TCP, m, > 0.
            beta: arm angles ``β_i`` about world z from world x, rad (default 0, 2π/3, 4π/3);
                pairwise distinct.
            singular_tolerance: dimensionless singularity tolerance in (0, 1).

        Raises:
            InvalidParameterError: a parameter is non-finite, non-positive or the arms coincide.
        """

    @staticmethod
    def paper(singular_tolerance: float = 1e-6) -> Delta:
        """The paper's robot (Omron Mini Delta, Table 1): a = 0.100 m, L = 0.150 m,
        l_T = 0.400 m, r = 0.040 m, β = 0, 2π/3, 4π/3."""

    @property
    def base_radius(self) -> float:
        """Base radius ``a``, m."""
    @property
    def upper_arm(self) -> float:
        """Upper arm length ``L``, m."""
    @property
    def lower_arm(self) -> float:
        """Lower link length ``l_T``, m."""
    @property
    def platform_radius(self) -> float:
        """Platform radius ``r``, m."""
    @property
    def beta(self) -> tuple[float, float, float]:
        """Arm angles ``β_i``, rad."""
    @property
    def singular_tolerance(self) -> float:
        """Dimensionless singularity tolerance in use."""

    def forward(self, q: ArrayLike) -> FloatArray:
        """Rigid forward kinematics.

        Args:
            q: motor angles ``q_a`` in rad, shape (3,) or (N, 3).

        Returns:
            TCP position in m, world frame, shape (3,) or (N, 3). Of the two assemblies the
            lower one (platform below the base) is returned.

        Raises:
            UnreachableError: no assembly exists. SingularError: direct singularity.
        """

    def forward_flexible(self, q: ArrayLike, delta: ArrayLike) -> FloatArray:
        """Flexible forward kinematics, closed form of eq. 42.

        Each lower link's end is at ``elbow_i + T_0^{i4} [l_T, 0, δ_i]``; since ``q_na`` and
        ``α`` are free this is the rigid three-sphere problem with lower-arm length
        ``√(l_T² + δ_i²)`` (DESIGN.md §3): the TCP moves at second order in δ.

        Args:
            q: motor angles, rad, shape (3,) or (N, 3).
            delta: tip deflections ``δ_i``, m, along each link base frame's +z, shape (3,) or
                (N, 3).

        Returns:
            TCP position, m, world frame, shape (3,) or (N, 3).
        """

    def forward_flexible_newton(
        self,
        q: ArrayLike,
        delta: ArrayLike,
        max_iterations: int = 50,
        step_tolerance: float = 1e-10,
    ) -> FloatArray:
        """Flexible forward kinematics by Newton's method on the nine loop-closure equations
        (eq. 41), unknowns ``q_na``, ``α`` and ``p``; agrees with :meth:`forward_flexible` to
        round-off. Same shapes as :meth:`forward_flexible`.

        Raises:
            ConvergenceError: no convergence within ``max_iterations``.
        """

    def inverse(
        self, p: ArrayLike, delta: ArrayLike | None = None, branch: str = "elbow-out"
    ) -> FloatArray:
        """Inverse kinematics: motor angles placing the TCP at ``p``.

        Args:
            p: TCP position, m, world frame, shape (3,) or (N, 3).
            delta: tip deflections, m, shape (3,) or (N, 3); default 0 (rigid).
            branch: ``"elbow-out"`` (the working mode, ``0 < q_na < π``) or ``"elbow-in"``.

        Returns:
            Motor angles ``q_a`` in rad, wrapped to (−π, π], shape (3,) or (N, 3).

        Raises:
            UnreachableError: a platform joint is out of reach (the message names the arm).
        """

    def passive_angles(
        self, q: ArrayLike, delta: ArrayLike | None = None, p: ArrayLike | None = None
    ) -> FloatArray:
        """Passive joint angles of every arm (eq. 33–34).

        Args:
            q: motor angles, rad, shape (3,) or (N, 3).
            delta: tip deflections, m (default 0).
            p: TCP, m, closing the loops; default: computed by :meth:`forward_flexible`.

        Returns:
            ``[q_na, α]`` per arm in rad, shape (3, 2) or (N, 3, 2): ``q_na`` about the elbow
            axis (link frame y) in (−π, π], ``α`` about the link frame z in [−π/2, π/2].
        """

    def jacobian(self, q: ArrayLike, delta: ArrayLike | None = None) -> FloatArray:
        """Velocity Jacobian ``J_q = ∂p/∂q_a`` (m/rad) at the pose of (q, delta); column ``i``
        belongs to motor ``i``. Shape (3, 3) or (N, 3, 3).

        Raises:
            SingularError: direct singularity.
        """

    def jacobian_delta(self, q: ArrayLike, delta: ArrayLike) -> FloatArray:
        """Deflection Jacobian ``J_δ = ∂p/∂δ`` (m/m) at the pose of (q, delta); column ``i``
        belongs to link ``i`` (zero at δ_i = 0). Shape (3, 3) or (N, 3, 3)."""

    def tcp_velocity(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        delta: ArrayLike | None = None,
        delta_dot: ArrayLike | None = None,
    ) -> FloatArray:
        """TCP velocity ``ṗ = J_q q̇ + J_δ δ̇`` in m/s, world frame, from motor angles (rad), motor
        rates (rad/s), deflections (m, default 0) and deflection rates (m/s, default 0).
        Shape (3,) or (N, 3)."""

    def tcp_acceleration(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        qddot: ArrayLike,
        delta: ArrayLike | None = None,
        delta_dot: ArrayLike | None = None,
        delta_ddot: ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """TCP velocity (m/s) and acceleration (m/s²), world frame, from motor angles, rates and
        accelerations (rad, rad/s, rad/s²) and deflections, rates and accelerations (m, m/s,
        m/s², default 0). Returns ``(pdot, pddot)``, each (3,) or (N, 3)."""

    def singularity(self, q: ArrayLike, delta: ArrayLike | None = None) -> FloatArray:
        """Dimensionless singularity measures ``[direct, inverse_0, inverse_1, inverse_2]`` in
        [0, 1] at the pose of (q, delta): ``direct = |det[û_1 û_2 û_3]|`` of the unit chords,
        ``inverse_i = |û_i · b̂_i|`` with ``b̂_i`` the unit elbow velocity. Shape (4,) or (N, 4)."""

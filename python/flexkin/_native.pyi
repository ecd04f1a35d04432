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

from collections.abc import Callable, Sequence
from typing import TypedDict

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

    Frames (docs/design.md §3): world z up, base centre at the origin. Arm ``i`` (0, 1, 2) lies in the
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
        ``√(l_T² + δ_i²)`` (docs/design.md §3): the TCP moves at second order in δ.

        Args:
            q: motor angles, rad, shape (3,) or (N, 3).
            delta: tip deflections ``δ_i``, m, along each link base frame's +z, shape (3,) or
                (N, 3); every ``|δ_i|`` below the link length ``l_T``.

        Returns:
            TCP position, m, world frame, shape (3,) or (N, 3).

        Raises:
            UnreachableError: no assembly exists, or a ``|δ_i| ≥ l_T`` (no inextensible link
            bends that far; the message names the arm, 0-based). SingularError: direct
            singularity.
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
        ``inverse_i = |û_i · b̂_i|`` with ``b̂_i`` the unit elbow velocity. Shape (4,) or (N, 4).
        Measured below the tolerance too (where :meth:`forward` raises :class:`SingularError`);
        raises it only where the pose itself is undetermined (direct measure 0 to round-off)."""

class LinkModel:
    """Euler–Bernoulli finite-element model of one flexible link (paper §2.2, docs/design.md §2).

    ``n_elements`` equal Hermite beam elements, nodes ``j = 0..n`` at ``x_j = j L / n`` from the
    root. Nodal DOF ``2j`` is the deflection ``w_j`` (m, along the link frame's +z), DOF
    ``2j + 1`` the slope ``θ_j = dw/dx`` (rad). Bending in the link's x–z plane only (the thin
    direction for a platen). An optional lumped mass and rotary inertia sit at the tip node.
    """

    def __init__(
        self,
        length: float,
        youngs_modulus: float,
        density: float,
        width: float,
        thickness: float,
        n_elements: int,
        bc: str | Sequence[int] = "clamped-free",
        tip_mass: float = 0.0,
        tip_inertia: float = 0.0,
    ) -> None:
        """A uniform link with a solid rectangular section bending about its thin axis
        (``I = b h³ / 12``, ``A = b h``).

        Args:
            length: link length ``L``, m, > 0.
            youngs_modulus: ``E``, Pa, > 0.
            density: ``ρ``, kg/m³, > 0.
            width: section width ``b``, m, > 0.
            thickness: section thickness ``h`` (the bending direction), m, > 0.
            n_elements: number of elements, >= 1.
            bc: boundary conditions, root first: ``"clamped-free"`` (the paper's),
                ``"pinned-pinned"``, ``"clamped-pinned"``, ``"clamped-clamped"``,
                ``"free-free"``, ``"pinned-free"`` (case-insensitive, ``_`` or space allowed),
                or a sequence of constrained nodal DOF indices.
            tip_mass: lumped mass at the tip node, kg, >= 0.
            tip_inertia: lumped rotary inertia at the tip node about the bending axis, kg m², >= 0.

        Raises:
            InvalidParameterError: a parameter is non-finite, out of range, or ``bc`` unknown.

        Example: the paper's platen (Table 2), 3 elements, clamped-free::

            >>> LinkModel(0.4, 71e9, 2740, 0.015, 0.003, 3, "clamped-free").frequencies_hz(2)
            array([15.41982467, 96.94194273])
        """

    @classmethod
    def from_section(
        cls,
        length: float,
        ei: float,
        rho_a: float,
        n_elements: int,
        bc: str | Sequence[int] = "clamped-free",
        tip_mass: float = 0.0,
        tip_inertia: float = 0.0,
    ) -> LinkModel:
        """A uniform link from its bending stiffness ``ei`` (N m², > 0) and mass per unit length
        ``rho_a`` (kg/m, > 0); other arguments as for the constructor. Strain sensors on such a
        model need an explicit half-thickness."""

    @property
    def length(self) -> float:
        """Link length, m."""
    @property
    def ei(self) -> float:
        """Bending stiffness ``E I``, N m²."""
    @property
    def rho_a(self) -> float:
        """Mass per unit length ``ρ A``, kg/m."""
    @property
    def n_elements(self) -> int:
        """Number of elements ``n``."""
    @property
    def n_nodes(self) -> int:
        """Number of nodes ``n + 1``."""
    @property
    def n_dofs(self) -> int:
        """Number of nodal DOFs ``2 (n + 1)``."""
    @property
    def bc(self) -> str:
        """Boundary conditions, e.g. ``"clamped-free"``."""
    @property
    def tip_mass(self) -> float:
        """Lumped tip mass, kg."""
    @property
    def tip_inertia(self) -> float:
        """Lumped tip rotary inertia, kg m²."""
    @property
    def total_mass(self) -> float:
        """Distributed plus lumped mass, kg."""
    @property
    def node_x(self) -> FloatArray:
        """Node positions from the root, m, shape (nodes,)."""
    @property
    def free_dofs(self) -> list[int]:
        """Unconstrained nodal DOFs, ascending (the rows/columns of the reduced matrices)."""
    @property
    def constrained_dofs(self) -> list[int]:
        """Constrained nodal DOFs, ascending."""

    def frequencies_hz(self, k: int) -> FloatArray:
        """The first ``k`` natural frequencies ``ω / 2π`` in Hz, ascending, shape (k,), from the
        generalised eigenproblem ``K X = ω² M X`` on the free DOFs (paper eq. 24–32). Rigid-body
        modes are exactly 0.

        Raises:
            InvalidParameterError: ``k`` not in 1..=len(free_dofs).
        """

    def omega(self, k: int) -> FloatArray:
        """The first ``k`` circular natural frequencies in rad/s, shape (k,)."""

    def mode_shapes(self, k: int, reference: str = "undeformed") -> FloatArray:
        """The first ``k`` mode shapes over all nodes, shape (k, nodes, 2): ``[..., 0]`` the
        deflection, ``[..., 1]`` the slope; constrained DOFs are exactly 0.

        With ``reference="undeformed"`` (default) they are mass-normalised,
        ``Xᵀ M X = I`` with the full :meth:`mass_matrix` (units m·kg^-½ and rad·kg^-½), the
        sign fixed so the largest deflection entry is positive. ``"root-tangent"`` or
        ``"chord"`` describe the same modes relative to the deformed link's root tangent or
        root→tip chord (docs/design.md §4, §6); those are no longer mass-normalised.
        """

    def mass_matrix(self, reduced: bool = False) -> FloatArray:
        """Consistent mass matrix (plus lumped masses), dense, (n_dofs, n_dofs); with
        ``reduced=True`` only the free DOFs, (len(free_dofs), len(free_dofs)). Units kg,
        kg m, kg m² by DOF pair."""

    def stiffness_matrix(self, reduced: bool = False) -> FloatArray:
        """Stiffness matrix assembled from the element matrices, dense, (n_dofs, n_dofs) or
        reduced to the free DOFs. Units N/m, N/rad, N m/rad by DOF pair."""

Sensor = str | tuple[str, float] | tuple[str, float, float]

class Estimate(TypedDict, total=False):
    """One sample's estimate (:meth:`VirtualSensor.estimate`); the ``_rate`` / ``_acc`` keys are
    present only when the rates / accelerations were given."""

    tip_deflection: float
    deflection: FloatArray
    slope: FloatArray
    tip_deflection_rate: float
    deflection_rate: FloatArray
    slope_rate: FloatArray
    tip_deflection_acc: float
    deflection_acc: FloatArray
    slope_acc: FloatArray

class BatchEstimate(TypedDict, total=False):
    """A batch estimate (:meth:`VirtualSensor.estimate_batch`); keys as in :class:`Estimate`,
    values arrays over the samples (and links); nodal keys only with ``nodal=True``."""

    tip_deflection: FloatArray
    deflection: FloatArray
    slope: FloatArray
    tip_deflection_rate: FloatArray
    deflection_rate: FloatArray
    slope_rate: FloatArray
    tip_deflection_acc: FloatArray
    deflection_acc: FloatArray
    slope_acc: FloatArray

class VirtualSensor:
    """The kinematic virtual sensor of one link (paper §2, eq. 3–4, 39).

    The flexible DOFs are approximated by retained modes, ``q ≈ X_r ε``; ``k ≥ r`` measurements
    ``y = S q`` fix ``ε`` in the least-squares sense, so every nodal DOF follows from one constant
    gain matrix ``G = X_r (S X_r)⁺`` (n_dofs, k): ``q = G y``, and, because ``G`` is constant,
    ``q̇ = G ẏ`` and ``q̈ = G ÿ``. The paper's case is one mode and the tip slope
    (``G = X_1 / X_1[tip slope]``; for the platen, clamped-free, 3 elements, the tip gain is
    0.29059 m/rad ≈ 0.7265 L).

    Inputs are the measured quantities relative to the link's base frame (docs/design.md §4): the tip
    slope ``θ_n`` in rad is the slope of the tip tangent relative to the root tangent.
    """

    def __init__(
        self,
        model: LinkModel,
        modes: int | Sequence[int] = 1,
        sensors: Sequence[Sensor] | str = ("tip_slope",),
        reference: str = "root-tangent",
    ) -> None:
        """Designs the gains.

        Args:
            model: the link model whose modes are used.
            modes: number of retained modes (the first ``modes``), or their indices.
            sensors: the measurements, in the order of ``y``: ``"tip_slope"`` (rad),
                ``"tip_deflection"`` (m), ``("slope", node)``, ``("deflection", node)``,
                ``("deflection_at", x_m)`` (Hermite-interpolated), or
                ``("strain", x_m[, half_thickness_m])`` (surface strain ``−c w''(x)`` on the +z
                face; ``c`` defaults to thickness / 2 of a rectangular model).
            reference: the line the modes are described from before designing the gains:
                ``"root-tangent"`` (default; the base frame of docs/design.md §4 — identity for
                clamped-free), ``"chord"`` or ``"undeformed"``.

        Raises:
            InvalidParameterError: bad modes or sensors (the message names the sensor index),
                or a retained mode whose frequency an unretained mode shares (e.g. one of a
                free-free link's two rigid-body modes: its shape is not unique).
            SingularError: a retained mode no sensor sees, or an ill-conditioned sensor set.
        """

    @property
    def model(self) -> LinkModel:
        """The link model."""
    @property
    def gains(self) -> FloatArray:
        """Gain matrix ``G`` (n_dofs, k): DOF unit per measurement unit (row ``2j`` to the
        deflection of node ``j``, row ``2j + 1`` to its slope)."""
    @property
    def tip_gains(self) -> FloatArray:
        """Row of ``G`` for the tip deflection, shape (k,); m/rad for the tip slope."""
    @property
    def modes(self) -> list[int]:
        """Retained mode indices."""
    @property
    def sensors(self) -> tuple[str, ...]:
        """Canonical names of the measurements, in order."""
    @property
    def reference(self) -> str:
        """Reference line of the modes used."""
    @property
    def condition(self) -> float:
        """2-norm condition number of the row- and column-equilibrated ``S X_r``."""
    @property
    def frequencies_hz(self) -> FloatArray:
        """Natural frequencies of the retained modes, Hz."""

    def estimate(
        self,
        y: ArrayLike,
        y_rate: ArrayLike | None = None,
        y_acc: ArrayLike | None = None,
    ) -> Estimate:
        """One sample: measurements ``y`` (a float for one sensor, else shape (k,)) and
        optionally their rates and accelerations.

        Returns:
            ``tip_deflection`` (float, m), ``deflection`` and ``slope`` (nodes,) in m and rad;
            with ``y_rate``: ``tip_deflection_rate``, ``deflection_rate``, ``slope_rate``
            (m/s, rad/s); with ``y_acc``: the ``_acc`` keys (m/s², rad/s²).

        Raises:
            NonFiniteError: an input is NaN or infinite, or a finite input overflows an output
                (as :meth:`estimate_batch` does).
        """

    def estimate_batch(
        self,
        slope: ArrayLike,
        slope_rate: ArrayLike | None = None,
        slope_acc: ArrayLike | None = None,
        nodal: bool = True,
    ) -> BatchEstimate:
        """Many samples (and links) in one call, GIL released, bit-for-bit equal to calling
        :meth:`estimate` per sample.

        Args:
            slope: measurements; for one sensor (the paper's tip slope, rad) shape (N,) or
                (N, links); for ``k`` sensors (N, k) or (N, links, k).
            slope_rate: their rates (same shape), optional.
            slope_acc: their accelerations (same shape), optional.
            nodal: also return the nodal arrays (set False to save memory).

        Returns:
            ``tip_deflection`` shaped like the samples ((N,) or (N, links)), m; with ``nodal``,
            ``deflection`` and ``slope`` shaped (..., nodes) in m and rad. With rates given, the
            same keys with ``_rate`` (m/s, rad/s); with accelerations, ``_acc`` (m/s², rad/s²).
            Keys whose input was not given are absent.
        """

IntArray = npt.NDArray[np.int64]

class NoiseGains(TypedDict):
    """Output noise per unit input noise of a linear differentiator (``flexkin::encoder::
    NoiseGains``): for :class:`Differentiator` the norms of the rate and acceleration weights
    (``‖c‖₂`` for ``"rms"``, ``‖c‖₁`` for ``"worst-case"``) and 1 for the position (the
    deflection uses the raw reading); for :class:`ModalObserver` the same norms of its impulse
    response to the total angle, rate and acceleration."""

    position: float
    """Gain of the angle used for the deflection (1 for the raw reading), dimensionless."""
    rate: float
    """Gain of the rate, 1/s."""
    acceleration: float
    """Gain of the acceleration, 1/s²."""

class Resolution(TypedDict):
    """Result of :func:`required_resolution`."""

    min_counts_per_rev: float
    """Smallest (real-valued) counts per revolution meeting the requirement, ``2π / q_max``."""
    bits: int
    """``⌈log2(min_counts_per_rev)⌉``."""
    counts_per_rev: int
    """``2**bits``."""
    max_quantum: float
    """Largest admissible quantum ``q_max``, rad per count."""
    limited_by: str
    """The requirement that set it: ``"deflection"``, ``"rate"`` or ``"acceleration"``."""

class Derivatives(TypedDict):
    """Output of :meth:`Differentiator.differentiate` and :meth:`ModalObserver.differentiate`."""

    angle: FloatArray
    rate: FloatArray
    acc: FloatArray
    index: IntArray
    delay: float

class Encoder:
    """An ideal incremental encoder: ``counts = round(angle / q + n)``, ``q = 2π / counts_per_rev``
    rad, ``n`` optional seeded Gaussian noise in counts. Multi-turn, rounding (zero-mean error,
    ``|e| ≤ q/2`` without noise)."""

    def __init__(
        self, counts_per_rev: int, sample_rate: float, noise_counts: float = 0.0, seed: int = 0
    ) -> None:
        """Args: counts per revolution (>= 1), sample rate in Hz (> 0), noise standard deviation
        in counts (>= 0) and its seed."""

    @property
    def counts_per_rev(self) -> int:
        """Counts per revolution."""
    @property
    def quantum(self) -> float:
        """``q = 2π / counts_per_rev``, rad per count."""
    @property
    def sample_rate(self) -> float:
        """Sample rate, Hz."""
    @property
    def noise_counts(self) -> float:
        """Noise standard deviation, counts."""
    @property
    def seed(self) -> int:
        """Noise seed (link column ``l`` of a 2-D series uses ``seed + l``)."""

    def read(self, angle: ArrayLike) -> IntArray:
        """Counts (int64) for a series of true angles in rad, shape (samples,) or
        (samples, links), read in sample order from the seeded state (every call restarts the
        noise stream, so the same input gives the same counts)."""

    def quantise(self, angle: ArrayLike) -> FloatArray:
        """The angle (rad) the counts of :meth:`read` stand for, same shape."""

    def angle(self, counts: IntArray) -> FloatArray:
        """The angle (rad) that int64 counts stand for, same shape."""

class Differentiator:
    """Savitzky–Golay differentiator on the last ``window`` encoder counts: a polynomial of
    ``order`` (2..=4) fitted by least squares, evaluated ``lag`` samples before the newest
    (default the centre, ``(window − 1) // 2``: linear phase, lowest noise; ``lag = 0`` is causal).
    Output delay ``lag / sample_rate`` s. Any window from ``order + 1`` up to 64 samples."""

    def __init__(
        self,
        quantum: float,
        sample_rate: float,
        window: int = 9,
        order: int = 4,
        lag: int | None = None,
    ) -> None:
        """Args: quantum in rad per count, sample rate in Hz, window length, polynomial order,
        lag in samples (< window)."""

    @staticmethod
    def for_encoder(
        encoder: Encoder, window: int = 9, order: int = 4, lag: int | None = None
    ) -> Differentiator:
        """A differentiator matched to ``encoder``'s quantum and sample rate."""

    @property
    def window(self) -> int:
        """Window length, samples."""
    @property
    def order(self) -> int:
        """Polynomial order."""
    @property
    def lag(self) -> int:
        """Lag of the output, samples."""
    @property
    def delay(self) -> float:
        """Delay of the output, s."""
    @property
    def sample_rate(self) -> float:
        """Sample rate, Hz."""
    @property
    def quantum(self) -> float:
        """Quantum, rad per count."""

    def coefficients(self, d: int) -> FloatArray:
        """Weights for derivative ``d`` (0 angle, 1 rate, 2 acceleration), oldest sample first,
        in rad/s^d per rad of input, shape (window,)."""

    def response_error(self, d: int, omega: float) -> float:
        """Bias of derivative ``d`` for a unit-amplitude sinusoid of circular frequency
        ``omega`` (rad/s), in rad/s^d."""

    def bandwidth(self, d: int, tolerance: float) -> float:
        """Frequency in Hz (up to Nyquist) below which derivative ``d``'s relative error stays
        under ``tolerance``."""

    def noise_gains(self, criterion: str = "rms") -> NoiseGains:
        """Output noise per unit input noise: ``"rms"`` (``‖c‖₂`` of each derivative's weights)
        or ``"worst-case"`` (``‖c‖₁``), for :func:`required_resolution`.

        Raises:
            InvalidParameterError: an unknown criterion.
        """

    def differentiate(self, counts: IntArray) -> Derivatives:
        """Angle (rad), rate (rad/s) and acceleration (rad/s²) from int64 counts shaped
        (samples,) or (samples, links).

        Returns:
            ``angle``, ``rate``, ``acc`` of shape (samples − window + 1, ...), output ``i``
            referring to sample ``index[i] = i + window − 1 − lag`` (int64, shape (M,)), and
            ``delay`` in s. The first ``window − 1`` samples give no output (nothing is padded).
        """

class ModeEstimateRun(TypedDict):
    """The series :meth:`ModeObserver.run` returns, each of shape (n,)."""

    value: FloatArray
    rate: FloatArray
    acceleration: FloatArray
    force: FloatArray
    innovation: FloatArray

class ModeObserver:
    """The forced-mode observer (``flexkin::encoder::ModeObserver``, docs/design.md §6
    "Real-time rates"): a steady-state Kalman observer of one modal coordinate ``a`` (m) measured
    directly each sample — e.g. a mode amplitude :class:`LoopSensor` solves from the encoders
    (``LoopEstimate["amplitudes"]``) — with the model ``ä = −ω² a − 2ζω ȧ + f``, ``f̈`` white:
    the link's own mode driven by a force ``f`` (m/s² per unit modal mass) that it estimates, so
    the robot's inertial, gravity and axial loads need no model. Outputs at the newest sample
    (no delay). The continuous model is discretised exactly (Van Loan); the steady-state gain is
    found at construction (Riccati iteration).

    This is what the sensor guide's observer rows run, one per link and mode
    (``closed_loop::LoopObserver``); ``scripts/observer_rates.py`` uses it at any sample rate.
    """

    def __init__(
        self,
        omega: float,
        zeta: float,
        sample_rate: float,
        measurement_variance: float,
        forcing_noise: float,
    ) -> None:
        """Args:
            omega: the mode's circular frequency, rad/s (>= 0, below Nyquist: ω / sample_rate < π),
                e.g. a pinned-pinned link's ``(kπ/L)² √(EI/ρA)``.
            zeta: its damping ratio, ``0 <= zeta < 1``.
            sample_rate: Hz, > 0.
            measurement_variance: variance of the measured amplitude, m² (> 0), e.g. the
                encoders' quantisation ``q²/12`` through the sensor's sensitivity.
            forcing_noise: intensity of the white ``f̈``, m²/s⁷ (> 0): larger follows faster
                forcing with more noise (the sensor guide chooses it by the innovations'
                likelihood on the run's own readings, 1e6–1e11).

        Raises:
            InvalidParameterError: a parameter out of range (the message names it).
            ConvergenceError: the Riccati iteration did not converge.
        """

    @property
    def omega(self) -> float:
        """Circular frequency, rad/s."""
    @property
    def zeta(self) -> float:
        """Damping ratio."""
    @property
    def sample_rate(self) -> float:
        """Hz."""
    @property
    def measurement_variance(self) -> float:
        """m²."""
    @property
    def forcing_noise(self) -> float:
        """m²/s⁷."""
    @property
    def innovation_variance(self) -> float:
        """Steady-state innovation variance ``H P⁻ Hᵀ + r``, m²: what a consistent model's
        innovations scatter by."""

    def gain(self) -> FloatArray:
        """Steady-state gain (4,), state order ``[a, ȧ, f, ḟ]`` (SI) per m of innovation."""

    def run(self, y: ArrayLike) -> ModeEstimateRun:
        """Runs a fresh copy of the observer (this object is not changed) over measurements ``y``
        (m, shape (n,), float64, finite); the first sample sets ``a``, the rest of the state
        zero. Returns the amplitude, its rate (m/s) and acceleration (m/s²), the force estimate
        (m/s²) and the innovation (m; 0 at the first sample), each (n,).

        Raises:
            ShapeError, DtypeError, NonFiniteError: a bad ``y`` (the message names it).
            InvalidParameterError: a finite ``y`` so large the observer's state would overflow
                (never an inf or NaN estimate).
        """

class ModalObserver:
    """Steady-state Kalman observer of 1–3 link modes from one encoder (``flexkin::encoder::
    ModalKalman``): each mode an oscillator ``η̈ = −ω² η − 2ζω η̇ + a``, ``a`` white modal
    acceleration noise of intensity ``accel_noise`` (rad·s^-3/2), the encoder reading
    ``Σ η + v`` with ``v`` the quantisation (``quantum² / 12``) plus optional extra noise.
    Outputs at the newest sample, **no delay**: angle ``Σ η`` (rad), rate ``Σ η̇`` (rad/s) and
    the model's acceleration ``Σ (−ω² η − 2ζω η̇)`` (rad/s²) — motion outside the modelled modes is
    attributed to the nearest mode, not differentiated. The first count initialises the lowest
    mode; a start-up transient of :meth:`settling_samples` follows. Larger ``accel_noise`` widens
    the bandwidth around each ω and raises the noise gain."""

    def __init__(
        self,
        frequencies_hz: Sequence[float],
        quantum: float,
        sample_rate: float,
        *,
        accel_noise: float | Sequence[float],
        damping: float | Sequence[float] | None = None,
        noise_counts: float = 0.0,
    ) -> None:
        """Args: the modes' natural frequencies in Hz (1 to 3, each ≥ 0 and below Nyquist; 0
        gives a constant-velocity part), the encoder quantum in rad per count, the sample rate in
        Hz, the modal acceleration noise intensity per mode (or one for all, > 0), damping ratios
        in [0, 1) (default 0), extra Gaussian encoder noise in counts (≥ 0).

        Raises:
            InvalidParameterError: a value out of range, or not 1–3 modes.
            ShapeError: ``damping`` or ``accel_noise`` with a length other than the mode count.
        """

    @staticmethod
    def for_encoder(
        encoder: Encoder,
        frequencies_hz: Sequence[float],
        *,
        accel_noise: float | Sequence[float],
        damping: float | Sequence[float] | None = None,
    ) -> ModalObserver:
        """An observer matched to ``encoder``'s quantum, sample rate and noise."""

    @property
    def frequencies_hz(self) -> list[float]:
        """The modes' natural frequencies, Hz."""
    @property
    def n_modes(self) -> int:
        """Number of modes."""
    @property
    def sample_rate(self) -> float:
        """Sample rate, Hz."""
    @property
    def quantum(self) -> float:
        """Quantum, rad per count."""
    @property
    def delay(self) -> float:
        """Delay of the output: 0 s."""

    def gain(self) -> FloatArray:
        """Steady-state gain per rad of innovation, state order ``[η0, η̇0, η1, η̇1, …]``, shape
        (2 n_modes,)."""

    def settling_samples(self, tolerance: float) -> int:
        """Samples until the observer's state impulse response has decayed to ``tolerance`` of
        its peak (the start-up and disturbance settling time).

        Raises:
            InvalidParameterError: a tolerance outside (0, 1), or no decay within 10⁶ samples.
        """

    def response_error(self, d: int, omega: float) -> float:
        """Bias of output ``d`` (0 angle, 1 rate, 2 acceleration) for a unit-amplitude sinusoid
        of circular frequency ``omega`` (rad/s), in rad/s^d: zero at the modelled frequencies of
        an undamped model."""

    def noise_gains(self, criterion: str = "rms") -> NoiseGains:
        """Output noise per unit input noise of the total angle, rate and acceleration, from the
        observer's impulse response: ``"rms"`` (its 2-norm) or ``"worst-case"`` (its 1-norm),
        for :func:`required_resolution`.

        Raises:
            InvalidParameterError: an unknown criterion.
        """

    def differentiate(self, counts: IntArray) -> Derivatives:
        """Angle (rad), rate (rad/s) and acceleration (rad/s²) at every sample from int64 counts
        shaped (samples,) or (samples, links); each link runs its own observer from a fresh
        state.

        Returns:
            ``angle``, ``rate``, ``acc`` of the input's shape, ``index = arange(samples)``
            (int64) and ``delay = 0.0``.
        """

class LoopReadings(TypedDict, total=False):
    """Rates or accelerations of the readings of :class:`LoopSensor` (keyword arguments
    ``rates`` / ``accelerations``): reading name to an array of the reading's shape, rad/s or
    rad/s². Missing keys are zeros."""

    motor: ArrayLike
    platform: ArrayLike
    elbow: ArrayLike
    tip_slope: ArrayLike
    platform_rotation: ArrayLike

class LoopEstimate(TypedDict):
    """One control cycle of :meth:`LoopSensor.estimate`; ``K`` is :attr:`LoopSensor.modes`.

    Per link ``i`` (rows 0, 1, 2 follow the arms of :class:`Delta`):

    - ``deflection`` (3,), m: tip deflection ``δ_i`` along the link's root-tangent frame ``+z``
      (``T_0^{i4}`` built from the *actual* passive angles, docs/design.md §4), i.e. what the
      reference simulator records as ``l{i}_tip_deflection``; ``deflection_rate`` (3,), m/s and
      ``deflection_acc`` (3,), m/s² its time derivatives.
    - ``tip_slope`` (3,), rad: tip tangent's angle from the root tangent toward ``+z``
      (``l{i}_tip_slope``).
    - ``amplitudes`` (3, K), m: the pinned-pinned mode amplitudes, chord-frame deflection
      ``w_c(x) = Σ_k a_k sin(kπx/l_T)``. Mode 1 has ``δ = −π a₁``, ``θ = −2π a₁ / l_T``
      (``δ/θ = l_T/2`` to first order); mode 2 moves the tip (``δ = −2π a₂``) without turning it.
      ``amplitude_rates`` (3, K), m/s and ``amplitude_accs`` (3, K), m/s²: their time
      derivatives (implicit-function theorem, like the deflection's).
    - ``joints`` (3, 4), rad: the link's joint angles ``[q_na, α, ψ, φ]``: ``q_na`` the elbow
      angle about the arm's ``y`` (as in :meth:`Delta.passive_angles`), ``α`` about the link
      base frame's ``z``, ``ψ`` the platform joint's angle about the link tip's ``z``, ``φ`` the
      platform joint's angle about the arm's ``y`` (rigid value ``q_a + q_na``). Measured ones
      are copied from the input.

    Platform, world frame (that of :class:`Delta`):

    - ``tcp`` (3,), m: the platform centre; ``tcp_rate`` (3,), m/s; ``tcp_acc`` (3,), m/s².
    - ``platform_rotation`` (3,), rad: the platform's rotation vector (axis × angle), zero for a
      rigid robot; the bent links tilt it.

    Solver: ``iterations`` (Newton steps this cycle, both phases, and the least-squares
    arrangements' Gauss–Newton steps after the first) and ``residual`` (max-norm of the scaled
    loop-closure residual at the solution: round-off for the square systems, the model's misfit
    for arrangement B with one mode).

    Self-checks (``flexkin::closed_loop::LoopQuality``): ``status`` (int: 0 ok,
    1 unchecked — no prediction yet, the first cycles or a re-acquisition, 2 ill-conditioned —
    ``condition`` above :attr:`LoopSensor.condition_limit`, 3 held — the cycle failed and this is
    the last good estimate, only from ``estimate_run(on_failure="hold")``); ``condition``
    (estimated condition number of the loop Jacobian in scaled variables, ``‖J‖_F / σ_min``);
    ``innovation`` (scaled residual at the predicted state with the new readings; 0.0 when
    unchecked); ``refreshes`` (fresh Jacobian factorisations in the iteration: usually 0 for the
    square arrangements; the least-squares ones, B1 and D1, add one per Gauss–Newton step after
    the first).
    """

    deflection: FloatArray
    deflection_rate: FloatArray
    deflection_acc: FloatArray
    tip_slope: FloatArray
    amplitudes: FloatArray
    amplitude_rates: FloatArray
    amplitude_accs: FloatArray
    tcp: FloatArray
    tcp_rate: FloatArray
    tcp_acc: FloatArray
    platform_rotation: FloatArray
    joints: FloatArray
    iterations: int
    residual: float
    status: int
    condition: float
    innovation: float
    refreshes: int

class LoopRun(TypedDict):
    """A run of :meth:`LoopSensor.estimate_run`: the keys of :class:`LoopEstimate` with a
    leading sample dimension ``n``: (n, 3), ``amplitudes``, ``amplitude_rates`` and
    ``amplitude_accs`` (n, 3, K), ``joints`` (n, 3, 4),
    ``iterations`` int64 (n,), ``residual`` (n,), ``status`` int8 (n,), ``condition`` (n,),
    ``innovation`` (n,), ``refreshes`` int64 (n,); and ``held``: ``(sample, message)`` of every
    sample held by ``on_failure="hold"`` (empty otherwise)."""

    deflection: FloatArray
    deflection_rate: FloatArray
    deflection_acc: FloatArray
    tip_slope: FloatArray
    amplitudes: FloatArray
    amplitude_rates: FloatArray
    amplitude_accs: FloatArray
    tcp: FloatArray
    tcp_rate: FloatArray
    tcp_acc: FloatArray
    platform_rotation: FloatArray
    joints: FloatArray
    iterations: IntArray
    residual: FloatArray
    status: npt.NDArray[np.int8]
    condition: FloatArray
    innovation: FloatArray
    refreshes: IntArray
    held: list[tuple[int, str]]

class LoopSensor:
    """The closed-loop virtual sensor (``flexkin::closed_loop``, docs/design.md §4 "What an encoder
    can actually read", §6).

    In the Delta the elbow turns freely about the bending axis and the platform holds the link's
    tip, so each lower link bends in **pinned-pinned** modes; and a real encoder reads a *joint*
    angle, which also moves with the link's rigid rotation and the platform's tilt. This sensor
    keeps the paper's idea (a few constant mode shapes whose amplitudes the readings fix) but
    closes the kinematic loop exactly: the 18 loop-closure equations of the three arms (position
    and orientation of each link's tip against its platform joint, eq. 41 extended) are solved
    each cycle by Newton's method for every angle the robot does not measure, the mode
    amplitudes and the platform's full pose, tilt included. Rates and accelerations follow from
    the implicit-function theorem with the given reading rates and accelerations (e.g. from
    :class:`Differentiator`).

    Sensing arrangements (what is measured per link, besides the motor angles ``q_a``):

    ============================  ======================================  ========  =========
    arrangement                   measured                                modes     unknowns
    ============================  ======================================  ========  =========
    ``"A"``/``"platform-joint"``  ``platform``: platform-joint angle       1         18
                                  ``φ_i`` about the arm's ``y``
    ``"A'"``/``"A′"``/``"elbow"`` ``elbow``: elbow angle ``q_na,i``        1         18
                                  (mounted near the base)
    ``"B"``/``"platform-and-      ``platform`` ``φ_i`` and ``elbow``      1 or 2    15 (least
    elbow"``                      ``q_na,i``                                        squares), 18
    ``"C"``/``"root-tangent-      ``tip_slope``: the root-tangent-        1         18
    slope"``                      relative tip slope ``θ_i`` (the
                                  paper's idealised input)
    ``"D"``/``"platform-joint-    ``platform`` ``φ_i`` and                1 or 2    15 (least
    and-imu"``                    ``platform_rotation`` ``ρ`` (the                  squares), 18
                                  platform IMU's attitude)
    ``"E"``/``"imu"``             ``platform_rotation`` ``ρ`` only (no     1         18
                                  passive-joint encoder)
    ============================  ======================================  ========  =========

    D and E read the platform's rotation vector ``ρ`` (rad, world frame, as
    ``LoopEstimate["platform_rotation"]``) from an IMU's attitude; its rates are ``ρ̇``, ``ρ̈``,
    not the gyroscope's body rate. Link ``i``'s bending reaches the platform's tilt only as
    ``θ_i sin α_i``, so E (and D's second mode) cannot see it with the TCP in arm ``i``'s vertical
    plane (``α_i = 0``; every arm on the robot's axis): there the cycle raises
    :class:`SingularError` or is flagged ill-conditioned (``status`` 2), never a silent guess,
    and near it the IMU's errors are amplified by ``1/sin α_i``. Both run the dense solver.

    Signs and frames: angles follow the right-hand rule of the frames of :class:`Delta`
    (docs/design.md §3–4); ``φ`` and ``q_na`` are what the reference simulator records as the
    platform-joint and elbow angles about the arm's ``y``, ``θ`` as ``l{i}_tip_slope``.

    The sensor is stateful: each cycle starts Newton's method from the state the last three
    good cycles predict (quadratic extrapolation; the previous solution before there are three;
    the rigid pose of the motor angles on the first cycle, after :meth:`reset`, and when
    re-acquiring after more than 4 failed cycles). A cycle checks itself: readings whose
    innovation exceeds ``innovation_tolerance`` (an encoder fault — stuck, count jump, stale or
    garbage — or a motion the model cannot follow) and solutions further than
    ``jump_tolerance`` from the prediction (another solution branch) are refused; the
    warm-started iteration falls back to full Newton before giving up; a residual at the round-off
    floor (1.1e-13 scaled: 4.5e-14 m for a 0.4 m link, 1.1e-13 rad) is accepted. A failed cycle
    raises; the state stays that of the last successful cycle. ``estimate_run(...,
    on_failure="hold")`` instead holds the last good estimate and marks the sample (``status``
    3, message in ``held``); a later good sample recovers by itself, no :meth:`reset` needed.
    """

    def __init__(
        self,
        arrangement: str,
        modes: int = 1,
        delta: Delta | None = None,
        *,
        link: LinkModel | None = None,
        max_iterations: int | None = None,
        position_tolerance: float | None = None,
        angle_tolerance: float | None = None,
        condition_limit: float | None = None,
        innovation_tolerance: float | None = None,
        jump_tolerance: float | None = None,
    ) -> None:
        """A sensor with the exact pinned-pinned modes of the lower arm, or with the first
        flexible modes of an FEM model of it.

        Args:
            arrangement: ``"A"``/``"platform-joint"``, ``"A'"``/``"A′"``/``"elbow"``,
                ``"B"``/``"platform-and-elbow"``, ``"C"``/``"root-tangent-slope"``,
                ``"D"``/``"platform-joint-and-imu"`` or ``"E"``/``"imu"`` (case-insensitive,
                ``_`` or space allowed).
            modes: modes per link, 1 or 2 (2 only with ``"B"`` and ``"D"``: one tip reading
                cannot see mode 2, which does not turn the tip).
            delta: the robot geometry; default :meth:`Delta.paper`.
            link: an FEM model of the lower arm whose first ``modes`` flexible modes (``ω > 0``;
                rigid modes are skipped), seen from the root tangent and interpolated with its
                Hermite shape functions, replace the exact pinned-pinned ones — any boundary
                conditions, sections and point masses (``flexkin::closed_loop::LinkShape::
                from_modal``). Each mode is scaled to a largest chord-frame deflection of 1 m per
                unit amplitude, positive chord slope at the root, so a ``"pinned-pinned"`` model
                reproduces the default up to discretisation. Its length must equal the geometry's
                lower arm.
            max_iterations: Newton iteration cap of each of the two phases per cycle (warm
                started, then full Newton), >= 1 (default 12).
            position_tolerance: convergence when every length step (TCP, mode amplitudes) is at
                or below this, m, > 0 (default 1e-11) ...
            angle_tolerance: ... and every angle step at or below this, rad, > 0 (default 1e-10).
            condition_limit: ``status`` 2 (ill-conditioned) above this condition estimate, > 0
                (default 1e3; on the paper run A reaches 2.9e3 near t = 4.09 s, B and C stay
                below 60; 1e2 for D and E, which see bending only through the platform's tilt
                ``θ_i sin α_i`` and amplify the IMU's errors by the condition:
                ``flexkin::closed_loop::IMU_CONDITION_LIMIT``).
            innovation_tolerance: readings refused as inconsistent above this innovation
                (scaled max-norm), > 0, ``math.inf`` turns the check off (default 5e-3).
            jump_tolerance: solutions refused as a branch jump further than this from the
                prediction (scaled max-norm), > 0, ``math.inf`` off (default 5e-3).

        Raises:
            InvalidParameterError: unknown arrangement, ``modes`` not 1 or 2, an arrangement
                that cannot determine that many modes, a bad option, a ``link`` whose length is
                not the lower arm's or with fewer than ``modes`` flexible modes.
        """

    @property
    def arrangement(self) -> str:
        """Canonical arrangement name: ``"platform-joint"``, ``"elbow"``, ``"platform-and-elbow"``,
        ``"root-tangent-slope"``, ``"platform-joint-and-imu"`` or ``"imu"``."""
    @property
    def modes(self) -> int:
        """Modes per link ``K``."""
    @property
    def unknowns(self) -> int:
        """Unknowns of the loop-closure system of 18 equations (15 for ``"B"`` and ``"D"`` with
        one mode: solved in the least-squares sense)."""
    @property
    def delta(self) -> Delta:
        """The robot geometry."""
    @property
    def max_iterations(self) -> int:
        """Newton iteration cap per cycle."""
    @property
    def position_tolerance(self) -> float:
        """Newton step tolerance of lengths, m."""
    @property
    def angle_tolerance(self) -> float:
        """Newton step tolerance of angles, rad."""
    @property
    def condition_limit(self) -> float:
        """Condition estimate above which a cycle is flagged ill-conditioned."""
    @property
    def innovation_tolerance(self) -> float:
        """Innovation (scaled max-norm) above which readings are refused."""
    @property
    def jump_tolerance(self) -> float:
        """Distance from the prediction (scaled max-norm) above which a solution is refused."""

    def reset(self) -> None:
        """Forgets the warm start, the prediction history and the last good estimate: the next
        cycle starts from the rigid pose of its motor angles."""

    def estimate(
        self,
        motor: ArrayLike,
        platform: ArrayLike | None = None,
        elbow: ArrayLike | None = None,
        tip_slope: ArrayLike | None = None,
        *,
        platform_rotation: ArrayLike | None = None,
        rates: LoopReadings | None = None,
        accelerations: LoopReadings | None = None,
    ) -> LoopEstimate:
        """One control cycle.

        Args:
            motor: motor angles ``q_a``, rad, shape (3,) (always needed).
            platform: platform-joint angles ``φ_i``, rad, (3,) (needed by A and B).
            elbow: elbow angles ``q_na,i``, rad, (3,) (needed by B).
            tip_slope: root-tangent-relative tip slopes ``θ_i``, rad, (3,) (needed by C).
            platform_rotation: the platform's rotation vector ``ρ`` from the IMU's attitude
                (x, y, z), rad, world frame, (3,) (needed by D and E).
            rates: the readings' rates, rad/s, e.g. ``{"motor": qdot, "platform": phidot}``
                (``"platform_rotation"``: ``ρ̇``); missing ones are zero.
            accelerations: the readings' accelerations, rad/s², likewise.

        Readings the arrangement does not use may be given; they are validated and ignored.

        Returns:
            :class:`LoopEstimate`.

        Raises:
            InvalidParameterError: a reading the arrangement needs is missing (the message names
                it), or a bad ``rates`` / ``accelerations`` key.
            ShapeError, DtypeError, NonFiniteError: a bad array (the message names it).
            ConvergenceError: Newton's method did not converge (a reading no robot of this model
                can produce, or a jump the warm start cannot follow), the readings are
                inconsistent with the predicted state (the message names the channel that best
                explains it), or the solution jumped to another branch.
            SingularError: the linearised loop closure is singular here.
            UnreachableError: the rigid start pose of the motor angles does not exist.
        """

    def estimate_run(
        self,
        motor: ArrayLike,
        platform: ArrayLike | None = None,
        elbow: ArrayLike | None = None,
        tip_slope: ArrayLike | None = None,
        *,
        platform_rotation: ArrayLike | None = None,
        rates: LoopReadings | None = None,
        accelerations: LoopReadings | None = None,
        on_failure: str = "raise",
    ) -> LoopRun:
        """A whole run: :meth:`estimate` for samples ``0..n`` in order, the warm start carried
        from sample to sample (starting from the sensor's current state, which is left at the
        last sample's), GIL released. Bit for bit equal to the loop of :meth:`estimate` calls.

        Args: as for :meth:`estimate`, each array of shape (n, 3) (samples × links), one common
        ``n`` (that of ``motor``); ``on_failure``: ``"raise"`` (stop at the first failed cycle)
        or ``"hold"`` (a controller's contract: a failed cycle gives the last good estimate with
        ``status`` 3 and its message in ``held``; never a NaN; a NaN or infinite reading is then
        that sample's failure, not a refusal of the run; only a failure before any good cycle
        raises).

        Returns:
            :class:`LoopRun`.

        Raises:
            As :meth:`estimate`; a non-finite value's message names the argument, the sample and
            the link; a failing cycle's message names the sample, and the sensor then keeps the
            state of the last successful sample.
        """

class ImuReadings(TypedDict):
    """What :func:`imu_readings` returns: the platform-rotation readings of
    :meth:`LoopSensor.estimate_run` for arrangements D and E, each (n, 3) (x, y, z), world frame:
    ``rotation`` ``ρ`` (rad), ``rotation_rate`` ``ρ̇`` (rad/s), ``rotation_acc`` ``ρ̈`` (rad/s²)."""

    rotation: FloatArray
    rotation_rate: FloatArray
    rotation_acc: FloatArray

def imu_readings(
    omega: ArrayLike,
    sample_rate: float,
    *,
    initial: ArrayLike | None = None,
    bias: ArrayLike | None = None,
) -> ImuReadings:
    """The platform IMU's gyro samples as the closed-loop sensor's platform-rotation readings
    (``flexkin::imu::ImuChannel``, docs/design.md §6 "Platform IMU").

    The attitude is integrated sample by sample from ``initial`` (trapezoid rule with the
    coning term, second order), the gyro's ``bias`` removed; the body rate is turned into the
    rotation vector's rate ``ρ̇ = J_r(ρ)⁻¹ ω_b``, and the body angular acceleration from the
    endpoint difference of the last three rates (no delay; 2.7 % low at 50 Hz and 1 kHz) into
    ``ρ̈``. Integration drifts: a residual bias ``δb`` adds ``δb·t``, white noise of density
    ``N`` a random walk ``N √t`` — calibrate the bias at standstill (the mean of the gyro
    samples at rest) and restart at each standstill.

    Args:
        omega: gyro samples, the platform's angular velocity in its own frame (what the
            simulator records as ``imu_gyro_x|y|z``), rad/s, shape (n, 3), finite.
        sample_rate: Hz, > 0.
        initial: the platform's rotation vector at the first sample, rad, (3,), ``|initial| <
            3`` (default zero: the rigid start).
        bias: the gyro bias to remove, rad/s, (3,) (default zero).

    Returns:
        :class:`ImuReadings`, each (n, 3), the first sample at ``initial``.

    Raises:
        ShapeError, DtypeError, NonFiniteError: a bad array (named).
        InvalidParameterError: ``sample_rate`` not > 0, or an attitude (``initial`` included)
            beyond 3 rad.
    """

def required_resolution(
    gain: float,
    differentiator: Differentiator | ModalObserver,
    *,
    deflection: float | None = None,
    rate: float | None = None,
    acceleration: float | None = None,
    criterion: str = "rms",
) -> Resolution:
    """Encoder resolution at which quantisation alone keeps the virtual sensor's tip deflection
    (m), its rate (m/s) and acceleration (m/s²) within the given accuracies
    (``flexkin::encoder::required_resolution``, the paper's open question):
    ``q_max = min over the given accuracies of tol / (|gain| · noise_gain · κ)`` with
    ``κ = 1/√12`` for ``criterion="rms"`` (white quantisation error) or ``1/2`` for
    ``"worst-case"``, ``noise_gain`` from ``differentiator.noise_gains(criterion)``. The
    differentiator's bias (its frequency response on the signal) is not included: check it with
    ``response_error``.

    Args:
        gain: the sensor's tip-deflection gain in m/rad (e.g. ``VirtualSensor(...).tip_gains[0]``),
            finite, non-zero (its sign is ignored).
        differentiator: the :class:`Differentiator` or :class:`ModalObserver` that will turn the
            counts into rates and accelerations (its quantum is not used, only its weights).
        deflection, rate, acceleration: the accuracies, > 0; at least one.
        criterion: ``"rms"`` or ``"worst-case"``.

    Raises:
        InvalidParameterError: no accuracy given, a non-positive or non-finite accuracy or gain,
            an unknown criterion, another object as ``differentiator``, or a requirement beyond
            62 bits per revolution.
    """

def sim_preset_json(name: str) -> str:
    """A preset simulator config as JSON text (private; use :func:`flexkin.preset`)."""

def sim_validate(kind: str, text: str) -> str:
    """Parses (``kind`` "json" or "toml") and validates a config; returns normalised JSON
    (private; use :func:`flexkin.validate_config`)."""

def estimate_log_run(
    robot: str,
    log: str,
    units: str = "counts",
    max_joint_speed: float = 100.0,
    time_tolerance: float = 0.05,
) -> tuple[list[str], FloatArray, str]:
    """Runs an encoder log through a robot file's sensor; returns (column names, data
    (estimates, columns), metadata JSON) (private; use :func:`flexkin.estimate_log`)."""

def sim_run(
    kind: str, text: str, progress: Callable[[float, float], object] | None = None
) -> tuple[list[str], FloatArray, str]:
    """Runs a config; returns (column names, data (samples, columns), metadata JSON) (private;
    use :func:`flexkin.simulate`)."""

def sweep_point(
    kind: str,
    text: str,
    sensor: str,
    counts_per_rev: int | None = None,
    record: bool = False,
    real_time: bool = False,
) -> tuple[list[tuple[str, float]], tuple[list[str], FloatArray, str] | None]:
    """Simulates a Delta config and evaluates one sensor on its record, GIL released; returns
    the metrics as (name, value) pairs and, if `record`, the record as :func:`sim_run` returns it
    (private; use :func:`flexkin.sweep` or :func:`flexkin.sweep_point`)."""

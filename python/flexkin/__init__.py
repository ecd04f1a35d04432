"""flexkin: kinematic virtual sensor for flexible links of parallel robots.

Python front of a Rust library implementing (and extending) Bengoa et al., "Virtual Sensor for
Kinematic Estimation of Flexible Links in Parallel Robots", Sensors 2017, 17, 1934.

Units are SI throughout (m, rad, s, kg, N). Array arguments must be float64 numpy arrays (other
dtypes raise :class:`DtypeError`; Python numbers and sequences are converted); results are new
float64 arrays. Every error derives from :class:`FlexkinError`; those caused by a bad argument
also derive from ``ValueError``. See ``flexkin/_native.pyi`` for units, frames and shapes of
each function.
"""

from flexkin._native import (
    ConvergenceError,
    Delta,
    Differentiator,
    DtypeError,
    Encoder,
    FlexkinError,
    InvalidParameterError,
    LinkModel,
    LoopSensor,
    ModalObserver,
    ModeObserver,
    NonFiniteError,
    ShapeError,
    SimulationError,
    SingularError,
    UnreachableError,
    VirtualSensor,
    __version__,
    imu_readings,
    required_resolution,
)
from flexkin._errors import _install_argument_names
from flexkin._estimate import estimate_log
from flexkin._record import Record, load_run
from flexkin._sim import preset, simulate, validate_config
from flexkin._sweep import sweep, sweep_point

_install_argument_names()

__all__ = [
    "ConvergenceError",
    "Delta",
    "Differentiator",
    "DtypeError",
    "Encoder",
    "FlexkinError",
    "InvalidParameterError",
    "LinkModel",
    "LoopSensor",
    "ModalObserver",
    "ModeObserver",
    "NonFiniteError",
    "Record",
    "ShapeError",
    "SimulationError",
    "SingularError",
    "UnreachableError",
    "VirtualSensor",
    "__version__",
    "estimate_log",
    "imu_readings",
    "load_run",
    "preset",
    "required_resolution",
    "simulate",
    "sweep",
    "sweep_point",
    "validate_config",
]

"""flexkin: kinematic virtual sensor for flexible links of parallel robots.

Python front of a Rust library implementing (and extending) Bengoa et al., "Virtual Sensor for
Kinematic Estimation of Flexible Links in Parallel Robots", Sensors 2017, 17, 1934.
Units are SI throughout (m, rad, s, kg, N); arrays are float64 numpy arrays.
"""

from flexkin._native import __version__

__all__ = ["__version__"]

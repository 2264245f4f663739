"""Environment models: WGS-84 Earth and rotation, J2 gravity, U.S. Standard Atmosphere 1976,
tabulated wind. Every per-step function is a compiled ``delta_sim._jit.kernel`` over scalars (SI)."""

from delta_sim.environment.atmosphere import us76, us76_array
from delta_sim.environment.earth import (
    GM_EARTH,
    J2_EARTH,
    OMEGA_EARTH,
    WGS84_A,
    WGS84_F,
    ecef_to_geodetic,
    geodetic_to_ecef,
    ned_to_ecef_dcm,
)
from delta_sim.environment.gravity import gravity_j2
from delta_sim.environment.wind import make_wind_table, wind_en

__all__ = [
    "GM_EARTH", "J2_EARTH", "OMEGA_EARTH", "WGS84_A", "WGS84_F",
    "ecef_to_geodetic", "geodetic_to_ecef", "ned_to_ecef_dcm", "gravity_j2",
    "us76", "us76_array", "wind_en", "make_wind_table",
]

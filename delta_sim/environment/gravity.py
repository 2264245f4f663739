"""Gravitational acceleration of an oblate Earth (point mass + J2 zonal harmonic).

The potential U = (GM / r) [1 - J2 (Re / r)^2 P2(z / r)], P2(s) = (3 s^2 - 1) / 2, has the
gradient (e.g. Vallado, "Fundamentals of Astrodynamics and Applications", 4th ed., Eq. 8-34;
Tewari, "Atmospheric and Space Flight Dynamics", Eq. 3.82)

    g_x = -(GM x / r^3) [1 + 1.5 J2 (Re/r)^2 (1 - 5 z^2/r^2)]
    g_y = -(GM y / r^3) [1 + 1.5 J2 (Re/r)^2 (1 - 5 z^2/r^2)]
    g_z = -(GM z / r^3) [1 + 1.5 J2 (Re/r)^2 (3 - 5 z^2/r^2)]

with z along the rotation (symmetry) axis. Because the field is axially symmetric, the
same formula holds in ECI axes (sharing z with ECEF) and in ECEF axes. No centrifugal term:
this is gravitation, not the "gravity" felt on the rotating Earth.
"""

from __future__ import annotations

import math

from delta_sim._jit import kernel


@kernel
def gravity_j2(x, y, z, gm, j2, re):
    """Gravitational acceleration (gx, gy, gz), m/s^2, at (x, y, z) m in an Earth-centred
    frame whose z axis is the Earth's spin axis.

    gm: gravitational parameter, m^3/s^2; j2: second zonal harmonic (dimensionless);
    re: reference (equatorial) radius of the harmonic, m. Formula: module docstring.
    At r = 0 the result is non-finite (a programming error upstream, reported as data by
    the propagators' finite-state checks).
    """
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    k = 1.5 * j2 * re * re / r2
    zr2 = z * z / r2
    c = -gm / (r2 * r)
    fxy = c * (1.0 + k * (1.0 - 5.0 * zr2))
    return fxy * x, fxy * y, c * (1.0 + k * (3.0 - 5.0 * zr2)) * z

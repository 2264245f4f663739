"""Tabulated horizontal wind profiles (east / north components versus altitude).

The compiled lookup :func:`wind_en` interpolates linearly between table rows and holds the
end values beyond the table. :func:`make_wind_table` validates user tables once, in
Python, so that the hot loop never checks.
"""

from __future__ import annotations

import numpy as np

from delta_sim._jit import kernel
from delta_sim.errors import InputError


@kernel
def wind_en(alt_m, table_alt_m, table_east_m_s, table_north_m_s):
    """Wind (east_m_s, north_m_s) at altitude alt_m by linear interpolation.

    The table arrays are float arrays of equal length >= 1, ``table_alt_m`` strictly
    increasing (build them with :func:`make_wind_table`). Below the first row and above the
    last the wind is the end row's value (constant extension). A NaN altitude gives NaN.
    """
    n = table_alt_m.shape[0]
    if alt_m != alt_m:
        return np.nan, np.nan
    if alt_m <= table_alt_m[0]:
        return table_east_m_s[0], table_north_m_s[0]
    if alt_m >= table_alt_m[n - 1]:
        return table_east_m_s[n - 1], table_north_m_s[n - 1]
    # table_alt_m[i - 1] <= alt_m < table_alt_m[i]
    i = np.searchsorted(table_alt_m, alt_m, side="right")
    w = (alt_m - table_alt_m[i - 1]) / (table_alt_m[i] - table_alt_m[i - 1])
    east = table_east_m_s[i - 1] + w * (table_east_m_s[i] - table_east_m_s[i - 1])
    north = table_north_m_s[i - 1] + w * (table_north_m_s[i] - table_north_m_s[i - 1])
    return east, north


def make_wind_table(alt_m, east_m_s, north_m_s, field: str = "wind"):
    """Validated ``(alt_m, east_m_s, north_m_s)`` float64 arrays for :func:`wind_en`.

    Raises :class:`~delta_sim.errors.InputError` naming ``field`` unless the three are
    finite 1-D sequences of one length >= 1 with strictly increasing altitudes.
    """
    arrays = []
    for name, v in (("alt_m", alt_m), ("east_m_s", east_m_s), ("north_m_s", north_m_s)):
        a = np.ascontiguousarray(np.asarray(v, dtype=np.float64))
        if a.ndim != 1 or a.size < 1:
            raise InputError(f"{field}.{name}", f"must be a 1-D list of at least one value, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{field}.{name}", "must be finite numbers")
        arrays.append(a)
    if not (arrays[0].size == arrays[1].size == arrays[2].size):
        raise InputError(field, f"alt_m, east_m_s and north_m_s must have one length, got "
                                f"{arrays[0].size}, {arrays[1].size}, {arrays[2].size}")
    if np.any(np.diff(arrays[0]) <= 0.0):
        raise InputError(f"{field}.alt_m", "altitudes must be strictly increasing (m)")
    return arrays[0], arrays[1], arrays[2]

"""Modal tables of a vehicle's shaped tanks: what the compiled flight core interpolates.

A tank with a ``shape`` block (domed or spherical, docs/vehicle.md) is solved once per shape
with the potential-flow eigenproblem (:mod:`delta_sim.slosh.eigen`, docs/models.md "Real tank
shapes") at :data:`N_ROWS` fill levels from nearly empty to nearly full, and the flight
interpolates the table linearly in the liquid volume
(:func:`delta_sim.vehicle.mass_properties.tank_fill_shaped`). The rows are the columns of
:data:`delta_sim.kernel_interface.SHAPE_TABLE`.

Cost. The eigenproblem is scale-free (lengths scale with R, volumes with R^3, the pendulum
length with R, the dimensionless fractions and the damping factor not at all), so one table
is solved at R = 1 for each dimensionless shape (bulkheads, dome ratios, barrel length / R)
and scaled to the tank's radius. About 0.1 s per row on the 2-core box: :data:`N_ROWS` = 41
rows cost 2-4 s per distinct shape, so a solved table is kept (:func:`unit_table`):

1. for the process (a memo);
2. **vendored**: the tables of the shapes the bundled vehicles (``vehicles/*.yaml``) use are
   shipped as package data in ``delta_sim/data/tank_tables/`` (written by
   ``tools/vendor_tank_tables.py``);
3. **on disk**, for any other shape: the user's store of :mod:`delta_sim.disk_cache`
   (``$DELTA_SIM_CACHE_DIR``, ``tank_tables/``), written atomically after a solve, so a shape
   is solved once per machine, not once per process (a campaign's workers read the table its
   parent solved when it checked the campaign against the nominal flight).

An entry is named by :func:`table_key`, the SHA-256 of the dimensionless shape and of the
solver's settings (:func:`solver_settings`: rows, fill range, mesh resolution, modes, and a
fingerprint of the source of the code that computes a table), and it repeats both; an entry
whose key, shape, settings or rows do not check (another solver version, a damaged or
truncated file) is ignored and the table solved afresh -- a stale table is never used and a
bad file is never an error. The versions of numpy and scipy are recorded in an entry but are
not part of its key: they can move the eigenvalues at round-off only (shift-invert ARPACK
converges to machine precision; a re-solve on the development box is bit-identical, the test
allows 1e-10), and keying on them would make every vendored table miss on any other
installation.

The damping factor is ``sqrt(omega_deep / omega) W / W_deep`` (the Stokes-layer dissipation
of the mode on the wetted wall relative to the deep flat cylinder's, which Eq 28 measures;
:func:`delta_sim.slosh.damping.shape_smooth_wall_damping`): a ratio independent of g and R.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from delta_sim import disk_cache
from delta_sim.kernel_interface import (
    SHAPE_TABLE, ST_CM_H, ST_DAMP_FACTOR, ST_FILL, ST_INERTIA_PER_KG, ST_LENGTH, ST_MASS_H,
    ST_MASS_VOL, ST_SURFACE_R, ST_VOLUME,
)
from delta_sim.slosh.damping import deep_cylinder_wall_dissipation
from delta_sim.slosh.modal import EPSILON_1
from delta_sim.slosh.shapes import TankShape, tank_shape

#: fill levels of a flight table (Chebyshev-clustered toward empty and full)
N_ROWS = 41
#: lowest and highest tabulated fill, fractions of the tank height (below and above, the end
#: rows are held: the residual of a drained tank sits in its bottom dome above 0.5 %)
FILL_LO = 0.005
FILL_HI = 0.995
#: mesh resolution of the table's solves (elements across the free surface; eigen's default,
#: the converged one of docs/models.md)
RESOLUTION = 16
#: the vendored tables (package data)
VENDORED_DIR = Path(__file__).resolve().parent.parent / "data" / "tank_tables"
#: the entries' folder in the user's store (delta_sim.disk_cache)
CACHE_KIND = "tank_tables"


def shape_of(tank) -> TankShape | None:
    """The :class:`~delta_sim.slosh.shapes.TankShape` of a vehicle-file tank, or None for the
    default flat-bottomed cylinder (closed forms, Eqs 1-6)."""
    sp = tank.shape
    if sp is None:
        return None
    if sp.kind == "spherical":
        return tank_shape("spherical", radius_m=tank.radius_m)
    s = tank_shape("cylinder", radius_m=tank.radius_m, barrel_length_m=tank.barrel_length_m,
                   bottom=sp.bottom, top=sp.top, dome_ratio=sp.dome_ratio, top_dome_ratio=sp.top_dome_ratio)
    return None if s.is_flat_cylinder else s


def _key(shape: TankShape) -> tuple:
    R = shape.radius_m
    lb = None if shape.barrel_length_m is None else round(shape.barrel_length_m / R, 12)
    return (shape.kind, shape.bottom, shape.top, round(shape.bottom_depth_m / R, 12),
            round(shape.top_depth_m / R, 12), lb)


def solve_unit_table(key: tuple, n_rows: int) -> np.ndarray:
    """The table of the shape ``key`` (:func:`_key`) at R = 1, solved afresh (no cache):
    :data:`N_ROWS` Chebyshev-clustered fills, the first mode of each (module docstring)."""
    from delta_sim.slosh.eigen import solve_modes

    kind, bottom, top, kb, kt, lb = key
    if kind == "spherical":
        shape = tank_shape("spherical", radius_m=1.0)
    else:
        shape = TankShape(1.0, lb, bottom, top, kb, kt, kind="cylinder")
    top_h = shape.height_m
    x = 0.5 * (1.0 - np.cos(np.pi * np.arange(n_rows) / (n_rows - 1)))
    fills = (FILL_LO + (FILL_HI - FILL_LO) * x) * top_h
    w_deep = deep_cylinder_wall_dissipation(1.0, EPSILON_1)
    om_deep = math.sqrt(EPSILON_1)
    t = np.zeros((n_rows, SHAPE_TABLE.size))
    for i, h in enumerate(fills):
        sm = solve_modes(shape, float(h), 1.0, n_modes=1, resolution=RESOLUTION)
        m = sm.modes[0]
        t[i, ST_VOLUME] = sm.liquid_volume_m3
        t[i, ST_FILL] = sm.fill_height_m
        t[i, ST_SURFACE_R] = sm.surface_radius_m
        t[i, ST_MASS_VOL] = m.mass_fraction * sm.liquid_volume_m3
        t[i, ST_MASS_H] = m.mass_height_m
        t[i, ST_LENGTH] = m.L_m
        t[i, ST_CM_H] = sm.cm_height_m
        t[i, ST_INERTIA_PER_KG] = _pitch_inertia_per_kg(shape, float(h))
        omega = math.sqrt(1.0 / m.L_m)
        t[i, ST_DAMP_FACTOR] = math.sqrt(om_deep / omega) * m.wall_dissipation / w_deep
    return t


_code_hash: str | None = None


def solver_code_fingerprint() -> str:
    """SHA-256 of the source of the code a table is computed by: ``slosh/eigen.py`` and
    ``slosh/shapes.py`` whole, :func:`solve_unit_table`, :func:`_pitch_inertia_per_kg`,
    ``damping.deep_cylinder_wall_dissipation``, the value of ``EPSILON_1`` and the table's
    columns (line endings normalised); computed once per process, without importing scipy.
    An installation without the source files (compiled only) gets ``""``: every table is then
    solved, none read or stored."""
    global _code_hash
    if _code_hash is None:
        from delta_sim.slosh import damping

        slosh = Path(__file__).resolve().parent.parent / "slosh"
        h = hashlib.sha256()
        try:
            for name in ("eigen.py", "shapes.py"):
                h.update(name.encode() + b"\0" + (slosh / name).read_bytes().replace(b"\r\n", b"\n") + b"\0")
            for fn in _SOLVER_FUNCTIONS + (damping.deep_cylinder_wall_dissipation,):
                h.update(inspect.getsource(fn).replace("\r\n", "\n").encode() + b"\0")
        except (OSError, TypeError):
            _code_hash = ""
            return _code_hash
        h.update(f"{EPSILON_1!r}\0{','.join(SHAPE_TABLE.names())}".encode())
        _code_hash = h.hexdigest()
    return _code_hash


def shape_record(key: tuple) -> dict:
    """The dimensionless shape ``key`` (:func:`_key`) as the mapping an entry stores."""
    kind, bottom, top, kb, kt, lb = key
    return {"kind": kind, "bottom": bottom, "top": top, "bottom_depth_over_R": kb,
            "top_depth_over_R": kt, "barrel_length_over_R": lb}


def solver_settings(n_rows: int) -> dict:
    """Everything besides the shape that a table depends on (module docstring)."""
    return {"n_rows": int(n_rows), "fill_lo": FILL_LO, "fill_hi": FILL_HI, "resolution": RESOLUTION,
            "n_modes": 1, "code": solver_code_fingerprint()}


def table_key(key: tuple, n_rows: int) -> str:
    """The entry name of a table: SHA-256 of its shape and solver settings as canonical JSON."""
    blob = json.dumps({"shape": shape_record(key), "solver": solver_settings(n_rows)},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


def table_entry(key: tuple, n_rows: int, table: np.ndarray) -> dict:
    """The stored form of a table (its shape and settings repeated, the rows as floats)."""
    from importlib import metadata

    def version(lib):
        try:
            return metadata.version(lib)
        except metadata.PackageNotFoundError:
            return "absent"

    return {"shape": shape_record(key), "solver": solver_settings(n_rows), "columns": list(SHAPE_TABLE.names()),
            "rows": [[float(v) for v in row] for row in np.asarray(table)],
            "computed_with": {lib: version(lib) for lib in ("numpy", "scipy")}}


def table_from_entry(value, key: tuple, n_rows: int) -> np.ndarray | None:
    """The table an entry holds if it is the one of ``key`` and these settings and its rows
    are sound (the right size, finite, volume and fill strictly increasing, lengths
    positive); else None."""
    try:
        if (value["shape"] != shape_record(key) or value["solver"] != solver_settings(n_rows)
                or value["columns"] != list(SHAPE_TABLE.names())):
            return None
        t = np.array(value["rows"], dtype=float)
    except (KeyError, TypeError, ValueError):
        return None
    if t.shape != (int(n_rows), SHAPE_TABLE.size) or not np.all(np.isfinite(t)):
        return None
    if np.any(np.diff(t[:, ST_VOLUME]) <= 0) or np.any(np.diff(t[:, ST_FILL]) <= 0) or np.any(t[:, ST_LENGTH] <= 0):
        return None
    return t


@lru_cache(maxsize=64)
def unit_table(key: tuple, n_rows: int) -> np.ndarray:
    """The table of the shape ``key`` at R = 1 (read-only): the process memo, then the
    vendored table, then the user's store, else solved and stored (module docstring)."""
    t = None
    if solver_code_fingerprint():  # (empty: no source to fingerprint; nothing stored is trusted)
        k = table_key(key, n_rows)
        t = table_from_entry(disk_cache.read_entry(VENDORED_DIR / f"{k}.json", k), key, n_rows)
        if t is None:
            t = table_from_entry(disk_cache.load(CACHE_KIND, k), key, n_rows)
    if t is None:
        t = solve_unit_table(key, n_rows)
        if solver_code_fingerprint():
            disk_cache.store(CACHE_KIND, k, table_entry(key, n_rows, t))
    t.setflags(write=False)
    return t


def _pitch_inertia_per_kg(shape: TankShape, h: float, n: int = 4001) -> float:
    """The liquid's pitch inertia about its own centre of mass per kg, m^2: the solid of
    revolution of the wetted profile, ``int pi r^2 (r^2/4 + (z - z_c)^2) dz / V`` (Simpson
    on ``n`` points; the flat cylinder gives ``(3 a^2 + h^2) / 12``)."""
    z = np.linspace(0.0, h, n)
    r2 = np.asarray(shape.wall_radius(z), float) ** 2
    wts = np.ones(n)
    wts[1:-1:2] = 4.0
    wts[2:-1:2] = 2.0
    wts *= (h / (n - 1)) / 3.0
    vol = np.sum(wts * r2)
    zc = np.sum(wts * r2 * z) / vol
    return float(np.sum(wts * r2 * (0.25 * r2 + (z - zc) ** 2)) / vol)


#: the table builder's own functions (the objects, as defined here: a test that replaces the
#: module's name keeps the fingerprint)
_SOLVER_FUNCTIONS = (solve_unit_table, _pitch_inertia_per_kg)


def flight_table(shape: TankShape, n_rows: int = N_ROWS) -> np.ndarray:
    """The SHAPE_TABLE rows of ``shape`` (a copy, scaled from the memoised R = 1 table)."""
    R = shape.radius_m
    t = np.array(unit_table(_key(shape), int(n_rows)))
    t[:, ST_VOLUME] *= R ** 3
    t[:, ST_MASS_VOL] *= R ** 3
    for c in (ST_FILL, ST_SURFACE_R, ST_MASS_H, ST_LENGTH, ST_CM_H):
        t[:, c] *= R
    t[:, ST_INERTIA_PER_KG] *= R * R
    return t


def barrel_fill_range(shape: TankShape) -> tuple[float, float]:
    """Fill heights (from the lowest point) between which the free surface is in the barrel;
    a sphere has none (an empty range)."""
    if shape.kind == "spherical":
        return math.inf, -math.inf
    return shape.barrel_start_m, shape.barrel_end_m


def tank_table(tank) -> np.ndarray | None:
    """The flight table of a vehicle-file tank (:func:`flight_table`), or None for the flat
    cylinder (closed forms)."""
    shp = shape_of(tank)
    return None if shp is None else flight_table(shp)


def fill_of(tank, liquid_kg: float, mass_scale: float = 1.0, sloshing: bool = True, *, table=False) -> dict:
    """The fill and mode-1 analog of a vehicle-file tank, as the flight computes it (the
    compiled kernels: :func:`~delta_sim.vehicle.mass_properties.tank_fill` for a flat cylinder,
    :func:`~delta_sim.vehicle.mass_properties.tank_fill_shaped` with the table otherwise).

    A dict with the keys of :func:`~delta_sim.vehicle.mass_properties.tank_fill_py` plus
    ``pendulum_length_m`` (None for the flat cylinder, whose frequency is Eq 1),
    ``surface_radius_m`` and ``damping_factor`` (1 for the flat cylinder). ``table``: the
    tank's :func:`tank_table`, when the caller evaluates many fills of one tank (it is built
    here otherwise: a copy and a scaling of the memoised unit table per call)."""
    from delta_sim.vehicle.mass_properties import tank_fill_py, tank_fill_shaped

    t = tank_table(tank) if table is False else table
    if t is None:
        d = tank_fill_py(tank.radius_m, tank.bottom_x_m, tank.density_kg_m3, liquid_kg, mass_scale, sloshing)
        d.update(pendulum_length_m=None, surface_radius_m=float(tank.radius_m), damping_factor=1.0)
        return d
    h, ms, xs, m0, x0, i0, ln, sr, df = tank_fill_shaped(t, t.shape[0], float(tank.bottom_x_m),
                                                       float(tank.density_kg_m3), float(liquid_kg),
                                                       float(mass_scale), bool(sloshing))
    return {"fill_height_m": h, "slosh_mass_kg": ms, "slosh_x_m": xs, "fixed_mass_kg": m0,
            "fixed_x_m": x0, "fixed_inertia_pitch_kg_m2": i0, "tanh_eps_h_a": None,
            "pendulum_length_m": ln, "surface_radius_m": sr, "damping_factor": df}


def frequency_of(tank, fill: dict, gbar_m_s2: float) -> float:
    """Mode-1 slosh frequency (rad/s) of a :func:`fill_of` result at axial acceleration gbar,
    as the flight computes it (Eq 1 for the flat cylinder, sqrt(gbar / L) from the table)."""
    from delta_sim.vehicle.mass_properties import GBAR_MIN, slosh_frequency

    if fill["pendulum_length_m"] is None:
        return slosh_frequency(tank.radius_m, fill["tanh_eps_h_a"], gbar_m_s2, tank.frequency_scale)
    return tank.frequency_scale * math.sqrt(max(gbar_m_s2, GBAR_MIN) / fill["pendulum_length_m"])

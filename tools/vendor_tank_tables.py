"""Vendor the modal tables of the bundled vehicles' shaped tanks into the package.

    .venv/bin/python tools/vendor_tank_tables.py            # (re)write delta_sim/data/tank_tables/
    .venv/bin/python tools/vendor_tank_tables.py --check    # exit 1 if one is missing or stale

Every tank with a ``shape`` block in ``vehicles/*.yaml`` is reduced to its dimensionless
shape (``delta_sim.vehicle.tank_tables``: one table per shape at R = 1, scaled to the tank's
radius in flight); each distinct shape is solved afresh (no cache) at the flight's settings
(:data:`~delta_sim.vehicle.tank_tables.N_ROWS` rows, mesh resolution
:data:`~delta_sim.vehicle.tank_tables.RESOLUTION`) and written, atomically, as
``delta_sim/data/tank_tables/<key>.json``, the key being the SHA-256 of the shape and the
solver's settings and code fingerprint (``tank_tables.table_key``). Tables no bundled vehicle
uses are removed. Run it after editing the solver (``slosh/eigen.py``, ``slosh/shapes.py``,
the table builder) or a bundled vehicle's tank shape: ``tests/test_tank_table_cache.py``
fails until the vendored tables are current. About 2-4 s per shape on the 2-core box.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from delta_sim import disk_cache
from delta_sim.vehicle import tank_tables as tt
from delta_sim.vehicle.loader import load_vehicle

ROOT = Path(__file__).resolve().parent.parent


def bundled_shape_keys(vehicle_dir: Path = ROOT / "vehicles") -> dict[tuple, list[str]]:
    """The dimensionless shape keys of every shaped tank of the bundled vehicles, with the
    ``file:tank`` names using each."""
    keys: dict[tuple, list[str]] = {}
    for path in sorted(vehicle_dir.glob("*.yaml")):
        v = load_vehicle(str(path))
        m = v.model
        tanks = m.tanks if m.stages is None else {n: t for st in m.stages for n, t in st.tanks.items()}
        for name, tank in tanks.items():
            shape = tt.shape_of(tank)
            if shape is not None:
                keys.setdefault(tt._key(shape), []).append(f"{path.name}:{name}")
    return keys


def main(argv: list[str]) -> int:
    check = "--check" in argv
    keys = bundled_shape_keys()
    wanted = {tt.table_key(k, tt.N_ROWS): k for k in keys}
    bad = 0
    for k, key in wanted.items():
        path = tt.VENDORED_DIR / f"{k}.json"
        current = tt.table_from_entry(disk_cache.read_entry(path, k), key, tt.N_ROWS) is not None
        if check:
            if not current:
                print(f"missing or stale: {path.name} ({', '.join(keys[key])})")
                bad += 1
            continue
        t0 = time.perf_counter()
        table = tt.solve_unit_table(key, tt.N_ROWS)
        if not disk_cache.write_entry(path, k, tt.table_entry(key, tt.N_ROWS, table)):
            print(f"could not write {path}", file=sys.stderr)
            return 1
        path.chmod(0o644)  # package data, readable by all (whatever the umask)
        print(f"{path.name}: {tt.shape_record(key)} for {', '.join(keys[key])} "
              f"({time.perf_counter() - t0:.1f} s)")
    for old in sorted(tt.VENDORED_DIR.glob("*.json")):
        if old.stem not in wanted:
            if check:
                print(f"unused: {old.name}")
                bad += 1
            else:
                old.unlink()
                print(f"removed unused {old.name}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

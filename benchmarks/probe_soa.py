"""Feasibility probe (not a test): what a structure-of-arrays batch would buy (issue 15,
targets 1-2).

    python benchmarks/probe_soa.py [--reps 2000000]

The flight core advances a batch one member at a time, each member's state in its own row
(array of structures), so every instruction works on one flight. This probe calls three of
the core's own kernels, unchanged, over N members in two layouts:

* ``aos``: member i's inputs in row i (the propagator's layout);
* ``soa``: input k of every member in row k (structure of arrays), the loop over members
  innermost, so that LLVM can vectorise it (4 doubles per AVX2 instruction).

It checks that both give the same values, bit for bit, and prints ns per member-evaluation
and their ratio, for N = 1, 8, 16, 32, 64. The kernels are:

* ``slosh_accel``: Bauer with split damping, divisions only;
* ``geodetic_fast``: square roots and divisions;
* ``us76``: a layer search and libm's ``log``/``exp``, which stay scalar (no SVML here);
* ``eq21``: the RHS's Eq 21 block, two Bauer tanks' ``tank_forcing`` and ``tank_coupling_add``
  and ``solve6_coupled``, one member at a time against blocks of LANES members (N = 16, 32,
  64), with the sums in a flat scratch.

A loop that is fed back into itself stands in for the RK4 stages' dependence. Results are in
docs/vehicle.md section 8, "What a structure-of-arrays batch would buy" and, for ``eq21``,
the tenth pass.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from delta_sim._jit import kernel  # noqa: E402
from delta_sim.dynamics.vehicle_rhs import (  # noqa: E402
    geodetic_fast, solve6_coupled, tank_coupling_add, tank_forcing)
from delta_sim.environment.atmosphere import us76  # noqa: E402
from delta_sim.slosh.models import BAUER, slosh_accel  # noqa: E402


@kernel(refcount=False)
def slosh_aos(S, O, reps):
    n = S.shape[0]
    for _ in range(reps):
        for i in range(n):
            O[i, 0], O[i, 1] = slosh_accel(BAUER, S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4], S[i, 5],
                                           S[i, 6], S[i, 7], S[i, 8], S[i, 9], S[i, 10], S[i, 11])
        for i in range(n):
            S[i, 0] += 1e-12 * O[i, 0]


@kernel(refcount=False)
def slosh_soa(S, O, reps):
    n = S.shape[1]
    for _ in range(reps):
        for i in range(n):
            O[0, i], O[1, i] = slosh_accel(BAUER, S[0, i], S[1, i], S[2, i], S[3, i], S[4, i], S[5, i],
                                           S[6, i], S[7, i], S[8, i], S[9, i], S[10, i], S[11, i])
        for i in range(n):
            S[0, i] += 1e-12 * O[0, i]


@kernel(refcount=False)
def geodetic_aos(S, O, reps):
    n = S.shape[0]
    for _ in range(reps):
        for i in range(n):
            O[i, 0], O[i, 1], O[i, 2] = geodetic_fast(S[i, 0], S[i, 1], S[i, 2])
        for i in range(n):
            S[i, 0] += 1e-9 * O[i, 2]


@kernel(refcount=False)
def geodetic_soa(S, O, reps):
    n = S.shape[1]
    for _ in range(reps):
        for i in range(n):
            O[0, i], O[1, i], O[2, i] = geodetic_fast(S[0, i], S[1, i], S[2, i])
        for i in range(n):
            S[0, i] += 1e-9 * O[2, i]


@kernel(refcount=False)
def us76_aos(S, O, reps):
    n = S.shape[0]
    for _ in range(reps):
        for i in range(n):
            O[i, 0], O[i, 1], O[i, 2], O[i, 3] = us76(S[i, 0])
        for i in range(n):
            S[i, 0] += 1e-9 * O[i, 1]


@kernel(refcount=False)
def us76_soa(S, O, reps):
    n = S.shape[1]
    for _ in range(reps):
        for i in range(n):
            O[0, i], O[1, i], O[2, i], O[3, i] = us76(S[0, i])
        for i in range(n):
            S[0, i] += 1e-9 * O[1, i]


#: members per lane block of the Eq 21 probe: a compile-time trip count, at least LLVM's
#: threshold (16) below which it does not vectorise a loop of known trip count
LANES = 16
#: inputs per tank (ms, y, z, yd, zd, omega, gbar, zeta_r, zeta_t, alpha, radius, x_s) and of
#: the rigid body (m_r, ixx, iyy, izz, wx, wy, wz, xcg, cdx, b0..b5) in the Eq 21 probe
_NTK = 12
_NRB = 15


@kernel(inline=True)
def _eq21_member(model, S, i):
    """Member i's body accelerations: the RHS's rigid-body terms, two tanks' Eq 21 terms, the
    6 x 6 solve (inputs in column i of S: the tanks' then the rigid body's)."""
    r = 2 * _NTK
    o = 0.0
    m_r = S[r, i]
    a_rigid = (m_r, o, o, o, o, o, m_r, o, o, o, o, o, m_r, o, o, o, o, o, S[r + 1, i], o, o,
               o, o, o, o, S[r + 2, i], o, o, o, o, o, o, S[r + 3, i])
    A = a_rigid  # (numba builds a long tuple only into a name assigned once)
    bv = (S[r + 9, i], S[r + 10, i], S[r + 11, i], S[r + 12, i], S[r + 13, i], S[r + 14, i])
    for k in range(2):
        j = _NTK * k
        ms = S[j, i]
        if ms > 0.0:
            y = S[j + 1, i]
            z = S[j + 2, i]
            a0y, a0z, x0a, n11, n12, n21, n22, cy, cz, px, g0x, g0y, g0z = tank_forcing(
                model, y, z, S[j + 3, i], S[j + 4, i], S[j + 5, i], S[j + 6, i], S[j + 7, i], S[j + 8, i],
                S[j + 9, i], S[j + 10, i], S[j + 11, i], S[r + 7, i], S[r + 4, i], S[r + 5, i], S[r + 6, i],
                S[r + 8, i], True)
            A, bv = tank_coupling_add(A, bv, ms, px, y, z, g0x, g0y, g0z, a0y, a0z, x0a, n11, n12, n21,
                                      n22, cy, cz)
    return solve6_coupled(A, bv)


@kernel(refcount=False)
def eq21_aos(S, O, reps):
    """One member at a time (the RHS's order); S (inputs, n) read column by column."""
    n = S.shape[1]
    for _ in range(reps):
        for i in range(n):
            O[0, i], O[1, i], O[2, i], O[3, i], O[4, i], O[5, i] = _eq21_member(BAUER, S, i)
        for i in range(n):
            S[1, i] += 1e-15 * O[0, i]


@kernel(inline=True)
def _sums_at(Z, m):
    """Member m's A (33 entries, solve6_coupled's order) and b (6) from the flat scratch."""
    a = (Z[0 * LANES + m], Z[1 * LANES + m], Z[2 * LANES + m], Z[3 * LANES + m], Z[4 * LANES + m],
         Z[5 * LANES + m], Z[6 * LANES + m], Z[7 * LANES + m], Z[8 * LANES + m], Z[9 * LANES + m],
         Z[10 * LANES + m], Z[11 * LANES + m], Z[12 * LANES + m], Z[13 * LANES + m],
         Z[14 * LANES + m], Z[15 * LANES + m], Z[16 * LANES + m], Z[17 * LANES + m],
         Z[18 * LANES + m], Z[19 * LANES + m], Z[20 * LANES + m], Z[21 * LANES + m],
         Z[22 * LANES + m], Z[23 * LANES + m], Z[24 * LANES + m], Z[25 * LANES + m],
         Z[26 * LANES + m], Z[27 * LANES + m], Z[28 * LANES + m], Z[29 * LANES + m],
         Z[30 * LANES + m], Z[31 * LANES + m], Z[32 * LANES + m])
    b = (Z[33 * LANES + m], Z[34 * LANES + m], Z[35 * LANES + m], Z[36 * LANES + m],
         Z[37 * LANES + m], Z[38 * LANES + m])
    return a, b


@kernel(inline=True)
def _store_sums(Z, m, a, b):
    """Member m's A and b into the flat scratch (each written out: a loop over them inside the
    loop over members would keep LLVM from vectorising that loop)."""
    Z[0 * LANES + m] = a[0]
    Z[1 * LANES + m] = a[1]
    Z[2 * LANES + m] = a[2]
    Z[3 * LANES + m] = a[3]
    Z[4 * LANES + m] = a[4]
    Z[5 * LANES + m] = a[5]
    Z[6 * LANES + m] = a[6]
    Z[7 * LANES + m] = a[7]
    Z[8 * LANES + m] = a[8]
    Z[9 * LANES + m] = a[9]
    Z[10 * LANES + m] = a[10]
    Z[11 * LANES + m] = a[11]
    Z[12 * LANES + m] = a[12]
    Z[13 * LANES + m] = a[13]
    Z[14 * LANES + m] = a[14]
    Z[15 * LANES + m] = a[15]
    Z[16 * LANES + m] = a[16]
    Z[17 * LANES + m] = a[17]
    Z[18 * LANES + m] = a[18]
    Z[19 * LANES + m] = a[19]
    Z[20 * LANES + m] = a[20]
    Z[21 * LANES + m] = a[21]
    Z[22 * LANES + m] = a[22]
    Z[23 * LANES + m] = a[23]
    Z[24 * LANES + m] = a[24]
    Z[25 * LANES + m] = a[25]
    Z[26 * LANES + m] = a[26]
    Z[27 * LANES + m] = a[27]
    Z[28 * LANES + m] = a[28]
    Z[29 * LANES + m] = a[29]
    Z[30 * LANES + m] = a[30]
    Z[31 * LANES + m] = a[31]
    Z[32 * LANES + m] = a[32]
    Z[33 * LANES + m] = b[0]
    Z[34 * LANES + m] = b[1]
    Z[35 * LANES + m] = b[2]
    Z[36 * LANES + m] = b[3]
    Z[37 * LANES + m] = b[4]
    Z[38 * LANES + m] = b[5]


@kernel(refcount=False)
def eq21_soa(S, O, Z, reps):
    """Blocks of LANES members, each step of the block over all of them before the next: the
    rigid-body rows, each tank's terms, the solve, with the sums in the flat scratch ``Z``
    (39 * LANES) whose rows are LANES apart (rows of a 2-D array are a run-time stride apart,
    and LLVM would need a run-time alias check for each pair of the 39 rows written)."""
    n = S.shape[1]
    r = 2 * _NTK
    o = 0.0
    for _ in range(reps):
        for g in range(0, n, LANES):
            for m in range(LANES):
                i = g + m
                m_r = S[r, i]
                _store_sums(Z, m, (m_r, o, o, o, o, o, m_r, o, o, o, o, o, m_r, o, o, o, o, o, S[r + 1, i],
                                   o, o, o, o, o, o, S[r + 2, i], o, o, o, o, o, o, S[r + 3, i]),
                            (S[r + 9, i], S[r + 10, i], S[r + 11, i], S[r + 12, i], S[r + 13, i], S[r + 14, i]))
            for k in range(2):
                j = _NTK * k
                for m in range(LANES):
                    i = g + m
                    ms = S[j, i]
                    if ms > 0.0:
                        y = S[j + 1, i]
                        z = S[j + 2, i]
                        a0y, a0z, x0a, n11, n12, n21, n22, cy, cz, px, g0x, g0y, g0z = tank_forcing(
                            BAUER, y, z, S[j + 3, i], S[j + 4, i], S[j + 5, i], S[j + 6, i], S[j + 7, i],
                            S[j + 8, i], S[j + 9, i], S[j + 10, i], S[j + 11, i], S[r + 7, i], S[r + 4, i],
                            S[r + 5, i], S[r + 6, i], S[r + 8, i], True)
                        a_in, b_in = _sums_at(Z, m)
                        a_out, b_out = tank_coupling_add(a_in, b_in, ms, px, y, z, g0x, g0y, g0z, a0y,
                                                         a0z, x0a, n11, n12, n21, n22, cy, cz)
                        _store_sums(Z, m, a_out, b_out)
            for m in range(LANES):
                a_all, b_all = _sums_at(Z, m)
                i = g + m
                O[0, i], O[1, i], O[2, i], O[3, i], O[4, i], O[5, i] = solve6_coupled(a_all, b_all)
        for i in range(n):
            S[1, i] += 1e-15 * O[0, i]

def _inputs(name: str, n: int, rng) -> np.ndarray:
    """(k, n): input k of member i in column i."""
    if name == "slosh_accel":
        cols = [rng.uniform(0.01, 0.1, n) for _ in range(4)] + [rng.uniform(-1, 1, n) for _ in range(2)]
        cols += [rng.uniform(4, 6, n), rng.uniform(20, 40, n), rng.uniform(0.01, 0.03, n),
                 rng.uniform(0.001, 0.003, n), np.full(n, 0.67), np.full(n, 1.8)]
    elif name == "geodetic_fast":
        lat, lon, r = rng.uniform(0.3, 0.6, n), rng.uniform(-1, 1, n), rng.uniform(6.37e6, 6.45e6, n)
        cols = [r * np.cos(lat) * np.cos(lon), r * np.cos(lat) * np.sin(lon), r * np.sin(lat)]
    elif name == "eq21":  # two LOX/fuel-like tanks mid-flight, then the rigid body
        cols = []
        for _ in range(2):
            cols += [rng.uniform(2e3, 4e3, n)] + [rng.uniform(-0.05, 0.05, n) for _ in range(4)]
            cols += [rng.uniform(4, 6, n), rng.uniform(20, 40, n), rng.uniform(0.01, 0.03, n),
                     rng.uniform(0.001, 0.003, n), np.full(n, 0.67), np.full(n, 1.8), rng.uniform(5, 25, n)]
        cols += [rng.uniform(1e5, 2e5, n), rng.uniform(2e4, 3e4, n), rng.uniform(5e6, 6e6, n),
                 rng.uniform(5e6, 6e6, n)] + [rng.uniform(-0.05, 0.05, n) for _ in range(3)]
        cols += [rng.uniform(10, 15, n), rng.uniform(-0.05, 0.0, n)]
        cols += [rng.uniform(1e6, 3e6, n)] + [rng.uniform(-1e4, 1e4, n) for _ in range(5)]
    else:
        cols = [rng.uniform(0.0, 60e3, n)]
    return np.array(cols)


#: a packed-double AVX instruction on ymm/zmm registers (the vectorised loop's)
_PACKED = re.compile(r"\bv[a-z0-9]+pd\s[^\n]*%[yz]mm")

PAIRS = {"slosh_accel": (slosh_aos, slosh_soa, 2), "geodetic_fast": (geodetic_aos, geodetic_soa, 3),
         "us76": (us76_aos, us76_soa, 4)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=2_000_000, help="member-evaluations per timing (count)")
    args = ap.parse_args(argv)
    for name, (aos, soa, nout) in PAIRS.items():
        for n in (1, 8, 16, 32, 64):
            soa_in = _inputs(name, n, np.random.default_rng(1))
            aos_in = np.ascontiguousarray(soa_in.T)
            o_aos, o_soa = np.zeros((n, nout)), np.zeros((nout, n))
            aos(aos_in.copy(), o_aos, 1)
            soa(soa_in.copy(), o_soa, 1)
            assert np.array_equal(o_aos.T, o_soa), f"{name}: the layouts disagree"
            reps = max(args.reps // n, 1)
            best = {}
            for label, f, x, o in (("aos", aos, aos_in, o_aos), ("soa", soa, soa_in, o_soa)):
                ts = []
                for _ in range(5):
                    t0 = time.perf_counter()
                    f(x, o, reps)
                    ts.append(time.perf_counter() - t0)
                best[label] = min(ts) / (reps * n) * 1e9
            print(f"{name:14s} N = {n:2d}: ns per member-evaluation  one member at a time {best['aos']:6.2f}"
                  f"  structure of arrays {best['soa']:6.2f}  ratio {best['aos'] / best['soa']:.2f}  (bit-identical)")
        asm = "".join(soa.inspect_asm().values())
        packed = len(re.findall(_PACKED, asm))
        print(f"{name:14s} packed (ymm/zmm) double instructions in the soa loop: {packed}")
    _eq21(args.reps)
    return 0


def _eq21(reps_total: int) -> None:
    """The Eq 21 block (two Bauer tanks' terms and the 6 x 6 solve) in blocks of LANES."""
    for n in (LANES, 2 * LANES, 4 * LANES):
        x = _inputs("eq21", n, np.random.default_rng(1))
        o_aos, o_soa, z = np.zeros((6, n)), np.zeros((6, n)), np.zeros(39 * LANES)
        eq21_aos(x.copy(), o_aos, 1)
        eq21_soa(x.copy(), o_soa, z, 1)
        same = np.array_equal(o_aos, o_soa)
        worst = float(np.max(np.abs(o_aos - o_soa) / np.maximum(np.abs(o_aos), 1e-300)))
        reps = max(reps_total // (10 * n), 1)
        best = {}
        for label, run in (("aos", lambda: eq21_aos(x, o_aos, reps)), ("soa", lambda: eq21_soa(x, o_soa, z, reps))):
            ts = []
            for _ in range(5):
                t0 = time.perf_counter()
                run()
                ts.append(time.perf_counter() - t0)
            best[label] = min(ts) / (reps * n) * 1e9
        agree = "bit-identical" if same else f"differ by up to {worst:.1e} relative"
        print(f"{'eq21':14s} N = {n:2d}: ns per member-evaluation  one member at a time {best['aos']:6.2f}"
              f"  blocks of {LANES} {best['soa']:6.2f}  ratio {best['aos'] / best['soa']:.2f}  ({agree})")
    asm = "".join(eq21_soa.inspect_asm().values())
    print(f"{'eq21':14s} packed (ymm/zmm) double instructions in the block loops: {len(re.findall(_PACKED, asm))}")


if __name__ == "__main__":
    raise SystemExit(main())

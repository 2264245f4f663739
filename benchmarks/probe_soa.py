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
* ``eq21``: the RHS's coupled core as the flight runs it (``coupling_tanks``: two Bauer tanks'
  terms; ``coupling_solve``: the 6 x 6 solve, the slosh accelerations), one member at a time (stride 1, as
  ``vehicle_rhs``) against blocks of LANES members (stride LANES, as ``vehicle_rhs_lanes``), N
  = 16, 32, 64. (Until the eleventh pass it timed a copy of that block written for the probe.)

A loop that is fed back into itself stands in for the RK4 stages' dependence. Results are in
docs/vehicle.md section 8, "What a structure-of-arrays batch would buy" and, for ``eq21``,
the tenth and eleventh passes.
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
from delta_sim.dynamics.vehicle_rhs import coupling_solve, coupling_tanks, geodetic_fast  # noqa: E402
from delta_sim.kernel_interface import (  # noqa: E402
    CP_A, CP_BSUM, CP_CDX, CP_SIZE, CP_VMASS, CP_W, CP_XCG, CT_ALPHA, CT_BLOCK, CT_GBAR, CT_MS, CT_OMEGA,
    CT_RADIUS, CT_XS, CT_Y, CT_YD, CT_Z, CT_ZD, CT_ZR, CT_ZT, LANES)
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
#: inputs per tank (ms, y, z, yd, zd, omega, gbar, zeta_r, zeta_t, alpha, radius, x_s) and of
#: the rigid body (m_r, ixx, iyy, izz, wx, wy, wz, xcg, cdx, b0..b5) in the Eq 21 probe
_NTK = 12
_NRB = 15
#: where each tank input goes in the core's exchange (TANK_COUPLING)
_TANK_FIELDS = (CT_MS, CT_Y, CT_Z, CT_YD, CT_ZD, CT_OMEGA, CT_GBAR, CT_ZR, CT_ZT, CT_ALPHA, CT_RADIUS, CT_XS)


@kernel(refcount=False)
def eq21_aos(Z1, ZT1, reps):
    """One member at a time: the production core (:func:`coupling_tanks`, Bauer, two tanks,
    then :func:`coupling_solve`) on each member's own exchange, stride 1, as :func:`vehicle_rhs`
    runs it."""
    n = Z1.shape[0]
    for _ in range(reps):
        for i in range(n):
            coupling_tanks(BAUER, Z1[i], ZT1[i], 1, 1, 2)
            coupling_solve(Z1[i], ZT1[i], 1, 1, 2)


@kernel(refcount=False)
def eq21_soa(Z, ZT, nl, reps):
    """Blocks of ``nl`` <= LANES members, the core across them (stride LANES), as
    :func:`vehicle_rhs_lanes` runs it."""
    for _ in range(reps):
        for g in range(Z.shape[0]):
            coupling_tanks(BAUER, Z[g], ZT[g], nl, LANES, 2)
            coupling_solve(Z[g], ZT[g], nl, LANES, 2)


def _eq21_exchange(x: np.ndarray):
    """The per-member exchanges (N, CP_SIZE), (N, 2 CT_BLOCK) of the eq21 inputs (k, N): what
    :func:`rhs_forces` and :func:`rhs_tanks` write (the rigid body's system, the rates, c.m. and cdot, each tank's
    slosh parameters)."""
    n = x.shape[1]
    z1, zt1 = np.zeros((n, CP_SIZE)), np.zeros((n, 2 * CT_BLOCK))
    r = 2 * _NTK
    a = np.zeros((n, 33))
    a[:, 0] = a[:, 6] = a[:, 12] = x[r]  # m_r on the translation diagonal
    a[:, 18], a[:, 25], a[:, 32] = x[r + 1], x[r + 2], x[r + 3]  # ixx, iyy, izz
    z1[:, CP_A:CP_A + 33] = a
    z1[:, CP_BSUM:CP_BSUM + 6] = x[r + 9:r + 15].T
    z1[:, CP_W:CP_W + 3] = x[r + 4:r + 7].T
    z1[:, CP_XCG], z1[:, CP_CDX], z1[:, CP_VMASS] = x[r + 7], x[r + 8], 1.0
    for k in range(2):
        for j, f in enumerate(_TANK_FIELDS):
            zt1[:, k * CT_BLOCK + f] = x[_NTK * k + j]
    return z1, zt1


def _blocked(z1: np.ndarray) -> np.ndarray:
    """(N, F) per member -> (N / LANES, F * LANES): entry f of lane m at f * LANES + m."""
    n, f = z1.shape
    return np.ascontiguousarray(z1.reshape(n // LANES, LANES, f).transpose(0, 2, 1).reshape(n // LANES, f * LANES))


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
    """The production coupled core (two Bauer tanks' terms, the 6 x 6 solve, the slosh
    accelerations) one member at a time against blocks of LANES."""
    for n in (LANES, 2 * LANES, 4 * LANES):
        z1, zt1 = _eq21_exchange(_inputs("eq21", n, np.random.default_rng(1)))
        zb, ztb = _blocked(z1), _blocked(zt1)
        eq21_aos(z1, zt1, 1)
        eq21_soa(zb, ztb, LANES, 1)
        same = np.array_equal(_blocked(z1), zb) and np.array_equal(_blocked(zt1), ztb)
        reps = max(reps_total // (10 * n), 1)
        best = {}
        for label, run in (("aos", lambda: eq21_aos(z1, zt1, reps)), ("soa", lambda: eq21_soa(zb, ztb, LANES, reps))):
            ts = []
            for _ in range(5):
                t0 = time.perf_counter()
                run()
                ts.append(time.perf_counter() - t0)
            best[label] = min(ts) / (reps * n) * 1e9
        agree = "bit-identical" if same else "NOT bit-identical"
        print(f"{'eq21':14s} N = {n:2d}: ns per member-evaluation  one member at a time {best['aos']:6.2f}"
              f"  blocks of {LANES} {best['soa']:6.2f}  ratio {best['aos'] / best['soa']:.2f}  ({agree})")
    asm = "".join(eq21_soa.inspect_asm().values())
    print(f"{'eq21':14s} packed (ymm/zmm) double instructions in the block loops: {len(re.findall(_PACKED, asm))}")


if __name__ == "__main__":
    raise SystemExit(main())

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
* ``us76``: a layer search and libm's ``log``/``exp``, which stay scalar (no SVML here).

A loop that is fed back into itself stands in for the RK4 stages' dependence. Results are in
docs/vehicle.md section 8, "What a structure-of-arrays batch would buy".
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
from delta_sim.dynamics.vehicle_rhs import geodetic_fast  # noqa: E402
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


def _inputs(name: str, n: int, rng) -> np.ndarray:
    """(k, n): input k of member i in column i."""
    if name == "slosh_accel":
        cols = [rng.uniform(0.01, 0.1, n) for _ in range(4)] + [rng.uniform(-1, 1, n) for _ in range(2)]
        cols += [rng.uniform(4, 6, n), rng.uniform(20, 40, n), rng.uniform(0.01, 0.03, n),
                 rng.uniform(0.001, 0.003, n), np.full(n, 0.67), np.full(n, 1.8)]
    elif name == "geodetic_fast":
        lat, lon, r = rng.uniform(0.3, 0.6, n), rng.uniform(-1, 1, n), rng.uniform(6.37e6, 6.45e6, n)
        cols = [r * np.cos(lat) * np.cos(lon), r * np.cos(lat) * np.sin(lon), r * np.sin(lat)]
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The cost model of docs/distributed.md: per-rank precompute time, exchange time and
memory of the two distributed shapes, (a) every rank computes the whole field (built)
and (b) a distributed sweep, for volumes up to 2048^3 and up to 64 ranks.

Rates are this machine's (docs/bench-precompute.md, 2 cores): sweep r = 0.7e9 cell-light
updates/s per core, classification s = 1.8e8 sub-samples/s per core, scaled linearly to
C cores per rank (a lower bound on time: the sweep is memory-bound). Network: bandwidth
B into a rank, latency per message L.

Usage: python3 bench/model_distributed.py [cores per rank, default 16]
"""
import math
import sys

C = int(sys.argv[1]) if len(sys.argv) > 1 else 16
R_SWEEP, R_CLASSIFY = 0.7e9, 1.8e8  # per core
B, L = 10e9, 5e-6
N, b, d = 72, 2, 2  # lights, bytes per voxel (16-bit), FieldResolutionScale 1/d
MPI_COUNT = 2**31 - 1
VOLUMES = [("CT 512x512x48", 512 * 512 * 48, 512 * 512 * 421 / d**3),
           ("512^3", 512**3, 512**3 / d**3), ("1024^3", 1024**3, 1024**3 / d**3),
           ("2048^3", 2048**3, 2048**3 / d**3)]


def precompute(F):
    """One process, C cores: classification (d^3 sub-samples per cell) plus sweep."""
    return F * d**3 / (C * R_CLASSIFY) + F * N / (C * R_SWEEP)


def shape_a(V, F, P):
    exchange = (P - 1) / P * V * b / B + math.log2(P) * L if P > 1 else 0.0
    memory = 2 * V * b + 4 * V + 22 * F + 4 * F / P
    return precompute(F), exchange, memory


def shape_b(V, F, P):
    layers = round(P ** (1 / 3))
    group = N / 6
    efficiency = group / (group + layers - 1)
    block = F / P
    planes = N * 6 * block ** (2 / 3) * 4 / B  # in and out through the faces a beam crosses
    halos = N * block ** (1 / 3) * L  # one lateral halo message per slab and light
    memory = (V * b + 4 * V + 22 * F) / P + 2 * N * block ** (2 / 3) * 4
    return precompute(F) / P / efficiency + planes + halos, memory


print(f"C = {C} cores per rank, B = {B / 1e9:g} GB/s, latency {L * 1e6:g} us, {N} lights, "
      f"FieldResolutionScale 1/{d}")
print("| volume | V | F | (a) precompute s | (a) exchange s, P = 64 | (a) memory per rank GB "
      "| (b) precompute s, P = 8 | (b) P = 64 | (b) memory per rank GB, P = 64 |")
print("|---|---|---|---|---|---|---|---|---|")
for name, V, F in VOLUMES:
    ta, xa, ma = shape_a(V, F, 64)
    tb8, _ = shape_b(V, F, 8)
    tb64, mb64 = shape_b(V, F, 64)
    x = f"{xa:.3g}" if V <= MPI_COUNT else f"refused (> 2^31 values); {xa:.3g} if chunked"
    print(f"| {name} | {V / 1e6:.4g} M | {F / 1e6:.4g} M | {ta:.3g} | {x} | {ma / 1e9:.3g} "
          f"| {tb8:.3g} | {tb64:.3g} | {mb64 / 1e9:.3g} |")

#!/usr/bin/env python3
"""Precompute an ambient light field from numpy and render it with the CPU fusion caster.

A hollow sphere with a dense core stands in for anatomy; the three panels are fusion
(dim1 = 0.6, dim2 = 0.4), ambient only (1, 0) and transmitted only (0, 1): the paper's
Fig 11 ablation, with the default (masked trilinear) field interpolation.
Usage: ambient_field_numpy.py OUTPUT.png
"""
import sys

import numpy as np

from shadowless import core
from shadowless.io import write_png


def phantom(n=96):
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    c = (n - 1) / 2.0
    r = np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2)
    shell = np.exp(-((r - 0.38 * n) / (0.04 * n)) ** 2)
    core_ = np.exp(-(np.sqrt((x - c - 0.1 * n) ** 2 + (y - c) ** 2 + (z - c) ** 2) / (0.12 * n)) ** 2)
    return (1000.0 * np.maximum(shell, core_)).astype(np.int16)


def main(out):
    volume = phantom()
    opacity = [(0, 0.0), (300, 0.0), (600, 0.4), (1000, 0.9)]
    color = [(0, 1.0, 0.9, 0.8), (1000, 1.0, 1.0, 1.0)]
    field = core.compute_field(volume, opacity=opacity, color=color, lights=72, field_scale=0.5)
    print(f"field {field.dims} in {field.seconds:.3f} s "
          f"({field.voxel_light_updates / field.seconds:.3g} voxel-light updates/s)")
    panels = []
    for mode, dim1, dim2 in (("fusion", 0.6, 0.4), ("ambient", 1.0, 0.0), ("transmitted", 0.0, 1.0)):
        image, stats = core.render(volume, opacity=opacity, color=color, field=field, width=256, height=256,
                                   azimuth=30, elevation=20, mode=mode, dim1=dim1, dim2=dim2)
        print(f"{mode:12s} {stats['seconds'] * 1000:.0f} ms")
        panels.append(image)
    write_png(out, np.concatenate(panels, axis=1))
    print("wrote", out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "ambient_field_numpy.png")

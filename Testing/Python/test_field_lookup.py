"""One-fetch field lookup (docs/mapper.md, "The fusion pass"): masked trilinear reads an RG
texture of (V m, m) through the texture unit's linear filter. The GPU images of both hosts
(the VTK mapper in its window, the GL host) match the CPU caster, the exact reference,
with float32 and float16 fields; switching the interpolation re-uploads the texture in
its other layout and never recomputes the field.
"""

import numpy as np
import pytest

from shadowless import core

from mapper_scenes import Mapper, Scene, image_data, new_mapper, shell_phantom


def diff_stats(a, b):
    d = np.abs(a[..., :3] - b[..., :3])
    return d.mean(), np.percentile(d, 99), d.max()


@pytest.mark.parametrize("precision", [Mapper.FLOAT32, Mapper.FLOAT16])
def test_the_mappers_one_fetch_matches_the_cpu_caster(precision):
    m = new_mapper(FieldPrecision=precision, AmbientInterpolation=Mapper.MASKED_TRILINEAR, FieldResolutionScale=0.5)
    s = Scene(m, image_data(shell_phantom(40), spacing=(1.0, 1.2, 0.8), origin=(-5, 3, 2)))
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99, worst = diff_stats(gpu, cpu)
    print(f"\nprecision {precision}: mean |GPU - CPU| {mean:.3f}/255, p99 {p99:.1f}/255, max {worst:.0f}/255")
    assert gpu[..., 3].max() > 100 and not m.GetLastErrorText()
    assert mean <= 1.0 and p99 <= 4.0


@pytest.mark.parametrize("precision", ["float32", "float16"])
def test_the_gl_hosts_one_fetch_matches_the_cpu_caster(precision):
    if not any(b["backend"] == "egl" and b["available"] for b in core.gl_backends()):
        pytest.fail("the GL host's EGL backend is not available here")
    vol = shell_phantom(40).astype(np.float32)
    opacity = [(0, 0.0), (250, 0.0), (500, 0.3), (1000, 0.9)]
    field = core.compute_field(vol, opacity=opacity, precision=precision, lights=24)
    args = dict(opacity=opacity, field=field, width=64, height=64, azimuth=30, elevation=20)
    gpu, _ = core.render(vol, backend="egl", **args)
    cpu, _ = core.render(vol, backend="cpu", **args)
    mean, p99, worst = diff_stats(255 * np.asarray(gpu), 255 * np.asarray(cpu))
    print(f"\n{precision}: GL host - CPU mean {mean:.4f}/255, p99 {p99:.3f}/255, max {worst:.3f}/255")
    assert np.asarray(gpu)[..., 3].max() > 0.4
    assert mean <= 0.05 and worst <= 1.0


def test_switching_the_interpolation_reuploads_and_never_recomputes():
    m = new_mapper(AmbientInterpolation=Mapper.MASKED_TRILINEAR, ShadingMode=Mapper.AMBIENT_ONLY)
    s = Scene(m, image_data(shell_phantom(32)))
    masked = s.render()
    m.SetAmbientInterpolation(Mapper.INVERSE_DISTANCE)
    idw = s.render()
    m.SetAmbientInterpolation(Mapper.MASKED_TRILINEAR)
    again = s.render()
    assert m.GetPrecomputeCount() == 1 and not m.GetLastErrorText()
    assert np.abs(masked - idw)[..., :3].max() >= 2, "the other layout is drawn"
    assert np.array_equal(masked, again), "and the RG texture comes back as it was"

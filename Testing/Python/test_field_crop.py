"""The field only where light can matter (docs/core.md, "The field's crop"): on the chest CT
(at a quarter of its in-plane resolution) with the ct-bone and ct-skin presets and on a
phantom, the cropped field is a box of the whole grid's cells, equals the whole field there
to float rounding, the whole field is 0 outside it, and the CPU caster draws the same image
with either; the mapper stores and reports the crop.
"""

import pathlib

import numpy as np
import pytest

from conftest import ball
from shadowless import core

CT = pathlib.Path(__file__).resolve().parents[2] / ".cache" / "data" / "lung1_image.nrrd"


def small_ct():
    from shadowless.io import read_volume

    if not CT.exists():
        pytest.fail(f"{CT} is missing: run scripts/fetch_data.sh")
    ct, spacing, origin = read_volume(str(CT))
    ct = np.ascontiguousarray(ct[:, ::4, ::4])  # 128 x 128 x 48
    return ct, (4 * spacing[0], 4 * spacing[1], spacing[2]), origin


def offset_of(crop, whole):
    o = (np.asarray(crop.origin) - np.asarray(whole.origin)) / np.asarray(whole.spacing)
    assert np.allclose(o, np.round(o), atol=1e-9) and crop.spacing == whole.spacing
    return [int(v) for v in np.round(o)]


def compare(volume, spacing, origin, opacity, color, **kw):
    args = dict(spacing=spacing, origin=origin, opacity=opacity, color=color, lights=24, **kw)
    whole = core.compute_field(volume, crop=False, **args)
    crop = core.compute_field(volume, **args)
    assert crop.whole_dims == whole.dims == whole.whole_dims
    (i, j, k), (nx, ny, nz) = offset_of(crop, whole), crop.dims
    w = np.array(whole.values)
    inside = w[k:k + nz, j:j + ny, i:i + nx]
    rel = np.abs(np.array(crop.values) - inside) / np.maximum(inside, 1e-3)
    outside = w.copy()
    outside[k:k + nz, j:j + ny, i:i + nx] = 0.0
    rargs = dict(spacing=spacing, origin=origin, opacity=opacity, color=color, width=96, height=96,
                 azimuth=30, elevation=-70)
    a, _ = core.render(volume, field=crop, **rargs)
    b, _ = core.render(volume, field=whole, **rargs)
    kept = np.prod(crop.dims) / np.prod(whole.dims)
    print(f"\ncrop {crop.dims} of {whole.dims} ({100 * kept:.0f}%): worst cell {rel.max():.2e} relative, "
          f"image {np.abs(a - b).max():.2e}; {crop.seconds:.3f} s against {whole.seconds:.3f} s")
    assert not outside.any(), "the whole field is 0 outside the crop"
    assert rel.max() <= (1e-3 if kw.get("precision") == "float16" else 2e-5)
    assert np.abs(a - b).max() <= 2e-5
    assert crop.voxel_light_updates < whole.voxel_light_updates
    assert crop.peak_working_bytes < whole.peak_working_bytes
    return kept


@pytest.mark.parametrize("preset", ["ct-bone", "ct-skin"])
def test_the_ct_crop_equals_the_whole_field(preset):
    ct, spacing, origin = small_ct()
    opacity, color = core.preset(preset, *core.finite_range(ct))
    assert compare(ct, spacing, origin, opacity, color) < 0.9


def test_a_phantom_crop_in_float16_with_reflections():
    vol = ball(40, radius=0.25, inside=100.0)
    opacity = [(0.0, 0.0), (40.0, 0.0), (60.0, 0.6), (100.0, 0.6)]
    assert compare(vol, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), opacity, None, precision="float16") < 0.5
    assert compare(vol, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), opacity, None, f0=0.04, field_scale=1.0) < 0.5


def test_the_mapper_stores_and_reports_the_crop():
    from mapper_scenes import Scene, image_data, new_mapper

    vol = ball(40, radius=0.25, inside=1000.0)  # the default property: opaque from 250
    s = Scene(new_mapper(), image_data(vol), size=32)
    image = s.render()
    m = s.mapper
    whole = core.compute_field(vol, opacity=[(0.0, 0.0), (250.0, 0.0), (500.0, 0.3), (1000.0, 0.9)], crop=False)
    dims = tuple(m.GetFieldDimensions())
    print(f"\nthe mapper's field {dims} of {whole.dims}")
    assert not m.GetLastErrorText() and image[..., 3].max() > 100
    assert np.prod(dims) < 0.5 * np.prod(whole.dims)
    assert m.GetFieldMemoryBytes() == 4 * np.prod(dims)

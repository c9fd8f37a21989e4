"""shadowless.core: the numpy API of the C++ core (compute_field, render, helpers)."""

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import COLOR, OPACITY, ball

from shadowless import core  # noqa: E402  (a missing build must fail, not skip)

SMALL = dict(lights=12, field_scale=1)


def field_of(volume, **kw):
    args = dict(opacity=OPACITY, color=COLOR, scalar_range=(0.0, 100.0), **SMALL)
    args.update(kw)
    return core.compute_field(volume, **args)


# ---- the package ---------------------------------------------------------------------


def test_import_shadowless_is_light():
    code = (
        "import sys, shadowless; "
        "assert shadowless.__version__ == '0.1.0'; "
        "assert 'vtkmodules' not in sys.modules, 'vtkmodules imported'; "
        "assert 'shadowless.core' not in sys.modules, 'core imported eagerly'; "
        "assert 'numpy' not in sys.modules, 'numpy imported'; "
        "print('ok')"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import shadowless

    assert shadowless.core is core  # lazy attribute
    assert core.__version__ == shadowless.__version__


# ---- volumes -------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.uint8, np.int16, np.uint16, np.int32, np.float32, np.float64])
def test_dtypes_accepted_and_equivalent(dtype):
    reference = field_of(ball(16, inside=100.0, dtype=np.float32)).values
    f = field_of(ball(16, inside=100.0, dtype=dtype))
    assert f.values.dtype == np.float32
    assert f.values.shape == reference.shape
    np.testing.assert_allclose(f.values, reference, atol=1e-6)


def test_non_contiguous_and_byteswapped_inputs(ball100):
    reference = field_of(ball100).values
    big = np.zeros((24, 24, 48), np.float32)
    big[:, :, ::2] = ball100
    strided = big[:, :, ::2]
    assert not strided.flags.c_contiguous
    np.testing.assert_allclose(field_of(strided).values, reference, atol=1e-6)

    fortran = np.asfortranarray(ball100)
    assert not fortran.flags.c_contiguous
    np.testing.assert_allclose(field_of(fortran).values, reference, atol=1e-6)

    swapped = ball100.astype(ball100.dtype.newbyteorder(">"))
    np.testing.assert_allclose(field_of(swapped).values, reference, atol=1e-6)


@pytest.mark.parametrize("dtype", [np.int64, np.bool_, np.float16, np.complex64, np.int8, np.uint32])
def test_bad_dtype_is_value_error(dtype):
    v = np.zeros((4, 4, 4), dtype)
    with pytest.raises(ValueError) as e:
        core.compute_field(v, opacity=OPACITY)
    msg = str(e.value)
    assert "volume" in msg and str(np.dtype(dtype)) in msg and "allowed" in msg
    for name in ("uint8", "int16", "uint16", "int32", "float32", "float64"):
        assert name in msg


@pytest.mark.parametrize("shape", [(4, 4), (2, 4, 4, 4), (5,)])
def test_bad_ndim_is_value_error(shape):
    with pytest.raises(ValueError, match=r"volume.*3-D.*ndim=%d" % len(shape)):
        core.compute_field(np.zeros(shape, np.float32), opacity=OPACITY)
    with pytest.raises(ValueError, match="volume"):
        core.render(np.zeros(shape, np.float32), opacity=OPACITY, mode="dvr")


@pytest.mark.parametrize("shape", [(0, 4, 4), (4, 0, 4), (4, 4, 0)])
def test_empty_volume_is_value_error(shape):
    with pytest.raises(ValueError, match="volume is empty"):
        core.compute_field(np.zeros(shape, np.float32), opacity=OPACITY)


def test_not_an_array_is_type_error():
    with pytest.raises(TypeError, match="volume"):
        core.compute_field([[[0.0]]], opacity=OPACITY)


@pytest.mark.parametrize(
    "kw, pattern",
    [
        (dict(spacing=(1, 1)), "spacing"),
        (dict(spacing=(1, 0, 1)), "spacing"),
        (dict(origin="abc"), "origin"),
        (dict(opacity=[(0, 0, 0)]), "opacity"),
        (dict(color=[(0, 1)]), "color"),
        (dict(unit_distance=0.0), "unit_distance"),
        (dict(scalar_range=(5, 1)), "scalar_range"),
        (dict(lights=0), "lights"),
        (dict(lights=10**6), "lights"),
        (dict(light_set="cube"), "light_set"),
        (dict(precision="float64"), "precision"),
        (dict(radius_scale=-1.0), "radius_scale"),
        (dict(f0=2.0), "f0"),
        (dict(generations=99), "generations"),
        (dict(threads=-1), "threads"),
        (dict(progress=3), "progress"),
    ],
)
def test_bad_arguments_name_themselves(ball100, kw, pattern):
    args = dict(opacity=OPACITY, lights=4)
    args.update(kw)
    with pytest.raises((ValueError, TypeError), match=pattern):
        core.compute_field(ball100, **args)


# ---- the field -----------------------------------------------------------------------


def test_field_values_shape_bounds_and_mask(ball100):
    f = field_of(ball100, f0=0.0, crop=False)  # the whole grid (test_field_crop.py: the crop)
    nx, ny, nz = f.dims
    assert f.values.shape == (nz, ny, nx)
    assert f.dims == f.whole_dims == (24, 24, 24)  # field_scale 1, isotropic spacing: the volume's grid
    v = f.values
    assert np.all(np.isfinite(v))
    assert v.min() >= 0.0 and v.max() <= 1.0
    # Zero where the opacity is zero: cells whose neighbourhood is all transparent.
    transparent = ball100 < 40.0
    eroded = transparent.copy()
    for axis in range(3):
        for shift in (-1, 1):
            eroded &= np.roll(transparent, shift, axis=axis)
    assert eroded.sum() > 1000
    assert np.all(v[eroded] == 0.0)
    # An exposed convex surface sees about half of the lights.
    assert v.max() > 0.3
    assert f.lights == 12
    assert f.precision == "float32"
    assert f.seconds >= 0.0
    assert 0.0 <= f.classify_seconds <= f.seconds and 0.0 <= f.sweep_seconds <= f.seconds
    assert f.reflect_seconds == 0.0 or f.reflect_seconds <= f.sweep_seconds
    assert f.voxel_light_updates > 0
    assert f.bytes >= v.size * 4
    assert f.peak_working_bytes >= 0
    assert f.audit is None
    with pytest.raises(ValueError):
        f.values[0, 0, 0] = 1.0  # read-only view


def test_field_geometry(core):
    v = ball(12, inside=100.0, shape=(10, 12, 14))
    f = core.compute_field(v, spacing=(0.5, 0.5, 0.5), origin=(1.0, 2.0, 3.0), opacity=OPACITY,
                           lights=4, field_scale=1, crop=False)
    assert f.dims == f.whole_dims == (14, 12, 10)
    np.testing.assert_allclose(f.spacing, (0.5, 0.5, 0.5))
    # The field grid covers the volume's cell box: points minus half a spacing.
    np.testing.assert_allclose(f.origin, (0.75, 1.75, 2.75))
    np.testing.assert_allclose(f.first_cell_center, (1.0, 2.0, 3.0))


def test_float16_halves_bytes(ball100):
    f32 = field_of(ball100, precision="float32")
    f16 = field_of(ball100, precision="float16")
    assert f16.precision == "float16"
    assert f16.bytes * 2 == f32.bytes
    assert f16.values.dtype == np.float32
    np.testing.assert_allclose(f16.values, f32.values, atol=1e-3)


@pytest.mark.parametrize("scale, dims", [(1, 24), (0.5, 12), (0.25, 6)])
def test_field_scale(ball100, scale, dims):
    f = field_of(ball100, field_scale=scale)
    assert f.whole_dims == (dims, dims, dims) and all(d <= dims for d in f.dims)
    assert f.field_scale == scale


@pytest.mark.parametrize("scale", [0.3, 2, 0, -0.5, 0.125])
def test_field_scale_validation(ball100, scale):
    with pytest.raises(ValueError) as e:
        core.compute_field(ball100, opacity=OPACITY, field_scale=scale)
    msg = str(e.value)
    assert "field_scale" in msg and "1, 0.5, 0.25" in msg
    assert core.field_scales() == [1.0, 0.5, 0.25]


def test_audit(ball100):
    f = field_of(ball100, audit=True)
    a = f.audit
    for key in ("emitted", "absorbed", "exited", "clipped", "terminated", "capped",
                "reflected_rays", "relative_closure_error"):
        assert key in a
    assert a["emitted"] > 0
    assert math.isfinite(a["relative_closure_error"])


def test_parameters_recorded(ball100):
    f = field_of(ball100, lights=8, light_set="fibonacci")
    p = f.parameters
    assert p["lights"] == 8 and p["light_set"] == "fibonacci" and p["field_scale"] == 1.0


def test_from_values_round_trip(ball100):
    f = field_of(ball100)
    g = core.Field.from_values(np.array(f.values), f.spacing, f.origin, lights=f.lights)
    assert g.dims == f.dims and g.spacing == f.spacing and g.origin == f.origin
    np.testing.assert_array_equal(g.values, f.values)
    a, _ = core.render(ball100, opacity=OPACITY, color=COLOR, scalar_range=(0, 100), field=f,
                       width=16, height=16)
    b, _ = core.render(ball100, opacity=OPACITY, color=COLOR, scalar_range=(0, 100), field=g,
                       width=16, height=16)
    np.testing.assert_array_equal(a, b)


# ---- progress and cancellation -----------------------------------------------------


def test_progress_called(ball100):
    seen = []
    field_of(ball100, progress=lambda x: seen.append(x))
    assert seen, "progress was never called"
    assert all(0.0 <= x <= 1.0 for x in seen)
    assert all(b >= a for a, b in zip(seen, seen[1:]))


def test_progress_true_continues(ball100):
    field_of(ball100, progress=lambda x: True)


def test_cancel_raises_cancelled(ball100):
    calls = []

    def cancel(x):
        calls.append(x)
        return False

    with pytest.raises(core.Cancelled):
        field_of(ball100, progress=cancel)
    assert len(calls) >= 1
    assert issubclass(core.Cancelled, KeyboardInterrupt)


def test_exception_in_progress_propagates(ball100):
    def boom(x):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        field_of(ball100, progress=boom)


def test_keyboard_interrupt_in_progress_propagates(ball100):
    def interrupt(x):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        field_of(ball100, progress=interrupt)


# ---- defaults and the parameter table -------------------------------------------------


def _signature_defaults(fn):
    """{name: default} of the numeric defaults in a pybind11 signature line."""
    sig = fn.__doc__.splitlines()[0]
    return {
        m.group(1): float(m.group(2))
        for m in re.finditer(r"(\w+): \w+ = (-?[0-9.]+(?:e-?[0-9]+)?)\b", sig)
    }


def test_parameter_specs_table(core):
    specs = core.parameter_specs()
    names = {s["name"] for s in specs}
    assert {"NumberOfLights", "DiscRadiusScale", "F0", "Epsilon", "SpawnEpsilon",
            "ReflectionGenerations", "FieldResolutionScale", "Dim1", "Dim2",
            "SampleDistance", "EarlyTerminationThreshold"} <= names
    for s in specs:
        assert set(s) == {"name", "min", "max", "default", "integer", "invalidates_field", "doc", "enabled_by"}
        assert s["enabled_by"] in names | {""}, s
        assert s["min"] <= s["default"] <= s["max"], s
        assert s["doc"]


def test_defaults_equal_parameter_specs(core):
    spec = {s["name"]: s["default"] for s in core.parameter_specs()}
    field = _signature_defaults(core.compute_field)
    assert field["lights"] == spec["NumberOfLights"]
    assert field["radius_scale"] == spec["DiscRadiusScale"]
    assert field["f0"] == spec["F0"]
    assert field["epsilon"] == spec["Epsilon"]
    assert field["spawn_epsilon"] == spec["SpawnEpsilon"]
    assert field["generations"] == spec["ReflectionGenerations"]
    assert field["field_scale"] == spec["FieldResolutionScale"]
    assert field["memory_limit_gib"] == spec["MemoryLimitGiB"]
    render = _signature_defaults(core.render)
    assert render["dim1"] == spec["Dim1"]
    assert render["dim2"] == spec["Dim2"]
    assert render["sample_distance"] == spec["SampleDistance"]
    assert render["early_termination"] == pytest.approx(spec["EarlyTerminationThreshold"], rel=1e-15)
    assert "light_set: str = 'antipodal'" in core.compute_field.__doc__
    assert "precision: str = 'float32'" in core.compute_field.__doc__
    assert "mode: str = 'fusion'" in core.render.__doc__
    assert f"interpolation: str = '{core.render_defaults()['interpolation']}'" in core.render.__doc__
    assert core.render_defaults()['interpolation'] == 'masked-trilinear'


# ---- rendering -----------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["fusion", "ambient", "transmitted", "dvr"])
@pytest.mark.parametrize("interpolation", ["idw", "masked-trilinear", "trilinear"])
def test_render_modes(ball100, mode, interpolation):
    f = field_of(ball100)
    img, stats = core.render(ball100, opacity=OPACITY, color=COLOR, scalar_range=(0, 100), field=f,
                             width=20, height=14, mode=mode, interpolation=interpolation)
    assert img.shape == (14, 20, 4) and img.dtype == np.float32
    assert np.all(np.isfinite(img))
    assert img.min() >= 0.0 and img.max() <= 1.0
    assert img[..., 3].max() > 0.5  # the ball is seen
    assert set(stats) >= {"seconds", "samples", "sample_distance"}
    assert stats["samples"] > 0 and stats["sample_distance"] > 0


def test_render_without_field(ball100):
    img, _ = core.render(ball100, opacity=OPACITY, color=COLOR, mode="dvr", width=8, height=8)
    assert img.shape == (8, 8, 4)
    with pytest.raises(ValueError, match="field"):
        core.render(ball100, opacity=OPACITY, color=COLOR, mode="fusion", width=8, height=8)


def test_render_rows_top_to_bottom(core):
    # Opaque matter only in the upper half (+y); the default camera has view-up +y.
    v = np.zeros((24, 24, 24), np.float32)
    v[:, 14:20, 6:18] = 100.0
    img, _ = core.render(v, opacity=OPACITY, color=COLOR, mode="dvr", width=24, height=24)
    alpha = img[..., 3]
    assert alpha[:12].max() > 0.5, "nothing in the top half"
    assert alpha[12:].max() < 1e-3, "matter drawn in the bottom half: rows not flipped"


def test_render_background_and_camera(ball100):
    f = field_of(ball100)
    img, _ = core.render(ball100, opacity=OPACITY, color=COLOR, field=f, width=16, height=16,
                         background=(0.2, 0.4, 0.6))
    corner = img[0, 0]
    np.testing.assert_allclose(corner[:3], (0.2, 0.4, 0.6), atol=1e-6)
    assert corner[3] == 0.0
    cam = dict(position=(12, 12, 200), focal_point=(12, 12, 12), view_up=(0, 1, 0), view_angle=20)
    img2, _ = core.render(ball100, opacity=OPACITY, color=COLOR, field=f, width=16, height=16,
                          camera=cam)
    assert img2.shape == (16, 16, 4)
    with pytest.raises(ValueError, match="camera"):
        core.render(ball100, opacity=OPACITY, field=f, camera=dict(eye=(0, 0, 1)))


@pytest.mark.parametrize("elevation", [90.0, -90.0])
def test_render_elevation_90_is_well_defined(ball100, elevation):
    # Top and bottom views: the view-up must not become parallel to the view direction.
    v = ball100.copy()
    v[:, :, :12] = 0.0  # not rotationally symmetric
    f = field_of(v)
    kw = dict(opacity=OPACITY, color=COLOR, scalar_range=(0, 100), field=f, width=24, height=24)
    at, _ = core.render(v, elevation=elevation, **kw)
    near, _ = core.render(v, elevation=elevation * 0.9999, **kw)
    assert np.all(np.isfinite(at)) and at[..., 3].max() > 0.5
    assert np.abs(at - near).mean() < 0.02


@pytest.mark.parametrize(
    "kw, pattern",
    [
        (dict(width=0), "width"),
        (dict(mode="mip"), "mode"),
        (dict(interpolation="cubic"), "interpolation"),
        (dict(dim1=-1.0), "dim1"),
        (dict(early_termination=0.1), "early_termination"),
        (dict(background=(0, 0)), "background"),
        (dict(field="nope"), "field"),
    ],
)
def test_render_bad_arguments(ball100, kw, pattern):
    args = dict(opacity=OPACITY, mode="dvr", width=8, height=8)
    args.update(kw)
    with pytest.raises((ValueError, TypeError), match=pattern):
        core.render(ball100, **args)


def test_render_rejects_field_of_other_volume(ball100):
    f = field_of(ball100)
    other = ball(16, inside=100.0)
    with pytest.raises(ValueError, match="another volume"):
        core.render(other, opacity=OPACITY, field=f, width=8, height=8)


def test_render_warns_on_stale_field(ball100):
    import warnings

    f = field_of(ball100)
    kw = dict(color=COLOR, scalar_range=(0, 100), field=f, width=8, height=8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        core.render(ball100, opacity=OPACITY, **kw)  # the field's own TF: no warning
        core.render(ball100, opacity=[(0, 0), (50, 0.9)], mode="dvr", **kw)  # no field used
    with pytest.warns(RuntimeWarning, match="another opacity"):
        core.render(ball100, opacity=[(0, 0), (50, 0.9)], **kw)
    g = core.Field.from_values(np.array(f.values), f.spacing, f.origin, opacity_hash=f.opacity_hash)
    with pytest.warns(RuntimeWarning, match="another opacity"):
        core.render(ball100, opacity=OPACITY, unit_distance=2.0, **dict(kw, field=g))


# ---- helpers -------------------------------------------------------------------------


def test_presets(core):
    names = core.presets()
    assert "ct-bone" in names and "mr-default" in names
    for name in names:
        opacity, color = core.preset(name, 0.0, 255.0)
        assert opacity and color
        assert all(len(p) == 2 for p in opacity) and all(len(c) == 4 for c in color)
    with pytest.raises(ValueError, match="nope"):
        core.preset("nope", 0, 1)


def test_parse_tf(core):
    assert core.parse_opacity("0:0,100:0.5") == [(0.0, 0.0), (100.0, 0.5)]
    assert core.parse_color("0:1:0.5:0") == [(0.0, 1.0, 0.5, 0.0)]
    with pytest.raises(ValueError, match="abc"):
        core.parse_opacity("abc")
    with pytest.raises(ValueError):
        core.parse_color("0:1:2")
    # Strings are accepted wherever a TF is.
    v = ball(8, inside=100.0)
    a = core.compute_field(v, opacity="0:0,40:0,60:0.6", lights=4).values
    b = core.compute_field(v, opacity=[(0, 0), (40, 0), (60, 0.6)], lights=4).values
    np.testing.assert_array_equal(a, b)


def test_finite_range(core):
    v = np.array([[[1.0, np.nan], [np.inf, -3.0]]], np.float32)
    assert core.finite_range(v) == (-3.0, 1.0)
    assert core.finite_range(np.full((2, 2, 2), np.nan, np.float32)) == (0.0, 0.0)
    assert core.finite_range(np.arange(8, dtype=np.int16).reshape(2, 2, 2)) == (0.0, 7.0)


def test_nan_volume_is_transparent(core):
    v = ball(12, inside=100.0)
    v[0, 0, 0] = np.nan
    v[5, 5, 5] = np.inf
    f = core.compute_field(v, opacity=OPACITY, scalar_range=(0, 100), lights=4, field_scale=1)
    assert np.all(np.isfinite(f.values))
    img, _ = core.render(v, opacity=OPACITY, field=f, scalar_range=(0, 100), width=8, height=8)
    assert np.all(np.isfinite(img))


def test_constant_volume(core):
    # r0 == r1: the table range is widened by 1, no division by zero.
    v = np.full((6, 6, 6), 7, np.uint8)
    f = core.compute_field(v, opacity=[(7, 0.5)], lights=4, field_scale=1)
    assert np.all(np.isfinite(f.values)) and f.values.max() > 0


# ---- EXR -----------------------------------------------------------------------------


def test_write_exr_round_trip(tmp_path, core):
    rgba = np.random.default_rng(1).random((5, 7, 4), dtype=np.float32)
    path = tmp_path / "x.exr"
    core.write_exr(path, rgba)
    assert path.stat().st_size > 0
    try:
        import OpenEXR
    except ImportError:
        pytest.skip("the OpenEXR pip package is not importable (pip install 'openexr>=3.3,<4')")
    with OpenEXR.File(str(path)) as f:
        pixels = f.channels()["RGBA"].pixels
    assert pixels.dtype == np.float32 and pixels.shape == (5, 7, 4)
    np.testing.assert_array_equal(pixels, rgba)  # top row first, exact float32


def test_write_exr_errors(tmp_path, core):
    with pytest.raises(ValueError, match="shape"):
        core.write_exr(tmp_path / "a.exr", np.zeros((4, 4, 3), np.float32))
    with pytest.raises(ValueError, match="shape"):
        core.write_exr(tmp_path / "a.exr", np.zeros((4, 4), np.float32))
    with pytest.raises(ValueError, match="floating"):
        core.write_exr(tmp_path / "a.exr", np.zeros((4, 4, 4), np.uint8))
    with pytest.raises(OSError, match="no-such-dir"):
        core.write_exr(tmp_path / "no-such-dir" / "a.exr", np.zeros((4, 4, 4), np.float32))
    # float64 is converted
    core.write_exr(tmp_path / "b.exr", np.zeros((2, 3, 4), np.float64))

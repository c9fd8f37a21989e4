"""The rules the core names once, against every copy on the Python side.

- The enumerations (Rendering/Core/shadowless/Enums.h, exported as
  shadowless.core.enum_specs()): the mapper's constants and SetXToY helpers, the
  command line's choices and defaults, the names render() and compute_field() accept.
- The field rule (shadingReadsField: a field is read iff the mode uses the ambient term
  and Dim1 > 0), the automatic sample distance (resolveSampleDistance) and the standard
  range message (checkParameter), as shadowless.core exports them and the CLI uses them.
No display needed (the mapper is only constructed, never rendered).
"""

import argparse

import numpy as np
import pytest

import shadowless
from shadowless import cli, core

ENUMS = {s["name"]: s for s in core.enum_specs()}
OPACITY = [(0.0, 0.0), (0.4, 0.0), (0.6, 0.8), (1.0, 0.8)]


def names(enum):
    return [e["name"] for e in ENUMS[enum]["entries"]]


def ball(n=12):
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    c = (n - 1) / 2
    return np.clip(1.0 - np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2) / (0.45 * n), 0, 1).astype(np.float32)


def test_one_table_per_enumerated_mapper_property():
    assert set(ENUMS) == {"LightSet", "FieldPrecision", "FieldSampling", "AmbientInterpolation", "ShadingMode",
                          "RenderBackend", "TransmittedReading", "QualityPreset"}
    for spec in ENUMS.values():
        assert [e["value"] for e in spec["entries"]] == list(range(len(spec["entries"]))), spec["name"]


def test_mapper_constants_and_helpers_spell_the_tables():
    m = shadowless.vtkAmbientFieldVolumeMapper()
    helpers = 0
    for name, spec in ENUMS.items():
        for e in spec["entries"]:
            assert getattr(m, e["vtk_name"]) == e["value"], (name, e)
            getattr(m, "Set" + name)(e["value"])
            assert getattr(m, "Get" + name)() == e["value"]
        getattr(m, "Set" + name)(len(spec["entries"]))  # one past the table: clamped to its end
        assert getattr(m, "Get" + name)() == spec["entries"][-1]["value"], name
        by_suffix = {e["vtk_name"].replace("_", ""): e["value"] for e in spec["entries"]}
        for method in (a for a in dir(m) if a.startswith(f"Set{name}To")):
            suffix = method[len(f"Set{name}To"):].upper()
            assert suffix in by_suffix, f"{method} is not in the {name} table"
            getattr(m, method)()
            assert getattr(m, "Get" + name)() == by_suffix[suffix], method
            helpers += 1
    assert helpers >= 4  # SetLightSetTo{Antipodal,Fibonacci}, SetRenderBackendTo{GPU,CPU}


def _render_options():
    parser = cli.build_parser(core)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {flag: a for a in sub.choices["render"]._actions for flag in a.option_strings}


def test_cli_choices_and_defaults_are_the_tables():
    options = _render_options()
    for flag, enum in cli.ENUM_OPTIONS.items():
        extra = list(cli.GL_HOST_BACKENDS) + [cli.REFERENCE_BACKEND] if enum == "RenderBackend" else []
        assert list(options[flag].choices) == names(enum) + extra, flag
    for flag in ("--light-set", "--precision", "--mode", "--backend"):
        assert options[flag].default == names(cli.ENUM_OPTIONS[flag])[0], flag
    assert options["--interpolation"].default == core.render_defaults()["interpolation"]
    assert options["--field-sampling"].default == core.field_defaults()["sampling"]
    assert core.field_defaults()["sampling"] in names("FieldSampling")


def test_core_accepts_exactly_the_table_names():
    v = ball()
    for light_set in names("LightSet"):
        for precision in names("FieldPrecision"):
            f = core.compute_field(v, opacity=OPACITY, lights=4, light_set=light_set, precision=precision)
            assert f.precision == precision
    for sampling in names("FieldSampling"):
        g = core.compute_field(v, opacity=OPACITY, lights=4, sampling=sampling)
        assert g.parameters["sampling"] == sampling
    with pytest.raises(ValueError, match="allowed: " + ", ".join(names("FieldSampling")) + "$"):
        core.compute_field(v, opacity=OPACITY, lights=4, sampling="corner")
    for mode in names("ShadingMode"):
        for interpolation in names("AmbientInterpolation"):
            core.render(v, opacity=OPACITY, field=f, mode=mode, interpolation=interpolation, width=4, height=4)
    with pytest.raises(ValueError, match="allowed: " + ", ".join(names("ShadingMode")) + "$"):
        core.render(v, opacity=OPACITY, mode="mip", width=4, height=4)
    with pytest.raises(ValueError, match="allowed: " + ", ".join(names("LightSet")) + "$"):
        core.compute_field(v, opacity=OPACITY, lights=4, light_set="cube")


@pytest.mark.parametrize("mode", names("ShadingMode"))
@pytest.mark.parametrize("dim1", [0.0, 0.5])
def test_render_needs_a_field_exactly_when_the_rule_says(mode, dim1):
    reads = core.shading_reads_field(mode, dim1)
    assert reads == (mode in ("fusion", "ambient") and dim1 > 0)
    v = ball()
    if reads:
        with pytest.raises(ValueError, match="needs the ambient field"):
            core.render(v, opacity=OPACITY, mode=mode, dim1=dim1, width=8, height=8)
    else:
        image, _ = core.render(v, opacity=OPACITY, mode=mode, dim1=dim1, width=8, height=8)
        assert image[..., 3].max() > 0


def test_fusion_with_dim1_zero_is_transmitted_only_without_a_field():
    # Before the one rule, render() asked for a field here although the shading reads none.
    v = ball()
    fusion, _ = core.render(v, opacity=OPACITY, mode="fusion", dim1=0.0, dim2=0.7, width=16, height=16)
    transmitted, _ = core.render(v, opacity=OPACITY, mode="transmitted", dim2=0.7, width=16, height=16)
    assert np.array_equal(fusion, transmitted) and fusion[..., 3].max() > 0


@pytest.mark.parametrize("dims, spacing, expected", [
    ((32, 32, 32), (1.0, 1.0, 1.0), 0.5),          # Dr = h/2
    ((32, 32, 32), (0.8, 0.6, 2.0), 0.3),          # in-plane only
    ((16, 12, 1), (1.0, 1.0, 0.2), 0.05),          # one slice: its slab is 0.2 thick
    ((16, 12, 16), (1.0, 1.0, 1e-3), 0.015 / 4),   # 16 slices 1e-3 apart
])
def test_automatic_sample_distance(dims, spacing, expected):
    assert core.resolve_sample_distance(dims, spacing) == pytest.approx(expected, rel=1e-12)
    assert core.resolve_sample_distance(dims, spacing, 0.7) == 0.7
    volume = np.full(dims[::-1], 0.8, np.float32)
    image, stats = core.render(volume, spacing=spacing, opacity=OPACITY, mode="dvr", width=16, height=16,
                               scalar_range=(0, 1))
    assert stats["sample_distance"] == pytest.approx(expected, rel=1e-12)
    assert image[8, 8, 3] > 0.01, "the slab is not blank"


def test_one_range_message():
    with pytest.raises(ValueError, match=r"^Dim1 is -1; it must be in \[0, 8\]$"):
        core.check_parameter("Dim1", -1)
    with pytest.raises(ValueError, match=r"^lights is 0; it must be in \[1, 4096\] \(NumberOfLights\)$"):
        core.check_parameter("NumberOfLights", 0, "lights")
    core.check_parameter("NumberOfLights", 4096)
    with pytest.raises(ValueError, match=r"^render: dim1 is -1; it must be in \[0, 8\] \(Dim1\)$"):
        core.render(ball(), opacity=OPACITY, mode="dvr", dim1=-1.0, width=4, height=4)
    parse = cli._ranged(core, {s["name"]: s for s in core.parameter_specs()}["Dim1"])
    with pytest.raises(argparse.ArgumentTypeError, match=r"^Dim1 is 9; it must be in \[0, 8\]$"):
        parse("9")
    assert parse("8") == 8.0

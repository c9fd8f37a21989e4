"""The quality presets (Limits.h qualityPresets(), Enums.h qualityPresetSpec()): the mapper,
the command line and the Python API set exactly the core table's values, Balanced is the
defaults, and the precedence rule holds everywhere: a preset applies its values when it
is selected, an individual setting made afterwards (mapper) or given explicitly (command
line, Python keywords) wins. Also the Exposure property's plumbing. No display needed.
"""

import argparse

import pytest

import shadowless
from shadowless import cli, core

PRESETS = core.quality_presets()
ENUM = next(s for s in core.enum_specs() if s["name"] == "QualityPreset")
PRECISIONS = {e["name"]: e["value"] for e in next(s for s in core.enum_specs() if s["name"] == "FieldPrecision")["entries"]}
INTERPOLATIONS = {e["name"]: e["value"] for e in
                  next(s for s in core.enum_specs() if s["name"] == "AmbientInterpolation")["entries"]}
SPECS = {s["name"]: s for s in core.parameter_specs()}


def mapper_values(m):
    return dict(lights=m.GetNumberOfLights(), field_scale=m.GetFieldResolutionScale(),
                precision=m.GetFieldPrecision(), interpolation=m.GetAmbientInterpolation(),
                sample_distance=m.GetSampleDistance())


def table_values(q):
    return dict(lights=q["lights"], field_scale=q["field_scale"], precision=PRECISIONS[q["precision"]],
                interpolation=INTERPOLATIONS[q["interpolation"]], sample_distance=q["sample_distance"])


def test_table_order_and_balanced_is_the_defaults():
    assert [q["name"] for q in PRESETS] == [e["name"] for e in ENUM["entries"]] == ["interactive", "balanced", "high"]
    assert [q["value"] for q in PRESETS] == [0, 1, 2]
    assert not ENUM["invalidates_field"]
    balanced = next(q for q in PRESETS if q["name"] == "balanced")
    fresh = shadowless.vtkAmbientFieldVolumeMapper()
    assert fresh.GetQualityPreset() == fresh.BALANCED
    assert mapper_values(fresh) == table_values(balanced)
    assert balanced["lights"] == SPECS["NumberOfLights"]["default"]
    assert balanced["field_scale"] == SPECS["FieldResolutionScale"]["default"]
    assert balanced["sample_distance"] == SPECS["SampleDistance"]["default"]
    assert balanced["interpolation"] == core.render_defaults()["interpolation"]


@pytest.mark.parametrize("q", PRESETS, ids=[q["name"] for q in PRESETS])
def test_mapper_sets_the_table(q):
    m = shadowless.vtkAmbientFieldVolumeMapper()
    m.SetNumberOfLights(5)
    m.SetFieldPrecision(m.FLOAT16)
    m.SetQualityPreset(q["value"])
    assert m.GetQualityPreset() == q["value"]
    assert mapper_values(m) == table_values(q)
    helper = getattr(m, "SetQualityPresetTo" + q["name"].capitalize())
    m.SetNumberOfLights(5)
    helper()
    assert mapper_values(m) == table_values(q)


def test_mapper_later_settings_win_and_reselecting_reapplies():
    m = shadowless.vtkAmbientFieldVolumeMapper()
    high = next(q for q in PRESETS if q["name"] == "high")
    m.SetQualityPresetToHigh()
    m.SetNumberOfLights(7)
    assert m.GetNumberOfLights() == 7, "a setting after the preset wins"
    assert m.GetQualityPreset() == m.HIGH, "the preset last selected is still reported"
    assert m.GetFieldResolutionScale() == high["field_scale"], "the preset's other values stay"
    m.SetQualityPresetToHigh()
    assert m.GetNumberOfLights() == high["lights"], "selecting a preset again re-applies all of it"
    m.SetQualityPreset(99)
    assert m.GetQualityPreset() == m.HIGH, "clamped to the table's end"
    t = m.GetMTime()
    m.SetQualityPreset(m.HIGH)
    assert m.GetMTime() == t, "re-selecting a preset whose values are all in place changes nothing"
    assert "QualityPreset: 2" in str(m)


def _parse(argv):
    parser = cli.build_parser(core)
    return cli.apply_quality(parser.parse_args(cli.join_negative_values(parser, argv)), core)


@pytest.mark.parametrize("q", PRESETS, ids=[q["name"] for q in PRESETS])
def test_cli_quality_sets_the_table(q):
    args = _parse(["render", "in.nrrd", "-o", "x.png", "--quality", q["name"]])
    assert (args.lights, args.field_scale, args.precision, args.interpolation, args.sample_distance) == (
        q["lights"], q["field_scale"], q["precision"], q["interpolation"], q["sample_distance"])
    field = _parse(["field", "in.nrrd", "-o", "x.vti", "--quality", q["name"]])
    assert (field.lights, field.field_scale, field.precision) == (q["lights"], q["field_scale"], q["precision"])


def test_cli_explicit_options_win_in_any_order():
    for argv in (["--quality", "high", "--lights", "12", "--interpolation", "idw"],
                 ["--lights", "12", "--interpolation", "idw", "--quality", "high"]):
        args = _parse(["render", "in.nrrd", "-o", "x.png"] + argv)
        high = next(q for q in PRESETS if q["name"] == "high")
        assert args.lights == 12 and args.interpolation == "idw", argv
        assert args.field_scale == high["field_scale"] and args.precision == high["precision"], argv
    default = _parse(["render", "in.nrrd", "-o", "x.png"])
    assert default.quality == "balanced" and default.lights == SPECS["NumberOfLights"]["default"]


def test_cli_options():
    parser = cli.build_parser(core)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    opts = {f: a for a in sub.choices["render"]._actions for f in a.option_strings}
    assert list(opts["--quality"].choices) == [e["name"] for e in ENUM["entries"]]
    assert opts["--exposure"].default == SPECS["Exposure"]["default"]
    with pytest.raises(cli.CLIError, match=r"Exposure is -1; it must be in \[0, 16\]"):
        _parse(["render", "in.nrrd", "-o", "x.png", "--exposure", "-1"])
    with pytest.raises(cli.CLIError, match="invalid choice"):
        _parse(["render", "in.nrrd", "-o", "x.png", "--quality", "ultra"])


@pytest.mark.parametrize("q", PRESETS, ids=[q["name"] for q in PRESETS])
def test_python_quality_preset(q):
    kw = shadowless.quality_preset(q["name"])
    assert kw["field"] == dict(lights=q["lights"], field_scale=q["field_scale"], precision=q["precision"])
    assert kw["render"] == dict(interpolation=q["interpolation"], sample_distance=q["sample_distance"])


def test_python_quality_preset_unknown_and_keywords_work():
    with pytest.raises(ValueError, match="quality preset 'ultra' is unknown; known: interactive, balanced, high"):
        shadowless.quality_preset("ultra")
    import numpy as np

    v = np.zeros((6, 6, 6), np.float32)
    v[1:5, 1:5, 1:5] = 1
    kw = shadowless.quality_preset("interactive")
    f = core.compute_field(v, opacity=[(0, 0), (1, 0.5)], **{**kw["field"], "lights": 6})
    assert f.lights == 6 and f.precision == kw["field"]["precision"]
    img, _ = core.render(v, opacity=[(0, 0), (1, 0.5)], field=f, width=8, height=8, **kw["render"])
    assert img[..., 3].max() > 0


def test_exposure_property():
    m = shadowless.vtkAmbientFieldVolumeMapper()
    spec = SPECS["Exposure"]
    assert not spec["invalidates_field"]
    assert m.GetExposure() == spec["default"]
    assert (m.GetExposureMinValue(), m.GetExposureMaxValue()) == (spec["min"], spec["max"])
    m.SetExposure(1e9)
    assert m.GetExposure() == spec["max"]
    m.SetExposure(1.25)
    assert "Exposure: 1.25" in str(m)

"""Transfer-function presets users already have (shadowless.tfpresets): 3D Slicer's
presets.xml and .vp files and ParaView's transfer-function JSON, by name, next to ours."""

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import assert_bad_input, ball, run_cli

from shadowless import core, tfpresets  # noqa: E402  (a missing build must fail, not skip)


def _xml_numbers(name, attribute):
    root = ET.parse(tfpresets.SLICER_FILE).getroot()
    element = next(e for e in root.iter("VolumeProperty") if e.get("name") == name)
    values = [float(v) for v in element.get(attribute).split()]
    assert int(values[0]) == len(values) - 1
    return values[1:]


def test_slicer_ct_bone_is_the_xml_points():
    p = tfpresets.resolve(core, "CT-Bone", -1000.0, 2000.0)
    assert p.source == "slicer" and p.unit_distance == "voxel"
    np.testing.assert_array_equal(np.ravel(p.opacity), _xml_numbers("CT-Bone", "scalarOpacity"))
    np.testing.assert_array_equal(np.ravel(p.color), _xml_numbers("CT-Bone", "colorTransfer"))
    assert p.opacity[2] == (641.385, 0.715686)  # the numbers as Slicer spells them
    assert p.gradient_opacity is None  # "4 0 1 255 1": 1 everywhere, no effect
    assert p.lighting == dict(shade=1.0, ambient=0.1, diffuse=0.9, specular=0.2, specularPower=10.0)
    # Names as the source spells them: ours is lower case, and differs.
    ours = tfpresets.resolve(core, "ct-bone", -1000.0, 2000.0)
    assert ours.source == "shadowless" and ours.opacity != p.opacity


def test_every_slicer_preset_parses_and_one_has_a_gradient_opacity():
    presets = tfpresets.slicer_presets()
    assert len(presets) >= 28 and {"CT-Bone", "MR-Default", "CT-AAA", "US-Fetal"} <= set(presets)
    graded = {n: p.gradient_opacity for n, p in presets.items() if p.gradient_opacity}
    assert list(graded) == ["uCT-Skull"]
    np.testing.assert_array_equal(np.ravel(sorted(graded["uCT-Skull"])),
                                  np.ravel(sorted(np.reshape(_xml_numbers("uCT-Skull", "gradientOpacity"), (-1, 2)).tolist())))


def test_slicer_vp_file(tmp_path):
    vp = tmp_path / "bone.vp"
    vp.write_text("1\n1\n0.9\n0.1\n0.2\n10\n8 -3024 0 -16.4458 0 641.385 0.715686 3071 0.705882\n"
                  "4 0 1 255 1\n16 -3024 0 0 0 -16.4458 0.729412 0.254902 0.301961 641.385 "
                  "0.905882 0.815686 0.552941 3071 1 1 1\n")
    p = tfpresets.resolve(core, str(vp), 0.0, 1.0)
    ref = tfpresets.resolve(core, "CT-Bone", 0.0, 1.0)
    assert p.opacity == ref.opacity and p.color == ref.color and p.lighting == ref.lighting
    vp.write_text("1\n1\n0.9\n")
    with pytest.raises(tfpresets.PresetError, match="a Slicer .vp file has 9 lines, this one 3"):
        tfpresets.resolve(core, str(vp), 0.0, 1.0)


def test_paraview_presets_resolve_rescaled_onto_the_range(tmp_path):
    p = tfpresets.resolve(core, "X Ray", -1000.0, 3000.0)  # ColorSpace RGB: the points
    assert p.source == "paraview"
    assert p.color == [(-1000.0, 1, 1, 1), (3000.0, 0, 0, 0)]
    assert p.opacity == [(-1000.0, 0.0), (3000.0, 1.0)]  # ParaView's default ramp
    lab = tfpresets.resolve(core, "Viridis (matplotlib)", 0.0, 10.0)  # sampled: not RGB space
    assert len(lab.color) == tfpresets.SAMPLES and lab.color[0][0] == 0.0 and lab.color[-1][0] == 10.0
    assert tfpresets.resolve(core, "paraview:X Ray", 0, 1).source == "paraview"
    # A JSON ParaView exported, with opacity points (x, a, midpoint, sharpness).
    exported = tmp_path / "mine.json"
    exported.write_text(json.dumps([{"Name": "mine", "ColorSpace": "RGB",
                                     "RGBPoints": [0, 0, 0, 0, 1, 1, 0.5, 0],
                                     "Points": [0, 0, 0.5, 0, 0.4, 0.2, 0.5, 0, 1, 0.9, 0.5, 0]}]))
    m = tfpresets.resolve(core, str(exported), 100.0, 200.0)
    assert m.color == [(100.0, 0, 0, 0), (200.0, 1, 0.5, 0)]
    assert m.opacity == [(100.0, 0), (140.0, 0.2), (200.0, 0.9)]
    with pytest.raises(tfpresets.PresetError, match="indexed \\(categorical\\) colour map"):
        indexed = next(n for n, d in tfpresets.paraview_presets().items() if "IndexedColors" in d)
        tfpresets.resolve(core, f"paraview:{indexed}", 0, 1)


def test_unknown_name_lists_close_matches_on_one_line(tmp_path):
    with pytest.raises(tfpresets.PresetError) as e:
        tfpresets.resolve(core, "CT-Bonee", 0.0, 1.0)
    message = str(e.value)
    assert "\n" not in message and "'CT-Bonee' is no preset" in message
    assert "close matches: " in message and "CT-Bone" in message and "CT-Bones" in message
    path = tmp_path / "v.vti"
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    from shadowless import scene

    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(scene.image_data(ball(10, inside=1200, outside=-1000, dtype=np.int16)))
    w.Write()
    assert_bad_input(run_cli("render", path, "-o", tmp_path / "x.png", "--preset", "viridis"),
                     "--preset 'viridis' is no preset", "Viridis (matplotlib)", "ct-bone")


def test_cli_renders_a_slicer_preset_with_voxel_unit_distance(tmp_path):
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    from shadowless import scene

    path = tmp_path / "v.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(scene.image_data(ball(12, inside=1200, outside=-1000, dtype=np.int16),
                                    spacing=(0.5, 1.0, 2.0)))
    w.Write()
    stats = tmp_path / "s.json"
    r = run_cli("render", path, "-o", tmp_path / "x.png", "--backend", "cpu", "--mode", "dvr",
                "--preset", "CT-Bone", "--size", "16", "--stats", stats)
    assert r.returncode == 0, r.stderr
    params = json.loads(stats.read_text())["parameters"]
    assert params["preset"] == "CT-Bone" and params["preset_source"] == "slicer"
    assert params["opacity"] == [list(n) for n in tfpresets.resolve(core, "CT-Bone", 0, 1).opacity]
    assert params["unit_distance"] == pytest.approx(1.0)  # (0.5 * 1 * 2) ** (1/3): one voxel
    assert params["preset_lighting_not_applied"]["shade"] == 1.0
    # A preset's gradient opacity is applied by every backend (docs/core.md, "Gradient opacity").
    r = run_cli("render", path, "-o", tmp_path / "x.png", "--backend", "cpu", "--preset", "uCT-Skull",
                "--size", "16", "--stats", stats)
    assert r.returncode == 0, r.stderr
    params = json.loads(stats.read_text())["parameters"]
    skull = tfpresets.resolve(core, "uCT-Skull", 0, 1).gradient_opacity
    assert params["gradient_opacity"] == [list(n) for n in skull]

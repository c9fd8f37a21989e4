"""The error budget (ErrorBudget.h, docs/tradeoff.md "The error budget") through every door:
shadowless.core (optical_depth_per_cell, predict_field_error, choose_field_setting), the
command line (--max-field-error as "1%" or "0.01", the chosen setting and the prediction
in the stats JSON, the knobs it chooses refused beside it, a warning for an impossible
budget) and the VTK mapper (MaxFieldError: its range from the parameter table, the
choice used by the precompute over the properties, reported by GetLastPredictedFieldError).
"""

import json
import math

import numpy as np
import pytest

from conftest import run_cli

import shadowless
from shadowless import core

SPEC = {s["name"]: s for s in core.parameter_specs()}["MaxFieldError"]
OPACITY = [(0.0, 0.0), (0.3, 0.0), (1.0, 0.1)]  # a soft ball: budgets of 10 to 50% can be met


def ball(n=24):
    z, y, x = np.mgrid[:n, :n, :n].astype(np.float32)
    r = np.sqrt((x - n / 2) ** 2 + (y - n / 2) ** 2 + (z - n / 2) ** 2)
    return np.clip(1.2 - r / (0.35 * n), 0, 1).astype(np.float32)


def test_the_parameter_table():
    assert SPEC["min"] == 0 and SPEC["max"] == 1 and SPEC["default"] == 0 and SPEC["invalidates_field"]


def test_core_choice_is_monotone_and_reports_its_prediction():
    v = ball()
    last = 0.0
    for budget in (0.9, 0.5, 0.3, 0.2, 0.1, 0.05):
        c = core.choose_field_setting(v, budget, opacity=OPACITY, sampling="entry-exit-mean")
        assert c["sampling"] == "entry-exit-mean" and c["max_field_error"] == budget
        assert set(c) >= {"lights", "field_scale", "precision", "predicted_field_error", "optical_depth_per_cell",
                          "cost", "bytes", "met"}
        if c["met"]:
            assert c["predicted_field_error"] <= budget
            assert c["cost"] >= last, f"{budget}: a tighter budget picked a cheaper setting"
            last = c["cost"]
        tau = core.optical_depth_per_cell(v, field_scale=c["field_scale"], opacity=OPACITY)
        assert c["optical_depth_per_cell"] == pytest.approx(tau)
        assert c["predicted_field_error"] == pytest.approx(
            core.predict_field_error(c["lights"], c["field_scale"], c["precision"], c["sampling"], tau))
    assert last > 0
    impossible = core.choose_field_setting(v, 1e-9, opacity=OPACITY)
    assert not impossible["met"]
    with pytest.raises(ValueError, match="MaxFieldError"):
        core.choose_field_setting(v, 0.0, opacity=OPACITY)


def write_vti(tmp_path):
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    from mapper_scenes import image_data

    vti = tmp_path / "ball.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(vti))
    w.SetInputData(image_data(ball()))
    assert w.Write() == 1
    return vti


OPACITY_ARG = "--opacity=" + ",".join(f"{x:g}:{a:g}" for x, a in OPACITY)


@pytest.mark.parametrize("text", ["30%", "0.3"])
def test_cli_reports_the_choice(tmp_path, text):
    vti = write_vti(tmp_path)
    stats = tmp_path / "s.json"
    r = run_cli("render", vti, "-o", tmp_path / "x.png", "--backend", "cpu", "--size", "24x24", OPACITY_ARG,
                "--max-field-error", text, "--stats", stats, "--no-progress")
    assert r.returncode == 0, r.stderr
    s = json.loads(stats.read_text())
    expected = core.choose_field_setting(ball(), 0.3, opacity=OPACITY)
    assert expected["met"]
    assert s["parameters"]["max_field_error"] == pytest.approx(0.3)
    assert s["predicted_field_error"] == pytest.approx(expected["predicted_field_error"])
    budget = s["error_budget"]
    for key in ("lights", "field_scale", "precision"):
        assert budget[key] == expected[key]
        assert s["parameters"][key] == expected[key], key
    assert s["lights"] == expected["lights"] and s["field_precision"] == expected["precision"]


def test_cli_refuses_what_it_would_override_and_bad_values(tmp_path):
    vti = write_vti(tmp_path)
    r = run_cli("render", vti, "-o", tmp_path / "x.png", "--max-field-error", "1%", "--lights", "12", "--no-progress")
    assert r.returncode == 2 and "--max-field-error chooses" in r.stderr and "--lights" in r.stderr, r.stderr
    for bad in ("150%", "-0.1", "abc"):
        r = run_cli("render", vti, "-o", tmp_path / "x.png", f"--max-field-error={bad}", "--no-progress")
        assert r.returncode == 2 and "--max-field-error" in r.stderr, r.stderr
    r = run_cli("render", vti, "-o", tmp_path / "x.png", "--backend", "reference", "--max-field-error", "1%",
                "--no-progress")
    assert r.returncode == 2 and "--max-field-error" in r.stderr, r.stderr


def test_cli_warns_for_an_impossible_budget(tmp_path):
    vti = write_vti(tmp_path)
    stats = tmp_path / "s.json"
    r = run_cli("render", vti, "-o", tmp_path / "x.png", "--backend", "cpu", "--size", "16x16", OPACITY_ARG,
                "--max-field-error", "1e-9", "--stats", stats, "--no-progress")
    assert r.returncode == 0 and "no setting is predicted to meet it" in r.stderr, r.stderr
    assert json.loads(stats.read_text())["error_budget"]["met"] is False


def test_mapper_property():
    m = shadowless.vtkAmbientFieldVolumeMapper()
    assert m.GetMaxFieldError() == SPEC["default"]
    assert (m.GetMaxFieldErrorMinValue(), m.GetMaxFieldErrorMaxValue()) == (SPEC["min"], SPEC["max"])
    m.SetMaxFieldError(5.0)
    assert m.GetMaxFieldError() == SPEC["max"]
    m.SetMaxFieldError(-1.0)
    assert m.GetMaxFieldError() == SPEC["min"]
    assert m.GetLastPredictedFieldError() == -1.0


def test_mapper_precompute_uses_the_budget():
    from shadowless import scene as _scene

    try:
        _scene.require_display()
    except _scene.NoDisplayError as e:
        pytest.fail(f"this test renders through VTK/OpenGL: {e}", pytrace=False)
    from mapper_scenes import Scene, image_data, new_mapper

    m = new_mapper()
    m.SetNumberOfLights(7)  # the budget overrides it, and it keeps its value
    m.SetMaxFieldError(0.3)
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction

    s = Scene(m, image_data(ball()), size=24)
    op = vtkPiecewiseFunction()
    for x, a in OPACITY:
        op.AddPoint(x, a)
    s.volume.GetProperty().SetScalarOpacity(op)
    s.render()
    expected = core.choose_field_setting(ball(), 0.3, opacity=OPACITY)
    assert m.GetPrecomputeCount() == 1
    assert m.GetNumberOfLights() == 7
    assert m.GetLastBudgetNumberOfLights() == expected["lights"]
    assert m.GetLastBudgetFieldResolutionScale() == expected["field_scale"]
    # The mapper's table comes from VTK's own sampling of the TF: the same to a few parts in 1e3.
    assert math.isclose(m.GetLastPredictedFieldError(), expected["predicted_field_error"], rel_tol=0.02)
    dims = [m.GetFieldDimensions()[a] for a in range(3)]
    assert dims == list(core.compute_field(ball(), lights=1, field_scale=expected["field_scale"],
                                           opacity=OPACITY).dims)

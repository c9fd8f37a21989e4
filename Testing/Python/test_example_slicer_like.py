"""Examples/Python/slicer_like.py, the Slicer-like consumer, run on a synthetic DICOM series
off screen (EGL without a DISPLAY): the preset, the ROI, the transfer-function shift and
the mapper switch each change the image as they should, and nothing is NaN."""

import pathlib
import subprocess
import sys

import numpy as np
import pytest

from test_orientation import SPACING, UID, phantom, rotation, write_dicom_series

from shadowless import scene  # noqa: E402

EXAMPLE = pathlib.Path(__file__).resolve().parents[2] / "Examples" / "Python" / "slicer_like.py"


def test_slicer_like_example(tmp_path):
    scene.require_display()  # renders through VTK (EGL without DISPLAY): fails, not skips
    write_dicom_series(tmp_path / "ct", phantom(), SPACING, (-12.0, 4.0, 30.0),
                       rotation(2, 10.0), UID)
    r = subprocess.run([sys.executable, str(EXAMPLE), str(tmp_path / "ct"), "--frames",
                        str(tmp_path / "f"), "--size", "48", "--lights", "8", "--shift", "300"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"stdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert "Traceback" not in r.stderr
    assert f"series {UID}" in r.stdout and "preset CT-Bone (slicer)" in r.stdout
    f = {n: np.load(tmp_path / "f" / f"{n}.npy")
         for n in ("full", "roi", "roi_shifted", "roi_shifted_vtk")}
    for name, rgba in f.items():
        assert rgba.shape == (48, 48, 4) and np.isfinite(rgba).all(), name
    alpha = {n: rgba[..., 3] > 0.05 for n, rgba in f.items()}
    assert alpha["full"].sum() > 100
    # The ROI keeps the patient's right half (R > centre; the anterior view shows the
    # patient's right on the screen's left): the screen's right half goes dark.
    right = np.s_[:, 30:]
    assert alpha["full"][right].sum() > 20 and alpha["roi"][right].sum() == 0
    assert alpha["roi"][:, :18].sum() == pytest.approx(alpha["full"][:, :18].sum(), abs=4)
    # Shifting the TF up by 300 HU makes bone less opaque: less coverage, a changed image.
    assert alpha["roi_shifted"].sum() < alpha["roi"].sum()
    assert np.abs(f["roi_shifted"] - f["roi"]).max() > 0.1
    # VTK's mapper on the same input, property and planes: the same silhouette, other shading.
    overlap = (alpha["roi_shifted"] & alpha["roi_shifted_vtk"]).sum()
    union = (alpha["roi_shifted"] | alpha["roi_shifted_vtk"]).sum()
    assert union > 0 and overlap / union > 0.8, (overlap, union)
    assert alpha["roi_shifted_vtk"][right].sum() == 0
    assert np.abs(f["roi_shifted_vtk"] - f["roi_shifted"])[..., :3].max() > 0.05

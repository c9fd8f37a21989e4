"""Medical image files and DICOM series through SimpleITK (for shadowless.io).

ITK's image IOs keep what VTK 9.2's readers drop: NRRD space directions and axis kinds,
the MetaImage TransformMatrix, the NIfTI qform/sform (ITK takes the sform when it is a
rigid placement, else the qform), and for DICOM the ImageOrientationPatient and
ImagePositionPatient of each slice, the slices sorted along the slice normal (GDCM's
IPPSorter) and one series chosen by its SeriesInstanceUID. Every geometry comes back in
ITK's physical space, LPS (a NRRD in another space, and NIfTI's RAS, are converted by
ITK): point (i, j, k) lies at origin + direction @ (spacing * (i, j, k)).

Each function returns a dict: volume ([z, y, x] numpy array), spacing, origin, direction
(9 numbers, row-major; column j is index axis j in world axes), reader (the ITK IO that
read it) and, for DICOM, series. Errors are VolumeError (io.py) with one line naming the
input.
"""

import numpy as np

#: The ITK image IO of each file kind: the reader is chosen by the name, never guessed
#: from the content (ITK would read a PNG named x.nrrd as a PNG).
IMAGE_IOS = {"nrrd": "NrrdImageIO", "meta": "MetaImageIO", "nifti": "NiftiImageIO"}

#: Slices of a DICOM series may be this far (relative to the median gap) from evenly
#: spaced; a larger deviation means a missing or duplicated slice, and is refused.
SLICE_GAP_TOLERANCE = 0.01


def sitk(error, what):
    """The SimpleITK module, or error(message) naming the package when it is missing."""
    try:
        import SimpleITK
    except ImportError:
        raise error(f"reading {what} needs SimpleITK, which is not importable here "
                    "(pip install SimpleITK; scripts/setup.sh installs it)") from None
    return SimpleITK


def itk_reason(exc):
    """The last line of an ITK exception: what went wrong, without ITK's file and line."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    lines = [line for line in lines if not line.startswith(("Exception thrown", "/"))]
    text = lines[-1] if lines else str(exc).strip()
    return text.replace("ITK ERROR: ", "")


def file_information(error, p, kind, not_readable):
    """(reader, size (x, y, z...), components, bytes per component) from the header only;
    not_readable() when the IO cannot read it at all."""
    s = sitk(error, f"a {kind.upper() if kind != 'meta' else 'MetaImage'} file")
    reader = s.ImageFileReader()
    reader.SetImageIO(IMAGE_IOS[kind])
    reader.SetFileName(str(p))
    try:
        reader.ReadImageInformation()
    except RuntimeError as e:
        raise not_readable(itk_reason(e)) from None
    size = tuple(int(n) for n in reader.GetSize())
    pixel = s.Image([1] * reader.GetDimension(), reader.GetPixelID())
    itemsize = np.dtype(s.GetArrayViewFromImage(pixel).dtype).itemsize
    return reader, size, int(reader.GetNumberOfComponents()), itemsize


def read_file(error, p, reader, what="it"):
    """Read a file whose information file_information() read; the image as a dict.
    `what` names the part read in the error (e.g. "its gzip data")."""
    try:
        image = reader.Execute()
    except RuntimeError as e:
        raise error(f"input '{p}': {reader.GetImageIO()} cannot read {what}: {itk_reason(e)}") from None
    return _as_dict(image, reader.GetImageIO())


def series_ids(error, p):
    s = sitk(error, "a DICOM series")
    try:
        return s, list(s.ImageSeriesReader.GetGDCMSeriesIDs(str(p)))
    except RuntimeError as e:
        raise error(f"input '{p}': GDCM cannot scan the directory: {itk_reason(e)}") from None


def read_dicom_series(error, p, series=None):
    """One DICOM series of a directory, slices sorted by ImagePositionPatient along the
    normal of ImageOrientationPatient; rescale slope and intercept applied (GDCM)."""
    s, ids = series_ids(error, p)
    if not ids:
        raise error(f"input '{p}': no DICOM series was found in the directory")
    if series is None and len(ids) > 1:
        listed = ", ".join(
            f"{uid} ({len(s.ImageSeriesReader.GetGDCMSeriesFileNames(str(p), uid))} files)"
            for uid in ids)
        raise error(f"input '{p}' holds {len(ids)} DICOM series: {listed}; choose one with "
                    "--series UID")
    uid = ids[0] if series is None else _series_uid(error, p, ids, series)
    files = s.ImageSeriesReader.GetGDCMSeriesFileNames(str(p), uid)
    reader = s.ImageSeriesReader()
    reader.SetFileNames(files)
    reader.MetaDataDictionaryArrayUpdateOn()
    shown = s.ProcessObject.GetGlobalWarningDisplay()
    s.ProcessObject.SetGlobalWarningDisplay(False)  # uneven slices: _check_slice_gaps says it
    try:
        image = reader.Execute()
    except RuntimeError as e:
        raise error(f"input '{p}': series {uid}: GDCM cannot read it: {itk_reason(e)}") from None
    finally:
        s.ProcessObject.SetGlobalWarningDisplay(shown)
    out = _as_dict(image, "GDCMImageIO")
    if len(files) > 1:
        _check_slice_gaps(error, p, uid, reader, len(files), out)
    out["series"] = uid
    return out


def _series_uid(error, p, ids, series):
    """The series UID the user named: in full, or a prefix matching exactly one."""
    if series in ids:
        return series
    matches = [uid for uid in ids if uid.startswith(series)]
    if len(matches) == 1:
        return matches[0]
    raise error(f"--series '{series}' {'matches several' if matches else 'is none'} of the "
                f"{len(ids)} DICOM series in '{p}': {', '.join(ids)}")


def _check_slice_gaps(error, p, uid, reader, count, image):
    """Refuse slices that are not evenly spaced along the normal (a missing or a duplicated
    slice): rendered with one spacing, such a volume would be distorted."""
    normal = np.reshape(image["direction"], (3, 3))[:, 2]
    positions = []
    for i in range(count):
        if not reader.HasMetaDataKey(i, "0020|0032"):
            return  # no ImagePositionPatient (e.g. a secondary capture): GDCM sorted by name
        text = reader.GetMetaData(i, "0020|0032")
        positions.append(float(np.dot(normal, [float(v) for v in text.split("\\")[:3]])))
    gaps = np.diff(positions)
    median = float(np.median(gaps))
    worst = float(np.max(np.abs(gaps - median)))
    if median <= 0 or worst > SLICE_GAP_TOLERANCE * median:
        raise error(
            f"input '{p}': series {uid}: its {count} slices are not evenly spaced along the "
            f"slice normal: gaps from {gaps.min():.6g} to {gaps.max():.6g} mm (median "
            f"{median:.6g}), beyond the limit of {100 * SLICE_GAP_TOLERANCE:g}% (a missing or "
            "duplicated slice?)")


def _as_dict(image, reader_name):
    s = sitk(ValueError, "an image")
    dimension = image.GetDimension()
    array = s.GetArrayFromImage(image)  # [z, y, x] (or [y, x]), a copy
    if dimension == 2:
        array = array[np.newaxis]
    components = image.GetNumberOfComponentsPerPixel()
    spacing = list(image.GetSpacing()) + [1.0] * (3 - dimension)
    origin = list(image.GetOrigin()) + [0.0] * (3 - dimension)
    d = np.eye(3)
    d[:dimension, :dimension] = np.reshape(image.GetDirection(), (dimension, dimension))
    return dict(volume=array, spacing=tuple(float(v) for v in spacing[:3]),
                origin=tuple(float(v) for v in origin[:3]),
                direction=tuple(float(v) for v in d.ravel()),
                components=components, dimension=dimension, reader=reader_name)

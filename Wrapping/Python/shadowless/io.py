"""Volume input and field/image output through VTK (imported lazily, on first use).

Readers, chosen by the name of the input:

=====================  ==========================
``.nrrd``, ``.nhdr``   ``vtkNrrdReader``
``.mha``, ``.mhd``     ``vtkMetaImageReader``
``.vti``               ``vtkXMLImageDataReader``
``.nii``, ``.nii.gz``  ``vtkNIFTIImageReader``
a directory            ``vtkDICOMImageReader`` (one series of DICOM slices)
=====================  ==========================

Volumes come back as ``(array, spacing, origin)``: a numpy array indexed ``[z, y, x]``
(C order, VTK's x-fastest point order, sharing VTK's buffer where it can), and the
``(x, y, z)`` spacing and origin of the point grid. The rescale slope and intercept of
NIfTI and DICOM files are applied (CT becomes Hounsfield units). Direction matrices are
not applied: the volume is taken as axis-aligned; for NIfTI the origin is what
vtkNIFTIImageReader gives (0: the qform/sform placement is not applied).
"""

import os
import pathlib
import re
import warnings

import numpy as np

__all__ = [
    "SUPPORTED_INPUTS",
    "VolumeError",
    "VTKWarning",
    "read_volume",
    "write_field_vti",
    "read_field_vti",
    "write_png",
    "FIELD_ARRAY_NAME",
]

#: The inputs read_volume accepts, as shown in error messages.
SUPPORTED_INPUTS = (
    ".nrrd", ".nhdr", ".mha", ".mhd", ".vti", ".nii", ".nii.gz", "a DICOM directory",
)

#: Name of the point-data array holding the field in a .vti.
FIELD_ARRAY_NAME = "AmbientField"

# numpy dtypes the core does not take, and the lossless (or nearest) one they become.
_WIDEN = {
    np.dtype(np.int8): np.int16,
    np.dtype(np.bool_): np.uint8,
    np.dtype(np.uint32): np.float64,
    np.dtype(np.int64): np.float64,
    np.dtype(np.uint64): np.float64,
    np.dtype(np.float16): np.float32,
}


class VolumeError(ValueError):
    """A volume or image file that cannot be read or written as asked."""


# ---- VTK error capture ------------------------------------------------------------------


class VTKWarning(UserWarning):
    """A warning VTK gave while reading or writing a file (not fatal)."""


class _VTKMessages:
    """Collects what VTK reports while a reader or writer runs, instead of printing it:
    ErrorEvent/WarningEvent of the algorithm and its executive, and the generic messages
    that go straight to the output window and vtkLogger (e.g. vtkImageReader's "File
    operation failed" for a truncated file). Use as a context manager around Update()."""

    def __init__(self, *objects):
        from vtkmodules.util.misc import calldata_type
        from vtkmodules.util.vtkConstants import VTK_STRING

        self.errors = []
        self.warnings = []

        @calldata_type(VTK_STRING)
        def on_error(_obj, _event, message=None):
            self.errors.append(_clean(message))

        @calldata_type(VTK_STRING)
        def on_warning(_obj, _event, message=None):
            self.warnings.append(_clean(message))

        # Keep the callables alive as long as the observers.
        self._callbacks = (on_error, on_warning)
        for obj in objects:
            if obj is None:
                continue
            obj.AddObserver("ErrorEvent", on_error)
            obj.AddObserver("WarningEvent", on_warning)

    def __enter__(self):
        from vtkmodules.vtkCommonCore import vtkLogger, vtkOutputWindow, vtkStringOutputWindow

        self._previous_window = vtkOutputWindow.GetInstance()
        self._window = vtkStringOutputWindow()
        vtkOutputWindow.SetInstance(self._window)
        self._verbosity = vtkLogger.GetCurrentVerbosityCutoff()
        vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
        return self

    def __exit__(self, *exc):
        from vtkmodules.vtkCommonCore import vtkLogger, vtkOutputWindow

        vtkOutputWindow.SetInstance(self._previous_window)
        vtkLogger.SetStderrVerbosity(self._verbosity)
        text = self._window.GetOutput() or ""
        for block in re.split(r"\n\s*\n", text):
            block = block.strip()
            if not block:
                continue
            if block.startswith("ERROR"):
                self.errors.append(_clean(block))
            elif "Warning" in block.split("\n", 1)[0]:
                self.warnings.append(_clean(block))
        return False

    def first_error(self):
        """The first error, or the first warning that reports a failure (a short read)."""
        for message in self.errors:
            if message:
                return message
        for message in self.warnings:
            if "fail" in message.lower():
                return message
        return None

    def other_warnings(self):
        return [m for m in self.warnings if m and "fail" not in m.lower()]


def _clean(message):
    """The text of a VTK message without its 'ERROR: In file, line' header and class prefix."""
    if message is None:
        return ""
    if isinstance(message, bytes):
        message = message.decode("utf-8", "replace")
    lines = [line.strip() for line in str(message).splitlines() if line.strip()]
    lines = [
        line
        for line in lines
        if not line.startswith(("ERROR: In ", "Warning: In ", "Generic Warning: In "))
    ]
    text = " ".join(lines)
    # "vtkNrrdReader (0x55d0c0): message" -> "message"
    if text.startswith("vtk") and "): " in text:
        text = text.split("): ", 1)[1]
    return text.strip()


def _watched(algorithm):
    return _VTKMessages(algorithm, algorithm.GetExecutive())


# ---- reading ----------------------------------------------------------------------------


def _kind(path):
    """The reader kind for a path, or None when the name is not recognised."""
    if path.is_dir():
        return "dicom"
    name = path.name.lower()
    if name.endswith(".nii.gz") or name.endswith(".nii"):
        return "nifti"
    suffix = path.suffix.lower()
    return {
        ".nrrd": "nrrd",
        ".nhdr": "nrrd",
        ".mha": "meta",
        ".mhd": "meta",
        ".vti": "vti",
    }.get(suffix)


_FORMAT_NAMES = {"nrrd": "NRRD", "meta": "MetaImage", "nifti": "NIfTI"}


def _supported():
    return ", ".join(SUPPORTED_INPUTS)


def read_volume(path):
    """Read a scalar volume; returns (array [z, y, x], spacing (x, y, z), origin (x, y, z)).

    Raises FileNotFoundError for a missing input and VolumeError (a ValueError) for an
    unknown format, a file VTK cannot read, no scalars, multi-component scalars or an
    empty extent. The message names the input.
    """
    volume, spacing, origin, _image = _read(path)
    return volume, spacing, origin


def _read(path, array_name=None):
    p = pathlib.Path(os.fspath(path))
    if not p.exists():
        raise FileNotFoundError(f"input '{p}' does not exist")
    kind = _kind(p)
    if kind is None:
        raise VolumeError(
            f"input '{p}': unknown volume format '{''.join(p.suffixes) or p.name}'; "
            f"supported: {_supported()}"
        )
    from vtkmodules import vtkIOImage, vtkIOXML

    if kind == "nrrd":
        reader = vtkIOImage.vtkNrrdReader()
        reader.SetFileName(str(p))
    elif kind == "meta":
        reader = vtkIOImage.vtkMetaImageReader()
        reader.SetFileName(str(p))
    elif kind == "vti":
        reader = vtkIOXML.vtkXMLImageDataReader()
        reader.SetFileName(str(p))
    elif kind == "nifti":
        reader = vtkIOImage.vtkNIFTIImageReader()
        reader.SetFileName(str(p))
    else:
        reader = vtkIOImage.vtkDICOMImageReader()
        reader.SetDirectoryName(str(p))

    if kind in _FORMAT_NAMES and not reader.CanReadFile(str(p)):
        raise VolumeError(f"input '{p}' is not a readable {_FORMAT_NAMES[kind]} file")

    with _watched(reader) as messages:
        reader.Update()
    error = messages.first_error()
    image = reader.GetOutput()
    extent = image.GetExtent() if image is not None else (0, -1, 0, -1, 0, -1)
    empty = extent[1] < extent[0] or extent[3] < extent[2] or extent[5] < extent[4]
    if kind == "dicom" and empty:
        detail = f" ({error})" if error else ""
        raise VolumeError(f"input '{p}': no DICOM series was found in the directory{detail}")
    if error:
        # The readers report truncated or malformed files as errors, with partial output.
        raise VolumeError(f"input '{p}': {error}")
    if empty:
        raise VolumeError(f"input '{p}': the volume has an empty extent {tuple(extent)}")
    for message in messages.other_warnings():
        warnings.warn(f"input '{p}': {message}", VTKWarning, stacklevel=3)

    point_data = image.GetPointData()
    scalars = point_data.GetArray(array_name) if array_name else None
    if scalars is None:
        scalars = point_data.GetScalars()
    if scalars is None:
        names = [point_data.GetArrayName(i) for i in range(point_data.GetNumberOfArrays())]
        names = [n for n in names if n is not None]
        if len(names) == 1:
            scalars = point_data.GetArray(names[0])
        elif names:
            raise VolumeError(
                f"input '{p}' has no active point scalars and {len(names)} point arrays "
                f"({', '.join(names)}); mark one as the scalars"
            )
        if scalars is None:
            raise VolumeError(f"input '{p}' has no point scalars")
    components = scalars.GetNumberOfComponents()
    if components != 1:
        raise VolumeError(
            f"input '{p}': scalars '{scalars.GetName() or ''}' have {components} components per "
            "point; only single-component scalars are supported"
        )

    from vtkmodules.util.numpy_support import vtk_to_numpy

    nx = extent[1] - extent[0] + 1
    ny = extent[3] - extent[2] + 1
    nz = extent[5] - extent[4] + 1
    values = vtk_to_numpy(scalars)  # shares VTK's buffer and keeps the array alive
    if values.size != nx * ny * nz:
        raise VolumeError(
            f"input '{p}': {values.size} scalars for an extent of {nx} x {ny} x {nz} points"
        )
    volume = values.reshape(nz, ny, nx)

    slope, intercept = 1.0, 0.0
    if kind in ("nifti", "dicom"):
        slope = float(reader.GetRescaleSlope())
        if kind == "nifti":
            intercept = float(reader.GetRescaleIntercept())
        else:
            intercept = float(reader.GetRescaleOffset())
        if kind == "nifti" and slope == 0.0:  # NIfTI: scl_slope 0 means "not scaled"
            slope, intercept = 1.0, 0.0
    if slope != 1.0 or intercept != 0.0:
        volume = _rescale(volume, slope, intercept)
    elif volume.dtype in _WIDEN:
        volume = volume.astype(_WIDEN[volume.dtype])

    spacing = tuple(float(s) for s in image.GetSpacing())
    origin0 = image.GetOrigin()
    # A non-zero extent start moves the first point.
    origin = tuple(float(origin0[a] + extent[2 * a] * spacing[a]) for a in range(3))
    return volume, spacing, origin, image


def _rescale(volume, slope, intercept):
    """slope * v + intercept, as int16 when that is exact and fits, else float32."""
    out = volume.astype(np.float64) * slope + intercept
    integral = float(slope).is_integer() and float(intercept).is_integer()
    if integral and np.issubdtype(volume.dtype, np.integer) and out.size:
        lo, hi = out.min(), out.max()
        if lo >= np.iinfo(np.int16).min and hi <= np.iinfo(np.int16).max:
            return out.astype(np.int16)
    return out.astype(np.float32)


# ---- the field as .vti --------------------------------------------------------------------


def _check_output(path, suffixes, what):
    p = pathlib.Path(os.fspath(path))
    if not p.name.lower().endswith(tuple(suffixes)):
        raise VolumeError(f"{what} '{p}' must end with {' or '.join(suffixes)}")
    parent = p.parent if str(p.parent) else pathlib.Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"{what} '{p}': directory '{parent}' does not exist")
    if p.is_dir():
        raise IsADirectoryError(f"{what} '{p}' is a directory")
    return p


def write_field_vti(path, field):
    """Write a Field as a .vti: point data "AmbientField" (float32) on the field grid,
    spacing = the cell size, origin = the first cell centre (cells become points)."""
    import json

    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkStringArray
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    p = _check_output(path, (".vti",), "field output")
    image = vtkImageData()
    image.SetDimensions(*field.dims)
    image.SetSpacing(*field.spacing)
    image.SetOrigin(*field.first_cell_center)
    values = np.array(field.values, dtype=np.float32, copy=True).reshape(-1)
    array = numpy_to_vtk(values, deep=True)
    array.SetName(FIELD_ARRAY_NAME)
    image.GetPointData().SetScalars(array)
    meta = vtkStringArray()
    meta.SetName("ShadowlessParameters")
    params = _jsonable(field.parameters)
    params["opacity_hash"] = str(field.opacity_hash)  # a uint64: a string, exactly
    meta.InsertNextValue(json.dumps(params, sort_keys=True))
    image.GetFieldData().AddArray(meta)

    writer = vtkXMLImageDataWriter()
    writer.SetFileName(str(p))
    writer.SetInputData(image)
    with _watched(writer) as messages:
        ok = writer.Write()
    if not ok or messages.first_error():
        reason = messages.first_error() or "vtkXMLImageDataWriter failed"
        raise OSError(f"cannot write field '{p}': {reason}")
    return p


def read_field_vti(path):
    """Read a field written by write_field_vti back as a shadowless.core.Field."""
    import json

    from . import core

    p = pathlib.Path(os.fspath(path))
    if p.exists() and _kind(p) != "vti":
        raise VolumeError(f"field '{p}' must be a .vti written by 'shadowless field'")
    volume, spacing, origin, image = _read(p, array_name=FIELD_ARRAY_NAME)
    if image.GetPointData().GetArray(FIELD_ARRAY_NAME) is None:
        raise VolumeError(f"field '{p}' has no point array '{FIELD_ARRAY_NAME}'")
    volume = np.asarray(volume, dtype=np.float32)
    lights = 0
    precision = "float32"
    opacity_hash = 0
    meta = image.GetFieldData().GetAbstractArray("ShadowlessParameters")
    if meta is not None and meta.GetNumberOfValues() > 0:
        try:
            params = json.loads(meta.GetValue(0))
            lights = int(params.get("lights", 0))
            precision = params.get("precision", "float32")
            opacity_hash = int(params.get("opacity_hash", 0))
        except (ValueError, TypeError):
            pass
    grid_origin = tuple(o - 0.5 * s for o, s in zip(origin, spacing))
    return core.Field.from_values(
        volume, spacing, grid_origin, precision=precision, lights=lights, opacity_hash=opacity_hash
    )


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# ---- PNG ----------------------------------------------------------------------------------


def to_rgb8(rgba):
    """(h, w, 3) uint8 from an RGBA float image whose RGB is already composited over the
    background (as render() returns it): clipped to [0, 1], times 255, rounded."""
    a = np.asarray(rgba)
    if a.ndim != 3 or a.shape[2] not in (3, 4) or a.shape[0] < 1 or a.shape[1] < 1:
        raise VolumeError(f"image must have shape (height, width, 4), got {a.shape}")
    rgb = np.nan_to_num(a[..., :3].astype(np.float64), nan=0.0, posinf=1.0, neginf=0.0)
    return np.rint(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.uint8)


def write_png(path, rgba):
    """Write an (h, w, 4) float image, top row first, as an 8-bit RGB PNG (vtkPNGWriter).

    RGB is written as it is (render() has composited it over the background already),
    clipped to [0, 1] and rounded to 8 bits; alpha is dropped.
    """
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.util.vtkConstants import VTK_UNSIGNED_CHAR
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOImage import vtkPNGWriter

    p = _check_output(path, (".png",), "PNG output")
    rgb8 = to_rgb8(rgba)
    h, w = rgb8.shape[:2]
    # vtkImageData rows run bottom to top; the PNG writer puts the last row on top.
    flat = np.ascontiguousarray(rgb8[::-1]).reshape(-1, 3)
    array = numpy_to_vtk(flat, deep=True, array_type=VTK_UNSIGNED_CHAR)
    array.SetName("RGB")
    image = vtkImageData()
    image.SetDimensions(w, h, 1)
    image.GetPointData().SetScalars(array)
    writer = vtkPNGWriter()
    writer.SetFileName(str(p))
    writer.SetInputData(image)
    with _watched(writer) as messages:
        writer.Write()
    error = messages.first_error()
    if error or not p.is_file():
        raise OSError(f"cannot write PNG '{p}': {error or 'vtkPNGWriter failed'}")
    return p

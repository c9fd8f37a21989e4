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
not applied: the volume is taken as axis-aligned, so a rotation (of a .vti, a NRRD's
space directions, a MetaImage TransformMatrix) only turns the view and is accepted, and a
reflection, which would mirror the volume, or a shear or scale is refused; for NIfTI the
origin is what vtkNIFTIImageReader gives (0: the qform/sform placement is not applied).

Where VTK's readers misread a header or let a defect pass (_headers.py), read_volume
checks the file itself: a NRRD whose first axis has 9 points or fewer is read on its own
axes (vtkNrrdReader would take that axis for components), one with spacing 0 or a vector
axis is named as such, and raw NRRD or MetaImage data shorter than the header promises
are refused as truncated. docs/reliability.md ("Bad input") lists every check.
"""

import os
import pathlib
import re
import warnings

import numpy as np

from . import _headers

__all__ = [
    "SUPPORTED_INPUTS",
    "VolumeError",
    "VTKWarning",
    "read_volume",
    "write_field_vti",
    "read_field_vti",
    "write_png",
    "read_image",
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


_FORMAT_NAMES = {"nrrd": "NRRD", "meta": "MetaImage", "nifti": "NIfTI", "vti": "VTK XML image (.vti)"}


def _supported():
    return ", ".join(SUPPORTED_INPUTS)


def read_volume(path):
    """Read a scalar volume; returns (array [z, y, x], spacing (x, y, z), origin (x, y, z)).

    Raises FileNotFoundError for a missing input and VolumeError (a ValueError) for an
    empty, unknown, mislabelled, truncated or unreadable file, no scalars, multi-component
    scalars, an empty extent, a spacing shadowless.core refuses (core.check_spacing), a
    direction matrix that is no rotation, or scalars none of which is finite. The message
    is one line naming the input, the value and the limit.
    """
    volume, spacing, origin, _image = _read(path)
    return volume, spacing, origin


def _read(path, array_name=None):
    p = pathlib.Path(os.fspath(path))
    kind = _input_kind(p)
    nrrd = _nrrd_checks(p) if kind == "nrrd" else None
    meta = _metaimage_checks(p) if kind == "meta" else None
    reader = _reader(kind, p)
    if kind in _FORMAT_NAMES and not reader.CanReadFile(str(p)):
        raise _not_readable(p, _FORMAT_NAMES[kind])
    if nrrd is not None:
        data, offset = _nrrd_data(p, nrrd.header)
        _check_data_size(p, reader, data, offset, f"'sizes: {nrrd.header.get('sizes')}'")
    if meta is not None:
        data, offset = meta.data_file(p)
        _check_data_size(p, reader, data, offset, f"'DimSize = {meta.fields.get('DimSize')}'")
    image, extent = _update(p, kind, reader)
    scalars = _scalars(p, image, array_name)
    volume, spacing = _point_values(p, image, extent, scalars, nrrd, reader)
    volume = _rescaled(kind, reader, volume)
    origin0 = image.GetOrigin()
    # A non-zero extent start moves the first point.
    origin = tuple(float(origin0[a] + extent[2 * a] * spacing[a]) for a in range(3))
    _check_spacing(p, spacing)
    m = image.GetDirectionMatrix()
    _check_direction(p, [[m.GetElement(r, c) for c in range(3)] for r in range(3)],
                     "its direction matrix")
    _check_finite(p, volume)
    return volume, spacing, origin, image


def _input_kind(p):
    if not p.exists():
        raise FileNotFoundError(f"input '{p}' does not exist")
    kind = _kind(p)
    if kind is None:
        raise VolumeError(
            f"input '{p}': unknown volume format '{''.join(p.suffixes) or p.name}'; "
            f"supported: {_supported()}"
        )
    if kind != "dicom" and p.stat().st_size == 0:
        raise VolumeError(f"input '{p}' is empty (0 bytes)")
    return kind


def _reader(kind, p):
    from vtkmodules import vtkIOImage, vtkIOXML

    if kind == "dicom":
        reader = vtkIOImage.vtkDICOMImageReader()
        reader.SetDirectoryName(str(p))
        return reader
    reader = {
        "nrrd": vtkIOImage.vtkNrrdReader,
        "meta": vtkIOImage.vtkMetaImageReader,
        "vti": vtkIOXML.vtkXMLImageDataReader,
        "nifti": vtkIOImage.vtkNIFTIImageReader,
    }[kind]()
    reader.SetFileName(str(p))
    return reader


def _not_readable(p, what):
    looks = _headers.looks_like(p)
    return VolumeError(
        f"input '{p}' is not a readable {what} file" + (f": it looks like {looks}" if looks else "")
    )


def _header_field(p, parse):
    try:
        return parse(p)
    except _headers.HeaderError as e:
        raise VolumeError(f"input '{p}': {e}") from None


def _update(p, kind, reader):
    """Run the reader; (image, extent), or VolumeError with VTK's first error."""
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
        warnings.warn(f"input '{p}': {message}", VTKWarning, stacklevel=4)
    return image, extent


def _scalars(p, image, array_name):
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
    return scalars


def _point_values(p, image, extent, scalars, nrrd, reader):
    """(volume [z, y, x], spacing): the scalars on the image's points, or on the NRRD's
    own axes where vtkNrrdReader took its first axis for components."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    dims = [extent[2 * a + 1] - extent[2 * a] + 1 for a in range(3)]
    components = scalars.GetNumberOfComponents()
    _check_scalar_type(p, scalars)
    values = vtk_to_numpy(scalars)  # shares VTK's buffer and keeps the array alive
    if nrrd is not None and _nrrd_axis0_taken(nrrd, dims, components):
        return _nrrd_volume(nrrd, reader, values), nrrd.spacing
    if components != 1:
        raise VolumeError(
            f"input '{p}': scalars '{scalars.GetName() or ''}' have {components} components per "
            "point; only single-component scalars are supported"
        )
    if values.size != dims[0] * dims[1] * dims[2]:
        raise VolumeError(
            f"input '{p}': {values.size} scalars for an extent of {dims[0]} x {dims[1]} x "
            f"{dims[2]} points"
        )
    return values.reshape(dims[::-1]), tuple(float(s) for s in image.GetSpacing())


def _check_scalar_type(p, scalars):
    """Every VTK integer and floating-point type is read (_WIDEN converts those the core
    does not take); bits (vtkBitArray) are refused."""
    from vtkmodules.util.numpy_support import get_vtk_to_numpy_typemap
    from vtkmodules.util.vtkConstants import VTK_BIT

    scalar_type = scalars.GetDataType()
    if scalar_type == VTK_BIT or scalar_type not in get_vtk_to_numpy_typemap():
        raise VolumeError(
            f"input '{p}': scalars '{scalars.GetName() or ''}' are of VTK type "
            f"{scalars.GetDataTypeAsString()}, which is not supported; store them as an integer "
            "or floating-point type (e.g. unsigned char)"
        )


def _rescaled(kind, reader, volume):
    """The rescale slope and intercept of NIfTI and DICOM applied; dtypes the core does not
    take widened (_WIDEN)."""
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
        return _rescale(volume, slope, intercept)
    if volume.dtype in _WIDEN:
        return volume.astype(_WIDEN[volume.dtype])
    return volume


# ---- the checks of the geometry and the values --------------------------------------------

#: How far a direction matrix D may be from a rotation: max |D^T D - I| (matrices printed
#: with 4 to 6 digits pass; a shear or a scale does not).
DIRECTION_TOLERANCE = 1e-3


def _check_spacing(p, spacing):
    """The spacing shadowless.core accepts (Limits.h, core.check_spacing)."""
    from . import core

    try:
        core.check_spacing(tuple(float(s) for s in spacing))
    except ValueError as e:
        raise VolumeError(f"input '{p}': {e}") from None


def _check_direction(p, matrix, what):
    """Volumes are read axis-aligned: a rotation only turns the view and is accepted; a
    reflection would mirror the volume and anything else shear or scale it: refused."""
    d = np.asarray(matrix, dtype=np.float64).reshape(3, 3)
    shown = "(" + ", ".join(f"{v:g}" for v in d.ravel()) + ")"
    if not np.all(np.isfinite(d)):
        raise VolumeError(f"input '{p}': {what} {shown} is not finite")
    error = float(np.abs(d.T @ d - np.eye(3)).max())
    if error > DIRECTION_TOLERANCE:
        raise VolumeError(
            f"input '{p}': {what} {shown} is not a rotation: max |D^T D - I| is {error:.3g}, "
            f"the limit {DIRECTION_TOLERANCE:g} (a volume is read axis-aligned; it cannot be "
            "sheared or scaled)"
        )
    det = float(np.linalg.det(d))
    if det < 0.0:
        raise VolumeError(
            f"input '{p}': {what} {shown} is a reflection (determinant {det:.3g}); read "
            "axis-aligned, the volume would render mirrored: flip one axis of the data and "
            "of the matrix first"
        )


def _check_finite(p, volume):
    """Refuse scalars none of which is finite (an empty image, or a broken file)."""
    if volume.dtype.kind != "f":
        return
    if not any(np.isfinite(slab).any() for slab in volume):  # stops at the first finite slab
        raise VolumeError(
            f"input '{p}': none of its {volume.size} {volume.dtype} scalars is finite "
            "(all NaN or infinite): nothing would be visible"
        )


def _check_data_size(p, reader, data, offset, promise):
    """Refuse uncompressed data shorter than the header promises: vtkNrrdReader says only
    "File operation failed", vtkMetaImageReader nothing (MetaIO writes to std::cerr)."""
    if data is None:
        return
    if not data.is_file():
        raise FileNotFoundError(f"input '{p}': its data file '{data}' does not exist")
    from vtkmodules.util.numpy_support import get_vtk_to_numpy_typemap
    from vtkmodules.vtkCommonCore import vtkDataArray

    with _watched(reader) as messages:
        reader.UpdateInformation()
    if messages.first_error():
        raise VolumeError(f"input '{p}': {messages.first_error()}")
    e = reader.GetDataExtent()
    count = reader.GetNumberOfScalarComponents()
    for a in range(3):
        count *= e[2 * a + 1] - e[2 * a] + 1
    scalar_type = reader.GetDataScalarType()
    need = count * np.dtype(get_vtk_to_numpy_typemap()[scalar_type]).itemsize
    have = data.stat().st_size - offset
    if have < need:
        where = f"the file holds {have} bytes after its {offset}-byte header" if data == p \
            else f"its data file '{data}' holds {have} bytes"
        type_name = vtkDataArray.CreateDataArray(scalar_type).GetDataTypeAsString()
        raise VolumeError(
            f"input '{p}': its header promises {promise}, {count} {type_name} values "
            f"({need} bytes), but {where}: the file is truncated"
        )


def _metaimage_checks(p):
    """The MetaImage header; refuses a TransformMatrix that is no rotation (VTK drops it)."""
    header = _headers.read_metaimage_header(p)
    direction = _header_field(p, lambda _p: header.direction())
    if direction is not None:
        _check_direction(p, np.reshape(direction, (3, 3)), "its TransformMatrix")
    return header


# ---- NRRD: what vtkNrrdReader misreads (_headers.py) ----------------------------------------


class _Nrrd:
    """A NRRD header that passed _nrrd_checks: its spatial axes and their spacing."""

    def __init__(self, header, spatial, spacing):
        self.header = header
        self.spatial = spatial  # the header's spatial axes (at most 3)
        self.spacing = spacing  # (x, y, z) of those axes, 1 for a missing one


def _nrrd_checks(p):
    """Refuse, before VTK reads it, a NRRD whose header vtkNrrdReader would misread or
    report as something else: components, too many axes, a bad spacing or direction."""
    header = _header_field(p, _headers.read_nrrd_header)
    if header is None:
        raise _not_readable(p, "NRRD")
    return _header_field(p, lambda _p: _nrrd_layout(p, header))


def _nrrd_layout(p, header):
    sizes, components = header.sizes, header.component_axes()
    for axis in components:
        if sizes[axis] > 1:
            raise VolumeError(
                f"input '{p}': NRRD axis {axis} (kind '{header.kinds[axis]}') holds {sizes[axis]} "
                "components per point; only single-component scalars are supported"
            )
    spatial = [a for a in range(header.dimension) if a not in components]
    if len(spatial) > 3 and sizes[0] == 1:
        spatial = spatial[1:]  # vtkNrrdReader takes it for one component
    if len(spatial) > 3 or components not in ([], [0]):
        raise VolumeError(
            f"input '{p}': NRRD 'sizes: {' '.join(map(str, sizes))}' has {len(spatial)} spatial "
            "axes and components after axis 0; a volume has at most 3 spatial axes, its "
            "components (if any) on axis 0 (e.g. 'kinds: vector domain domain domain')"
        )
    spacings = header.spacings()
    spacing = [spacings[a] if spacings[a] is not None else 1.0 for a in spatial]
    spacing = tuple(spacing + [1.0] * (3 - len(spacing)))
    _check_spacing(p, spacing)
    vectors = [header.directions()[a] for a in spatial]
    if len(vectors) == 3 and all(v is not None and len(v) == 3 for v in vectors):
        columns = np.array(vectors, dtype=np.float64).T / np.array(spacing)
        _check_direction(p, columns, "its space directions (normalised)")
    return _Nrrd(header, spatial, spacing)


def _nrrd_data(p, header):
    """(file, offset) of raw data at a known place; (None, 0) for gzip or text data and
    lists of files (VTK reports those itself)."""
    if header.get("encoding") != "raw":
        return None, 0
    if header.get("data file") is None:
        return (p, header.offset) if header.offset is not None else (None, 0)
    return _headers.nrrd_data_file(p, header), 0


def _nrrd_axis0_taken(nrrd, dims, components):
    """Whether vtkNrrdReader took the header's first axis, a spatial one, for components
    (it does so for 9 points or fewer): its extent is then the other axes'."""
    if nrrd.spatial[:1] != [0] or components != nrrd.header.sizes[0]:
        return False
    rest = [nrrd.header.sizes[a] for a in nrrd.spatial[1:]]
    return dims == rest + [1] * (3 - len(rest))


def _nrrd_volume(nrrd, reader, values):
    """The scalars on the header's own axes (the file order is x fastest either way)."""
    sizes = [nrrd.header.sizes[a] for a in nrrd.spatial]
    volume = values.reshape((sizes + [1] * (3 - len(sizes)))[::-1])
    if reader.GetFileLowerLeft() == 0 and nrrd.header.get("encoding") == "raw":
        # A left-handed space: vtkImageReader flips the rows of its y axis, here the file's
        # axis 2 (z). Undo that and flip y, as it does for any other file of this space.
        volume = volume[:, ::-1, :]
        if len(sizes) == 3:
            volume = volume[::-1]
    return np.ascontiguousarray(volume)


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


# ---- images in --------------------------------------------------------------------------


def read_image(path):
    """Read a PNG or an OpenEXR image as float32 (height, width, channels), top row first.

    PNG (vtkPNGReader): 8-bit values / 255 (16-bit ones / 65535), channels as stored
    (grey, grey + alpha, RGB or RGBA). EXR (shadowless.core.read_exr): R, G, B and, when
    the file has it, A, as float32. Returns (image, has_alpha); grey becomes RGB. Raises
    FileNotFoundError for a missing file, ValueError for any other suffix, OSError when
    the file cannot be read.
    """
    p = pathlib.Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"image '{path}' does not exist" if not p.exists() else f"image '{path}' is not a file")
    name = p.name.lower()
    if name.endswith(".exr"):
        from . import core

        image = np.asarray(core.read_exr(str(p)), dtype=np.float32)
    elif name.endswith(".png"):
        image = _read_png(p)
    else:
        raise ValueError(f"image '{path}' must end with .png or .exr")
    if image.shape[2] in (1, 2):  # grey, grey + alpha
        image = np.concatenate([np.repeat(image[..., :1], 3, axis=2), image[..., 1:]], axis=2)
    return image, image.shape[2] == 4


def _read_png(p):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    reader = vtkPNGReader()
    if not reader.CanReadFile(str(p)):
        raise OSError(f"cannot read PNG '{p}': not a PNG file")
    reader.SetFileName(str(p))
    with _watched(reader) as messages:
        reader.Update()
    error = messages.first_error()
    out = reader.GetOutput()
    scalars = out.GetPointData().GetScalars()
    if error or scalars is None:
        raise OSError(f"cannot read PNG '{p}': {error or 'vtkPNGReader failed'}")
    w, h, _ = out.GetDimensions()
    values = vtk_to_numpy(scalars)
    scale = 65535.0 if values.dtype == np.uint16 else 255.0
    image = values.reshape(h, w, -1).astype(np.float32) / np.float32(scale)
    return np.ascontiguousarray(image[::-1])  # vtkImageData rows run bottom to top

"""Volume input and field/image output (VTK and SimpleITK imported lazily, on first use).

Readers, chosen by the name of the input (docs/io.md):

=====================  ==================================================================
``.nrrd``, ``.nhdr``   SimpleITK (ITK's NrrdImageIO): space directions, space origin, kinds
``.mha``, ``.mhd``     SimpleITK (MetaImageIO): TransformMatrix, Offset
``.nii``, ``.nii.gz``  SimpleITK (NiftiImageIO): sform when rigid, else qform; scl_slope
a directory            SimpleITK (GDCM): one DICOM series, slices sorted along the normal
``.vti``               ``vtkXMLImageDataReader`` (keeps the direction matrix)
=====================  ==================================================================

VTK 9.2's readers of the first four drop the orientation (vtkNrrdReader keeps only the
lengths of the space directions, vtkMetaImageReader ignores TransformMatrix,
vtkNIFTIImageReader leaves the qform/sform aside, vtkDICOMImageReader has no
ImageOrientationPatient and no series selection), so ITK reads them; VTK's XML reader is
kept for .vti, which ITK does not read and which stores VTK's own direction matrix.

``read_image`` returns a VolumeImage: the scalars as a numpy array indexed ``[z, y, x]``
(x fastest), and the geometry as ITK and VTK 9 define it, point (i, j, k) at
``origin + direction @ (spacing * (i, j, k))``. The world frame is ITK's physical space,
LPS (x to the patient's left, y to posterior, z to superior) for every medical format, and
a .vti's own frame. The rescale slope and intercept of NIfTI and DICOM are applied (CT
becomes Hounsfield units). ``read_volume`` returns ``(array, spacing, origin)`` of a volume
whose direction is the identity and refuses any other (it would lose the orientation).

Before ITK reads a NRRD or a MetaImage, read_image checks the header itself
(_headers.py): component axes, a spacing of 0, a direction that is no rotation or
reflection, and raw data shorter than the header promises are named as such.
docs/reliability.md ("Bad input") lists every check.
"""

import os
import pathlib
import re
import warnings
from typing import NamedTuple, Optional

import numpy as np

from . import _headers, _itkread

__all__ = [
    "SUPPORTED_INPUTS",
    "VolumeError",
    "VTKWarning",
    "read_volume",
    "read_image",
    "VolumeImage",
    "write_field_vti",
    "read_field_vti",
    "write_png",
    "read_picture",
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


class VolumeImage(NamedTuple):
    """A scalar volume and its place in the world (ITK's and VTK 9's image geometry).

    volume: numpy array [z, y, x]; spacing, origin: (x, y, z); direction: 9 numbers,
    row-major, column j the world direction of index axis j (a rotation, or a rotation
    and a reflection). Point (i, j, k) is at origin + direction @ (spacing * (i, j, k)),
    in LPS for the medical formats (module docstring). reader: what read it; series: the
    DICOM SeriesInstanceUID (None for files)."""

    volume: np.ndarray
    spacing: tuple
    origin: tuple
    direction: tuple = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    reader: str = ""
    series: Optional[str] = None

    def direction_matrix(self):
        return np.reshape(np.asarray(self.direction, dtype=np.float64), (3, 3))

    @property
    def axis_aligned(self):
        """Whether the direction is the identity (within DIRECTION_TOLERANCE)."""
        return float(np.abs(self.direction_matrix() - np.eye(3)).max()) <= DIRECTION_TOLERANCE

    def index_to_world(self):
        """The 4x4 matrix taking (i, j, k, 1) to world coordinates."""
        m = np.eye(4)
        m[:3, :3] = self.direction_matrix() * np.asarray(self.spacing, dtype=np.float64)
        m[:3, 3] = self.origin
        return m

    def data_to_world(self):
        """The 4x4 matrix taking the unrotated dataset frame (origin + spacing * index,
        where the CPU ray caster and the field live) to world coordinates: the direction
        applied about the first point, as vtkImageData and the mapper do."""
        d = self.direction_matrix()
        o = np.asarray(self.origin, dtype=np.float64)
        m = np.eye(4)
        m[:3, :3] = d
        m[:3, 3] = o - d @ o
        return m

    def world_bounds(self):
        """(xmin, xmax, ymin, ymax, zmin, zmax) of the points' box in world coordinates."""
        n = self.volume.shape[::-1]
        corners = np.array([[i, j, k, 1.0] for i in (0, n[0] - 1) for j in (0, n[1] - 1)
                            for k in (0, n[2] - 1)])
        w = (self.index_to_world() @ corners.T)[:3]
        return tuple(float(v) for a in range(3) for v in (w[a].min(), w[a].max()))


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


def read_image(path, series=None):
    """Read a scalar volume with its geometry: a VolumeImage (see its docstring).

    series: for a DICOM directory holding several series, the SeriesInstanceUID to read
    (or a prefix matching one); None reads the only series and refuses to guess among
    several (the error lists them).

    Raises FileNotFoundError for a missing input and VolumeError (a ValueError) for an
    empty, unknown, mislabelled, truncated or unreadable file, no scalars, multi-component
    scalars, an empty extent, a spacing shadowless.core refuses (core.check_spacing), a
    direction matrix that is neither a rotation nor a reflection, unevenly spaced DICOM
    slices, or scalars none of which is finite. The message is one line naming the input,
    the value and the limit.
    """
    p = pathlib.Path(os.fspath(path))
    kind = _input_kind(p)
    if series is not None and kind != "dicom":
        raise VolumeError(f"input '{p}': a series ({series}) can only be chosen in a DICOM "
                          "directory")
    if kind == "vti":
        return _read_vti(p)[0]
    if kind == "dicom":
        read = _itkread.read_dicom_series(VolumeError, p, series)
    else:
        read = _read_itk_file(p, kind)
    return _finished(p, kind, read)


def read_volume(path):
    """Read a scalar volume placed on its index axes: (array [z, y, x], spacing (x, y, z),
    origin (x, y, z)). The errors of read_image, and VolumeError for a direction matrix
    other than the identity: this triple cannot carry it (read_image keeps it)."""
    image = read_image(path)
    if not image.axis_aligned:
        raise VolumeError(
            f"input '{os.fspath(path)}': its direction matrix {_shown(image.direction)} is not "
            "the identity; read_volume returns the volume on its index axes and would lose "
            "that orientation: use shadowless.io.read_image, which keeps it")
    return image.volume, image.spacing, image.origin


def _shown(matrix):
    return "(" + ", ".join(f"{v:g}" for v in np.ravel(matrix)) + ")"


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


def _not_readable(p, what, reason=None):
    """The error for a file its reader cannot read: what its first bytes say it is, or
    (when they say it is what its name says) the reader's reason."""
    looks = _headers.looks_like(p)
    if looks and what.lower() not in looks.lower():
        detail = f": it looks like {looks}"
    else:
        detail = f": {reason}" if reason else ""
    return VolumeError(f"input '{p}' is not a readable {what} file{detail}")


def _header_field(p, parse):
    try:
        return parse(p)
    except _headers.HeaderError as e:
        raise VolumeError(f"input '{p}': {e}") from None


def _finished(p, kind, read):
    """The checks every volume passes, and the VolumeImage."""
    if read["components"] != 1:
        raise VolumeError(f"input '{p}': it holds {read['components']} components per point; "
                          "only single-component scalars are supported")
    volume = _narrowed(kind, read["volume"])
    _check_spacing(p, read["spacing"])
    _check_direction(p, read["direction"], "its direction matrix")
    _check_finite(p, volume)
    return VolumeImage(volume, read["spacing"], read["origin"], read["direction"],
                       read["reader"], read.get("series"))


# ---- NRRD, MetaImage, NIfTI: SimpleITK ---------------------------------------------------


def _read_itk_file(p, kind):
    nrrd = _nrrd_checks(p) if kind == "nrrd" else None
    meta = _metaimage_checks(p) if kind == "meta" else None
    data, offset = (None, 0)
    if nrrd is not None:
        data, offset = _nrrd_data(p, nrrd)
    elif meta is not None:
        data, offset = meta.data_file(p)
    if data is not None and not data.is_file():
        raise FileNotFoundError(f"input '{p}': its data file '{data}' does not exist")
    reader, size, components, itemsize = _itkread.file_information(
        VolumeError, p, kind, lambda reason: _not_readable(p, _FORMAT_NAMES[kind], reason))
    if len(size) > 3:
        raise VolumeError(f"input '{p}': a {len(size)}-D image (sizes {' x '.join(map(str, size))}); "
                          "a volume has at most 3 axes")
    if components != 1:
        raise VolumeError(f"input '{p}': it holds {components} components per point; only "
                          "single-component scalars are supported")
    promise = f"'sizes: {nrrd.get('sizes')}'" if nrrd is not None else \
        f"'DimSize = {meta.fields.get('DimSize')}'" if meta is not None else ""
    _check_data_size(p, data, offset, promise, int(np.prod(size)) * components * itemsize, size)
    # A short compressed stream is ITK's error, said with the encoding.
    what = f"its {nrrd.get('encoding')} data" if nrrd is not None and nrrd.get("encoding") else "it"
    return _itkread.read_file(VolumeError, p, reader, what)


def _narrowed(kind, volume):
    """dtypes the core does not take widened (_WIDEN); NIfTI and DICOM scalars that ITK
    rescaled to a wider type (float32, int32) but that are all integers in int16's range
    stored as int16 (exact, half the memory or less: CT in Hounsfield units)."""
    wide = volume.dtype.kind == "f" or (volume.dtype.kind in "iu" and volume.dtype.itemsize > 2)
    if kind in ("nifti", "dicom") and wide and volume.size:
        lo, hi = float(np.nanmin(volume)), float(np.nanmax(volume))
        info = np.iinfo(np.int16)
        if info.min <= lo and hi <= info.max and np.array_equal(volume, np.rint(volume)):
            return volume.astype(np.int16)
    if volume.dtype in _WIDEN:
        return volume.astype(_WIDEN[volume.dtype])
    return volume


# ---- .vti: vtkXMLImageDataReader -----------------------------------------------------------


def _read_vti(p, array_name=None):
    """(VolumeImage, the vtkImageData) of a .vti."""
    from vtkmodules import vtkIOXML

    reader = vtkIOXML.vtkXMLImageDataReader()
    reader.SetFileName(str(p))
    if not reader.CanReadFile(str(p)):
        raise _not_readable(p, _FORMAT_NAMES["vti"])
    image, extent = _update(p, reader)
    scalars = _scalars(p, image, array_name)
    volume, spacing = _point_values(p, image, extent, scalars)
    origin0 = image.GetOrigin()
    m = image.GetDirectionMatrix()
    direction = tuple(float(m.GetElement(r, c)) for r in range(3) for c in range(3))
    # A non-zero extent start moves the first point (along the image's own axes).
    shift = np.reshape(direction, (3, 3)) @ (np.asarray(spacing) * [extent[0], extent[2], extent[4]])
    origin = tuple(float(origin0[a] + shift[a]) for a in range(3))
    read = dict(volume=volume, spacing=spacing, origin=origin, direction=direction,
                components=1, reader="vtkXMLImageDataReader")
    return _finished(p, "vti", read), image


def _update(p, reader):
    """Run the reader; (image, extent), or VolumeError with VTK's first error."""
    with _watched(reader) as messages:
        reader.Update()
    error = messages.first_error()
    image = reader.GetOutput()
    extent = image.GetExtent() if image is not None else (0, -1, 0, -1, 0, -1)
    empty = extent[1] < extent[0] or extent[3] < extent[2] or extent[5] < extent[4]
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


def _point_values(p, image, extent, scalars):
    """(volume [z, y, x], spacing): the scalars on the image's points."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    dims = [extent[2 * a + 1] - extent[2 * a] + 1 for a in range(3)]
    components = scalars.GetNumberOfComponents()
    _check_scalar_type(p, scalars)
    values = vtk_to_numpy(scalars)  # shares VTK's buffer and keeps the array alive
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


# ---- the checks of the geometry and the values --------------------------------------------

#: How far a direction matrix D may be from orthonormal: max |D^T D - I| (matrices printed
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
    """A rotation, or a rotation and a reflection (det -1: a left-handed index frame, e.g.
    a NRRD in LPS with its y axis to anterior), is kept and rendered; a shear or a scale
    is refused (the spacing says the scale)."""
    d = np.asarray(matrix, dtype=np.float64).reshape(3, 3)
    shown = _shown(d)
    if not np.all(np.isfinite(d)):
        raise VolumeError(f"input '{p}': {what} {shown} is not finite")
    error = float(np.abs(d.T @ d - np.eye(3)).max())
    if error > DIRECTION_TOLERANCE:
        raise VolumeError(
            f"input '{p}': {what} {shown} is not a rotation: max |D^T D - I| is {error:.3g}, "
            f"the limit {DIRECTION_TOLERANCE:g} (a rotation, or a rotation and a reflection, "
            "places the volume; it cannot be sheared or scaled)"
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


def _check_data_size(p, data, offset, promise, need, size):
    """Refuse uncompressed data shorter than the header promises (ITK reads a short
    MetaImage with a note on std::cerr only)."""
    if data is None:
        return
    have = data.stat().st_size - offset
    if have < need:
        where = f"the file holds {have} bytes after its {offset}-byte header" if data == p \
            else f"its data file '{data}' holds {have} bytes"
        raise VolumeError(
            f"input '{p}': its header promises {promise}, {int(np.prod(size))} values "
            f"({need} bytes), but {where}: the file is truncated"
        )


def _metaimage_checks(p):
    """The MetaImage header; refuses a TransformMatrix that is no rotation or reflection."""
    header = _headers.read_metaimage_header(p)
    direction = _header_field(p, lambda _p: header.direction())
    if direction is not None:
        _check_direction(p, np.reshape(direction, (3, 3)), "its TransformMatrix")
    return header


# ---- NRRD: the header checked before ITK reads it (_headers.py) -----------------------------


def _nrrd_checks(p):
    """Refuse, before ITK reads it, a NRRD whose header says something a scalar volume
    cannot be: components, too many axes, a bad spacing, a shear. Returns the header."""
    header = _header_field(p, _headers.read_nrrd_header)
    if header is None:
        raise _not_readable(p, "NRRD")
    _header_field(p, lambda _p: _nrrd_layout(p, header))
    return header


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
        spatial = spatial[1:]  # a first axis of one point: one component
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


def _nrrd_data(p, header):
    """(file, offset) of raw data at a known place; (None, 0) for compressed or text data
    and lists of files (ITK reports those itself)."""
    if header.get("encoding") != "raw":
        return None, 0
    if header.get("data file") is None:
        return (p, header.offset) if header.offset is not None else (None, 0)
    return _headers.nrrd_data_file(p, header), 0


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


def write_field_vti(path, field, image=None):
    """Write a Field as a .vti: point data "AmbientField" (float32) on the field grid,
    spacing = the cell size, origin = the first cell centre (cells become points). With
    `image` (the VolumeImage it was computed for) the grid is placed in that volume's
    world: its direction matrix, the origin turned with it (so ParaView overlays the two)."""
    import json

    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkStringArray
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    p = _check_output(path, (".vti",), "field output")
    volume_image = image
    image = vtkImageData()
    image.SetDimensions(*field.dims)
    image.SetSpacing(*field.spacing)
    origin = np.append(np.asarray(field.first_cell_center, dtype=np.float64), 1.0)
    if volume_image is not None and not volume_image.axis_aligned:
        origin = volume_image.data_to_world() @ origin
        image.SetDirectionMatrix(*volume_image.direction)
    image.SetOrigin(*origin[:3])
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


def read_field_vti(path, image=None):
    """Read a field written by write_field_vti back as a shadowless.core.Field, in the
    dataset frame of `image` (the VolumeImage it is for) when the .vti is placed with a
    direction matrix: that direction must be the image's."""
    import json

    from . import core

    p = pathlib.Path(os.fspath(path))
    if p.exists() and _kind(p) != "vti":
        raise VolumeError(f"field '{p}' must be a .vti written by 'shadowless field'")
    _input_kind(p)
    volume_image = image
    read, image = _read_vti(p, array_name=FIELD_ARRAY_NAME)
    volume, spacing, origin = read.volume, read.spacing, read.origin
    if not read.axis_aligned:
        same = volume_image is not None and np.allclose(
            read.direction_matrix(), volume_image.direction_matrix(), atol=DIRECTION_TOLERANCE)
        if not same:
            raise VolumeError(f"field '{p}': its direction matrix {_shown(read.direction)} is not "
                              "the volume's; the field belongs to another placement")
        back = np.linalg.inv(volume_image.data_to_world()) @ np.append(origin, 1.0)
        origin = tuple(float(v) for v in back[:3])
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
    # A placed field's lights were fixed to the world by that direction (compute_field's).
    direction = None if read.axis_aligned else volume_image.direction
    return core.Field.from_values(
        volume, spacing, grid_origin, precision=precision, lights=lights, opacity_hash=opacity_hash,
        direction=direction,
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


def read_picture(path):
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

"""What VTK 9.2's readers leave out of a volume file's header, read here (for shadowless.io).

- NRRD: vtkNrrdReader takes the first axis for vector components when it has 9 points or
  fewer or spacing 0 (and any fourth axis likewise), ignores the axis ``kinds`` and keeps
  only the lengths of the ``space directions`` (as the spacing), not their orientation.
- MetaImage: vtkMetaImageReader ignores ``TransformMatrix`` (the direction), and MetaIO
  reads truncated data with a note on std::cerr only, returning a partly filled volume.
- Both: a file shorter than its header promises is told apart here.

Only the header's text is parsed; the data stay VTK's to read.
"""

import pathlib

# Enough for any real header; vtkNrrdReader itself reads at most 4 MiB of it.
HEADER_BYTES = 1 << 20

#: NRRD axis kinds of a spatial (domain) axis or of none stated; every other kind
#: ("vector", "RGB-color", "list", ...) holds components.
NRRD_DOMAIN_KINDS = frozenset({"domain", "space", "time", "???", "none"})

# The first bytes of formats a mislabelled input often is, to say what it looks like.
_MAGIC = (
    (0, b"\x89PNG\r\n\x1a\n", "a PNG image"),
    (0, b"\xff\xd8\xff", "a JPEG image"),
    (0, b"II*\x00", "a TIFF image"),
    (0, b"MM\x00*", "a TIFF image"),
    (0, b"\x1f\x8b", "a gzip-compressed file"),
    (0, b"PK\x03\x04", "a ZIP archive"),
    (0, b"NRRD", "a NRRD file"),
    (0, b"<?xml", "an XML file"),
    (0, b"<VTKFile", "a VTK XML file"),
    (0, b"ObjectType", "a MetaImage file"),
    (0, b"NDims", "a MetaImage file"),
    (128, b"DICM", "a DICOM file"),
    (344, b"n+1\x00", "a NIfTI-1 file"),
    (344, b"ni1\x00", "a NIfTI-1 header"),
)


def looks_like(path):
    """What a file's first bytes say it is ("a PNG image", ...), or None."""
    try:
        with open(path, "rb") as f:
            head = f.read(352)
    except OSError:
        return None
    for offset, magic, what in _MAGIC:
        if head[offset:offset + len(magic)] == magic:
            return what
    return None


class HeaderError(ValueError):
    """A header that cannot be parsed; the message says which field and why."""


class NrrdHeader:
    """The fields of a NRRD header ("field: description" lines up to the first blank line).

    offset: bytes before attached data (the header and its blank line); None when the
    header does not end within HEADER_BYTES (a detached header without a blank line)."""

    def __init__(self, fields, offset):
        self.fields = fields
        self.offset = offset
        self.dimension = self._int("dimension")
        self.sizes = self._numbers("sizes", int)
        if len(self.sizes) != self.dimension or min(self.sizes, default=0) < 1:
            raise HeaderError(f"NRRD 'sizes: {fields.get('sizes', '')}' must give "
                              f"{self.dimension} sizes of at least 1 ('dimension: {self.dimension}')")
        kinds = fields.get("kinds")
        self.kinds = kinds.split() if kinds else None
        if self.kinds is not None and len(self.kinds) != self.dimension:
            raise HeaderError(f"NRRD 'kinds: {kinds}' must give {self.dimension} kinds")

    def _int(self, name):
        try:
            return int(self.fields[name])
        except KeyError:
            raise HeaderError(f"NRRD header has no '{name}' field") from None
        except ValueError:
            raise HeaderError(f"NRRD '{name}: {self.fields[name]}' is not an integer") from None

    def _numbers(self, name, kind):
        text = self.fields.get(name, "")
        try:
            return [kind(v) for v in text.split()]
        except ValueError:
            raise HeaderError(f"NRRD '{name}: {text}' is not a list of numbers") from None

    def get(self, name, default=None):
        return self.fields.get(name, self.fields.get(name.replace(" ", ""), default))

    def component_axes(self):
        """Axes whose kind is not spatial (vector, colour, list, ...)."""
        if self.kinds is None:
            return []
        return [i for i, k in enumerate(self.kinds) if k not in NRRD_DOMAIN_KINDS]

    def directions(self):
        """Per axis, the 'space directions' vector (a list of floats), or None ("none" or
        no such field)."""
        text = self.get("space directions")
        if text is None:
            return [None] * self.dimension
        out = []
        for item in text.split():
            if item == "none":
                out.append(None)
                continue
            try:
                out.append([float(v) for v in item.strip("()").split(",")])
            except ValueError:
                raise HeaderError(f"NRRD 'space directions: {text}': '{item}' is not a "
                                  "vector (x,y,z)") from None
        if len(out) != self.dimension:
            raise HeaderError(f"NRRD 'space directions: {text}' must give {self.dimension} "
                              "vectors or none")
        return out

    def spacings(self):
        """Per axis, the spacing as vtkNrrdReader takes it: the length of the axis's
        space direction (0 for "none"), else its 'spacings' entry, else None (VTK then
        uses 1)."""
        directions = self.directions()
        if any(d is not None for d in directions):
            return [0.0 if d is None else sum(c * c for c in d) ** 0.5 for d in directions]
        values = self._numbers("spacings", float) if "spacings" in self.fields else []
        return [values[i] if i < len(values) else None for i in range(self.dimension)]


def read_nrrd_header(path):
    """The NrrdHeader of a file, or None when it does not start with "NRRD". Raises
    HeaderError for a header that cannot be parsed."""
    with open(path, "rb") as f:
        head = f.read(HEADER_BYTES)
    if not head.startswith(b"NRRD"):
        return None
    end = _blank_line_end(head)
    text = head[:end] if end is not None else head
    fields = {}
    for line in text.decode("latin-1").splitlines()[1:]:
        line = line.strip()
        if not line:
            break
        if line.startswith("#") or ": " not in line:
            continue  # comments and "key:=value" pairs
        name, description = line.split(": ", 1)
        fields[name] = description.strip()
    return NrrdHeader(fields, end)


def _blank_line_end(head):
    """Offset after the first empty line ("\\n\\n" or "\\n\\r\\n"), as vtkNrrdReader finds it."""
    ends = [i + len(sep) for sep in (b"\n\n", b"\n\r\n") for i in [head.find(sep)] if i >= 0]
    return min(ends) if ends else None


def nrrd_data_file(path, header):
    """The detached data file the header names ('data file: NAME'), or None (attached).
    Lists and patterns of files give None too: vtkNrrdReader checks those itself."""
    name = header.get("data file")
    if name is None or len(name.split()) != 1 or name.split()[0] == "LIST":
        return None
    return pathlib.Path(path).parent / name


class MetaImageHeader:
    """The "Key = value" lines of a MetaImage header, up to ElementDataFile (the last).

    offset: bytes up to the end of the ElementDataFile line (where LOCAL data start);
    None when there is no such line within HEADER_BYTES."""

    def __init__(self, fields, offset):
        self.fields = fields
        self.offset = offset

    def direction(self):
        """The 9 numbers of TransformMatrix (or its aliases Rotation, Orientation), or None."""
        for name in ("TransformMatrix", "Rotation", "Orientation"):
            if name in self.fields:
                text = self.fields[name]
                try:
                    numbers = [float(v) for v in text.split()]
                except ValueError:
                    numbers = []
                if len(numbers) != 9:
                    raise HeaderError(f"MetaImage '{name} = {text}' is not 9 numbers")
                return numbers
        return None

    def data_file(self, path):
        """The file holding uncompressed data at a known place: the header's own file
        (LOCAL) or a detached one, with the offset its data start at; (None, 0) for
        compressed data, lists, patterns and a HeaderSize (MetaIO's to check)."""
        name = self.fields.get("ElementDataFile", "")
        compressed = self.fields.get("CompressedData", "False").lower() == "true"
        if compressed or "HeaderSize" in self.fields or not name or " " in name or "%" in name:
            return None, 0
        if name == "LOCAL":
            return (pathlib.Path(path), self.offset) if self.offset is not None else (None, 0)
        if name == "LIST":
            return None, 0
        return pathlib.Path(path).parent / name, 0


def read_metaimage_header(path):
    """The MetaImageHeader of a file (which may be no MetaImage at all: then it has no
    fields VTK needs, and vtkMetaImageReader.CanReadFile says so)."""
    with open(path, "rb") as f:
        head = f.read(HEADER_BYTES)
    fields = {}
    offset = 0
    for line in head.splitlines(keepends=True):
        offset += len(line)
        name, sep, value = line.decode("latin-1").partition("=")
        if not sep:
            break
        fields[name.strip()] = value.strip()
        if name.strip() == "ElementDataFile":
            return MetaImageHeader(fields, offset)
    return MetaImageHeader(fields, None)

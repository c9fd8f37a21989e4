"""Transfer-function presets by name: ours, 3D Slicer's and ParaView's (docs/io.md).

- ours: shadowless.core.presets() (ct-bone, ct-skin, mr-default, ...), lower case;
- 3D Slicer's: its presets.xml (CT-Bone, MR-Default, ...), vendored in data/ with its
  licence; also any Slicer presets.xml or .vp file given by path;
- ParaView's: its built-in colour maps (Viridis (matplotlib), Cool to Warm, ...), exported
  into data/paraview-presets.json; also a transfer-function JSON ParaView exported, by path.

Names are matched as their source spells them; "slicer:NAME" and "paraview:NAME" pick one
source when two would share a name. resolve() returns a Preset: opacity nodes [(x, a)],
colour nodes [(x, r, g, b)], the gradient opacity nodes [(g, a)] when they are not
identically 1, the unit distance the opacities are meant for and the lighting settings the
source carries (Slicer's Phong terms: not applied, our lighting is the ambient field).
"""

import difflib
import functools
import json
import pathlib
import xml.etree.ElementTree as ET
from typing import NamedTuple, Optional

DATA = pathlib.Path(__file__).resolve().parent / "data"
SLICER_FILE = DATA / "slicer-presets.xml"
PARAVIEW_FILE = DATA / "paraview-presets.json"
SAMPLES = 256  # nodes sampled from a colour map interpolated in a space other than RGB


class PresetError(ValueError):
    """A preset name or file that cannot be used; one line naming it."""


class Preset(NamedTuple):
    name: str
    source: str  # "shadowless", "slicer", "paraview"
    opacity: list
    color: list
    gradient_opacity: Optional[list] = None  # None: identically 1 (no effect)
    unit_distance: str = "mm"  # "mm": per dataset unit; "voxel": per voxel (Slicer)
    lighting: Optional[dict] = None  # the source's shading settings, not applied


# ---- 3D Slicer: presets.xml and .vp ------------------------------------------------------


def _numbers(text, what, group):
    """Slicer's "N v1 v2 ..." (N the count of values) as tuples of `group` values."""
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise PresetError(f"{what}: '{text[:60]}' is not a list of numbers") from None
    if not values or int(values[0]) != len(values) - 1 or (len(values) - 1) % group:
        raise PresetError(f"{what}: '{text[:60]}' does not start with its count of values, "
                          f"a multiple of {group}")
    v = values[1:]
    return [tuple(v[i:i + group]) for i in range(0, len(v), group)]


def _gradient(nodes):
    """None when the gradient opacity is 1 for every gradient magnitude >= 0 (no effect:
    every Slicer preset but a few), else the nodes. Piecewise linear, held beyond its
    ends (vtkPiecewiseFunction): 1 at 0 and at every node above 0 is 1 everywhere."""
    nodes = sorted(tuple(n) for n in nodes)

    def at(x):
        if x <= nodes[0][0]:
            return nodes[0][1]
        for (x0, a0), (x1, a1) in zip(nodes, nodes[1:]):
            if x <= x1:
                return a0 + (a1 - a0) * (x - x0) / (x1 - x0) if x1 > x0 else a1
        return nodes[-1][1]

    if at(0.0) == 1.0 and all(a == 1.0 for g, a in nodes if g > 0.0):
        return None
    return nodes


def _slicer_preset(name, opacity, gradient, color, lighting, what):
    return Preset(
        name=name, source="slicer",
        opacity=_numbers(opacity, f"{what}: scalarOpacity", 2),
        color=_numbers(color, f"{what}: colorTransfer", 4),
        gradient_opacity=_gradient(_numbers(gradient, f"{what}: gradientOpacity", 2)),
        unit_distance="voxel", lighting=lighting)


def read_slicer_xml(path):
    """{name: Preset} of a Slicer presets.xml (MRML VolumeProperty elements)."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        raise PresetError(f"preset file '{path}': not a readable Slicer presets XML: {e}") from None
    out = {}
    for e in root.iter("VolumeProperty"):
        name = e.get("name")
        lighting = {k: float(e.get(k)) for k in ("shade", "ambient", "diffuse", "specular",
                                                   "specularPower") if e.get(k) is not None}
        out[name] = _slicer_preset(name, e.get("scalarOpacity", ""), e.get("gradientOpacity", "2 0 1"),
                                   e.get("colorTransfer", ""), lighting, f"Slicer preset '{name}'")
    if not out:
        raise PresetError(f"preset file '{path}' holds no VolumeProperty element")
    return out


def read_slicer_vp(path):
    """A Slicer .vp file (vtkMRMLVolumePropertyStorageNode): interpolation, shade,
    diffuse, ambient, specular, specular power, then the scalar opacity, gradient opacity
    and colour lines."""
    p = pathlib.Path(path)
    lines = [line.strip() for line in p.read_text(encoding="latin-1").splitlines() if line.strip()]
    if len(lines) < 9:
        raise PresetError(f"preset file '{p}': a Slicer .vp file has 9 lines, this one {len(lines)}")
    try:
        keys = ("interpolation", "shade", "diffuse", "ambient", "specular", "specularPower")
        lighting = {k: float(v) for k, v in zip(keys, lines[:6]) if k != "interpolation"}
    except ValueError:
        raise PresetError(f"preset file '{p}': its first 6 lines are not numbers") from None
    return _slicer_preset(p.stem, lines[6], lines[7], lines[8], lighting, f"preset file '{p}'")


@functools.lru_cache(maxsize=1)
def slicer_presets():
    return read_slicer_xml(SLICER_FILE)


# ---- ParaView: transfer-function JSON ------------------------------------------------------

# ParaView's ColorSpace names -> vtkColorTransferFunction's.
_COLOR_SPACES = {"RGB": "RGB", "HSV": "HSV", "Lab": "Lab", "CIELAB": "LabCIEDE2000",
                 "Diverging": "Diverging", "Step": "Step"}


def read_paraview_json(path):
    """{name: the JSON object} of a ParaView transfer-function JSON (a list of presets)."""
    try:
        data = json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    except (ValueError, OSError) as e:
        raise PresetError(f"preset file '{path}': not a readable ParaView JSON: {e}") from None
    if isinstance(data, dict):
        data = [data]
    if not isinstance(data, list) or not all(isinstance(d, dict) and "Name" in d for d in data):
        raise PresetError(f"preset file '{path}': a ParaView preset JSON is a list of objects "
                          "with a Name")
    return {d["Name"]: d for d in data}


@functools.lru_cache(maxsize=1)
def paraview_presets():
    return read_paraview_json(PARAVIEW_FILE)


def _paraview_preset(d, lo, hi, what):
    """ParaView's preset over the scalar range [lo, hi], as ParaView applies one: its
    points rescaled onto the range; its opacity 'Points' when it has some, else
    ParaView's default ramp from 0 at lo to 1 at hi."""
    rgb = d.get("RGBPoints")
    if not rgb:
        kind = "an indexed (categorical) colour map" if "IndexedColors" in d else "no RGBPoints"
        raise PresetError(f"{what} is {kind}; a volume needs a continuous colour map")
    nodes = [tuple(rgb[i:i + 4]) for i in range(0, len(rgb) - len(rgb) % 4, 4)]
    x0, x1 = nodes[0][0], nodes[-1][0]

    def rescaled(x):
        return lo + (x - x0) * (hi - lo) / (x1 - x0) if x1 > x0 else lo

    space = d.get("ColorSpace", "RGB")
    if space not in _COLOR_SPACES:
        raise PresetError(f"{what}: ColorSpace '{space}' is not one of {', '.join(_COLOR_SPACES)}")
    color = [(rescaled(x), r, g, b) for x, r, g, b in nodes]
    if space != "RGB":
        color = _sampled_colors(color, _COLOR_SPACES[space], lo, hi)
    points = d.get("Points")
    if points:
        opacity = _sampled_opacity([tuple(points[i:i + 4]) for i in range(0, len(points), 4)],
                                   rescaled, lo, hi)
    else:
        opacity = [(lo, 0.0), (hi, 1.0)]
    return Preset(name=d["Name"], source="paraview", opacity=opacity, color=color)


def _sampled_colors(nodes, space, lo, hi):
    """RGB nodes at SAMPLES points of a colour function interpolated in `space` (VTK's
    vtkColorTransferFunction): our tables interpolate linearly in RGB."""
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction

    f = vtkColorTransferFunction()
    getattr(f, f"SetColorSpaceTo{space}")()
    for x, r, g, b in nodes:
        f.AddRGBPoint(x, r, g, b)
    xs = [lo + (hi - lo) * i / (SAMPLES - 1) for i in range(SAMPLES)] if hi > lo else [lo]
    return [(x, *f.GetColor(x)) for x in xs]


def _sampled_opacity(points, rescaled, lo, hi):
    """ParaView's opacity points (x, a, midpoint, sharpness): as they are when every
    midpoint is 0.5 and sharpness 0 (linear), else sampled at SAMPLES points."""
    if all(abs(m - 0.5) < 1e-12 and s == 0.0 for _, _, m, s in points):
        return [(rescaled(x), a) for x, a, _, _ in points]
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction

    f = vtkPiecewiseFunction()
    for x, a, m, s in points:
        f.AddPoint(rescaled(x), a, m, s)
    xs = [lo + (hi - lo) * i / (SAMPLES - 1) for i in range(SAMPLES)] if hi > lo else [lo]
    return [(x, f.GetValue(x)) for x in xs]


# ---- by name ---------------------------------------------------------------------------------


def names(core):
    """{source: [names]}: every preset resolve() takes by name."""
    return {"shadowless": list(core.presets()), "slicer": list(slicer_presets()),
            "paraview": [n for n, d in paraview_presets().items() if d.get("RGBPoints")]}


def resolve(core, name, lo, hi):
    """The Preset a name (or a file path) gives over the scalar range [lo, hi]."""
    source, _, rest = name.partition(":")
    if source in ("slicer", "paraview") and rest:
        return _by_source(core, source, rest, lo, hi, name)
    if name.lower().endswith((".xml", ".vp", ".json")):
        return _from_file(core, pathlib.Path(name), lo, hi)
    for source in ("shadowless", "slicer", "paraview"):
        if name in names(core)[source]:
            return _by_source(core, source, name, lo, hi, name)
    raise PresetError(unknown_message(core, name))


def _by_source(core, source, name, lo, hi, shown):
    if source == "shadowless":
        opacity, color = core.preset(name, lo, hi)
        return Preset(name=name, source=source, opacity=list(opacity), color=list(color))
    table = slicer_presets() if source == "slicer" else paraview_presets()
    if name not in table:
        raise PresetError(unknown_message(core, shown))
    if source == "slicer":
        return table[name]
    return _paraview_preset(table[name], lo, hi, f"ParaView preset '{name}'")


def _from_file(core, p, lo, hi):
    if not p.is_file():
        raise PresetError(f"preset file '{p}' does not exist")
    suffix = p.suffix.lower()
    if suffix == ".vp":
        return read_slicer_vp(p)
    if suffix == ".xml":
        found = read_slicer_xml(p)
    elif suffix == ".json":
        found = {n: _paraview_preset(d, lo, hi, f"preset '{n}' of '{p}'")
                 for n, d in read_paraview_json(p).items()}
    else:
        raise PresetError(f"preset file '{p}': not .xml or .vp (Slicer) or .json (ParaView)")
    if len(found) != 1:
        raise PresetError(f"preset file '{p}' holds {len(found)} presets ({', '.join(found)}); "
                          "name one of them instead, or keep one in the file")
    return next(iter(found.values()))


def unknown_message(core, name):
    """One line: the name is no preset; the close matches of every source (case ignored),
    else ours."""
    everything = [(n, s) for s, ns in names(core).items() for n in ns]
    lowered = {}
    for n, s in everything:
        lowered.setdefault(n.lower(), []).append(n)
    close = difflib.get_close_matches(name.lower(), list(lowered), n=6, cutoff=0.6)
    close += [k for k in lowered if name.lower() in k and k not in close][:6 - len(close)]
    matches = [n for k in close for n in lowered[k]]
    near = f" (close matches: {', '.join(matches)})" if matches else ""
    return (f"--preset '{name}' is no preset{near}; ours are "
            f"{', '.join(names(core)['shadowless'])}; Slicer's and ParaView's go by their "
            "names (shadowless --list-presets)")

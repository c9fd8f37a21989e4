"""The ``shadowless`` command line.

    shadowless field  INPUT -o FIELD.vti   [options]   precompute the ambient light field
    shadowless render INPUT -o IMAGE.png   [options]   precompute it and render
    shadowless compare IMAGE REFERENCE [--stats F.json]  RMSE, PSNR, SSIM over the object

``render --backend gpu`` (the default) renders through the VTK mapper
(shadowless.vtkAmbientFieldVolumeMapper) in an off-screen vtkRenderWindow: the headless EGL
window by default (DISPLAY unset, or SHADOWLESS_EGL=1; no X server needed), VTK's X window
when DISPLAY is set (or SHADOWLESS_EGL=0); ``--backend cpu`` renders with the
core's CPU ray caster (numpy, no display); ``--backend egl`` and ``--backend osmesa`` run
the mapper's fusion shader through the VTK-free headless GL host (no display, no VTK);
``--backend reference`` renders the ground truth the field approximates, with no field
(shadowless.core.render_reference, docs/reference.md).
All write the same PNG, EXR and --stats JSON.

Run as ``python -m shadowless.cli`` (``.venv/bin/shadowless`` after scripts/setup.sh).
The ranges and defaults of the numeric options come from shadowless.core's
parameter_specs() (Rendering/Core/shadowless/Limits.h), the choices of the enumerated
ones from its enum_specs() (Rendering/Core/shadowless/Enums.h), never from this file.

Bad input gives one line on stderr, ``shadowless: error: ...``, and exit status 2;
Ctrl-C cancels the precompute cleanly (status 130).
"""

import argparse
import json
import math
import os
import pathlib
import re
import sys
import time
import warnings

PROG = "shadowless"
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 1
EXIT_CANCELLED = 130

#: --preset auto: ct-bone when the data look like Hounsfield units, else mr-default.
AUTO_PRESET = "auto"
HOUNSFIELD_AIR_BELOW = -500.0

# CLI option -> parameter name in core.parameter_specs().
SPEC_OPTIONS = {
    "--lights": "NumberOfLights",
    "--radius-scale": "DiscRadiusScale",
    "--f0": "F0",
    "--epsilon": "Epsilon",
    "--spawn-epsilon": "SpawnEpsilon",
    "--generations": "ReflectionGenerations",
    "--dim1": "Dim1",
    "--dim2": "Dim2",
    "--exposure": "Exposure",
    "--sample-distance": "SampleDistance",
    "--early-termination": "EarlyTerminationThreshold",
    "--memory-limit-gib": "MemoryLimitGiB",
}
FIELD_SCALE_SPEC = "FieldResolutionScale"

# CLI option -> enumeration in core.enum_specs() (its first entry is the default).
ENUM_OPTIONS = {
    "--light-set": "LightSet",
    "--precision": "FieldPrecision",
    "--field-sampling": "FieldSampling",
    "--interpolation": "AmbientInterpolation",
    "--mode": "ShadingMode",
    "--backend": "RenderBackend",
    "--transmitted": "TransmittedReading",
}
# --backend beyond the mapper's RenderBackend: the headless GL host
# (shadowless.core.render(backend=...)), whose names are gl::backendName's.
GL_HOST_BACKENDS = ("egl", "osmesa")
#: Which window the gpu backend renders in: vtkHeadlessEGLRenderWindow::IsDefaultForThisProcess.
WINDOW_RULE = ("headless EGL by default, with no X server: DISPLAY unset or SHADOWLESS_EGL=1; "
               "VTK's X window when DISPLAY is set, or SHADOWLESS_EGL=0")
#: --quality: the keys of core.quality_presets() -> the option (dest) each sets unless the
#: option is given explicitly (an explicit option wins, whatever the order).
QUALITY_OPTIONS = {
    "lights": "lights",
    "field_scale": "field_scale",
    "precision": "precision",
    "interpolation": "interpolation",
    "sample_distance": "sample_distance",
}
# --backend reference: the core's reference renderer (no field, docs/reference.md).
REFERENCE_BACKEND = "reference"
# Options of the field, which the reference backend does not compute (dest names).
FIELD_OPTIONS = ("lights", "light_set", "radius_scale", "field_scale", "precision", "f0", "epsilon",
                 "spawn_epsilon", "generations", "audit", "memory_limit_gib", "interpolation", "field",
                 "max_field_error")
GPU_TIMED_RENDERS = 3  # render_ms: the median of these, after a first (upload, compile) render


class CLIError(Exception):
    """Bad input on the command line: reported on one line, exit status 2."""


class _ListPresets(argparse.Action):
    """--list-presets: the names --preset takes, by source; then exit."""

    def __call__(self, parser, namespace, values, option_string=None):
        from . import core, tfpresets

        for source, names in tfpresets.names(core).items():
            print(f"{source} ({len(names)}): {', '.join(names)}")
        parser.exit()


class _Parser(argparse.ArgumentParser):
    """argparse, but errors become CLIError (one line, no usage block)."""

    def error(self, message):
        raise CLIError(f"{message} (see '{self.prog} --help')")


def _fmt(v):
    """A number as the user would type it."""
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return f"{v:g}"


# ---- argument types ---------------------------------------------------------------------


class _Explicit(argparse.Action):
    """Store the value and note the option as given (args.explicit), so that --quality
    leaves it alone."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        given = set(getattr(namespace, "explicit", ()))
        given.add(self.dest)
        namespace.explicit = given


def apply_quality(args, core):
    """Give the knobs of the --quality preset (core.quality_presets()) its values, except
    those given explicitly on the command line."""
    if not hasattr(args, "quality"):  # a subcommand without the field's options (compare)
        return args
    preset = next(q for q in core.quality_presets() if q["name"] == args.quality)
    given = set(getattr(args, "explicit", ()))
    for key, dest in QUALITY_OPTIONS.items():
        if hasattr(args, dest) and dest not in given:
            setattr(args, dest, preset[key])
    return args


def _fraction(core):
    """--max-field-error: '1%' or '0.01', in MaxFieldError's range (parameter_specs())."""
    spec = next(s for s in core.parameter_specs() if s["name"] == "MaxFieldError")

    def parse(text):
        t = text.strip()
        try:
            value = float(t[:-1]) / 100.0 if t.endswith("%") else float(t)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a fraction (0.01) or a percentage (1%)") from None
        if not spec["min"] <= value <= spec["max"]:
            raise argparse.ArgumentTypeError(f"{text} is {value:g}; it must be in [{spec['min']:g}, {spec['max']:g}]")
        return value

    return parse


BUDGET_OPTIONS = ("lights", "field_scale", "precision")  # what --max-field-error chooses (dest names)


def apply_error_budget(args, core, volume, tf):
    """--max-field-error: set --lights, --field-scale and --precision to the cheapest setting
    core.choose_field_setting predicts to meet it; returns its dict for the stats (None when
    off). Refuses those options given with it; warns when no setting is predicted to meet it
    (the most accurate one is used)."""
    budget = getattr(args, "max_field_error", 0.0)
    if not budget:
        return None
    given = sorted(set(getattr(args, "explicit", ())) & set(BUDGET_OPTIONS))
    if given:
        flags = ", ".join("--" + g.replace("_", "-") for g in given)
        raise CLIError(f"--max-field-error chooses the lights, field scale and precision; drop {flags}")
    kw = {k: tf[k] for k in ("spacing", "origin", "opacity", "unit_distance", "scalar_range")}
    choice = core.choose_field_setting(volume, budget, sampling=args.field_sampling, **kw)
    for key in BUDGET_OPTIONS:
        setattr(args, key, choice[key])
    if not choice["met"]:
        import warnings

        warnings.warn(f"--max-field-error {budget:g}: no setting is predicted to meet it; using the most "
                      f"accurate ({choice['lights']} lights, field scale {choice['field_scale']:g}, "
                      f"{choice['precision']}), predicted {choice['predicted_field_error']:.3g}")
    return choice


def _ranged(core, spec):
    kind = int if spec["integer"] else float

    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"'{text}' is not {'an integer' if kind is int else 'a number'}"
            ) from None
        try:  # the range and its message are the core's (shadowless.core.check_parameter)
            core.check_parameter(spec["name"], value)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return value

    parse.__name__ = spec["name"]
    return parse


def _size(text):
    m = re.fullmatch(r"\s*(\d+)\s*(?:[xX]\s*(\d+)\s*)?", text)
    if not m:
        raise argparse.ArgumentTypeError(f"'{text}' is not WxH (e.g. 512x512) or N")
    from . import core  # the limit is the core's (Limits.h ImageSizeMax)

    w = int(m.group(1))
    h = int(m.group(2)) if m.group(2) else w
    size_max = core.volume_limits()["image_size_max"]
    if not (1 <= w <= size_max and 1 <= h <= size_max):
        raise argparse.ArgumentTypeError(f"'{text}': width and height must be in [1, {size_max}]")
    return (w, h)


def _finite(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"'{text}' is not finite")
    return value


def _positive(text):
    value = _finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text} must be > 0")
    return value


def _threads(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text} must be >= 0 (0: all cores)")
    return value


def _numbers(count, what, lo=-math.inf, hi=math.inf):
    def parse(text):
        parts = [p for p in re.split(r"[,:\s]+", text.strip()) if p]
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"'{text}' is not {what}")
        if not all(lo <= v <= hi for v in values):
            raise argparse.ArgumentTypeError(
                f"'{text}': each of {what} must be in [{_fmt(lo)}, {_fmt(hi)}]")
        return values

    return parse


def _key_light(text):
    """--key-light AZIMUTH,ELEVATION[,INTENSITY]: degrees in the camera's start view, and
    an intensity in [0, 8] (default 1)."""
    parts = text.split(",")
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"'{text}' is not AZIMUTH,ELEVATION[,INTENSITY]")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not AZIMUTH,ELEVATION[,INTENSITY] (numbers)") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"'{text}': the values must be finite")
    intensity = values[2] if len(values) == 3 else 1.0
    if not 0.0 <= intensity <= 8.0:
        raise argparse.ArgumentTypeError(f"'{text}': the intensity is {intensity:g}; it must be in [0, 8]")
    return values[0], values[1], intensity


def _key_light_directions(core, args, camera):
    """The --key-light directions (dataset = world coordinates here), fixed to the camera's
    start view: (0, 0) points from the focal point towards the camera."""
    pos, focal = camera["position"], camera["focal_point"]
    to_eye = [p - f for p, f in zip(pos, focal)]
    return [(core.key_light_direction(az, el, to_eye, camera["view_up"]), i) for az, el, i in args.key_light]


def _field_scale(scales):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            value = None
        for s in scales:
            if value is not None and abs(value - s) <= 1e-9:
                return s
        raise argparse.ArgumentTypeError(
            f"'{text}' is not one of {', '.join(_fmt(s) for s in scales)}"
        )

    return parse


def _int_in(lo, hi, what):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{what} is {value}; it must be in [{lo}, {hi}]")
        return value

    return parse


def _tf_text(parse_fn):
    def parse(text):
        try:
            return parse_fn(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None

    return parse


# ---- enumerations ------------------------------------------------------------------------


def _enum_entries(core, flag):
    """The entries (value, vtk_name, name) of the core's table for an enumerated option."""
    name = ENUM_OPTIONS[flag]
    for spec in core.enum_specs():
        if spec["name"] == name:
            return spec["entries"]
    raise RuntimeError(f"shadowless.core.enum_specs() lacks {name}")


def _choices(core, flag):
    return [e["name"] for e in _enum_entries(core, flag)]


def _set_enum(mapper, core, flag, name):
    """mapper.Set<Property>(value) for the option's spelling `name`, by the core's table."""
    value = next(e["value"] for e in _enum_entries(core, flag) if e["name"] == name)
    getattr(mapper, "Set" + ENUM_OPTIONS[flag])(value)


# ---- the parser ---------------------------------------------------------------------------


def build_parser(core):
    specs = {s["name"]: s for s in core.parameter_specs()}
    missing = sorted((set(SPEC_OPTIONS.values()) | {FIELD_SCALE_SPEC}) - set(specs))
    if missing:
        raise RuntimeError(f"shadowless.core.parameter_specs() lacks {', '.join(missing)}")
    presets = list(core.presets())
    scales = list(core.field_scales())
    default_scale = specs[FIELD_SCALE_SPEC]["default"]

    def enum_option(group, flag, help, extra=(), default=None):
        # Choices and default (the table's first entry) from core.enum_specs().
        names = _choices(core, flag)
        group.add_argument(flag, choices=names + list(extra), action=_Explicit,
                           default=names[0] if default is None else default, help=help)

    def spec_option(group, flag, **kw):
        spec = specs[SPEC_OPTIONS[flag]]
        default = int(spec["default"]) if spec["integer"] else spec["default"]
        doc = kw.pop("help", None) or spec["doc"]
        group.add_argument(
            flag,
            type=_ranged(core, spec),
            default=default,
            action=_Explicit,
            metavar="N" if spec["integer"] else "X",
            help=f"{doc} [{_fmt(spec['min'])}..{_fmt(spec['max'])}, default {_fmt(default)}]",
            **kw,
        )

    parser = _Parser(
        prog=PROG,
        description="Shadowless: cinematic volume rendering with a precomputed ambient "
        "light field (after Yuan et al., PLoS ONE 2024).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {core.__version__}")
    parser.add_argument("--list-presets", action=_ListPresets, nargs=0,
                        help="list the transfer-function presets by source and exit")
    sub = parser.add_subparsers(dest="command", metavar="{field,render,compare}", parser_class=_Parser)
    sub.required = True

    def common(p):
        p.add_argument(
            "input",
            metavar="INPUT",
            help="volume: .nrrd/.nhdr, .mha/.mhd, .vti, .nii/.nii.gz, or a DICOM directory "
            "(read with its orientation, in LPS; docs/io.md)",
        )
        p.add_argument(
            "--series", metavar="UID",
            help="the DICOM series to read when the directory holds several: its "
            "SeriesInstanceUID, or a prefix matching one (default: the only series)",
        )
        tf = p.add_argument_group("transfer function")
        tf.add_argument(
            "--preset",
            default=AUTO_PRESET,
            metavar="NAME",
            help=f"transfer-function preset: ours ({', '.join(presets)}), 3D Slicer's "
            "(CT-Bone, MR-Default, ...), ParaView's colour maps ('Viridis (matplotlib)', ...), "
            "as each spells them (slicer:NAME, paraview:NAME pick one source), or a Slicer "
            ".xml/.vp or ParaView .json file (--list-presets lists the names; default "
            f"{AUTO_PRESET}: ct-bone when the data look like Hounsfield units, minimum <= "
            f"{_fmt(HOUNSFIELD_AIR_BELOW)}, else mr-default)",
        )
        tf.add_argument(
            "--opacity",
            type=_tf_text(core.parse_opacity),
            metavar="X:A,...",
            help="scalar opacity nodes (opacity per unit distance), replacing the preset's",
        )
        tf.add_argument(
            "--gradient-opacity",
            type=_tf_text(core.parse_opacity),
            metavar="M:A,...",
            help="gradient opacity nodes (vtkVolumeProperty's: the opacity is multiplied by A at "
            "gradient magnitude M, in data units per average spacing as VTK measures it), "
            "replacing the preset's",
        )
        tf.add_argument(
            "--color",
            type=_tf_text(core.parse_color),
            metavar="X:R:G:B,...",
            help="colour nodes (r, g, b in [0, 1]), replacing the preset's",
        )
        tf.add_argument(
            "--unit-distance",
            type=_positive,
            default=None,
            metavar="D",
            help="scalar opacity unit distance in dataset units (default 1, i.e. 1 mm for CT; "
            "with a Slicer preset the mean voxel size, as Slicer's opacities are per voxel)",
        )
        tf.add_argument(
            "--scalar-range",
            type=_numbers(2, "MIN,MAX"),
            metavar="MIN,MAX",
            help="scalar range the transfer-function tables span (default: the data's finite range)",
        )
        fld = p.add_argument_group("ambient light field")
        qualities = [e["name"] for e in next(
            s for s in core.enum_specs() if s["name"] == "QualityPreset")["entries"]]
        fld.add_argument(
            "--quality",
            choices=qualities,
            default="balanced",
            help="quality preset (default %(default)s: the defaults): sets --lights, --field-scale, "
            "--precision and, for render, --interpolation and --sample-distance to the preset's "
            "values (core.quality_presets(), docs/tradeoff.md); those given explicitly win",
        )
        spec_option(fld, "--lights")
        enum_option(fld, "--light-set", "light directions (default %(default)s)")
        spec_option(fld, "--radius-scale")
        fld.add_argument(
            "--field-scale",
            type=_field_scale(scales),
            default=default_scale,
            action=_Explicit,
            metavar="{" + ",".join(_fmt(s) for s in scales) + "}",
            help=f"field resolution relative to the Eq 7 grid (default {_fmt(default_scale)})",
        )
        enum_option(fld, "--precision", "field storage (default %(default)s)")
        enum_option(fld, "--field-sampling",
                    "what a field cell records of each light's path through it (default %(default)s; "
                    "docs/core.md, \"The surface bias\")",
                    default=core.field_defaults()["sampling"])
        fld.add_argument(
            "--max-field-error",
            type=_fraction(core),
            default=0.0,
            metavar="E",
            help="error budget: the largest field error at the visible points to accept, as a fraction or a "
            "percentage (0.01 or 1%%); picks the cheapest --lights, --field-scale and --precision the error "
            "model predicts to meet it (docs/tradeoff.md, \"The error budget\"); 0 (default) turns it off",
        )
        spec_option(fld, "--f0")
        spec_option(fld, "--epsilon")
        spec_option(fld, "--spawn-epsilon")
        spec_option(fld, "--generations")
        fld.add_argument(
            "--audit", action="store_true", help="compute the energy audit (in --stats)"
        )
        run = p.add_argument_group("run")
        run.add_argument(
            "--threads", type=_threads, default=0, metavar="N", help="threads (default 0: all cores)"
        )
        spec_option(run, "--memory-limit-gib")
        run.add_argument("--stats", metavar="FILE.json", help="write timings and parameters as JSON")
        run.add_argument(
            "--no-progress", action="store_true",
            help="no precompute progress on stderr (by default a bar redrawn in place on a "
            "terminal, else one line per 10%% step)"
        )

    pf = sub.add_parser(
        "field", help="precompute the ambient light field and write it as .vti",
        description="Precompute the ambient light field of a volume and write it as a .vti "
        "(point array 'AmbientField' at the field's cell centres).",
    )
    common(pf)
    pf.add_argument("-o", "--output", required=True, metavar="FIELD.vti", help="field output (.vti)")

    pr = sub.add_parser(
        "render", help="render a volume to PNG (and EXR) with the VTK mapper (gpu) or the CPU "
        "fusion ray caster",
        description="Precompute the ambient light field (unless --mode needs none, or --field "
        "gives one) and render the volume: --backend gpu (default) through "
        "vtkAmbientFieldVolumeMapper in an off-screen VTK window (" + WINDOW_RULE + "), "
        "--backend cpu with the core's CPU fusion ray caster.",
    )
    common(pr)
    pr.add_argument("-o", "--output", required=True, metavar="IMAGE.png", help="8-bit PNG output")
    rnd = pr.add_argument_group("rendering")
    enum_option(
        rnd,
        "--backend",
        extra=GL_HOST_BACKENDS + (REFERENCE_BACKEND,),
        help="gpu: vtkAmbientFieldVolumeMapper in an off-screen VTK window (" + WINDOW_RULE +
        "); cpu: the core's CPU ray caster; egl, osmesa: the mapper's fusion shader "
        "through the VTK-free headless GL host, on an EGL (NVIDIA or Mesa) or OSMesa context, "
        "no display needed; reference: the ground truth, the CPU ray caster with the ambient "
        "term gathered from shadow rays at every sample, no field (docs/reference.md; minutes) "
        "(default %(default)s)",
    )
    ref = core.reference_defaults()
    rnd.add_argument(
        "--reference-directions",
        type=_int_in(ref["directions_min"], ref["directions_max"], "--reference-directions"),
        default=ref["directions"],
        metavar="M",
        help="--backend reference: directions of the ambient gather at every sample, a "
        f"spherical Fibonacci set [{ref['directions_min']}..{ref['directions_max']}, "
        f"default {ref['directions']}]",
    )
    rnd.add_argument("--exr", metavar="IMAGE.exr", help="also write float32 RGBA OpenEXR")
    rnd.add_argument(
        "--progressive", action="store_true",
        help="--backend gpu: compute the field as an interactive session does after an edit, "
        "on the mapper's asynchronous worker with ProgressiveRefinement: a frame with the "
        "coarse stage's field first, then one with the requested field (the image written); "
        "--stats gives first_lit_seconds and precompute_seconds, from the render that asks "
        "for the field to the end of the first lit frame and of the requested field's frame",
    )
    rnd.add_argument(
        "--field",
        metavar="FIELD.vti",
        help="use a field written by 'shadowless field' (same volume and opacity) "
        "instead of computing one",
    )
    spec_option(rnd, "--dim1")
    spec_option(rnd, "--dim2")
    spec_option(rnd, "--exposure")
    enum_option(rnd, "--mode", "shading; ambient and transmitted are the Fig 11 ablations (default %(default)s)")
    enum_option(
        rnd,
        "--interpolation",
        default=core.render_defaults()["interpolation"],
        help="ambient-field interpolation; idw is Eq 13, masked-trilinear its continuous "
        "variant (default %(default)s)",
    )
    rnd.add_argument(
        "--size",
        type=_size,
        metavar="WxH",
        help="image size (default: the volume's axial size, x by y points)",
    )
    _camera_options(rnd)
    spec_option(rnd, "--sample-distance")
    spec_option(rnd, "--early-termination")
    rnd.add_argument(
        "--background",
        type=_numbers(3, "R,G,B", 0.0, 1.0),
        default=(0.0, 0.0, 0.0),
        metavar="R,G,B",
        help="background colour in [0, 1] (default 0,0,0)",
    )
    rnd.add_argument(
        "--nearest", action="store_true", help="nearest-neighbour scalar sampling (default linear)"
    )
    keys = pr.add_argument_group("key lights (shadowed directional lights, docs/core.md)")
    keys.add_argument(
        "--key-light", type=_key_light, action="append", default=[], metavar="AZ,EL[,I]",
        help="a shadowed directional light (repeatable, at most 6): AZ and EL in degrees "
        "relative to the camera's start view (0,0: from the camera; AZ towards its right, EL "
        "towards its up), fixed to the volume; intensity I (default 1)",
    )
    keys.add_argument(
        "--shade", action="store_true",
        help="key lights shade with Blinn-Phong on the scalar gradient (vtkVolumeProperty Shade; "
        "ambient 0.1, diffuse 0.7, specular 0.2, power 10) instead of isotropically",
    )
    enum_option(keys, "--transmitted",
                "reading of the transmitted term: headlight (1 - A, the paper's), schlick "
                "(Schlick at F0 = 0 on the gradient) or lambert (|n.v|) (default %(default)s)")
    pc = sub.add_parser(
        "compare", help="RMSE, PSNR and SSIM of an image against a reference over the object's pixels",
        description="Compare IMAGE with REFERENCE (PNG or EXR, the same size) over the object "
        "pixels: where either image's alpha is above 0, or, for an image without alpha (the "
        "RGB PNG of 'shadowless render'), its RGB differs from the background. RMSE and PSNR "
        "(data range 1) over their R, G, B; SSIM (scikit-image, 7x7 window) averaged over them.",
    )
    pc.add_argument("image", metavar="IMAGE", help="image to judge (.png or .exr)")
    pc.add_argument("reference", metavar="REFERENCE", help="reference image (.png or .exr)")
    pc.add_argument("--stats", metavar="FILE.json",
                    help="write the metrics as JSON (rmse, psnr (null when identical), ssim, ...)")
    pc.add_argument(
        "--background",
        type=_numbers(3, "R,G,B", 0.0, 1.0),
        default=(0.0, 0.0, 0.0),
        metavar="R,G,B",
        help="the background the images were rendered over, for images without alpha (default 0,0,0)",
    )
    return parser


def _camera_options(rnd):
    """The camera: the calls of scene.frame_camera, in its order (README, docs/io.md)."""
    from .scene import VIEWS

    rnd.add_argument(
        "--view", choices=list(VIEWS), metavar="{" + ",".join(VIEWS) + "}",
        help="start from an anatomical view, as 3D Slicer's (the world is LPS: 'anterior' "
        "looks at the face, patient's right on the left; default: VTK's camera, looking "
        "down -z with y up, i.e. 'superior')")
    rnd.add_argument(
        "--view-up", type=_numbers(3, "X,Y,Z"), metavar="X,Y,Z",
        help="the start's view up in world coordinates (made orthogonal to the direction, "
        "as vtkCamera::OrthogonalizeViewUp)")
    rnd.add_argument("--azimuth", type=_finite, default=0.0, metavar="DEG",
                     help="vtkCamera::Azimuth after ResetCamera: about the view up (default 0)")
    rnd.add_argument("--elevation", type=_finite, default=0.0, metavar="DEG",
                     help="vtkCamera::Elevation after the azimuth, then OrthogonalizeViewUp: "
                     "about the right axis (default 0)")
    rnd.add_argument(
        "--view-angle", type=_finite, default=30.0, metavar="DEG", help="vertical view angle (default 30)"
    )
    rnd.add_argument("--parallel", action="store_true",
                     help="parallel projection (the parallel scale frames the volume)")
    rnd.add_argument("--zoom", type=_positive, default=1.0, metavar="F",
                     help="vtkCamera::Zoom, last: the view angle (or parallel scale) divided "
                     "by F (default 1)")


def _value_options(parser):
    """The option strings (all subcommands) that take a value."""
    options = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                options |= _value_options(sub)
        elif action.option_strings and action.nargs != 0:
            options.update(action.option_strings)
    return options


_NEGATIVE = re.compile(r"-[0-9.]")


def join_negative_values(parser, argv):
    """argparse takes '--opacity -1000:0,300:0.5' for two options (the value starts with
    '-' and is no plain negative number); join such values: '--opacity=-1000:0,...'."""
    options = _value_options(parser)
    out = []
    i = 0
    while i < len(argv):
        token = argv[i]
        takes_value = token.startswith("--") and token in options
        if takes_value and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{token}={argv[i + 1]}")
            i += 2
        else:
            out.append(token)
            i += 1
    return out


# ---- progress -------------------------------------------------------------------------------


class ProgressBar:
    """Progress on stderr. On a terminal: one line redrawn with '\\r' at most ~10 times
    per second. Elsewhere (a log, a pipe, CI): a line per 10% step reached, no '\\r',
    at most 11 lines per run (`terminal` overrides the stream's isatty())."""

    STEP = 0.1  # the fraction between two lines when the stream is no terminal

    def __init__(self, label, stream=None, enabled=True, width=30, interval=0.1, terminal=None):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        if terminal is None:
            isatty = getattr(self.stream, "isatty", None)
            terminal = bool(isatty()) if isatty is not None else False
        self.terminal = terminal
        self.width = width
        self.interval = interval
        self.start = time.monotonic()
        self.last = -math.inf
        self.drawn = False
        self.finished_drawn = False
        self.fraction = 0.0
        self.logged_step = -1  # the last 10% step written as a line

    def __call__(self, fraction):
        self.fraction = fraction
        if not self.enabled:
            return True
        now = time.monotonic()
        if not self.terminal:
            self._log(fraction, now)
            return True
        finished = fraction >= 1.0 and not self.finished_drawn
        if finished or now - self.last >= self.interval:
            self.last = now
            self._draw(fraction, now)
        return True

    def _log(self, fraction, now):
        f = min(max(float(fraction), 0.0), 1.0)
        step = int(math.floor(f / self.STEP + 1e-9))
        if step > self.logged_step:
            self.logged_step = step
            self.stream.write(f"{self.label} {100 * min(step * self.STEP, 1.0):3.0f}% "
                              f"{now - self.start:6.1f} s\n")
            self.stream.flush()

    def _draw(self, fraction, now):
        f = min(max(float(fraction), 0.0), 1.0)
        filled = int(round(f * self.width))
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {100 * f:5.1f}% {now - self.start:6.1f} s")
        self.stream.flush()
        self.drawn = True
        self.finished_drawn = f >= 1.0

    def close(self):
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False


# ---- the commands ------------------------------------------------------------------------


def _check_output(path, suffixes, what):
    p = pathlib.Path(path)
    if not p.name.lower().endswith(tuple(suffixes)):
        raise CLIError(f"{what} '{path}' must end with {' or '.join(suffixes)}")
    parent = p.parent
    if not parent.is_dir():
        raise CLIError(f"{what} '{path}': directory '{parent}' does not exist")
    if p.is_dir():
        raise CLIError(f"{what} '{path}' is a directory")
    return p


def _choose_tf(core, args, data_range, image):
    """(preset name, opacity, colour, tfpresets.Preset, unit distance): --preset resolved
    over the data range (tfpresets.resolve), --opacity and --color replacing its nodes."""
    import numpy as np

    from . import tfpresets

    name = args.preset
    if name == AUTO_PRESET:
        name = "ct-bone" if data_range[0] <= HOUNSFIELD_AIR_BELOW else "mr-default"
    try:
        preset = tfpresets.resolve(core, name, data_range[0], data_range[1])
    except tfpresets.PresetError as e:
        raise CLIError(str(e)) from None
    opacity = args.opacity if args.opacity is not None else preset.opacity
    color = args.color if args.color is not None else preset.color
    unit = args.unit_distance
    if unit is None:  # Slicer's opacities are per voxel (its dataset frame is IJK)
        unit = float(np.prod(image.spacing) ** (1.0 / 3.0)) if preset.unit_distance == "voxel" else 1.0
    return name, list(opacity), list(color), preset, unit


def _field_kwargs(args):
    return dict(
        lights=args.lights,
        light_set=args.light_set,
        radius_scale=args.radius_scale,
        field_scale=args.field_scale,
        precision=args.precision,
        sampling=args.field_sampling,
        f0=args.f0,
        epsilon=args.epsilon,
        spawn_epsilon=args.spawn_epsilon,
        generations=args.generations,
        threads=args.threads,
        audit=args.audit,
        memory_limit_gib=args.memory_limit_gib,
    )


def _human_bytes(n):
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024.0
    return f"{n} B"


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        try:
            return _jsonable(obj.item())
        except (TypeError, ValueError):
            pass
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _nodes_within(nodes, lo, hi):
    """Transfer-function nodes [(x, v...)] that give, over any scalar range, what the CPU
    path's tables spanning [lo, hi] give: the function inside, its end values held outside
    (the gpu backend's mapper spans its tables over the data's range instead)."""
    nodes = sorted((tuple(float(c) for c in n) for n in nodes), key=lambda n: n[0])
    if not nodes:
        return nodes

    def at(x):
        if x <= nodes[0][0]:
            return nodes[0][1:]
        for (x0, *v0), (x1, *v1) in zip(nodes, nodes[1:]):
            if x <= x1:
                f = (x - x0) / (x1 - x0) if x1 > x0 else 1.0
                return tuple(a + f * (b - a) for a, b in zip(v0, v1))
        return nodes[-1][1:]

    if hi <= lo:
        return [(lo, *at(lo))]
    return [(lo, *at(lo))] + [n for n in nodes if lo < n[0] < hi] + [(hi, *at(hi))]


class _Interrupts:
    """SIGINT while VTK runs (its Python observers turn a KeyboardInterrupt into exit(1)):
    remember it and raise KeyboardInterrupt at the next check()."""

    def __enter__(self):
        import signal

        self.hit = False
        self._signal = signal
        try:
            self._previous = signal.signal(signal.SIGINT, self._handler)
        except ValueError:  # not the main thread
            self._previous = None
        return self

    def _handler(self, *_):
        self.hit = True

    def check(self):
        if self.hit:
            raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self._previous is not None:
            self._signal.signal(self._signal.SIGINT, self._previous)
        return False


def _sample_distance(core, args, image):
    """--sample-distance, or for 0 (automatic) the core's rule for the volume and its
    direction: half the in-plane spacing of the index axes nearest world x and y
    (VolumeView::inPlaneSpacing), so a file stored on permuted axes (a sagittal series,
    say) gets the step of the same volume stored axially."""
    if args.sample_distance > 0:
        return args.sample_distance
    dims = [int(n) for n in image.volume.shape[::-1]]
    return core.resolve_sample_distance(dims, tuple(image.spacing), 0.0, direction=image.direction)


def _cpu_camera(args, image, size):
    """The camera of the cpu and GL host backends: scene.frame_camera on a renderer of no
    window, framing the volume's world box, exactly as the gpu backend frames it."""
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the renderer's factory)
    from vtkmodules.vtkRenderingCore import vtkRenderer

    from . import scene

    return scene.frame_camera(vtkRenderer(), image.world_bounds(), args.azimuth, args.elevation,
                              args.view_angle, view=args.view, view_up=args.view_up,
                              zoom=args.zoom, parallel=args.parallel)


def _world_to_ndc(camera, size, image):
    from . import scene

    return scene.world_to_ndc(camera, size[0], size[1], image.data_to_world())


def _add_key_lights(core, args, renderer, camera, bounds):
    """The --key-light lights as scene lights of the renderer (the mapper reads them); its
    automatic headlight is then not created, as VTK does once a light exists."""
    from vtkmodules.vtkRenderingCore import vtkLight

    centre = [0.5 * (bounds[2 * a] + bounds[2 * a + 1]) for a in range(3)]
    cam = dict(position=camera.GetPosition(), focal_point=camera.GetFocalPoint(), view_up=camera.GetViewUp())
    for direction, intensity in _key_light_directions(core, args, cam):
        light = vtkLight()
        light.SetLightTypeToSceneLight()
        light.SetPositional(False)
        light.SetFocalPoint(*centre)
        light.SetPosition(*[c + d for c, d in zip(centre, direction)])
        light.SetIntensity(intensity)
        renderer.AddLight(light)


def _key_lights_arg(core, args, camera, image):
    """--key-light as core.render's key_lights: directions fixed to the camera's start view
    (a vtkCamera in world coordinates), taken to dataset coordinates by the inverse of the
    image's direction matrix."""
    import numpy as np

    cam = dict(position=camera.GetPosition(), focal_point=camera.GetFocalPoint(), view_up=camera.GetViewUp())
    rot = np.asarray(image.direction_matrix(), dtype=float)
    return [dict(direction=tuple(float(c) for c in rot.T @ np.asarray(d, dtype=float)), intensity=i)
            for d, i in _key_light_directions(core, args, cam)]


def _render_gpu(args, core, sio, image, tf, size):
    """Render through shadowless.vtkAmbientFieldVolumeMapper in an off-screen window.
    Returns (image (h, w, 4) float32 top row first, stats dict)."""
    import statistics

    import shadowless
    from vtkmodules.vtkRenderingCore import vtkVolume

    from . import scene

    opacity, color = tf["opacity"], tf["color"]
    if args.scalar_range:
        lo, hi = tf["scalar_range"]
        opacity, color = _nodes_within(opacity, lo, hi), _nodes_within(color, lo, hi)
    window, renderer = scene.offscreen_window(size[0], size[1], args.background)
    mapper = shadowless.vtkAmbientFieldVolumeMapper()
    m = mapper
    volume, spacing = image.volume, image.spacing
    m.SetInputData(scene.image_data(volume, spacing, image.origin, direction=image.direction))
    m.SetNumberOfLights(args.lights)
    _set_enum(m, core, "--light-set", args.light_set)
    m.SetDiscRadiusScale(args.radius_scale)
    m.SetFieldResolutionScale(args.field_scale)
    _set_enum(m, core, "--precision", args.precision)
    _set_enum(m, core, "--field-sampling", args.field_sampling)
    m.SetF0(args.f0)
    m.SetEpsilon(args.epsilon)
    m.SetSpawnEpsilon(args.spawn_epsilon)
    m.SetReflectionGenerations(args.generations)
    m.SetDim1(args.dim1)
    m.SetDim2(args.dim2)
    m.SetExposure(args.exposure)
    m.SetSampleDistance(_sample_distance(core, args, image))
    m.SetEarlyTerminationThreshold(args.early_termination)
    _set_enum(m, core, "--mode", args.mode)
    _set_enum(m, core, "--interpolation", args.interpolation)
    m.SetNumberOfThreads(args.threads)
    m.SetMemoryLimitGiB(args.memory_limit_gib)
    m.SetRenderBackendToGPU()
    prop = scene.volume_property(opacity, color, unit_distance=tf["unit_distance"],
                                 linear=not args.nearest,
                                 gradient_opacity=tf["gradient_opacity"])
    vol = vtkVolume()
    vol.SetMapper(m)
    vol.SetProperty(prop)
    renderer.AddVolume(vol)
    # The EXR: a float32 colour buffer read back, not the window's 8 bits (only if asked).
    framebuffer = scene.float_color_pass(renderer) if args.exr else None
    camera = scene.frame_camera(renderer, vol.GetBounds(), args.azimuth, args.elevation,
                                args.view_angle, view=args.view, view_up=args.view_up,
                                zoom=args.zoom, parallel=args.parallel)
    _set_enum(m, core, "--transmitted", args.transmitted)
    if args.shade:
        prop.ShadeOn()
    if args.key_light:
        _add_key_lights(core, args, renderer, camera, vol.GetBounds())
        m.KeyLightsOn()

    def failed(what):
        text = " ".join((m.GetLastErrorText() or "").split()) or (messages.first_error() or "")
        text = text.replace("vtkAmbientFieldVolumeMapper: ", "")
        return CLIError(f"gpu backend: {what}: {text or 'no message'}")

    stats = dict(precompute_seconds=None)
    with _Interrupts() as interrupts, sio._VTKMessages(m, window, renderer) as messages:
        uses_field = core.shading_reads_field(args.mode, args.dim1)
        if uses_field and args.progressive:
            stats.update(_progressive_precompute(m, window))
            interrupts.check()
            if m.GetLastErrorText() or messages.first_error():
                raise failed("the precompute failed")
        elif uses_field:
            bar = ProgressBar("precompute", enabled=not args.no_progress)
            observer = m.AddObserver("ProgressEvent", lambda obj, _e: bar(obj.GetProgress()))
            try:
                ok = m.UpdateField(vol)
                if ok:
                    bar(1.0)
            finally:
                m.RemoveObserver(observer)
                bar.close()
            interrupts.check()
            if not ok:
                raise failed("the precompute failed")
            stats["precompute_seconds"] = m.GetLastPrecomputeSeconds()

        def frame():
            t0 = time.perf_counter()
            window.Render()
            window.WaitForCompletion()
            return time.perf_counter() - t0

        first = frame()
        interrupts.check()
        if m.GetLastErrorText() or messages.first_error():
            raise failed("the render failed")
        times = []
        for _ in range(GPU_TIMED_RENDERS):
            times.append(frame())
            interrupts.check()
        rgba = scene.read_rgba(window)
        if framebuffer is not None:
            rgba = scene.read_float_rgba(framebuffer)
        gl = "unknown"
        for line in (window.ReportCapabilities() or "").splitlines():
            if "renderer string" in line.lower():
                gl = line.split(":", 1)[1].strip()
        # Which window rendered: the headless EGL one (no DISPLAY) or VTK's X window.
        vtk_window = window.GetClassName()
        if hasattr(window, "GetContextDescription"):
            vtk_window += f" ({window.GetContextDescription()})"
        if m.GetLastErrorText() or messages.first_error():
            raise failed("the render failed")
        counts = m.GetPrecomputeCount()
        field_bytes = int(m.GetFieldMemoryBytes()) if uses_field else None
        renderer.RemoveAllViewProps()
        m.ReleaseGraphicsResources(window)
        window.Finalize()

    dims = [int(d) for d in volume.shape[::-1]]
    sd = core.resolve_sample_distance(dims, spacing, _sample_distance(core, args, image))
    stats.update(
        render_ms=1000.0 * statistics.median(times),
        first_render_ms=1000.0 * first,
        render_ms_method=f"median of {GPU_TIMED_RENDERS} renders (Render + WaitForCompletion) "
        "after a first one (texture upload, shader compile); same camera",
        render_samples=None,
        sample_distance=sd,
        gl_renderer=gl,
        vtk_window=vtk_window,
        precompute_count=counts,
        camera=scene.camera_dict(camera),
        field_bytes=field_bytes,
        field_dims=list(m.GetFieldDimensions()) if uses_field else None,
        field_spacing=list(m.GetFieldSpacing()) if uses_field else None,
        lights=args.lights if uses_field else None,
        field_precision=args.precision if uses_field else None,
    )
    if uses_field:
        d = stats["field_dims"]
        stats["voxel_light_updates"] = d[0] * d[1] * d[2] * args.lights
    return rgba, stats


PROGRESSIVE_POLL_SECONDS = 0.005


def _progressive_precompute(mapper, window):
    """The field through the mapper's asynchronous worker with ProgressiveRefinement, polled
    by hand (the CLI runs no event loop): the render that asks for the field starts the
    worker, each stage it brings is drawn at once. Returns the --stats entries."""
    from vtkmodules.vtkRenderingUI import vtkGenericRenderWindowInteractor

    m = mapper
    iren = vtkGenericRenderWindowInteractor()  # never started: PollPrecompute() is called here
    iren.SetRenderWindow(window)
    m.SetPrecomputeInteractor(iren)
    m.AsynchronousPrecomputeOn()
    m.ProgressiveRefinementOn()
    names = {m.NO_FIELD: "none", m.PREVIOUS_FIELD: "previous", m.COARSE_FIELD: "coarse",
             m.REQUESTED_FIELD: "requested"}
    t0 = time.perf_counter()
    window.Render()  # the "edit": this render asks for the field and starts the worker
    frames, first_lit = [], None
    while m.IsPrecomputePending():
        if not m.PollPrecompute():
            time.sleep(PROGRESSIVE_POLL_SECONDS)
            continue
        window.Render()
        window.WaitForCompletion()
        t = time.perf_counter() - t0
        frames.append(dict(stage=names[m.GetRenderedFieldStage()], seconds=t))
        if first_lit is None and m.GetRenderedFieldStage() in (m.COARSE_FIELD, m.REQUESTED_FIELD):
            first_lit = t
    final = frames[-1] if frames else None
    m.SetPrecomputeInteractor(None)  # the timed renders that follow draw, nothing pending
    return dict(
        progressive=True,
        first_lit_seconds=first_lit,
        precompute_seconds=final["seconds"] if final and final["stage"] == "requested" else None,
        first_lit_stage=frames[0]["stage"] if frames else None,
        progressive_frames=frames,
        coarse_precompute_seconds=m.GetLastCoarseStageSeconds() if m.GetCoarseStageCount() else None,
        field_precompute_seconds=m.GetLastPrecomputeSeconds(),
        seconds_method="from the Render() that asks for the field to the end of the frame drawn "
        "with it (Render + WaitForCompletion), the worker polled every "
        f"{1000 * PROGRESSIVE_POLL_SECONDS:.0f} ms",
    )


def _check_reference_options(args, core):
    """The reference backend computes no field: a field option set to other than its
    default would be ignored, so it is refused; --reference-directions likewise needs
    --backend reference."""
    defaults = vars(build_parser(core).parse_args(["render", "IN", "-o", "OUT.png"]))
    if args.backend != REFERENCE_BACKEND:
        if args.reference_directions != defaults["reference_directions"]:
            raise CLIError("--reference-directions needs --backend reference")
        return
    if args.quality != defaults["quality"]:
        raise CLIError(f"--quality {args.quality}: no effect with --backend reference, which renders without a field")
    changed = [d for d in FIELD_OPTIONS if getattr(args, d) != defaults[d]]
    if changed:
        names = ", ".join("--" + d.replace("_", "-") for d in changed)
        raise CLIError(f"{names}: no effect with --backend reference, which renders without a field")


def _render_reference(args, core, image, size, tf, gpu_stats):
    """The reference image and its stats (the render stats plus the gather's), through the
    same oriented camera as the cpu backend."""
    from . import scene

    camera = _cpu_camera(args, image, size)
    gpu_stats["camera"] = scene.camera_dict(camera)
    bar = ProgressBar("reference", enabled=not args.no_progress)
    try:
        return core.render_reference(
            image.volume,
            camera=dict(world_to_ndc=_world_to_ndc(camera, size, image)),
            width=size[0],
            height=size[1],
            azimuth=args.azimuth,
            elevation=args.elevation,
            view_angle=args.view_angle,
            dim1=args.dim1,
            dim2=args.dim2,
            mode=args.mode,
            sample_distance=_sample_distance(core, args, image),
            early_termination=args.early_termination,
            linear=not args.nearest,
            background=args.background,
            threads=args.threads,
            directions=args.reference_directions,
            progress=bar,
            **tf,
        )
    finally:
        bar.close()


def run_compare(args):
    """shadowless compare IMAGE REFERENCE: print the metrics, write them with --stats."""
    from . import compare

    stats_path = _check_output(args.stats, ("",), "--stats output") if args.stats else None
    for what, path in (("image", args.image), ("reference", args.reference)):
        if not os.path.exists(path):
            raise CLIError(f"{what} '{path}' does not exist")
    try:
        result = compare.compare_files(args.image, args.reference, args.background)
    except compare.CompareError as e:
        raise CLIError(str(e)) from None
    result["background"] = list(args.background)
    if stats_path is not None:
        try:
            with open(stats_path, "w", encoding="utf-8") as f:
                json.dump(_jsonable(result), f, indent=2, allow_nan=False)  # psnr inf: null
                f.write("\n")
        except OSError as e:
            raise CLIError(f"--stats output '{stats_path}': {e.strerror or e}") from None
    psnr = "inf" if math.isinf(result["psnr"]) else f"{result['psnr']:.2f}"
    print(f"{PROG}: {args.image} against {args.reference} over {result['pixels']} object pixels "
          f"of {result['pixels_total']}: RMSE {result['rmse']:.6g}, PSNR {psnr} dB, SSIM "
          f"{result['ssim']:.6f}, max |difference| {result['max_abs_diff']:.6g}"
          + (f" | wrote {stats_path}" if stats_path else ""), flush=True)
    return 0


def run(args, core, sio):
    t_start = time.perf_counter()
    command = args.command
    if command == "compare":
        return run_compare(args)
    backend = args.backend if command == "render" else "cpu"  # the precompute runs on the CPU
    out = _check_output(args.output, (".vti",) if command == "field" else (".png",),
                        "field output" if command == "field" else "output")
    exr = None
    if command == "render" and args.exr:
        exr = _check_output(args.exr, (".exr",), "--exr output")
    stats_path = None
    if args.stats:
        stats_path = _check_output(args.stats, ("",), "--stats output")
    if not os.path.exists(args.input):
        raise CLIError(f"input '{args.input}' does not exist")
    if command == "render":
        _check_reference_options(args, core)
    if backend == "gpu":
        if args.field:
            raise CLIError("--field needs --backend cpu (the gpu backend's mapper computes "
                           "its own field)")
        if args.audit:
            raise CLIError("--audit needs --backend cpu (the mapper does not compute the "
                           "energy audit)")
    if command == "render" and args.progressive and backend != "gpu":
        raise CLIError(f"--progressive needs --backend gpu (the mapper's asynchronous worker), "
                       f"not {backend}")

    t0 = time.perf_counter()
    image = sio.read_image(args.input, series=args.series)
    volume, spacing, origin = image.volume, image.spacing, image.origin
    load_seconds = time.perf_counter() - t0
    nz, ny, nx = volume.shape
    if backend == "gpu":
        # Before VTK opens a window: without an X server it would abort the process.
        from . import scene

        try:
            scene.require_display()
        except scene.NoDisplayError as e:
            raise CLIError(str(e)) from None

    if backend in GL_HOST_BACKENDS:
        # Before the precompute: a missing EGL or OSMesa library is bad input, said at once.
        status = {b["backend"]: b for b in core.gl_backends()}
        if backend not in status:
            raise CLIError(f"--backend {backend} needs the headless GL host, which this build "
                           "left out (configure with -DSHADOWLESS_BUILD_GLHOST=ON)")
        if not status[backend]["available"]:
            raise CLIError(status[backend]["description"])

    data_range = tuple(core.finite_range(volume))
    scalar_range = tuple(args.scalar_range) if args.scalar_range else data_range
    if scalar_range[0] > scalar_range[1]:
        raise CLIError(f"--scalar-range {scalar_range[0]:g},{scalar_range[1]:g}: MIN > MAX")
    preset, opacity, color, preset_tf, unit_distance = _choose_tf(core, args, data_range, image)
    gradient_opacity = (list(args.gradient_opacity) if args.gradient_opacity is not None
                        else preset_tf.gradient_opacity)
    tf = dict(
        spacing=spacing,
        origin=origin,
        direction=image.direction,  # the lights are fixed to the world (docs/io.md)
        opacity=opacity,
        color=color,
        unit_distance=unit_distance,
        scalar_range=scalar_range,
        gradient_opacity=gradient_opacity,
    )

    budget = apply_error_budget(args, core, volume, tf) if backend != REFERENCE_BACKEND else None
    field = None
    field_source = None
    needs_field = command == "field" or (
        backend != REFERENCE_BACKEND and core.shading_reads_field(args.mode, args.dim1))
    if command == "render" and args.field:
        if not os.path.exists(args.field):
            raise CLIError(f"--field '{args.field}' does not exist")
        field = sio.read_field_vti(args.field, image)
        field_source = str(args.field)
    elif needs_field and backend != "gpu":
        bar = ProgressBar("precompute", enabled=not args.no_progress)
        try:
            field = core.compute_field(volume, progress=bar, **tf, **_field_kwargs(args))
        finally:
            bar.close()
        field_source = "computed"

    rgba = render_stats = None
    size = None
    # What the stats say about the field (the gpu backend's mapper holds its own).
    computed = field is not None and field_source == "computed"
    finfo = dict(
        precompute_seconds=field.seconds if computed else None,
        classify_seconds=field.classify_seconds if computed else None,
        sweep_seconds=field.sweep_seconds if computed else None,
        reflect_seconds=field.reflect_seconds if computed else None,
        field_dims=field.dims if field is not None else None,
        field_spacing=field.spacing if field is not None else None,
        field_bytes=field.bytes if field is not None else None,
        field_precision=field.precision if field is not None else None,
        peak_working_bytes=field.peak_working_bytes if field is not None else None,
        lights=field.lights if field is not None else None,
        voxel_light_updates=field.voxel_light_updates if computed else None,
        audit=field.audit if field is not None else None,
    )
    gpu_stats = {}
    if command == "render":
        size = args.size or (nx, ny)
        if backend == "gpu":
            rgba, gpu_stats = _render_gpu(args, core, sio, image, tf, size)
            render_stats = dict(seconds=gpu_stats["render_ms"] / 1000.0, samples=None,
                                sample_distance=gpu_stats["sample_distance"])
            if gpu_stats["precompute_seconds"] is not None:
                computed = True
                field_source = "computed"
                for key in ("precompute_seconds", "field_dims", "field_spacing", "field_bytes",
                            "field_precision", "lights", "voxel_light_updates"):
                    finfo[key] = gpu_stats.get(key)
        elif backend == REFERENCE_BACKEND:
            rgba, render_stats = _render_reference(args, core, image, size, tf, gpu_stats)
        else:
            from . import scene

            camera = _cpu_camera(args, image, size)
            gpu_stats["camera"] = scene.camera_dict(camera)
            rgba, render_stats = core.render(
                volume,
                camera=dict(world_to_ndc=_world_to_ndc(camera, size, image)),
                field=field,
                width=size[0],
                height=size[1],
                azimuth=args.azimuth,
                elevation=args.elevation,
                view_angle=args.view_angle,
                dim1=args.dim1,
                dim2=args.dim2,
                exposure=args.exposure,
                mode=args.mode,
                interpolation=args.interpolation,
                sample_distance=_sample_distance(core, args, image),
                early_termination=args.early_termination,
                linear=not args.nearest,
                background=args.background,
                threads=args.threads,
                key_lights=_key_lights_arg(core, args, camera, image),
                shade=args.shade,
                transmitted=args.transmitted,
                shadow_scale=args.field_scale,
                **tf,
                **(dict(backend=backend, timed_frames=GPU_TIMED_RENDERS)
                   if backend in GL_HOST_BACKENDS else {}),
            )
        sio.write_png(out, rgba)
        if exr is not None:
            core.write_exr(str(exr), rgba)
    else:
        sio.write_field_vti(out, field, image)

    total_seconds = time.perf_counter() - t_start
    precompute_seconds = finfo["precompute_seconds"]
    vlu = finfo["voxel_light_updates"]
    # --progressive: precompute_seconds runs from the edit to the final frame; the rate is
    # the requested field's own precompute's.
    rate_seconds = gpu_stats.get("field_precompute_seconds") or precompute_seconds
    vlu_rate = vlu / rate_seconds if vlu and rate_seconds else None
    render_ms = 1000.0 * render_stats["seconds"] if render_stats is not None else None

    if stats_path is not None:
        params = dict(
            preset=preset,
            quality=args.quality,
            opacity=opacity,
            color=color,
            unit_distance=unit_distance,
            scalar_range=scalar_range,
            preset_source=preset_tf.source,
            preset_gradient_opacity=preset_tf.gradient_opacity,
            gradient_opacity=gradient_opacity,
            preset_lighting_not_applied=preset_tf.lighting,
            **_field_kwargs(args),
        )
        params["max_field_error"] = getattr(args, "max_field_error", 0.0)
        if command == "render":
            params.update(
                mode=args.mode,
                interpolation=args.interpolation,
                dim1=args.dim1,
                dim2=args.dim2,
                exposure=args.exposure,
                size=size,
                azimuth=args.azimuth,
                elevation=args.elevation,
                view_angle=args.view_angle,
                view=args.view,
                view_up=args.view_up,
                zoom=args.zoom,
                parallel=args.parallel,
                sample_distance=args.sample_distance,
                early_termination=args.early_termination,
                background=args.background,
                linear=not args.nearest,
                field=field_source,
            )
        stats = dict(
            command=command,
            version=core.__version__,
            backend=backend,
            input=str(args.input),
            input_dims=[nx, ny, nz],
            input_spacing=spacing,
            input_origin=origin,
            input_direction=image.direction,
            input_world="LPS" if image.reader != "vtkXMLImageDataReader" else "the .vti's own",
            input_reader=image.reader,
            input_series=image.series,
            input_dtype=str(volume.dtype),
            data_range=data_range,
            load_seconds=load_seconds,
            parameters=params,
            precompute_seconds=precompute_seconds,
            classify_seconds=finfo["classify_seconds"],
            sweep_seconds=finfo["sweep_seconds"],
            reflect_seconds=finfo["reflect_seconds"],
            field_dims=finfo["field_dims"],
            field_spacing=finfo["field_spacing"],
            field_bytes=finfo["field_bytes"],
            field_precision=finfo["field_precision"],
            peak_working_bytes=finfo["peak_working_bytes"],
            lights=finfo["lights"],
            voxel_light_updates=vlu,
            voxel_light_updates_per_second=vlu_rate,
            audit=finfo["audit"],
            # --max-field-error: the error model's prediction for the chosen setting (None when off).
            predicted_field_error=budget["predicted_field_error"] if budget else None,
            error_budget=budget,
            render_ms=render_ms,
            render_samples=render_stats["samples"] if render_stats else None,
            sample_distance=render_stats["sample_distance"] if render_stats else None,
            image_size=list(size) if size else None,
            outputs=dict(
                output=str(out), exr=str(exr) if exr else None, stats=str(stats_path)
            ),
            total_seconds=time.perf_counter() - t_start,
        )
        if backend == "gpu" and command == "render":
            for key in ("first_render_ms", "render_ms_method", "gl_renderer", "vtk_window",
                        "precompute_count"):
                stats[key] = gpu_stats.get(key)
            if args.progressive:
                for key in ("progressive", "first_lit_seconds", "first_lit_stage", "progressive_frames",
                            "coarse_precompute_seconds", "field_precompute_seconds", "seconds_method"):
                    stats[key] = gpu_stats.get(key)
            if exr is not None:
                stats["exr_note"] = ("read back from a float32 RGBA framebuffer "
                                     "(vtkFramebufferPass); the PNG is it rounded to 8 bits")
        if command == "render":
            stats["camera"] = gpu_stats.get("camera")
        if backend == REFERENCE_BACKEND and command == "render":
            for key in FIELD_OPTIONS:  # no field: their defaults took no part
                params.pop(key, None)
            params["reference_directions"] = args.reference_directions
            stats["reference"] = dict(
                directions=render_stats["directions"],
                direction_set="spherical Fibonacci (sphereDirections(M, fibonacci))",
                shadow_step=render_stats["shadow_step"],
                shadow_cutoff=render_stats["shadow_cutoff"],
                gathers=render_stats["gathers"],
                shadow_rays=render_stats["shadow_rays"],
                shadow_samples=render_stats["shadow_samples"],
                seconds=render_stats["seconds"],
            )
        if backend in GL_HOST_BACKENDS and command == "render":
            stats["first_render_ms"] = 1000.0 * render_stats["first_draw_seconds"]
            stats["upload_ms"] = 1000.0 * render_stats["upload_seconds"]
            stats["render_ms_method"] = (
                f"median of {GPU_TIMED_RENDERS} draws (draw + glFinish) after a first one; "
                "texture upload and shader compile timed apart")
            for key in ("gl_backend", "egl_platform", "gl_vendor", "gl_renderer", "gl_version"):
                stats[key] = render_stats.get(key)
        try:
            with open(stats_path, "w", encoding="utf-8") as f:
                json.dump(_jsonable(stats), f, indent=2, allow_nan=False)
                f.write("\n")
        except OSError as e:
            raise CLIError(f"--stats output '{stats_path}': {e.strerror or e}") from None

    parts = [f"{nx}x{ny}x{nz} {volume.dtype} loaded in {load_seconds:.3f} s"]
    if computed:
        d = finfo["field_dims"]
        rate = f", {vlu_rate:.3g} voxel-light updates/s" if vlu_rate else ""
        parts.append(
            f"field {d[0]}x{d[1]}x{d[2]} {finfo['field_precision']}, {finfo['lights']} lights, "
            f"{precompute_seconds:.3f} s{rate}, {_human_bytes(finfo['field_bytes'])}"
        )
    elif field is not None:
        parts.append(f"field from {field_source}")
    if render_ms is not None:
        how = (f", median of {GPU_TIMED_RENDERS}" if backend not in ("cpu", REFERENCE_BACKEND)
               else f", {args.reference_directions} directions" if backend == REFERENCE_BACKEND else "")
        parts.append(f"render {size[0]}x{size[1]} {args.mode} ({backend}) {render_ms:.1f} ms{how}")
    outputs = [str(out)] + ([str(exr)] if exr else []) + ([str(stats_path)] if stats_path else [])
    parts.append(f"wrote {', '.join(outputs)}")
    print(f"{PROG}: " + " | ".join(parts) + f" | total {total_seconds:.3f} s", flush=True)
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    text = " ".join(str(message).split())
    print(f"{PROG}: warning: {text}", file=sys.stderr, flush=True)


def _error(message):
    message = " ".join(str(message).split())  # one line
    print(f"{PROG}: error: {message}", file=sys.stderr, flush=True)


def main(argv=None):
    """Entry point; returns the exit status (0, 1 internal error, 2 bad input, 130 cancelled)."""
    debug = bool(os.environ.get("SHADOWLESS_DEBUG"))
    warnings.showwarning = _show_warning
    try:
        from . import core
        from . import io as sio
    except ImportError as e:
        _error(f"cannot import the compiled core (shadowless.core): {e}; build the project first")
        return EXIT_INTERNAL
    try:
        parser = build_parser(core)
        argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
        args = apply_quality(parser.parse_args(join_negative_values(parser, argv)), core)
        return run(args, core, sio)
    except KeyboardInterrupt:  # Ctrl-C, and core.Cancelled (a KeyboardInterrupt)
        print(f"{PROG}: cancelled", file=sys.stderr, flush=True)
        return EXIT_CANCELLED
    except SystemExit:
        raise  # --help, --version
    except CLIError as e:
        _error(e)
        return EXIT_BAD_INPUT
    except (ValueError, TypeError, OSError) as e:
        if debug:
            raise
        _error(e)
        return EXIT_BAD_INPUT
    except Exception as e:  # a bug: still one line, unless SHADOWLESS_DEBUG is set
        if debug:
            raise
        _error(f"internal error: {type(e).__name__}: {e} (set SHADOWLESS_DEBUG=1 for a traceback)")
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())

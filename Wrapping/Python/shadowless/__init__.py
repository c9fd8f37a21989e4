"""Shadowless: cinematic volume rendering with a precomputed ambient light field.

After Yuan et al., PLoS ONE 2024. ``import shadowless`` is cheap and needs neither VTK
nor the compiled core; the submodules load on first use:

- ``shadowless.core``: the C++ core for numpy volumes (``compute_field``, ``render``,
  ``presets``, ``parameter_specs``, ``write_exr``, ...), a pybind11 extension;
- ``shadowless.io``: reading volumes and writing fields and PNGs through VTK;
- ``shadowless.cli``: the ``shadowless`` command line (``python -m shadowless.cli``);
- ``shadowless.vtkAmbientFieldVolumeMapper``: the VTK volume mapper (first access imports
  the VTK wrappers and registers the OpenGL override, so ``New()`` returns
  ``vtkOpenGLAmbientFieldVolumeMapper``); usable next to ``vtkmodules`` in
  /usr/bin/python3, the project's .venv and pvpython;
- ``shadowless.vtkHeadlessEGLRenderWindow``: VTK rendering without X through EGL. Any
  first access to a VTK class here also loads it, so without a DISPLAY
  ``vtkRenderWindow()`` becomes this headless window (``SHADOWLESS_EGL=0`` keeps X).
"""

import importlib

__version__ = "0.1.0"

_LAZY_SUBMODULES = ("core", "io", "cli")
# VTK classes and the wrapped module that defines each; the OpenGL module is imported
# for both, since importing it registers the object-factory override.
_VTK_CLASSES = {
    "vtkAmbientFieldVolumeMapper": "shadowlessRenderingVolume",
    "vtkOpenGLAmbientFieldVolumeMapper": "shadowlessRenderingVolumeOpenGL2",
    "vtkHeadlessEGLRenderWindow": "shadowlessRenderingHeadless",
}

__all__ = ["__version__", "quality_preset", *_LAZY_SUBMODULES, *_VTK_CLASSES]

#: The keys of core.quality_presets() that are compute_field() keywords; the others
#: (interpolation, sample_distance) are render() keywords.
_FIELD_KEYS = ("lights", "field_scale", "precision")
_RENDER_KEYS = ("interpolation", "sample_distance")


def quality_preset(name):
    """The keywords a quality preset ('interactive', 'balanced', 'high') sets, from the
    core's one table (core.quality_presets(), Limits.h): a dict with 'field' (for
    compute_field) and 'render' (for render). Keywords given explicitly win:
    ``compute_field(v, **{**quality_preset("high")["field"], "lights": 24})``."""
    from . import core

    presets = core.quality_presets()
    for q in presets:
        if q["name"] == name:
            return dict(field={k: q[k] for k in _FIELD_KEYS}, render={k: q[k] for k in _RENDER_KEYS})
    known = ", ".join(q["name"] for q in presets)
    raise ValueError(f"quality preset '{name}' is unknown; known: {known}")


def __getattr__(name):
    # PEP 562: import the heavy submodules on first attribute access.
    if name in _LAZY_SUBMODULES:
        module = importlib.import_module(f".{name}", __name__)
        globals()[name] = module
        return module
    if name in _VTK_CLASSES:
        importlib.import_module(".shadowlessRenderingVolumeOpenGL2", __name__)
        try:  # its autoinit: headless vtkRenderWindow without a DISPLAY
            importlib.import_module(".shadowlessRenderingHeadless", __name__)
        except ImportError:  # built with SHADOWLESS_BUILD_HEADLESS=OFF
            if name == "vtkHeadlessEGLRenderWindow":
                raise
        cls = getattr(importlib.import_module(f".{_VTK_CLASSES[name]}", __name__), name)
        globals()[name] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY_SUBMODULES) | set(_VTK_CLASSES))

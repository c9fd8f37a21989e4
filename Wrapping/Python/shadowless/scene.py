"""Small VTK scene helpers shared by the CLI's gpu backend, the examples and the benchmarks.

Everything here renders through a real vtkRenderWindow (OpenGL). ParaView 5.11's VTK is
X-only, so without a DISPLAY the windows are ``vtkHeadlessEGLRenderWindow``s (module
Shadowless::RenderingHeadless: an EGL context, no X server; docs/headless.md); with a
DISPLAY they are VTK's X windows. ``SHADOWLESS_EGL=1`` / ``0`` forces / forbids EGL.
Call ``require_display()`` first: it raises NoDisplayError naming what is missing, where
VTK's X window would abort the process.

- ``uses_egl()``: whether this process renders through EGL;

- ``image_data(volume, spacing, origin)``: a numpy volume [z, y, x] as vtkImageData;
- ``volume_property(opacity, color, ...)``: transfer-function nodes (as shadowless.core's
  presets give them) as a vtkVolumeProperty;
- ``frame_camera(renderer, bounds, azimuth, elevation, view_angle)``: the camera the CPU
  path (shadowless.core.render) uses: vtkRenderer::ResetCamera, then Azimuth and Elevation
  about the focal point, with the view up turned with the elevation (well defined at
  +-90 degrees, equal to Elevation + OrthogonalizeViewUp elsewhere);
- ``offscreen_window(width, height)``: (render window, renderer), off screen, no MSAA;
- ``read_rgba(window)``: the back buffer as float32 RGBA, top row first;
- ``float_color_pass(renderer)``, ``read_float_rgba(pass)``: render into a float32
  framebuffer and read it back unrounded (the gpu backend's EXR);
- ``VIEWS``, ``view_rotation``, ``world_to_ndc``: the anatomical views and the camera
  matrices shared by the CLI's backends;
"""

import math
import os

NO_DISPLAY_MESSAGE = ("the gpu backend needs OpenGL: an EGL driver without DISPLAY, or an X "
                      "display (xvfb-run); or use --backend cpu")


class NoDisplayError(RuntimeError):
    """No OpenGL for VTK: no EGL context and no X display (VTK's X window would abort)."""


def _headless_window_class():
    """vtkHeadlessEGLRenderWindow, or None when the module was not built. Importing it
    runs the module's autoinit: without a display, vtkRenderWindow() becomes this class."""
    try:
        from .shadowlessRenderingHeadless import vtkHeadlessEGLRenderWindow
    except ImportError:
        return None
    return vtkHeadlessEGLRenderWindow


def uses_egl():
    """True when this process's VTK windows are headless EGL ones: no DISPLAY (or
    SHADOWLESS_EGL=1) and the headless module built. The rule itself is the C++ one,
    vtkHeadlessEGLRenderWindow::IsDefaultForThisProcess()."""
    cls = _headless_window_class()
    return cls is not None and bool(cls.IsDefaultForThisProcess())


_EGL_PROBE = {}  # "error" -> "" (a context was made) or why not; probed once per process


def _egl_error():
    """"" when an EGL context can be created here, else the window's error text."""
    if "error" not in _EGL_PROBE:
        from vtkmodules.vtkCommonCore import vtkObject

        cls = _headless_window_class()
        shown = vtkObject.GetGlobalWarningDisplay()
        vtkObject.GlobalWarningDisplayOff()  # the error is raised below, not logged
        try:
            probe = cls()
            ok = probe.InitializeContext()
            _EGL_PROBE["error"] = "" if ok else probe.GetLastErrorText()
            probe.Finalize()
            del probe
        finally:
            vtkObject.SetGlobalWarningDisplay(shown)
    return _EGL_PROBE["error"]


_X_PROBES = {}  # display name -> an open Xlib connection, kept for the process's lifetime


def _x_display_opens(name):
    """Whether Xlib can open display `name` (None when libX11 cannot be loaded: unknown).

    The probe's connection stays open: Xvfb (as xvfb-run starts it, without -noreset)
    resets when its last client disconnects, and a connection VTK opens during that reset
    fails, which makes VTK abort."""
    import ctypes
    import ctypes.util

    if name in _X_PROBES:
        return True
    try:
        xlib = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
    except OSError:
        return None
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    handle = xlib.XOpenDisplay(name.encode())
    if not handle:
        return False
    _X_PROBES[name] = handle
    return True


def require_display(message=NO_DISPLAY_MESSAGE):
    """Raise NoDisplayError unless VTK can render here: through EGL when uses_egl() (the
    error names the packages to install), else on an X display that opens (VTK's X render
    window calls abort() when it cannot connect, which no Python code could catch)."""
    if uses_egl():
        error = _egl_error()
        if error:
            raise NoDisplayError(f"{error}; {message}")
        return
    name = os.environ.get("DISPLAY", "").strip()
    if not name:
        raise NoDisplayError(message)
    if _x_display_opens(name) is False:
        raise NoDisplayError(f"cannot open the X display DISPLAY={name}; {message}")


def image_data(volume, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), name="scalars",
               direction=None):
    """vtkImageData holding a copy of a numpy volume indexed [z, y, x] (x fastest), with a
    direction matrix (9 numbers, row-major, as shadowless.io.VolumeImage.direction) when
    given: point (i, j, k) at origin + direction @ (spacing * (i, j, k))."""
    import numpy as np
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData

    v = np.ascontiguousarray(volume)
    if v.ndim != 3:
        raise ValueError(f"image_data: the volume must be 3-D [z, y, x], got shape {v.shape}")
    nz, ny, nx = v.shape
    img = vtkImageData()
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*[float(s) for s in spacing])
    img.SetOrigin(*[float(o) for o in origin])
    if direction is not None:
        img.SetDirectionMatrix(*[float(d) for d in np.ravel(direction)])
    arr = numpy_to_vtk(v.reshape(-1), deep=True)
    arr.SetName(name)
    img.GetPointData().SetScalars(arr)
    return img


def volume_property(opacity, color, unit_distance=1.0, linear=True, shade=False,
                    gradient_opacity=None):
    """A vtkVolumeProperty from opacity nodes [(x, a)] (opacity per unit distance) and
    colour nodes [(x, r, g, b)]; `shade` turns on VTK's gradient (Phong) shading with
    ambient 0.2, diffuse 0.8, specular 0.3, power 20 (our mapper ignores Shade);
    `gradient_opacity` nodes [(g, a)] set the gradient opacity (None: VTK's default, 1)."""
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkVolumeProperty

    otf = vtkPiecewiseFunction()
    for x, a in opacity:
        otf.AddPoint(float(x), float(a))
    ctf = vtkColorTransferFunction()
    for x, r, g, b in color:
        ctf.AddRGBPoint(float(x), float(r), float(g), float(b))
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(otf)
    prop.SetColor(ctf)
    prop.SetScalarOpacityUnitDistance(float(unit_distance))
    if gradient_opacity is not None:
        gtf = vtkPiecewiseFunction()
        for g, a in gradient_opacity:
            gtf.AddPoint(float(g), float(a))
        prop.SetGradientOpacity(gtf)
    if linear:
        prop.SetInterpolationTypeToLinear()
    else:
        prop.SetInterpolationTypeToNearest()
    if shade:
        prop.ShadeOn()
        prop.SetAmbient(0.2)
        prop.SetDiffuse(0.8)
        prop.SetSpecular(0.3)
        prop.SetSpecularPower(20.0)
    else:
        prop.ShadeOff()
    return prop


#: The anatomical views, as 3D Slicer's vtkMRMLCameraNode::RotateTo gives them (its RAS
#: turned into LPS, the world of shadowless.io): (direction of projection, view up). The
#: camera looks from the named side: "anterior" looks at the face, the patient's right on
#: the screen's left. The default camera (looking down -z, y up) is "superior" in LPS.
VIEWS = {
    "anterior": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "posterior": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "left": ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "right": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "superior": ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),
    "inferior": ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0)),
}
DEFAULT_VIEW = ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0))  # vtkCamera's: from +z, y up


def view_rotation(view=None, view_up=None):
    """The rotation taking VTK's default camera frame (looking down -z, y up) to a view:
    an anatomical one (VIEWS) or the default direction, with `view_up` (x, y, z) replacing
    its up (made orthogonal to the direction, as vtkCamera::OrthogonalizeViewUp does).
    Raises ValueError for an unknown view or an up along the direction (or zero)."""
    import numpy as np

    if view is not None and view not in VIEWS:
        raise ValueError(f"view '{view}' is not one of {', '.join(VIEWS)}")
    dop, up = VIEWS[view] if view is not None else DEFAULT_VIEW
    dop = np.asarray(dop, dtype=np.float64)
    if view_up is not None:
        u = np.asarray(view_up, dtype=np.float64)
        ortho = u - np.dot(u, dop) * dop
        if not np.all(np.isfinite(u)) or np.linalg.norm(ortho) <= 1e-6 * max(np.linalg.norm(u), 1e-300):
            raise ValueError(f"view up ({', '.join(f'{c:g}' for c in u)}) is zero or along the "
                             f"direction of projection ({', '.join(f'{c:g}' for c in dop)}); it "
                             "must have a part across it")
        up = ortho / np.linalg.norm(ortho)
    up = np.asarray(up, dtype=np.float64)
    right = np.cross(dop, up)
    return np.column_stack([right, up, -dop])  # columns: images of x, y, z


def frame_camera(renderer, bounds=None, azimuth=0.0, elevation=0.0, view_angle=30.0,
                 view=None, view_up=None, zoom=1.0, parallel=False):
    """Frame `bounds` (default: the renderer's visible props) as shadowless.core.render
    does, and return the vtkCamera. The order of the calls, each VTK's:

    1. the start: VTK's default camera turned to `view` (VIEWS) and `view_up`
       (view_rotation), then vtkRenderer::ResetCamera(bounds): the focal point at the
       centre, the distance radius / sin(view_angle / 2), the parallel scale the radius;
    2. vtkCamera::Azimuth(azimuth): about the view up, through the focal point;
    3. vtkCamera::Elevation(elevation) then OrthogonalizeViewUp(): about the right axis
       (the core turns the view up with the position, which equals that wherever it is
       defined and stays defined at +-90 degrees);
    4. ParallelProjectionOn when `parallel`, then vtkCamera::Zoom(zoom) (the view angle,
       or the parallel scale, divided by zoom);
    5. vtkRenderer::ResetCameraClippingRange(bounds).

    The core computes steps 1 to 3 for the default start (core.camera_framing); another
    start turns that camera rigidly about the focal point, which is what the same calls
    give from the turned start (they act in the camera's own frame)."""
    import numpy as np

    from shadowless import core

    cam = renderer.GetActiveCamera()
    if bounds is None:
        bounds = renderer.ComputeVisiblePropBounds()
    c = core.camera_framing(tuple(bounds), float(azimuth), float(elevation), float(view_angle))
    if not (math.isfinite(zoom) and zoom > 0.0 and view_angle / zoom < 180.0):
        raise ValueError(f"zoom={zoom:g} must be > 0 and keep the view angle over zoom "
                         f"({view_angle:g} / {zoom:g}) below 180 degrees")
    renderer.ResetCamera(bounds)  # VTK's own bookkeeping; it also sets the view angle to 30
    turn = view_rotation(view, view_up)
    focal = np.asarray(c["focal_point"], dtype=np.float64)
    position = focal + turn @ (np.asarray(c["position"], dtype=np.float64) - focal)
    cam.SetViewAngle(c["view_angle"])
    cam.SetFocalPoint(*focal)
    cam.SetPosition(*position)
    cam.SetViewUp(*(turn @ np.asarray(c["view_up"], dtype=np.float64)))
    cam.SetParallelProjection(bool(parallel))
    b = np.asarray(bounds, dtype=np.float64)
    cam.SetParallelScale(max(0.5 * float(np.linalg.norm(b[1::2] - b[0::2])), 1e-12))
    if zoom != 1.0:
        cam.Zoom(float(zoom))
    renderer.ResetCameraClippingRange(bounds)
    return cam


def world_to_ndc(camera, width, height, data_to_world=None):
    """The camera's world -> NDC matrix (vtkCamera::GetCompositeProjectionTransformMatrix
    at the image's aspect, depth -1..1) times `data_to_world` (4x4, e.g.
    VolumeImage.data_to_world()): as shadowless.core.render's camera['world_to_ndc'] (16
    numbers, row-major), it renders an oriented volume from the dataset frame the CPU ray
    caster works in, as the mapper does with the image's direction matrix."""
    import numpy as np

    m = camera.GetCompositeProjectionTransformMatrix(float(width) / float(height), -1.0, 1.0)
    w2n = np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])
    if data_to_world is not None:
        w2n = w2n @ np.asarray(data_to_world, dtype=np.float64)
    return [float(v) for v in w2n.ravel()]


def camera_dict(camera):
    """A vtkCamera as shadowless.core.render's `camera` argument."""
    return dict(
        position=tuple(camera.GetPosition()),
        focal_point=tuple(camera.GetFocalPoint()),
        view_up=tuple(camera.GetViewUp()),
        view_angle=camera.GetViewAngle(),
        parallel=bool(camera.GetParallelProjection()),
        parallel_scale=camera.GetParallelScale(),
        clipping_range=tuple(camera.GetClippingRange()),
    )


def offscreen_window(width, height, background=(0.0, 0.0, 0.0)):
    """(vtkRenderWindow, vtkRenderer): off screen, no multisampling, one renderer with the
    given background (alpha 0, so the read-back alpha is the volume's accumulated alpha)."""
    # The OpenGL factories: the render window and the GPU volume mapper.
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
    from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow

    require_display("rendering with VTK needs OpenGL: EGL without DISPLAY, or an X display")
    window = _headless_window_class()() if uses_egl() else vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(int(width), int(height))
    renderer = vtkRenderer()
    renderer.SetBackground(*[float(c) for c in background])
    renderer.SetBackgroundAlpha(0.0)
    window.AddRenderer(renderer)
    return window, renderer


def read_rgba(window):
    """The window's back buffer (vtkWindowToImageFilter, ReadFrontBufferOff, RGBA) as a
    float32 array (height, width, 4) in [0, 1], top row first. RGB is what the window
    shows (composited over the background), A the accumulated opacity."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

    w2i = vtkWindowToImageFilter()
    w2i.SetInput(window)
    w2i.ReadFrontBufferOff()
    w2i.SetInputBufferTypeToRGBA()
    w2i.ShouldRerenderOff()
    w2i.Update()
    out = w2i.GetOutput()
    w, h, _ = out.GetDimensions()
    a = vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 4)
    return (a[::-1].astype(np.float32) / 255.0).copy()


def float_color_pass(renderer):
    """Render `renderer` into a float32 RGBA framebuffer (vtkFramebufferPass with
    ColorFormat Float32 around vtkRenderStepsPass: VTK's usual steps), which the pass then
    copies to the window; read_float_rgba reads it back. Returns the pass."""
    from vtkmodules.vtkRenderingOpenGL2 import (vtkFramebufferPass, vtkRenderStepsPass,
                                                vtkTextureObject)

    framebuffer = vtkFramebufferPass()
    framebuffer.SetColorFormat(vtkTextureObject.Float32)
    framebuffer.SetDelegatePass(vtkRenderStepsPass())
    renderer.SetPass(framebuffer)
    return framebuffer


def read_float_rgba(framebuffer):
    """The colour texture of a float_color_pass after a render, as float32 (height, width,
    4), top row first: not rounded to 8 bits (RGB composited over the background, A the
    accumulated opacity, as read_rgba)."""
    import numpy as np
    from vtkmodules.util.vtkConstants import VTK_FLOAT

    texture = framebuffer.GetColorTexture()
    if texture is None or texture.GetVTKDataType() != VTK_FLOAT or texture.GetComponents() != 4:
        raise RuntimeError("read_float_rgba: the pass holds no float32 RGBA colour texture "
                           "(render the window first)")
    w, h = texture.GetWidth(), texture.GetHeight()
    out = np.zeros(w * h * 4, np.float32)
    if not texture.Download().Download2D(VTK_FLOAT, out, [w, h], 4, [0, 0]):
        raise RuntimeError("read_float_rgba: downloading the colour texture failed")
    return out.reshape(h, w, 4)[::-1].copy()

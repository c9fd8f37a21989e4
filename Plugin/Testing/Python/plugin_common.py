"""Shared set-up of the ParaView plugin tests (pvpython, pvbatch, GUI, client-server).

Environment (set by Plugin/Testing/CMakeLists.txt):
  SHADOWLESS_PLUGIN     the built ShadowlessPlugin.so
  SHADOWLESS_CT         the CT volume (lung1_image.nrrd)
  SHADOWLESS_CT_VTI     the same CT subsampled as open_ct() does, as XML image data
                        (make_ct_piece_data.py; the MPI test reads it piece by piece)
  SHADOWLESS_BASELINES  folder of the committed baseline PNGs
  SHADOWLESS_TEMP       folder for the test images (a failing comparison leaves its
                        image and difference there; a missing baseline writes the image
                        to copy into the baselines)
"""
import os
import signal
import socket
import subprocess
import sys
import time

PLUGIN = os.environ.get("SHADOWLESS_PLUGIN", "")
CT = os.environ.get("SHADOWLESS_CT", "")
CT_VTI = os.environ.get("SHADOWLESS_CT_VTI", "")
BASELINES = os.environ.get("SHADOWLESS_BASELINES", "")
TEMP = os.environ.get("SHADOWLESS_TEMP", os.getcwd())

VIEW_SIZE = [200, 200]
REPRESENTATION = "Shadowless Volume"
# The CT is 512x512x48 (0.57 x 0.57 x 5 mm); every 4th pixel in-plane keeps the tests fast.
SAMPLE_RATE = [4, 4, 1]

# The ct-bone preset of shadowless.core (Rendering/Core/TransferFunction.cpp): opacity per
# millimetre and albedo colours; test_plugin_state checks that the example's copy agrees.
CT_BONE_OPACITY = [(-1024, 0.0), (150, 0.0), (300, 0.15), (700, 0.6), (3071, 0.9)]
CT_BONE_COLOR = [(-1024, 0.3, 0.3, 0.3), (150, 0.75, 0.45, 0.25), (300, 0.95, 0.75, 0.5),
                 (700, 1.0, 0.95, 0.85), (3071, 1.0, 1.0, 1.0)]


def fail(message):
    """Report and exit 1. os._exit, not sys.exit: ParaView 5.11's pvpython segfaults while
    tearing down after sys.exit() once a view exists (even sys.exit(0))."""
    print("FAILED: " + message, flush=True)
    sys.stderr.flush()
    for server in list(_SERVERS):  # os._exit skips the callers' finally blocks
        server.stop()
    os._exit(1)


_SERVERS = []


class Server:
    """A pvserver on a free localhost port, its output in TEMP/pvserver.log.

    `launcher` goes before the pvserver command (e.g. [mpiexec, "-n", "2"]). The server
    runs in its own process group, so stop() also ends the ranks that mpiexec starts;
    fail() stops every running server before it exits. Use as a context manager."""

    def __init__(self, pvserver, launcher=(), env=None, startup_s=60, log_path=None):
        with socket.socket() as s:
            s.bind(("localhost", 0))
            self.port = s.getsockname()[1]
        os.makedirs(TEMP, exist_ok=True)
        self.log_path = log_path or os.path.join(TEMP, "pvserver.log")
        self._log = open(self.log_path, "w")
        env = dict(os.environ if env is None else env, PARAVIEW_LOG_RENDERING_VERBOSITY="INFO")
        command = [*launcher, pvserver, f"--server-port={self.port}"]
        self._process = subprocess.Popen(command, stdout=self._log, stderr=subprocess.STDOUT,
                                         env=env, start_new_session=True)
        _SERVERS.append(self)
        self._wait_for_connection(startup_s)

    def _wait_for_connection(self, startup_s):
        deadline = time.time() + startup_s
        while "Accepting connection" not in self.log_text(settle_s=0):
            if self._process.poll() is not None or time.time() > deadline:
                fail(f"pvserver did not start (exit {self._process.poll()}):\n" + self.log_text(0))
            time.sleep(0.2)

    def log_text(self, settle_s=0.3):
        """The server's log so far; settle_s lets its asynchronous writes arrive."""
        self._log.flush()
        time.sleep(settle_s)
        with open(self.log_path) as f:
            return f.read()

    def stop(self):
        if self in _SERVERS:
            _SERVERS.remove(self)
        if self._process.poll() is None:
            self._signal(signal.SIGTERM)
            try:
                self._process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self._signal(signal.SIGKILL)
                self._process.wait()
        self._signal(signal.SIGKILL)  # ranks that outlive their launcher
        self._log.close()

    def _signal(self, sig):
        try:
            os.killpg(self._process.pid, sig)
        except ProcessLookupError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


PLUGIN_XML = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "ShadowlessPlugin",
                          "ShadowlessVolume.xml")


def panel_group_in_xml(label):
    """The property names of the plugin XML's panel group `label`, in order."""
    import xml.etree.ElementTree as ET
    groups = ET.parse(PLUGIN_XML).getroot().iter("PropertyGroup")
    return next([p.get("name") for p in g.findall("Property")] for g in groups if g.get("label") == label)


def require_environment():
    for name, value in (("SHADOWLESS_PLUGIN", PLUGIN), ("SHADOWLESS_CT", CT)):
        if not value or not os.path.exists(value):
            fail(f"{name}={value!r} does not exist (run the tests through ctest)")


def load_plugin(remote=False):
    from paraview import simple
    simple.LoadPlugin(PLUGIN, remote=False, ns=globals())
    if remote:
        simple.LoadPlugin(PLUGIN, remote=True, ns=globals())


def open_ct(sample_rate=SAMPLE_RATE):
    """The CT, subsampled in-plane, as an image-data pipeline output."""
    from paraview import simple
    reader = simple.NrrdReader(FileName=CT)
    reader.UpdatePipeline()
    subset = simple.ExtractSubset(Input=reader)
    subset.VOI = reader.GetDataInformation().GetExtent()
    subset.SampleRateI, subset.SampleRateJ, subset.SampleRateK = sample_rate
    return subset


def open_ct_pieces():
    """open_ct()'s image, from the .vti fixture: readable in pieces on several ranks."""
    from paraview import simple
    if not CT_VTI or not os.path.exists(CT_VTI):
        fail(f"SHADOWLESS_CT_VTI={CT_VTI!r} does not exist (the paraview.ct_pieces fixture makes it)")
    return simple.XMLImageDataReader(FileName=[CT_VTI])


def apply_ct_bone(display, array="ImageScalars"):
    """Colour by the CT's array with the ct-bone preset: colour map and opacity map."""
    from paraview import simple
    simple.ColorBy(display, ("POINTS", array))
    lut = simple.GetColorTransferFunction(array)
    pwf = simple.GetOpacityTransferFunction(array)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RGBPoints = [v for p in CT_BONE_COLOR for v in p]
    lut.ColorSpace = "RGB"
    pwf.Points = [v for x, a in CT_BONE_OPACITY for v in (x, a, 0.5, 0.0)]
    lut.RescaleTransferFunction(-1024.0, 3071.0)
    pwf.RescaleTransferFunction(-1024.0, 3071.0)
    display.ScalarOpacityUnitDistance = 1.0
    return lut, pwf


def show_ct(view=None, source=None):
    """Show the CT as "Shadowless Volume" in a small view, anterior view, ct-bone."""
    from paraview import simple
    source = source or open_ct()
    view = view or simple.CreateView("RenderView")
    view.ViewSize = VIEW_SIZE
    view.OrientationAxesVisibility = 0
    view.Background = [0.0, 0.0, 0.0]
    try:  # ParaView 5.11: the palette's background is used unless this is off
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    display = simple.Show(source, view)
    display.SetRepresentationType(REPRESENTATION)
    if display.Representation != REPRESENTATION:
        fail(f"Representation is {display.Representation!r} after SetRepresentationType")
    lut, pwf = apply_ct_bone(display)
    # The baselines were recorded before the defaults moved to Exposure 1.5 and the full
    # field grid (docs/tradeoff.md): keep their look.
    display.Exposure = 1.0
    display.FieldResolutionScale = 0.5
    frame_anterior(view, source)
    return view, display, source, lut, pwf


def frame_anterior(view, source):
    from paraview import simple
    source.UpdatePipeline()
    b = source.GetDataInformation().GetBounds()
    c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
    view.CameraFocalPoint = c
    view.CameraPosition = [c[0], c[1] - 3.0 * (b[3] - b[2]), c[2]]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraViewAngle = 30.0
    simple.ResetCamera(view)


def compare(view, name, threshold=10.0, baseline=None):
    """Save the view to TEMP/name.png and compare with BASELINES/<baseline or name>.png.

    Two criteria, both must hold: vtkTesting's image regression test at `threshold`
    (as VTK's own tests), and a strict per-pixel check (mean absolute difference below
    1/255, no more than 0.5% of pixels off by more than 16/255), because VTK 9.2's
    thresholded difference forgives some visible changes. Returns (ok, message).
    """
    from paraview import simple
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.vtkTestingRendering import vtkTesting
    from vtkmodules.util.numpy_support import vtk_to_numpy

    os.makedirs(TEMP, exist_ok=True)
    image = os.path.join(TEMP, name + ".png")
    simple.SaveScreenshot(image, view, ImageResolution=VIEW_SIZE, TransparentBackground=0)
    valid = os.path.join(BASELINES, (baseline or name) + ".png")
    if not os.path.exists(valid):
        return False, f"no baseline {valid}; the image is {image} (copy it there if it is right)"
    testing = vtkTesting()
    for arg in ("-T", TEMP, "-V", valid):
        testing.AddArgument(arg)
    vtk_ok = testing.RegressionTest(image, threshold) == vtkTesting.PASSED

    def pixels(path):
        r = vtkPNGReader()
        r.SetFileName(path)
        r.Update()
        d = r.GetOutput().GetDimensions()
        a = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())
        return a.reshape(d[1], d[0], -1)[:, :, :3].astype(float)

    a, b = pixels(image), pixels(valid)
    if a.shape != b.shape:
        return False, f"{image} is {a.shape}, the baseline {valid} is {b.shape}"
    diff = abs(a - b)
    mean = diff.mean()
    off = (diff.max(axis=2) > 16).mean()
    strict_ok = mean < 1.0 and off < 0.005
    message = (f"{name}: vtkTesting {'passed' if vtk_ok else 'FAILED'} (threshold {threshold}); "
               f"mean |diff| {mean:.3f}/255, {100 * off:.2f}% of pixels off by > 16/255 "
               f"({'ok' if strict_ok else 'FAILED'}) against {valid}")
    return vtk_ok and strict_ok, message


def check_image(view, name, **kw):
    ok, message = compare(view, name, **kw)
    print(message, flush=True)
    if not ok:
        fail(message)


def server_mapper(display):
    """The vtkAmbientFieldVolumeMapper of a display in a builtin session (client = server)."""
    # The mapper's Python type comes from the project's wrappers (same library as the
    # plugin's), so its getters are callable.
    import shadowless.shadowlessRenderingVolumeOpenGL2  # noqa: F401
    rep = display.GetClientSideObject().GetActiveRepresentation()
    if rep is None or not rep.IsA("vtkAmbientFieldVolumeRepresentation"):
        fail(f"the active representation is {rep.GetClassName() if rep else None}, "
             "not vtkAmbientFieldVolumeRepresentation")
    return rep, rep.GetActor().GetMapper()


def precompute_count(display):
    """PrecomputeCount as the server reports it (works in builtin and client-server)."""
    display.SMProxy.UpdatePropertyInformation()
    return display.GetPropertyValue("PrecomputeCount")

"""The ambient field and image of "Shadowless Volume" when ParaView splits the CT across
MPI ranks (docs/distributed.md).

Run first in one process (the reference), then under `mpiexec -n N pvbatch --symmetric`
(every rank runs this script, so each can check its own representation):

- field: on every rank, at every cell centre of the whole volume's field grid inside the
  rank's piece, the rank's field equals the field of the whole volume computed in one
  process (a standalone vtkOpenGLAmbientFieldVolumeMapper on the whole .vti, same volume
  property and parameters) within 0.1 % relative; the field of the piece alone (what the
  plugin used to compute) must differ by more, so the comparison can fail. In the
  one-process run the representation's own field is compared the same way.
- recompute rules, on every rank: the first render computes the field once; camera moves,
  a colour edit and a switch to "Volume" and back do not recompute; an opacity edit
  recomputes once, and the new field again equals the one-process field.
- image: rank 0's screenshot against the one-process run's, for "Shadowless Volume" and
  for ParaView's own "Volume" on the same data and camera; ours may differ by no more than
  ParaView's own representation does (plus 0.25/255 of mean, 0.5 % of pixels: the
  two differences are measured on different images).

Usage (ctest): pvbatch TestShadowlessMPI.py <reference folder>            (one process)
               mpiexec -n N pvbatch --symmetric TestShadowlessMPI.py <reference folder>
"""
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402
from vtkmodules.vtkParallelCore import vtkMultiProcessController  # noqa: E402
from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkIntArray  # noqa: E402

REFERENCE = sys.argv[1]
TOLERANCE = 1e-3  # relative, what the issue asks
FIELD_PARAMETERS = ("NumberOfLights", "LightSet", "DiscRadiusScale", "F0", "Epsilon", "SpawnEpsilon",
                    "ReflectionGenerations", "FieldResolutionScale", "FieldPrecision", "NumberOfThreads",
                    "MemoryLimitGiB")
controller = vtkMultiProcessController.GetGlobalController()
rank, ranks = controller.GetLocalProcessId(), controller.GetNumberOfProcesses()
failures = []


START = time.time()


def log(message):
    print(f"[rank {rank}/{ranks}] {time.time() - START:5.1f} s: {message}", flush=True)


def check(ok, message):
    log(("" if ok else "FAILED: ") + message)
    if not ok:
        failures.append(message)


def all_ok():
    """Whether no rank has failed so far (collective: every rank calls it)."""
    mine, result = vtkIntArray(), vtkIntArray()
    mine.InsertNextValue(1 if failures else 0)
    controller.AllReduce(mine, result, 0)  # vtkCommunicator::MAX_OP
    return result.GetValue(0) == 0


def one_process_field(mapper, volume_property, image):
    """The field of `image` computed by a standalone mapper in this process."""
    import shadowless.shadowlessRenderingVolumeOpenGL2 as gl
    from vtkmodules.vtkRenderingCore import vtkVolume
    ref = gl.vtkOpenGLAmbientFieldVolumeMapper()
    ref.SetInputData(image)
    ref.SetScalarModeToUsePointFieldData()
    ref.SelectScalarArray("ImageScalars")
    for name in FIELD_PARAMETERS:
        getattr(ref, "Set" + name)(getattr(mapper, "Get" + name)())
    volume = vtkVolume()
    volume.SetProperty(volume_property)
    if not ref.UpdateField(volume):
        pc.fail(f"the one-process field failed: {ref.GetLastErrorText()}")
    return ref


def field_error(mapper, ref, bounds, stride=2):
    """Largest relative difference of `mapper`'s field from `ref`'s at the cell centres of
    ref's grid inside `bounds` (every `stride`-th per axis, and the first and last two of
    each axis inside, at the piece's seams), how many cells were compared and how many of
    them ref lights (> 0)."""
    o, s, d = ref.GetFieldOrigin(), ref.GetFieldSpacing(), ref.GetFieldDimensions()
    axes = []
    for a in range(3):
        centres = [o[a] + (i + 0.5) * s[a] for i in range(d[a])]
        inside = [c for c in centres if bounds[2 * a] <= c <= bounds[2 * a + 1]]
        axes.append(sorted(set(inside[::stride] + inside[:2] + inside[-2:])))
    worst, count, lit = 0.0, 0, 0
    for z in axes[2]:
        for y in axes[1]:
            for x in axes[0]:
                a, b = mapper.GetFieldValueAt(x, y, z), ref.GetFieldValueAt(x, y, z)
                err = math.inf if math.isnan(a) else abs(a - b) / max(abs(b), 1e-6)
                worst = max(worst, err)
                count += 1
                lit += b > 0
    return worst, count, lit


def check_field(display, rep, mapper, what, control=True):
    piece = mapper.GetInputDataObject(0, 0)
    if piece is None or piece.GetNumberOfPoints() == 0:
        log(f"{what}: no data on this rank")
        return 0.0
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader
    reader = vtkXMLImageDataReader()
    reader.SetFileName(pc.CT_VTI)
    reader.Update()
    prop = rep.GetActor().GetProperty()
    ref = one_process_field(mapper, prop, reader.GetOutput())
    err, count, lit = field_error(mapper, ref, piece.GetBounds())
    log(f"{what}: piece extent {piece.GetExtent()}, field {mapper.GetFieldDimensions()} cells kept "
        f"of {ref.GetFieldDimensions()}")
    check(count > 0 and err <= TOLERANCE,
          f"{what}: field vs the one-process field at {count} cell centres ({lit} lit): max relative "
          f"difference {err:.2e} (limit {TOLERANCE:g})")
    if ranks > 1 and control:
        alone = one_process_field(mapper, prop, piece)
        err_alone = field_error(alone, ref, piece.GetBounds())[0]
        log(f"{what}: the piece lit alone would differ by {err_alone:.2e}")
        return err_alone
    return 0.0


def largest(value):
    """The largest of every rank's `value` (collective)."""
    mine, result = vtkDoubleArray(), vtkDoubleArray()
    mine.InsertNextValue(value)
    controller.AllReduce(mine, result, 0)  # vtkCommunicator::MAX_OP
    return result.GetValue(0)


def screenshot(view, name):
    path = os.path.join(pc.TEMP if ranks > 1 else REFERENCE, f"{name}.png")
    simple.SaveScreenshot(path, view, ImageResolution=pc.VIEW_SIZE, TransparentBackground=0)
    return path


def difference(path_a, path_b):
    """(mean |diff| in 1/255, fraction of pixels off by > 16/255)."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy

    def pixels(path):
        r = vtkPNGReader()
        r.SetFileName(path)
        r.Update()
        return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())[:, :3].astype(float)

    d = abs(pixels(path_a) - pixels(path_b))
    return d.mean(), (d.max(axis=1) > 16).mean()


def counts_of(mapper):
    return mapper.GetPrecomputeCount()


os.makedirs(REFERENCE, exist_ok=True)
pc.load_plugin()
view, display, source, lut, pwf = pc.show_ct(source=pc.open_ct_pieces())
simple.Render(view)
rep, mapper = pc.server_mapper(display)
piece = mapper.GetInputDataObject(0, 0)
has_data = piece is not None and piece.GetNumberOfPoints() > 0
check(not has_data or mapper.GetPrecomputeCount() == 1,
      f"first render: {mapper.GetPrecomputeCount()} precomputes (1 expected), error "
      f"{mapper.GetLastErrorText()!r}")
check(ranks == 1 or not has_data or mapper.GetWholeVolume() is not None,
      "the mapper has the whole volume" if ranks > 1 else "one process: no whole volume needed")
alone = largest(check_field(display, rep, mapper, "first render"))
# A piece in front of the body holds only air (field 0 everywhere, alone or not), so the
# control asks that the pieces lit alone differ somewhere, on some rank.
check(ranks == 1 or alone > TOLERANCE, f"the pieces lit alone differ from the one-process field "
      f"by up to {alone:.2e} (must exceed {TOLERANCE:g}: the comparison can fail)")

# Images: ours, then ParaView's own Volume representation, same data and camera.
images = {"ShadowlessVolume": screenshot(view, "ShadowlessVolumeMPI")}
display.SetRepresentationType("Volume")
pc.apply_ct_bone(display)
simple.Render(view)
images["Volume"] = screenshot(view, "ParaViewVolumeMPI")
display.SetRepresentationType(pc.REPRESENTATION)
simple.Render(view)
if rank == 0 and ranks > 1:
    ref_images = {"ShadowlessVolume": os.path.join(REFERENCE, "ShadowlessVolumeMPI.png"),
                  "Volume": os.path.join(REFERENCE, "ParaViewVolumeMPI.png")}
    diffs = {k: difference(images[k], ref_images[k]) for k in images}
    for k, (mean, off) in diffs.items():
        log(f"{ranks}-process image vs one process, {k}: mean |diff| {mean:.3f}/255, "
            f"{100 * off:.2f}% of pixels off by > 16/255")
    (ours_mean, ours_off), (theirs_mean, theirs_off) = diffs["ShadowlessVolume"], diffs["Volume"]
    check(ours_mean <= theirs_mean + 0.25 and ours_off <= theirs_off + 0.005,
          "Shadowless Volume differs from one process no more than ParaView's Volume does")
    with open(os.path.join(pc.TEMP, f"image_differences_{ranks}.json"), "w") as f:
        json.dump(diffs, f)

# What recomputes: nothing but the opacity edit, once per rank.
first = counts_of(mapper)
check(first == (1 if has_data else 0), f"after the switch to Volume and back: {first} precomputes")
cam = view.GetActiveCamera()
for _ in range(3):
    cam.Azimuth(10)
    simple.Render(view)
lut.RGBPoints = [-1024, 0.1, 0.2, 0.9, 300, 0.9, 0.2, 0.1, 3071, 1, 1, 0]
simple.Render(view)
check(counts_of(mapper) == first, f"camera moves and a colour edit: {counts_of(mapper) - first} precomputes")
pwf.Points = [-1024, 0, 0.5, 0, 200, 0, 0.5, 0, 400, 0.3, 0.5, 0, 3071, 0.9, 0.5, 0]
simple.Render(view)
check(counts_of(mapper) == first + (1 if has_data else 0),
      f"an opacity edit: {counts_of(mapper) - first} precomputes")
check_field(display, rep, mapper, "after the opacity edit", control=False)

if not all_ok():
    pc.fail(f"{len(failures)} check(s) failed on this rank; see the log of every rank")
log("TestShadowlessMPI: ok")

"""What recomputes the ambient field in ParaView: camera moves, colour-map edits, the
fusion weights, hiding and showing, switching to Volume and back never do; opacity-map
edits, field parameters and new data do, once each. The
precompute's progress reaches ParaView's progress handler (the GUI's progress bar), and
ParaView's abort request cancels it for good (the next change of its inputs recomputes).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402

pc.load_plugin()
view, display, source, lut, pwf = pc.show_ct()
rep, mapper = pc.server_mapper(display)


def expect(count, what):
    simple.Render(view)
    if mapper.GetLastErrorText():
        pc.fail(f"after {what}: mapper error {mapper.GetLastErrorText()}")
    got = pc.precompute_count(display)
    if got != mapper.GetPrecomputeCount():
        pc.fail(f"PrecomputeCount property {got} != mapper's {mapper.GetPrecomputeCount()}")
    if got != count:
        pc.fail(f"after {what}: {got} precomputes, expected {count}")
    print(f"{what}: {got} precomputes (expected {count})", flush=True)


expect(1, "first render")
cam = view.GetActiveCamera()
for _ in range(3):
    cam.Azimuth(20)
    cam.Elevation(5)
    expect(1, "camera move")
simple.Hide(source, view)
simple.Render(view)
simple.Show(source, view)
expect(1, "Hide and Show")
display.SetRepresentationType("Volume")
simple.Render(view)
display.SetRepresentationType(pc.REPRESENTATION)
expect(1, "switch to Volume and back")
lut.RGBPoints = [-1024, 0.1, 0.2, 0.9, 300, 0.9, 0.2, 0.1, 3071, 1, 1, 0]
expect(1, "colour-map edit (RGBPoints)")
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(-1024.0, 3071.0)
expect(1, "colour-map preset")
display.Dim1 = 0.8
display.Dim2 = 0.5
display.SampleDistance = 3.0
expect(1, "Dim1, Dim2, SampleDistance")
pwf.Points = [-1024, 0, 0.5, 0, 200, 0, 0.5, 0, 400, 0.3, 0.5, 0, 3071, 0.9, 0.5, 0]
expect(2, "opacity-map edit")
display.ScalarOpacityUnitDistance = 2.0
expect(3, "ScalarOpacityUnitDistance")
display.NumberOfLights = 36
expect(4, "NumberOfLights")
cam.Azimuth(30)
expect(4, "camera move")

# Progress: a precompute long enough for ParaView's progress interval (0.1 s).
handler = simple.servermanager.ActiveConnection.Session.GetProgressHandler()
seen = []
handler.AddObserver("ProgressEvent",
                    lambda h, e: seen.append((h.GetLastProgressText(), h.GetLastProgress())))
display.NumberOfLights = 1024
expect(5, "NumberOfLights = 1024")
count = 5
if mapper.GetLastPrecomputeSeconds() < 0.3:  # a fast machine: make it longer, once
    display.FieldResolutionScale = 1.0
    display.NumberOfLights = 4096
    count += 1
    expect(count, "FieldResolutionScale = 1, NumberOfLights = 4096")
print(f"precompute for the progress check: {mapper.GetLastPrecomputeSeconds():.2f} s", flush=True)
ours = [p for text, p in seen if text and "Shadowless" in text]
print(f"progress events: {len(seen)}, from the precompute: {ours}", flush=True)
if not any(0 < p < 100 for p in ours):
    pc.fail(f"no intermediate precompute progress reached the progress handler: {seen}")

# Abort: ParaView's abort request (the representation's AbortExecute, which the progress
# bar's abort button sets) cancels the running precompute. The volume then draws nothing,
# and renders do not restart that precompute (an abort stays an abort) until something the
# field depends on changes.
aborted = []


def abort(r, e):
    # The representation's own progress while it reports a precompute (its progress text
    # says so); not that of its other pipeline work.
    text = r.GetProgressText() or ""
    if not aborted and "Shadowless" in text and 0.0 < r.GetProgress() < 1.0:
        aborted.append(r.GetProgress())
        r.SetAbortExecute(1)


tag = rep.AddObserver("ProgressEvent", abort)
display.NumberOfLights = 512
simple.Render(view)
rep.RemoveObserver(tag)
if not aborted:
    pc.fail("no progress event of the representation to abort from")
if "cancelled" not in mapper.GetLastErrorText():
    pc.fail(f"the abort did not cancel the precompute: error {mapper.GetLastErrorText()!r}")
if pc.precompute_count(display) != count:
    pc.fail(f"the aborted precompute was counted or redone: {pc.precompute_count(display)}")
print(f"abort at progress {aborted[0]:.3f}: cancelled, {count} precomputes", flush=True)
cam.Azimuth(10)
simple.Render(view)
if pc.precompute_count(display) != count or "cancelled" not in mapper.GetLastErrorText():
    pc.fail("a camera move after the abort restarted the aborted precompute")
display.NumberOfLights = 256
count += 1
expect(count, "a light-count change after the abort")
source.SampleRateI = 8  # new data on a coarser grid: recomputes (the piece is not reused)
source.SampleRateJ = 8
expect(count + 1, "new data (every 8th pixel)")
if list(mapper.GetFieldDimensions())[0] > 64:  # every 8th of 512 pixels: 64 cells on the default full grid
    pc.fail(f"the field {mapper.GetFieldDimensions()} was not made from the new, coarser data")
print("TestShadowlessPrecomputeCount: ok")

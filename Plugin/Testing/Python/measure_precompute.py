"""Not a test: times the plugin in pvbatch on the CT (docs/plugin.md keeps the table).
For each in-plane sample rate and FieldResolutionScale: a camera-move frame, a
colour-edit frame, an opacity-edit frame (which recomputes: precompute + draw), the
precompute alone (the mapper's LastPrecomputeSeconds) and the progress events ParaView's
progress handler received during the opacity-edit frame. Run with pvpython or pvbatch.

Usage: SHADOWLESS_PLUGIN=... SHADOWLESS_CT=... PYTHONPATH=<build>/lib/python3.11/site-packages \\
       xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" pvbatch measure_precompute.py
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402

pc.load_plugin()
handler = simple.servermanager.ActiveConnection.Session.GetProgressHandler()
events = []
handler.AddObserver("ProgressEvent", lambda h, e: events.append(time.time()))
print("| in-plane rate | voxels | FieldResolutionScale | field cells | camera frame s "
      "| colour-edit frame s | opacity-edit frame s | its precompute s | progress events |")
print("|---|---|---|---|---|---|---|---|---|")
for rate in (4, 2, 1):
    for scale in (0.5, 1.0):
        view, display, source, lut, pwf = pc.show_ct(source=pc.open_ct([rate, rate, 1]))
        rep, mapper = pc.server_mapper(display)
        display.FieldResolutionScale = scale
        view.ViewSize = [400, 400]

        def frame():
            t = time.time()
            simple.Render(view)
            return time.time() - t

        frame()
        view.GetActiveCamera().Azimuth(10)
        cam = frame()
        lut.RGBPoints = [-1024, 0.2, 0.2, 0.2, 300, 0.9, 0.6, 0.4, 3071, 1, 1, 1]
        colour = frame()
        count = mapper.GetPrecomputeCount()
        pwf.Points = [-1024, 0, 0.5, 0, 160, 0, 0.5, 0, 320, 0.2, 0.5, 0, 3071, 0.9, 0.5, 0]
        events.clear()
        opacity = frame()
        n_events = len(events)
        pre = mapper.GetLastPrecomputeSeconds()
        assert mapper.GetPrecomputeCount() == count + 1
        d = source.GetDataInformation().GetExtent()
        vox = (d[1] - d[0] + 1) * (d[3] - d[2] + 1) * (d[5] - d[4] + 1)
        fd = "x".join(str(v) for v in mapper.GetFieldDimensions())
        print(f"| {rate} | {vox} | {scale} | {fd} | {cam:.2f} | {colour:.2f} | {opacity:.2f} | {pre:.2f} "
              f"| {n_events} |", flush=True)
        simple.Delete(display)
        simple.Delete(view)

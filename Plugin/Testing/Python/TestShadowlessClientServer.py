"""Client-server: a pvserver on localhost and this pvpython client. The plugin is loaded on
both sides (the client needs the XML, the server the classes); the server reads the CT,
precomputes and renders; the client's image is compared with its baseline (and its
difference from the builtin session's image printed; docs/plugin.md), and the server's
precompute count, read from its log (PARAVIEW_LOG_RENDERING_VERBOSITY=INFO: the
representation logs each precompute; information properties are pulled from the client's
copy of the representation, which holds no data), shows that colour edits and camera
moves do not recompute and opacity edits do.

Usage (ctest): pvpython TestShadowlessClientServer.py <pvserver executable>
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
server = pc.Server(sys.argv[1])


def server_count():
    """The number of the server's last logged precompute (0 before any)."""
    found = re.findall(r"Shadowless: ambient field precompute (\d+):", server.log_text())
    return int(found[-1]) if found else 0


with server:
    from paraview import simple
    simple.Connect("localhost", server.port)
    if not simple.servermanager.ActiveConnection.IsRemote():
        pc.fail("the connection is not remote")
    pc.load_plugin(remote=True)
    # Lossless image delivery, so the client's image can equal the builtin baseline.
    settings = simple.GetSettingsProxy("RenderViewSettings")
    print("image compressor was:", settings.CompressorConfig, flush=True)
    settings.CompressorConfig = "NULL"
    view, display, source, lut, pwf = pc.show_ct()
    simple.Render(view)
    ok, message = pc.compare(view, "ShadowlessVolumeClientServer-vs-builtin", baseline="ShadowlessVolume")
    print("client-server image vs the builtin baseline (measured, not asserted): " + message, flush=True)
    pc.check_image(view, "ShadowlessVolumeClientServer")
    counts = [server_count()]
    lut.RGBPoints = [-1024, 0.1, 0.2, 0.9, 300, 0.9, 0.2, 0.1, 3071, 1, 1, 0]
    view.GetActiveCamera().Azimuth(25)
    simple.Render(view)
    counts.append(server_count())
    pwf.Points = [-1024, 0, 0.5, 0, 200, 0, 0.5, 0, 400, 0.3, 0.5, 0, 3071, 0.9, 0.5, 0]
    simple.Render(view)
    counts.append(server_count())
    print(f"server-side PrecomputeCount: first render, colour edit + camera, opacity edit: {counts}")
    if counts != [1, 1, 2]:
        pc.fail(f"server PrecomputeCount {counts}, expected [1, 1, 2]")
    simple.Disconnect()
    print("TestShadowlessClientServer: ok", flush=True)

"""Client-server with the volume split across MPI ranks: `mpiexec -n N pvserver` on
localhost and this pvpython client (docs/distributed.md). The server reads the CT in
pieces (.vti), every rank gathers the whole volume and lights its piece with the whole
volume's field; the client's image is compared with the one-process images of
TestShadowlessMPI.py (its reference folder), for "Shadowless Volume" and for ParaView's
own "Volume" on the same data and camera: ours may differ by no more than ParaView's
does (the margins of TestShadowlessMPI.py). The server's log
(PARAVIEW_LOG_RENDERING_VERBOSITY=INFO, every rank's lines tagged with its rank) shows
that every rank gathered the whole volume, computed its field once, did not recompute on
a colour edit and a camera move, and recomputed once on an opacity edit; a bad setting
made on the client (an unsupported blend mode) reaches the client as the server's error.

Usage (ctest): pvpython TestShadowlessClientServerMPI.py <reference folder> <mpiexec> <ranks>
                        [mpiexec options...] -- <pvserver>
"""
import os
import re
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
reference, mpiexec, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3])
split = sys.argv.index("--")
mpi_options, pvserver = sys.argv[4:split], sys.argv[split + 1]


# pvpython runs as an MPI singleton: its Open MPI / PMIx variables would make mpiexec fail.
env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "OPAL_", "PRTE_"))}
server = pc.Server(pvserver, launcher=[mpiexec, *mpi_options, "-n", str(ranks)], env=env, startup_s=120)


def server_counts():
    """The number of each rank's last logged precompute (0 before any)."""
    text = server.log_text(settle_s=0.5)  # the ranks write their logs asynchronously
    counts = [0] * ranks
    for r, n in re.findall(r"\[pvserver\.(\d+)\s*\].*Shadowless: ambient field precompute (\d+):", text):
        counts[int(r)] = max(counts[int(r)], int(n))
    return counts


def difference(path_a, path_b):
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy

    def pixels(path):
        r = vtkPNGReader()
        r.SetFileName(path)
        r.Update()
        return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())[:, :3].astype(float)

    d = abs(pixels(path_a) - pixels(path_b))
    return d.mean(), (d.max(axis=1) > 16).mean()


with server:
    from paraview import simple
    simple.Connect("localhost", server.port)
    pc.load_plugin(remote=True)
    simple.GetSettingsProxy("RenderViewSettings").CompressorConfig = "NULL"  # lossless
    view, display, source, lut, pwf = pc.show_ct(source=pc.open_ct_pieces())
    simple.Render(view)
    ours = os.path.join(pc.TEMP, "ShadowlessVolumeMPI.png")
    simple.SaveScreenshot(ours, view, ImageResolution=pc.VIEW_SIZE, TransparentBackground=0)
    display.SetRepresentationType("Volume")
    pc.apply_ct_bone(display)
    simple.Render(view)
    theirs = os.path.join(pc.TEMP, "ParaViewVolumeMPI.png")
    simple.SaveScreenshot(theirs, view, ImageResolution=pc.VIEW_SIZE, TransparentBackground=0)
    display.SetRepresentationType(pc.REPRESENTATION)
    simple.Render(view)
    (om, oo) = difference(ours, os.path.join(reference, "ShadowlessVolumeMPI.png"))
    (tm, to) = difference(theirs, os.path.join(reference, "ParaViewVolumeMPI.png"))
    print(f"client + {ranks}-rank pvserver vs one process: Shadowless Volume mean |diff| {om:.3f}/255, "
          f"{100 * oo:.2f}% off by > 16/255; ParaView's Volume {tm:.3f}/255, {100 * to:.2f}%", flush=True)
    if not (om <= tm + 0.25 and oo <= to + 0.005):
        pc.fail("Shadowless Volume differs from one process more than ParaView's Volume does")

    counts = [server_counts()]
    lut.RGBPoints = [-1024, 0.1, 0.2, 0.9, 300, 0.9, 0.2, 0.1, 3071, 1, 1, 0]
    view.GetActiveCamera().Azimuth(25)
    simple.Render(view)
    counts.append(server_counts())
    pwf.Points = [-1024, 0, 0.5, 0, 200, 0, 0.5, 0, 400, 0.3, 0.5, 0, 3071, 0.9, 0.5, 0]
    simple.Render(view)
    counts.append(server_counts())
    print(f"per-rank precompute counts: first render, colour edit + camera, opacity edit: {counts}",
          flush=True)
    if counts != [[1] * ranks, [1] * ranks, [2] * ranks]:
        pc.fail(f"per-rank counts {counts}, expected one precompute per rank, then none, then one")
    gathered = set(re.findall(r"Shadowless: whole volume gathered on rank (\d+) of", server.log_text(0)))
    if gathered != {str(r) for r in range(ranks)}:
        pc.fail(f"the ranks that gathered the whole volume: {sorted(gathered)}")

    # An error of the server's mapper reaches the client (ParaView forwards the root's).
    from vtkmodules.vtkCommonCore import vtkOutputWindow
    seen = []
    window = vtkOutputWindow.GetInstance()
    tag = window.AddObserver("ErrorEvent", lambda o, e: seen.append(e))
    display.BlendMode = "Isosurface"
    simple.Render(view)
    time.sleep(1.0)
    window.RemoveObserver(tag)
    text = server.log_text(0)
    ranks_reporting = sorted(set(re.findall(r"\[pvserver\.(\d+)\s*\].*blend mode ISOSURFACE_BLEND \(5\) is not supported", text)))
    print(f"after an unsupported blend mode: {len(seen)} error event(s) on the client; the server's "
          f"ranks {ranks_reporting} logged it", flush=True)
    if "blend mode ISOSURFACE_BLEND (5) is not supported" not in text or not seen:
        pc.fail("the unsupported blend mode's error did not reach the server's log and the client")
    display.BlendMode = "Composite"
    simple.Render(view)
    simple.Disconnect()
    print("TestShadowlessClientServerMPI: ok", flush=True)

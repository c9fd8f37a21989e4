"""How the client-server image differs from the builtin one, for "Shadowless Volume" and
for ParaView's own "Volume" (vtkSmartVolumeMapper) on the same CT, TF and camera: a
measurement (docs/plugin.md), not a test.

    SHADOWLESS_PLUGIN=build/lib/paraview-5.11/plugins/ShadowlessPlugin/ShadowlessPlugin.so \
    SHADOWLESS_CT=.cache/data/lung1_image.nrrd SHADOWLESS_TEMP=out/client-server \
    SHADOWLESS_BASELINES=Plugin/Testing/Data/Baseline SHADOWLESS_TESTING_PYTHON=Plugin/Testing/Python \
    PYTHONPATH=build/lib/python3.11/site-packages \
    xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" pvpython Plugin/Testing/Python/measure_client_server.py

Each of the four renders runs in its own pvpython (with its own pvserver for the
client-server ones, lossless image delivery); the table compares their screenshots.
"""
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
PVPYTHON = os.environ.get("PVPYTHON", "pvpython")  # sys.executable is not pvpython here


def render(mode, representation, out):
    import plugin_common as pc
    from paraview import simple

    server = None
    if mode == "client-server":
        server = pc.Server("pvserver", log_path=out + ".pvserver.log")
        simple.Connect("localhost", server.port)
        simple.GetSettingsProxy("RenderViewSettings").CompressorConfig = "NULL"
    pc.load_plugin(remote=mode == "client-server")
    view, display, source, lut, pwf = pc.show_ct()
    if representation == "Volume":
        display.SetRepresentationType("Volume")
        pc.apply_ct_bone(display)
    simple.Render(view)
    simple.SaveScreenshot(out, view, ImageResolution=pc.VIEW_SIZE)
    if server:
        simple.Disconnect()
        server.stop()
    os._exit(0)


def main():
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    temp = os.environ.get("SHADOWLESS_TEMP", os.getcwd())
    os.makedirs(temp, exist_ok=True)

    def load(path):
        r = vtkPNGReader()
        r.SetFileName(path)
        r.Update()
        nx, ny, _ = r.GetOutput().GetDimensions()
        return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).reshape(ny, nx, -1)[..., :3].astype(int)

    print("| representation | mean abs. difference, client-server vs builtin | pixels off by > 16/255 |")
    print("|---|---|---|")
    for rep in ("Shadowless Volume", "Volume"):
        images = {}
        for mode in ("builtin", "client-server"):
            out = os.path.join(temp, f"{mode}_{rep.replace(' ', '')}.png")
            subprocess.run([PVPYTHON, __file__, "--render", mode, rep, out], check=True,
                           stdout=subprocess.DEVNULL)
            images[mode] = load(out)
        d = np.abs(images["builtin"] - images["client-server"])
        print(f"| {rep} | {d.mean():.2f}/255 | {100 * (d.max(axis=-1) > 16).mean():.2f} % |", flush=True)
    os._exit(0)


if len(sys.argv) > 1 and sys.argv[1] == "--render":
    render(*sys.argv[2:5])
else:
    main()

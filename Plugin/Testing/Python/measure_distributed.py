"""Not a test: what the distributed field costs per rank (docs/distributed.md keeps the
table). Under `mpiexec -n P pvbatch --symmetric`, every rank shows the CT (.vti, read in
pieces) as "Shadowless Volume"; the first render gathers the whole volume and computes
its field, an opacity edit then recomputes it (no gathering). Rank 0 prints one table row:
the slowest rank's gather, precompute and opacity-edit frame, and the largest per-rank
figures (piece, kept field, whole volume held, peak resident memory).

Usage (from the repository root; the .vti from make_ct_piece_data.py):
    for P in 1 2 3 4; do
      PARAVIEW_LOG_RENDERING_VERBOSITY=INFO SHADOWLESS_PLUGIN=build/lib/paraview-5.11/plugins/ShadowlessPlugin/ShadowlessPlugin.so \\
      SHADOWLESS_CT=.cache/data/lung1_image.nrrd SHADOWLESS_CT_VTI=<ct.vti> \\
      PYTHONPATH=build/lib/python3.11/site-packages xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" \\
      mpiexec --oversubscribe -n $P pvbatch --symmetric Plugin/Testing/Python/measure_distributed.py <scale>
    done
"""
import os
import resource
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402
from vtkmodules.vtkCommonCore import vtkDoubleArray  # noqa: E402
from vtkmodules.vtkParallelCore import vtkMultiProcessController  # noqa: E402

scale = float(sys.argv[1]) if len(sys.argv) > 1 else 0.5
controller = vtkMultiProcessController.GetGlobalController()
rank, ranks = controller.GetLocalProcessId(), controller.GetNumberOfProcesses()


def largest(values):
    mine, result = vtkDoubleArray(), vtkDoubleArray()
    for v in values:
        mine.InsertNextValue(v)
    controller.AllReduce(mine, result, 0)  # vtkCommunicator::MAX_OP
    return [result.GetValue(i) for i in range(len(values))]


# The representation logs its gather in ParaView's rendering category (the command line
# sets PARAVIEW_LOG_RENDERING_VERBOSITY=INFO); each rank reads its own log file.
from vtkmodules.vtkCommonCore import vtkLogger  # noqa: E402
LOG = os.path.join(os.environ.get("SHADOWLESS_TEMP", "/tmp"), f"measure_distributed.{rank}.log")
vtkLogger.LogToFile(LOG, vtkLogger.TRUNCATE, vtkLogger.VERBOSITY_INFO)


def gather_seconds():
    import re
    found = re.findall(r"whole volume gathered on rank \d+ of \d+ \(([0-9.]+) s\)", open(LOG).read())
    return float(found[-1]) if found else 0.0


pc.load_plugin()
view, display, source, lut, pwf = pc.show_ct(source=pc.open_ct_pieces())
display.FieldResolutionScale = scale
view.ViewSize = [400, 400]
rep, mapper = pc.server_mapper(display)
t = time.time()
simple.Render(view)
first = time.time() - t
gather = gather_seconds()
pwf.Points = [-1024, 0, 0.5, 0, 160, 0, 0.5, 0, 320, 0.2, 0.5, 0, 3071, 0.9, 0.5, 0]
t = time.time()
simple.Render(view)
edit = time.time() - t
pre = mapper.GetLastPrecomputeSeconds()
piece = mapper.GetInputDataObject(0, 0)
whole = mapper.GetWholeVolume()
values = [gather, pre, edit, first, piece.GetNumberOfPoints() if piece else 0, mapper.GetFieldMemoryBytes(),
          whole.GetActualMemorySize() * 1024.0 if whole else 0.0,
          resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0]
g, p, e, f, n, kept, held, rss = largest(values)
if rank == 0:
    vox = (whole or piece).GetNumberOfPoints()
    fd = "x".join(str(v) for v in mapper.GetFieldDimensions())
    if ranks == 1:
        print("| ranks | voxels | FieldResolutionScale | largest piece, voxels | rank 0's field kept, cells "
              "| gather s | precompute s | opacity-edit frame s | first frame s | kept field MB "
              "| whole volume held MB | peak RSS MB |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    print(f"| {ranks} | {vox} | {scale} | {int(n)} | {fd} | {g:.3f} | {p:.2f} | {e:.2f} | {f:.2f} "
          f"| {kept / 1e6:.1f} | {held / 1e6:.1f} | {rss / 1e6:.0f} |", flush=True)

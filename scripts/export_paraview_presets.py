"""Write ParaView's built-in transfer-function presets as JSON (run with pvpython):

    pvpython --force-offscreen-rendering scripts/export_paraview_presets.py OUT.json

The presets are compiled into libvtkRemotingViews (no JSON file is installed); this is how
Wrapping/Python/shadowless/data/paraview-presets.json was made (its README.md)."""

import json
import sys

from paraview.modules.vtkRemotingViews import vtkSMTransferFunctionPresets

# ParaView 5.11 has a singleton; older ones make a new object.
make = getattr(vtkSMTransferFunctionPresets, "GetInstance", vtkSMTransferFunctionPresets)
presets = make()
out = [json.loads(presets.GetPresetAsString(i)) for i in range(presets.GetNumberOfPresets())]
with open(sys.argv[1], "w", encoding="utf-8") as f:
    json.dump(out, f)
print(f"{len(out)} presets written to {sys.argv[1]}")

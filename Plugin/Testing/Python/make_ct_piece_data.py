"""Test fixture: the CT subsampled as the tests' ExtractSubset does (every 4th pixel
in-plane, vtkExtractVOI), written as uncompressed-by-zlib XML image data, which ParaView
can read piece by piece on several ranks (vtkPNrrdReader cannot read sub-extents of the
gzip-compressed NRRD: "File and requested extents must agree").

Usage: python3 make_ct_piece_data.py <lung1_image.nrrd> <out.vti> [in-plane sample rate, default 4]
"""
import sys

from vtkmodules.vtkIOImage import vtkNrrdReader
from vtkmodules.vtkImagingCore import vtkExtractVOI
from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

reader = vtkNrrdReader()
reader.SetFileName(sys.argv[1])
reader.Update()
voi = vtkExtractVOI()
voi.SetInputConnection(reader.GetOutputPort())
voi.SetVOI(reader.GetOutput().GetExtent())
rate = int(sys.argv[3]) if len(sys.argv) > 3 else 4
voi.SetSampleRate(rate, rate, 1)
writer = vtkXMLImageDataWriter()
writer.SetInputConnection(voi.GetOutputPort())
writer.SetFileName(sys.argv[2])
writer.SetDataModeToAppended()
writer.EncodeAppendedDataOff()
writer.SetCompressorTypeToNone()
if not writer.Write():
    sys.exit(f"could not write {sys.argv[2]}")
out = voi.GetOutput()
print(f"wrote {sys.argv[2]}: extent {out.GetExtent()}, spacing {out.GetSpacing()}, "
      f"array {out.GetPointData().GetScalars().GetName()}")

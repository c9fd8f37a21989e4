vtk_module_add_module(Shadowless::RenderingVolume
  CLASSES vtkAmbientFieldVolumeMapper)
# The VTK-free algorithm; kept private so the public header stays VTK-only.
vtk_module_link(Shadowless::RenderingVolume PRIVATE shadowless_core)

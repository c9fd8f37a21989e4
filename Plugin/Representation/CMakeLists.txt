vtk_module_add_module(Shadowless::ParaViewRepresentation
  CLASSES
    vtkAmbientFieldVolumeRepresentation)

#include "vtkPVAmbientFieldVolumeMapper.h"

#include "vtkObjectFactory.h"

vtkStandardNewMacro(vtkPVAmbientFieldVolumeMapper);

bool vtkPVAmbientFieldVolumeMapper::PrepareForRender(vtkVolume* vol)
{
  PreparedView view;
  return this->PrepareInput(vol, view);
}

void vtkPVAmbientFieldVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}

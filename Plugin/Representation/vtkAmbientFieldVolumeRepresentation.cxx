#include "vtkAmbientFieldVolumeRepresentation.h"

#include "vtkAlgorithm.h"
#include "vtkCellData.h"
#include "vtkCommand.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkMatrix3x3.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLAmbientFieldVolumeMapper.h"
#include "vtkPVLODVolume.h"
#include "vtkPVLogger.h"
#include "vtkPVRenderView.h"
#include "vtkPVView.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkPointData.h"

#include <algorithm> // for std::equal

namespace
{
bool SameArrays(vtkFieldData* a, vtkFieldData* b)
{
  if (a->GetNumberOfArrays() != b->GetNumberOfArrays())
  {
    return false;
  }
  for (int i = 0; i < a->GetNumberOfArrays(); ++i)
  {
    vtkAbstractArray* x = a->GetAbstractArray(i);
    vtkAbstractArray* y = b->GetAbstractArray(i);
    if (x != y || (x && x->GetMTime() != y->GetMTime()))
    {
      return false;
    }
  }
  return true;
}

// Same grid (extent, origin, spacing, direction) and the very same arrays, unmodified.
bool SameImage(vtkImageData* a, vtkImageData* b)
{
  int ea[6], eb[6];
  a->GetExtent(ea);
  b->GetExtent(eb);
  if (!std::equal(ea, ea + 6, eb) || !std::equal(a->GetOrigin(), a->GetOrigin() + 3, b->GetOrigin()) ||
    !std::equal(a->GetSpacing(), a->GetSpacing() + 3, b->GetSpacing()) ||
    !std::equal(a->GetDirectionMatrix()->GetData(), a->GetDirectionMatrix()->GetData() + 9,
      b->GetDirectionMatrix()->GetData()))
  {
    return false;
  }
  return SameArrays(a->GetPointData(), b->GetPointData()) &&
    SameArrays(a->GetCellData(), b->GetCellData());
}
} // namespace

vtkStandardNewMacro(vtkAmbientFieldVolumeRepresentation);

//----------------------------------------------------------------------------
vtkAmbientFieldVolumeRepresentation::vtkAmbientFieldVolumeRepresentation()
{
  this->Mapper = vtkSmartPointer<vtkOpenGLAmbientFieldVolumeMapper>::New();
  // The superclass drives VolumeMapper (input, scalar array, blend mode, actor); it only
  // downcasts it to its own mapper types, with SafeDownCast, so ours is left alone there.
  this->VolumeMapper = this->Mapper;
  // In the GUI the precompute runs on a worker thread (see SetAsynchronousPrecompute).
  this->Mapper->SetAsynchronousPrecompute(1);
  for (unsigned long event : { vtkCommand::StartEvent, vtkCommand::ProgressEvent, vtkCommand::EndEvent })
  {
    this->ObserverTags.push_back(
      this->Mapper->AddObserver(event, this, &vtkAmbientFieldVolumeRepresentation::OnMapperEvent));
  }
}

//----------------------------------------------------------------------------
vtkAmbientFieldVolumeRepresentation::~vtkAmbientFieldVolumeRepresentation()
{
  for (unsigned long tag : this->ObserverTags)
  {
    this->Mapper->RemoveObserver(tag);
  }
}

//----------------------------------------------------------------------------
vtkAmbientFieldVolumeMapper* vtkAmbientFieldVolumeRepresentation::GetAmbientFieldMapper()
{
  return this->Mapper;
}

//----------------------------------------------------------------------------
int vtkAmbientFieldVolumeRepresentation::ProcessViewRequest(
  vtkInformationRequestKey* request_type, vtkInformation* inInfo, vtkInformation* outInfo)
{
  if (!this->Superclass::ProcessViewRequest(request_type, inInfo, outInfo))
  {
    return 0;
  }
  if (request_type == vtkPVView::REQUEST_RENDER())
  {
    // The superclass has connected the delivered piece and passed the parameters on.
    this->PrepareField(vtkPVView::SafeDownCast(inInfo->Get(vtkPVView::VIEW())));
  }
  return 1;
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();
  if (this->UseTransfer2D)
  {
    vtkWarningMacro("Shadowless Volume uses the 1D colour and opacity maps; the 2D transfer "
                    "function (UseTransfer2D) is ignored.");
  }
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::PrepareField(vtkPVView* view)
{
  if (!this->GetVisibility() || !this->Actor->GetVisibility())
  {
    return;
  }
  vtkAlgorithm* producer = this->Mapper->GetInputAlgorithm();
  if (!producer)
  {
    return;
  }
  producer->Update();
  vtkImageData* image = vtkImageData::SafeDownCast(this->Mapper->GetInputDataObject(0, 0));
  if (!image || image->GetNumberOfPoints() == 0)
  {
    this->StableInput = nullptr;
    return; // a process without data (client, render server): the outline is drawn
  }
  // ParaView re-delivers the piece as a new vtkImageData (a shallow copy) whenever the
  // representation re-executes, e.g. on each update under MPI. The mapper keys its field
  // on the image it renders, so keep rendering the previous image while the new one holds
  // the same arrays on the same grid: no precompute for unchanged data.
  if (!this->StableInput || !SameImage(this->StableInput, image))
  {
    this->StableInput = image;
  }
  this->Mapper->SetInputData(this->StableInput);
  // The GUI's render view has the interactor whose timers poll an asynchronous
  // precompute; views of pvpython, pvbatch and servers have none (synchronous).
  // Only the GUI's interactor (QVTKInteractor, driven by Qt's event loop) runs timers
  // all the time; pvpython's X interactor and pvbatch's generic one run none.
  vtkPVRenderView* renderView = vtkPVRenderView::SafeDownCast(view);
  vtkRenderWindowInteractor* iren = renderView ? renderView->GetInteractor() : nullptr;
  this->Mapper->SetPrecomputeInteractor(iren && iren->IsA("QVTKInteractor") ? iren : nullptr);
  this->InPrepare = true;
  this->Mapper->PrepareForRender(this->Actor); // errors: the mapper's error event and text
  this->InPrepare = false;
  this->AsyncPrecomputeRunning = this->Mapper->IsPrecomputePending();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::OnMapperEvent(vtkObject*, unsigned long event, void*)
{
  // Progress of a precompute becomes this algorithm's progress, which vtkPVProgressHandler
  // (registered for every proxy's VTK object) sends to the client's progress bar: from
  // PrepareField() when synchronous, from the interactor's timer (the GUI thread) when
  // asynchronous. Other Start/Progress/End events of the mapper (its own pipeline
  // updates, 0 then 1) are not a precompute's and are ignored.
  if (!this->InPrepare && !this->AsyncPrecomputeRunning)
  {
    return;
  }
  switch (event)
  {
    case vtkCommand::StartEvent:
      this->SetProgressText("Shadowless: ambient light field");
      this->UpdateProgress(0.0);
      break;
    case vtkCommand::ProgressEvent:
      this->UpdateProgress(this->Mapper->GetProgress());
      // ParaView's abort request reaches this algorithm; pass it to the precompute (the
      // mapper reads AbortExecute in either path, and keeps the abort for that state).
      if (this->GetAbortExecute())
      {
        this->Mapper->SetAbortExecute(1);
        this->SetAbortExecute(0);
      }
      break;
    case vtkCommand::EndEvent:
    {
      if (this->Mapper->GetPrecomputeCount() == this->LoggedPrecomputeCount)
      {
        break; // the end of the mapper's own pipeline update, not of a precompute
      }
      this->LoggedPrecomputeCount = this->Mapper->GetPrecomputeCount();
      this->AsyncPrecomputeRunning = false;
      this->UpdateProgress(1.0);
      this->SetProgressText(nullptr);
      // ParaView's rendering log category: PARAVIEW_LOG_RENDERING_VERBOSITY=INFO shows it
      // (the client-server test reads the server's count from it).
      const int* d = this->Mapper->GetFieldDimensions();
      vtkVLogF(PARAVIEW_LOG_RENDERING_VERBOSITY(),
        "Shadowless: ambient field precompute %d: %dx%dx%d cells, %lld bytes, %.3f s%s",
        this->Mapper->GetPrecomputeCount(), d[0], d[1], d[2],
        static_cast<long long>(this->Mapper->GetFieldMemoryBytes()),
        this->Mapper->GetLastPrecomputeSeconds(), this->InPrepare ? "" : " (asynchronous)");
      break;
    }
    default:
      break;
  }
}

//----------------------------------------------------------------------------
int vtkAmbientFieldVolumeRepresentation::GetPrecomputeCount()
{
  return this->Mapper->GetPrecomputeCount();
}

//----------------------------------------------------------------------------
double vtkAmbientFieldVolumeRepresentation::GetLastPrecomputeSeconds()
{
  return this->Mapper->GetLastPrecomputeSeconds();
}

//----------------------------------------------------------------------------
vtkIdType vtkAmbientFieldVolumeRepresentation::GetFieldMemoryBytes()
{
  return this->Mapper->GetFieldMemoryBytes();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetNumberOfLights(int value)
{
  this->Mapper->SetNumberOfLights(value);
}

int vtkAmbientFieldVolumeRepresentation::GetNumberOfLights()
{
  return this->Mapper->GetNumberOfLights();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetLightSet(int value)
{
  this->Mapper->SetLightSet(value);
}

int vtkAmbientFieldVolumeRepresentation::GetLightSet()
{
  return this->Mapper->GetLightSet();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetDiscRadiusScale(double value)
{
  this->Mapper->SetDiscRadiusScale(value);
}

double vtkAmbientFieldVolumeRepresentation::GetDiscRadiusScale()
{
  return this->Mapper->GetDiscRadiusScale();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetF0(double value)
{
  this->Mapper->SetF0(value);
}

double vtkAmbientFieldVolumeRepresentation::GetF0()
{
  return this->Mapper->GetF0();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetEpsilon(double value)
{
  this->Mapper->SetEpsilon(value);
}

double vtkAmbientFieldVolumeRepresentation::GetEpsilon()
{
  return this->Mapper->GetEpsilon();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetSpawnEpsilon(double value)
{
  this->Mapper->SetSpawnEpsilon(value);
}

double vtkAmbientFieldVolumeRepresentation::GetSpawnEpsilon()
{
  return this->Mapper->GetSpawnEpsilon();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetReflectionGenerations(int value)
{
  this->Mapper->SetReflectionGenerations(value);
}

int vtkAmbientFieldVolumeRepresentation::GetReflectionGenerations()
{
  return this->Mapper->GetReflectionGenerations();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetFieldResolutionScale(double value)
{
  this->Mapper->SetFieldResolutionScale(value);
}

double vtkAmbientFieldVolumeRepresentation::GetFieldResolutionScale()
{
  return this->Mapper->GetFieldResolutionScale();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetFieldPrecision(int value)
{
  this->Mapper->SetFieldPrecision(value);
}

int vtkAmbientFieldVolumeRepresentation::GetFieldPrecision()
{
  return this->Mapper->GetFieldPrecision();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetAmbientInterpolation(int value)
{
  this->Mapper->SetAmbientInterpolation(value);
}

int vtkAmbientFieldVolumeRepresentation::GetAmbientInterpolation()
{
  return this->Mapper->GetAmbientInterpolation();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetDim1(double value)
{
  this->Mapper->SetDim1(value);
}

double vtkAmbientFieldVolumeRepresentation::GetDim1()
{
  return this->Mapper->GetDim1();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetDim2(double value)
{
  this->Mapper->SetDim2(value);
}

double vtkAmbientFieldVolumeRepresentation::GetDim2()
{
  return this->Mapper->GetDim2();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetExposure(double value)
{
  this->Mapper->SetExposure(value);
}

double vtkAmbientFieldVolumeRepresentation::GetExposure()
{
  return this->Mapper->GetExposure();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetQualityPreset(int value)
{
  this->Mapper->SetQualityPreset(value);
}

int vtkAmbientFieldVolumeRepresentation::GetQualityPreset()
{
  return this->Mapper->GetQualityPreset();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetSampleDistance(double value)
{
  this->Mapper->SetSampleDistance(value);
}

double vtkAmbientFieldVolumeRepresentation::GetSampleDistance()
{
  return this->Mapper->GetSampleDistance();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetEarlyTerminationThreshold(double value)
{
  this->Mapper->SetEarlyTerminationThreshold(value);
}

double vtkAmbientFieldVolumeRepresentation::GetEarlyTerminationThreshold()
{
  return this->Mapper->GetEarlyTerminationThreshold();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetShadingMode(int value)
{
  this->Mapper->SetShadingMode(value);
}

int vtkAmbientFieldVolumeRepresentation::GetShadingMode()
{
  return this->Mapper->GetShadingMode();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetRenderBackend(int value)
{
  this->Mapper->SetRenderBackend(value);
}

int vtkAmbientFieldVolumeRepresentation::GetRenderBackend()
{
  return this->Mapper->GetRenderBackend();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetAsynchronousPrecompute(int value)
{
  this->Mapper->SetAsynchronousPrecompute(value);
}

int vtkAmbientFieldVolumeRepresentation::GetAsynchronousPrecompute()
{
  return this->Mapper->GetAsynchronousPrecompute();
}

void vtkAmbientFieldVolumeRepresentation::SetNumberOfThreads(int value)
{
  this->Mapper->SetNumberOfThreads(value);
}

int vtkAmbientFieldVolumeRepresentation::GetNumberOfThreads()
{
  return this->Mapper->GetNumberOfThreads();
}

void vtkAmbientFieldVolumeRepresentation::SetMemoryLimitGiB(double value)
{
  this->Mapper->SetMemoryLimitGiB(value);
}

double vtkAmbientFieldVolumeRepresentation::GetMemoryLimitGiB()
{
  return this->Mapper->GetMemoryLimitGiB();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Mapper:\n";
  this->Mapper->PrintSelf(os, indent.GetNextIndent());
}

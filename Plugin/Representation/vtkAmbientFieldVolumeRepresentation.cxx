#include "vtkAmbientFieldVolumeRepresentation.h"

#include "vtkAbstractMapper.h"
#include "vtkAlgorithm.h"
#include "vtkCellData.h"
#include "vtkCommand.h"
#include "vtkCommunicator.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkMatrix3x3.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLAmbientFieldVolumeMapper.h"
#include "vtkPVLODVolume.h"
#include "vtkPVLogger.h"
#include "vtkPVRenderView.h"
#include "vtkPVView.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkPointData.h"

#include <algorithm> // for std::equal
#include <chrono>    // for std::chrono::steady_clock
#include <cstring>   // for std::memcpy
#include <limits>    // for std::numeric_limits
#include <sstream>   // for std::ostringstream
#include <string>    // for std::string
#include <vector>    // for std::vector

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

// What one rank holds of the rendered array: the extent of its values (points, or cells
// for cell data; empty when it has none), the array's type and components.
struct PieceInfo
{
  int extent[6] = { 0, -1, 0, -1, 0, -1 };
  int type = -1;
  int components = 0;
  int cells = 0;
  bool empty() const { return type < 0 || extent[1] < extent[0] || extent[3] < extent[2] || extent[5] < extent[4]; }
  vtkIdType values() const
  {
    return this->empty() ? 0
                         : static_cast<vtkIdType>(extent[1] - extent[0] + 1) * (extent[3] - extent[2] + 1) *
        (extent[5] - extent[4] + 1) * components;
  }
};
constexpr int PieceInfoInts = 9;

// The extent of the values: a point extent, or the cells between its points.
void ValueExtent(const int points[6], bool cells, int out[6])
{
  for (int a = 0; a < 3; ++a)
  {
    out[2 * a] = points[2 * a];
    out[2 * a + 1] = cells ? std::max(points[2 * a], points[2 * a + 1] - 1) : points[2 * a + 1];
  }
}

std::vector<PieceInfo> ShareInfo(vtkMultiProcessController* c, vtkImageData* piece, vtkDataArray* array, bool cells)
{
  int mine[PieceInfoInts] = { 0, -1, 0, -1, 0, -1, -1, 0, cells ? 1 : 0 };
  if (piece && array)
  {
    ValueExtent(piece->GetExtent(), cells, mine);
    mine[6] = array->GetDataType();
    mine[7] = array->GetNumberOfComponents();
  }
  const int n = c->GetNumberOfProcesses();
  std::vector<int> all(static_cast<std::size_t>(PieceInfoInts) * n);
  c->AllGather(mine, all.data(), PieceInfoInts);
  std::vector<PieceInfo> info(n);
  for (int r = 0; r < n; ++r)
  {
    const int* v = all.data() + static_cast<std::size_t>(PieceInfoInts) * r;
    std::copy(v, v + 6, info[r].extent);
    info[r].type = v[6];
    info[r].components = v[7];
    info[r].cells = v[8];
  }
  return info;
}

// Every rank agrees on the array's type, components and association; each piece lies
// inside the whole extent. Empty when so, else the error.
std::string CheckPieces(const std::vector<PieceInfo>& info, const int whole[6])
{
  const PieceInfo* first = nullptr;
  for (std::size_t r = 0; r < info.size(); ++r)
  {
    const PieceInfo& p = info[r];
    if (p.empty())
    {
      continue;
    }
    first = first ? first : &p;
    std::ostringstream msg;
    if (p.type != first->type || p.components != first->components || p.cells != first->cells)
    {
      msg << "rank " << r << " holds the rendered array as type " << p.type << " with " << p.components
          << " components (" << (p.cells ? "cell" : "point") << " data), another rank as type " << first->type
          << " with " << first->components << " (" << (first->cells ? "cell" : "point") << " data)";
      return msg.str();
    }
    for (int a = 0; a < 3; ++a)
    {
      if (p.extent[2 * a] < whole[2 * a] || p.extent[2 * a + 1] > whole[2 * a + 1])
      {
        msg << "the piece of rank " << r << " (axis " << "xyz"[a] << ": " << p.extent[2 * a] << " to "
            << p.extent[2 * a + 1] << ") is outside the whole extent (" << whole[2 * a] << " to "
            << whole[2 * a + 1] << ")";
        return msg.str();
      }
    }
  }
  return std::string();
}

// Copies each rank's values (rank order in `all`) into their place in `out`, an array
// over the extent `whole`, marking what they cover; returns how many values were covered.
vtkIdType Assemble(const std::vector<PieceInfo>& info, vtkDataArray* all, const int whole[6], vtkDataArray* out)
{
  const int nx = whole[1] - whole[0] + 1, ny = whole[3] - whole[2] + 1, nz = whole[5] - whole[4] + 1;
  std::vector<unsigned char> covered(static_cast<std::size_t>(nx) * ny * nz, 0);
  const int comps = out->GetNumberOfComponents();
  const std::size_t bytesPerValue = static_cast<std::size_t>(out->GetDataTypeSize()) * comps;
  const char* src = static_cast<const char*>(all->GetVoidPointer(0));
  char* dst = static_cast<char*>(out->GetVoidPointer(0));
  for (const PieceInfo& p : info)
  {
    if (p.empty())
    {
      continue;
    }
    const int* e = p.extent;
    const std::size_t row = static_cast<std::size_t>(e[1] - e[0] + 1);
    for (int k = e[4]; k <= e[5]; ++k)
    {
      for (int j = e[2]; j <= e[3]; ++j, src += row * bytesPerValue)
      {
        const std::size_t at =
          (static_cast<std::size_t>(k - whole[4]) * ny + (j - whole[2])) * nx + (e[0] - whole[0]);
        std::memcpy(dst + at * bytesPerValue, src, row * bytesPerValue);
        std::fill(covered.begin() + at, covered.begin() + at + row, 1);
      }
    }
  }
  return static_cast<vtkIdType>(std::count(covered.begin(), covered.end(), 1));
}

// The whole volume of the rendered array, gathered from every rank's piece; nullptr on a
// rank without data, or when no rank needs it (each rank with data holds the whole
// extent). Collective: every rank calls it. Sets `error` when the pieces do not fit.
vtkSmartPointer<vtkImageData> GatherPieces(vtkMultiProcessController* c, vtkImageData* piece,
  vtkDataArray* array, bool cells, const int wholePoints[6], std::string& error)
{
  const std::vector<PieceInfo> info = ShareInfo(c, piece, array, cells);
  int whole[6];
  ValueExtent(wholePoints, cells, whole);
  error = CheckPieces(info, whole);
  bool needed = false;
  const PieceInfo* first = nullptr;
  for (const PieceInfo& p : info)
  {
    needed = needed || (!p.empty() && !std::equal(p.extent, p.extent + 6, whole));
    first = (!first && !p.empty()) ? &p : first;
  }
  const double total = static_cast<double>(whole[1] - whole[0] + 1) * (whole[3] - whole[2] + 1) *
    (whole[5] - whole[4] + 1) * (first ? first->components : 1);
  if (error.empty() && needed && total > std::numeric_limits<int>::max())
  {
    std::ostringstream msg;
    msg << "the whole volume has " << total << " values; one gather over MPI is limited to "
        << std::numeric_limits<int>::max() << " (vtkMPICommunicator's message count)";
    error = msg.str();
  }
  if (!error.empty() || !needed)
  {
    return nullptr; // every rank decides alike: `info` is the same everywhere
  }
  vtkSmartPointer<vtkDataArray> send = array;
  if (!piece || !array)
  {
    send = vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(first->type));
    send->SetNumberOfComponents(first->components);
  }
  auto all = vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(first->type));
  all->SetNumberOfComponents(first->components);
  c->AllGatherV(send, all);
  if (!piece || !array)
  {
    return nullptr;
  }
  auto values = vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(first->type));
  values->SetName(array->GetName());
  values->SetNumberOfComponents(first->components);
  const vtkIdType n = static_cast<vtkIdType>(whole[1] - whole[0] + 1) * (whole[3] - whole[2] + 1) * (whole[5] - whole[4] + 1);
  values->SetNumberOfTuples(n);
  const vtkIdType covered = Assemble(info, all, whole, values);
  if (covered != n)
  {
    std::ostringstream msg;
    msg << "the pieces cover " << covered << " of the " << n << " values of the whole extent";
    error = msg.str();
    return nullptr;
  }
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(const_cast<int*>(wholePoints));
  image->SetOrigin(piece->GetOrigin());
  image->SetSpacing(piece->GetSpacing());
  image->SetDirectionMatrix(piece->GetDirectionMatrix());
  vtkDataSetAttributes* data = cells ? static_cast<vtkDataSetAttributes*>(image->GetCellData())
                                     : static_cast<vtkDataSetAttributes*>(image->GetPointData());
  data->SetScalars(values);
  return image;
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
  }
  // ParaView re-delivers the piece as a new vtkImageData (a shallow copy) whenever the
  // representation re-executes, e.g. on each update under MPI. The mapper keys its field
  // on the image it renders, so keep rendering the previous image while the new one holds
  // the same arrays on the same grid: no precompute for unchanged data.
  else if (!this->StableInput || !SameImage(this->StableInput, image))
  {
    this->StableInput = image;
  }
  this->UpdateWholeVolume(this->StableInput); // every rank, with data or not
  if (!this->StableInput)
  {
    return; // a process without data (client, render server): the outline is drawn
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
bool vtkAmbientFieldVolumeRepresentation::UpdateWholeVolume(vtkImageData* piece)
{
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  // Split across ranks, the images are composited as 8-bit premultiplied RGBA (IceT),
  // where a colour above its opacity overflows (cyan pixels at piece seams).
  this->Mapper->SetClampColorToOpacity(c && c->GetNumberOfProcesses() > 1);
  if (!c || c->GetNumberOfProcesses() < 2)
  {
    this->Mapper->SetWholeVolume(nullptr); // one process: the input is the whole volume
    return true;
  }
  // The array the mapper renders, as it selects it (the superclass set its selection).
  int cells = 0;
  vtkDataArray* array = piece ? vtkAbstractMapper::GetScalars(piece, this->Mapper->GetScalarMode(),
                                  this->Mapper->GetArrayAccessMode(), this->Mapper->GetArrayId(),
                                  this->Mapper->GetArrayName(), cells)
                              : nullptr;
  const vtkMTimeType time = array ? std::max(array->GetMTime(), piece->GetMTime()) : 0;
  int changed = piece != this->GatheredPiece || array != this->GatheredArray || time != this->GatheredTime;
  int anyChanged = 0;
  c->AllReduce(&changed, &anyChanged, 1, vtkCommunicator::MAX_OP);
  if (!anyChanged)
  {
    return !this->GatherFailed; // every rank keeps what it has
  }
  this->GatheredPiece = piece;
  this->GatheredArray = array;
  this->GatheredTime = time;
  std::string error;
  const auto start = std::chrono::steady_clock::now();
  this->WholeVolume = GatherPieces(c, piece, array, cells != 0, this->WholeExtent, error);
  this->GatherSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  this->GatherFailed = !error.empty();
  this->Mapper->SetWholeVolume(this->WholeVolume);
  if (this->GatherFailed)
  {
    vtkErrorMacro("Shadowless: cannot assemble the whole volume from the ranks' pieces (" << error
                                                                                         << "); each piece is lit alone");
    return false;
  }
  vtkVLogF(PARAVIEW_LOG_RENDERING_VERBOSITY(), "Shadowless: whole volume %s on rank %d of %d (%.3f s)",
    this->WholeVolume ? "gathered" : "not needed", c->GetLocalProcessId(), c->GetNumberOfProcesses(),
    this->GatherSeconds);
  return true;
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
double vtkAmbientFieldVolumeRepresentation::GetLastGatherSeconds()
{
  return this->GatherSeconds;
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
void vtkAmbientFieldVolumeRepresentation::SetFieldSampling(int value)
{
  this->Mapper->SetFieldSampling(value);
}

int vtkAmbientFieldVolumeRepresentation::GetFieldSampling()
{
  return this->Mapper->GetFieldSampling();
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
void vtkAmbientFieldVolumeRepresentation::SetLightCutFaces(int value)
{
  this->Mapper->SetLightCutFaces(value);
}

int vtkAmbientFieldVolumeRepresentation::GetLightCutFaces()
{
  return this->Mapper->GetLightCutFaces();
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
void vtkAmbientFieldVolumeRepresentation::SetKeyLights(int value)
{
  this->Mapper->SetKeyLights(value);
}

int vtkAmbientFieldVolumeRepresentation::GetKeyLights()
{
  return this->Mapper->GetKeyLights();
}

void vtkAmbientFieldVolumeRepresentation::SetTransmittedReading(int value)
{
  this->Mapper->SetTransmittedReading(value);
}

int vtkAmbientFieldVolumeRepresentation::GetTransmittedReading()
{
  return this->Mapper->GetTransmittedReading();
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

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::SetProgressiveRefinement(int value)
{
  this->Mapper->SetProgressiveRefinement(value);
}

int vtkAmbientFieldVolumeRepresentation::GetProgressiveRefinement()
{
  return this->Mapper->GetProgressiveRefinement();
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

void vtkAmbientFieldVolumeRepresentation::SetMaxFieldError(double value)
{
  this->Mapper->SetMaxFieldError(value);
}

double vtkAmbientFieldVolumeRepresentation::GetMaxFieldError()
{
  return this->Mapper->GetMaxFieldError();
}

//----------------------------------------------------------------------------
void vtkAmbientFieldVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Mapper:\n";
  this->Mapper->PrintSelf(os, indent.GetNextIndent());
}

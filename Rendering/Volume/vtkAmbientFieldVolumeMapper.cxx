#include "vtkAmbientFieldVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMath.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkWeakPointer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "shadowless/AmbientField.h"
#include "shadowless/CutRegion.h"
#include "shadowless/Enums.h"
#include "shadowless/ErrorBudget.h"
#include "shadowless/FusionPass.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/GradientOpacity.h"
#include "shadowless/KeyLights.h"
#include "shadowless/Limits.h"
#include "shadowless/Occupancy.h"
#include "shadowless/SubField.h"
#include "shadowless/TransferFunction.h"

#include <glm/geometric.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>

vtkAbstractObjectFactoryNewMacro(vtkAmbientFieldVolumeMapper);

namespace lim = shadowless::limits;

// Setters clamp to the parameter's range in the core's table (shadowless/Limits.h), the
// one source of truth.
#define SHADOWLESS_CLAMPED_SETTER(Name, Type)                                                      \
  void vtkAmbientFieldVolumeMapper::Set##Name(Type value)                                          \
  {                                                                                                \
    const Type v = static_cast<Type>(shadowless::parameterSpec(#Name).clamp(value));               \
    if (this->Name != v)                                                                           \
    {                                                                                              \
      this->Name = v;                                                                              \
      this->Modified();                                                                            \
    }                                                                                              \
  }                                                                                                \
  Type vtkAmbientFieldVolumeMapper::Get##Name##MinValue()                                          \
  {                                                                                                \
    return static_cast<Type>(shadowless::parameterSpec(#Name).min);                                \
  }                                                                                                \
  Type vtkAmbientFieldVolumeMapper::Get##Name##MaxValue()                                          \
  {                                                                                                \
    return static_cast<Type>(shadowless::parameterSpec(#Name).max);                                \
  }

SHADOWLESS_CLAMPED_SETTER(NumberOfLights, int)
SHADOWLESS_CLAMPED_SETTER(DiscRadiusScale, double)
SHADOWLESS_CLAMPED_SETTER(F0, double)
SHADOWLESS_CLAMPED_SETTER(Epsilon, double)
SHADOWLESS_CLAMPED_SETTER(SpawnEpsilon, double)
SHADOWLESS_CLAMPED_SETTER(ReflectionGenerations, int)
SHADOWLESS_CLAMPED_SETTER(Dim1, double)
SHADOWLESS_CLAMPED_SETTER(Dim2, double)
SHADOWLESS_CLAMPED_SETTER(Exposure, double)
SHADOWLESS_CLAMPED_SETTER(SampleDistance, double)
SHADOWLESS_CLAMPED_SETTER(EarlyTerminationThreshold, double)
SHADOWLESS_CLAMPED_SETTER(LightCutFaces, vtkTypeBool)
SHADOWLESS_CLAMPED_SETTER(MaxFieldError, double)

#undef SHADOWLESS_CLAMPED_SETTER

double vtkAmbientFieldVolumeMapper::GetFieldResolutionScaleMinValue()
{
  return 1.0 / lim::FieldResolutionDivisorMax;
}
double vtkAmbientFieldVolumeMapper::GetFieldResolutionScaleMaxValue()
{
  return 1.0 / lim::FieldResolutionDivisorMin;
}

void vtkAmbientFieldVolumeMapper::SetFieldResolutionScale(double value)
{
  // Snap to 1, 0.5 or 0.25 (the divisors 1, 2, 4), nearest on a log scale.
  double best = 1.0;
  for (int d = lim::FieldResolutionDivisorMin; d <= lim::FieldResolutionDivisorMax; d *= 2)
  {
    if (std::abs(std::log2(std::max(value, 1e-9) * d)) < std::abs(std::log2(std::max(value, 1e-9) / best)))
    {
      best = 1.0 / d;
    }
  }
  if (this->FieldResolutionScale != best)
  {
    this->FieldResolutionScale = best;
    this->Modified();
  }
}

double vtkAmbientFieldVolumeMapper::GetMemoryLimitGiBMinValue()
{
  return lim::MemoryLimitGiBMin;
}
double vtkAmbientFieldVolumeMapper::GetMemoryLimitGiBMaxValue()
{
  return lim::MemoryLimitGiBMax;
}

#define SHADOWLESS_ENUM_SETTER(Name, Lo, Hi)                                                       \
  void vtkAmbientFieldVolumeMapper::Set##Name(int value)                                           \
  {                                                                                                \
    const int v = value < (Lo) ? (Lo) : (value > (Hi) ? (Hi) : value);                             \
    if (this->Name != v)                                                                           \
    {                                                                                              \
      this->Name = v;                                                                              \
      this->Modified();                                                                            \
    }                                                                                              \
  }
SHADOWLESS_ENUM_SETTER(LightSet, ANTIPODAL, FIBONACCI)
SHADOWLESS_ENUM_SETTER(FieldPrecision, FLOAT32, FLOAT16)
SHADOWLESS_ENUM_SETTER(FieldSampling, SLAB_ENTRY, VISIBLE_DEPTH)
SHADOWLESS_ENUM_SETTER(AmbientInterpolation, INVERSE_DISTANCE, TRILINEAR)
SHADOWLESS_ENUM_SETTER(ShadingMode, FUSION, PLAIN_DVR)
SHADOWLESS_ENUM_SETTER(RenderBackend, GPU, CPU)
SHADOWLESS_ENUM_SETTER(TransmittedReading, HEADLIGHT, LAMBERT)
#undef SHADOWLESS_ENUM_SETTER

void vtkAmbientFieldVolumeMapper::SetQualityPreset(int value)
{
  const int v = value < INTERACTIVE ? INTERACTIVE : (value > HIGH ? HIGH : value);
  const shadowless::QualityPresetValues& p = shadowless::qualityPreset(v);
  if (this->QualityPreset != v)
  {
    this->QualityPreset = v;
    this->Modified();
  }
  // Through the setters: each calls Modified() only when its value changes.
  this->SetNumberOfLights(p.numberOfLights);
  this->SetFieldResolutionScale(p.fieldResolutionScale);
  this->SetFieldPrecision(p.fieldPrecision);
  this->SetAmbientInterpolation(p.ambientInterpolation);
  this->SetSampleDistance(p.sampleDistance);
}

namespace
{
using ParameterGetter = double (*)(vtkAmbientFieldVolumeMapper*);

// A parameter the field depends on, read through the mapper's getter of that name.
double parameterValue(vtkAmbientFieldVolumeMapper* m, const std::string& name)
{
#define SHADOWLESS_GETTER(Name)                                                                    \
  {                                                                                                \
    #Name, [](vtkAmbientFieldVolumeMapper* mapper) -> double { return mapper->Get##Name(); }       \
  }
  static const std::map<std::string, ParameterGetter> getters = { SHADOWLESS_GETTER(NumberOfLights),
    SHADOWLESS_GETTER(LightSet), SHADOWLESS_GETTER(DiscRadiusScale), SHADOWLESS_GETTER(F0),
    SHADOWLESS_GETTER(Epsilon), SHADOWLESS_GETTER(SpawnEpsilon),
    SHADOWLESS_GETTER(ReflectionGenerations), SHADOWLESS_GETTER(FieldResolutionScale),
    SHADOWLESS_GETTER(FieldPrecision), SHADOWLESS_GETTER(FieldSampling), SHADOWLESS_GETTER(MaxFieldError) };
#undef SHADOWLESS_GETTER
  const auto it = getters.find(name);
  if (it == getters.end())
  {
    throw std::logic_error("vtkAmbientFieldVolumeMapper: no getter for the field parameter '" + name + "'");
  }
  return it->second(m);
}

// The value of every parameter the field depends on: each entry of
// shadowless::parameterSpecs() and shadowless::enumSpecs() that invalidates the field
// (a number only while its enabling parameter, if it has one, is > 0).
std::map<std::string, double> fieldParameterValues(vtkAmbientFieldVolumeMapper* m)
{
  std::map<std::string, double> values;
  for (const shadowless::ParameterSpec& s : shadowless::parameterSpecs())
  {
    if (s.invalidatesField && (s.enabledBy.empty() || parameterValue(m, s.enabledBy) > 0.0))
    {
      values[s.name] = parameterValue(m, s.name);
    }
  }
  for (const shadowless::EnumSpec* e : shadowless::enumSpecs())
  {
    if (e->invalidatesField)
    {
      values[e->property] = parameterValue(m, e->property);
    }
  }
  return values;
}
} // namespace

// Everything the field depends on (architecture.md: "one explicit function"). Camera,
// colours, shading mode and window size are deliberately absent, and so are Dim1/Dim2,
// the sample distance and the early termination, whose ParameterSpec entries say that
// they do not invalidate the field.
struct vtkAmbientFieldVolumeMapper::FieldKey
{
  const void* image = nullptr;
  const void* array = nullptr;
  vtkMTimeType dataTime = 0;                // the later of the image's and the array's MTime
  std::uint64_t opacityHash = 0;            // opacity table, its range and unit distance
  std::map<std::string, double> parameters; // fieldParameterValues()
  const void* whole = nullptr;              // SetWholeVolume(): the image, its array, the
  const void* wholeArray = nullptr;         // later of their MTimes
  vtkMTimeType wholeTime = 0;
  std::vector<double> cut; // what LightCutFaces makes empty to the light (CutRegion::values())
  // 0: the field these inputs ask for; 1: the coarse stage of it (ProgressiveRefinement,
  // shadowless::coarseStage()), so that a coarse field never passes for the requested one.
  int stage = 0;
  // The image's direction matrix: the light rig is fixed to the world through it, and the
  // grid's in-plane spacing is that of the index axes nearest world x and y (Volume.h).
  glm::dmat3 direction{ 1.0 };

  bool operator==(const FieldKey& o) const
  {
    return std::tie(image, array, dataTime, opacityHash, parameters, whole, wholeArray, wholeTime, cut, stage) ==
      std::tie(o.image, o.array, o.dataTime, o.opacityHash, o.parameters, o.whole, o.wholeArray, o.wholeTime, o.cut,
        o.stage) &&
      direction == o.direction;
  }
  /// The key of the coarse stage of the field this key asks for.
  FieldKey coarse() const
  {
    FieldKey k = *this;
    k.stage = 1;
    return k;
  }
  /// The key as one line of text (GetRenderedFieldKey()).
  std::string text() const
  {
    std::ostringstream os;
    os << "stage=" << (stage ? "coarse" : "requested") << " opacity=" << std::hex << opacityHash << std::dec
       << " data=" << image << "/" << array << "@" << dataTime;
    for (const auto& p : parameters)
    {
      os << " " << p.first << "=" << p.second;
    }
    os << " cut=" << cut.size();
    for (double c : cut)
    {
      os << "," << c;
    }
    return os.str();
  }
  /// Whether a field made for `o` lies on the grid of this key over the same data (the
  /// grid follows from the data and FieldResolutionScale alone).
  bool sameDataAndGrid(const FieldKey& o) const
  {
    return image == o.image && array == o.array && dataTime == o.dataTime && whole == o.whole &&
      wholeArray == o.wholeArray && wholeTime == o.wholeTime && direction == o.direction &&
      parameters.at("FieldResolutionScale") == o.parameters.at("FieldResolutionScale");
  }
};

// What ValidateInput() and SelectScalars() found: the values to render and their grid.
struct vtkAmbientFieldVolumeMapper::ScalarInput
{
  vtkImageData* image = nullptr;
  vtkDataArray* scalars = nullptr;
  int dims[3] = { 0, 0, 0 };
  double origin[3] = { 0, 0, 0 }; // of the first value (a cell centre for cell data)
  double spacing[3] = { 1, 1, 1 };
  glm::dmat3 direction{ 1.0 }; // the image's direction matrix (VolumeView::direction)
  bool cellData = false;       // values at cell centres
};

struct vtkAmbientFieldVolumeMapper::Internals
{
  // Scalars as float (what the textures and the core read).
  std::vector<float> scalars;
  const void* scalarsImage = nullptr;
  const void* scalarsArray = nullptr;
  vtkMTimeType scalarsTime = 0;
  unsigned long scalarsVersion = 0;
  shadowless::VolumeView view;

  // Distributed rendering (SetWholeVolume): the whole volume, its scalars as float.
  vtkSmartPointer<vtkImageData> whole;
  std::vector<float> wholeScalars;
  const void* wholeArray = nullptr;
  vtkMTimeType wholeTime = 0;
  shadowless::VolumeView wholeView;
  /// The volume the field is computed on: the whole volume when there is one.
  const shadowless::VolumeView& fieldVolume() const { return whole ? wholeView : view; }
  /// With a whole volume, keeps the cells of its field that interpolation reads inside the input.
  void keepInputCells(shadowless::AmbientField& f) const
  {
    if (whole)
    {
      f = shadowless::extractCells(f, shadowless::cellsCovering(f.grid(), view.cellBox(), 1));
    }
  }

  // Transfer-function tables.
  shadowless::TransferTable table;
  vtkMTimeType tableTime = 0;
  const void* tableProperty = nullptr;
  double tableRange[2] = { 0, 0 };
  unsigned long tableVersion = 0;
  std::vector<float> stepOpacity;
  double stepOpacityDistance = -1.0; // the resolved sample distance it is corrected for
  unsigned long stepOpacityTableVersion = 0;

  // What the clipping planes and the cropping leave, in dataset coordinates (UpdateCut),
  // and the part of it the precompute sees: all of it with LightCutFaces on, else nothing.
  shadowless::CutRegion cut;
  shadowless::CutRegion lightingCut;

  // Empty-space skipping: per block of BlockSize^3 cells, whether any opacity is possible.
  std::vector<unsigned char> occupancy;
  int blockDims[3] = { 0, 0, 0 };
  unsigned long occupancyVersion = 0;
  unsigned long occupancyScalars = 0, occupancyTable = 0;

  // The field and what it was computed from.
  shadowless::AmbientField field;
  std::vector<float> fieldValues;
  bool hasField = false;
  FieldKey key;
  unsigned long fieldVersion = 0;
  unsigned long fieldCounter = 0; // the versions of both slots are drawn from it
  // The coarse stage of an asynchronous precompute (ProgressiveRefinement): shown only for
  // the state it was computed for, dropped when a requested field is stored.
  shadowless::AmbientField coarseField;
  std::vector<float> coarseValues;
  bool hasCoarse = false;
  FieldKey coarseKey;
  unsigned long coarseVersion = 0;
  std::string renderedKey, requestedKey; // the last prepared frame's (GetRenderedFieldKey)

  std::string lastError;
  double requestedSampleDistance = 0.0; // RequestedSampleDistance() of the current input
  vtkSmartPointer<vtkImageData> mask;   // SetMaskInput(): refused by the fusion ray caster
  std::set<std::string> warned;         // the unsupported settings already warned about

  // Asynchronous precompute: at most one job; a newer key cancels it (the latest wins).
  struct Job
  {
    FieldKey key;
    std::vector<float> scalars; // the job's own copy: the render may replace in.scalars
    shadowless::VolumeView view;
    shadowless::TransferTable table;
    std::atomic<double> progress{ 0.0 };
    std::atomic<bool> cancel{ false };
    std::future<shadowless::AmbientField> result;
    // ProgressiveRefinement: the coarse stage, computed first by the same worker.
    bool progressive = false;
    bool coarseTaken = false;
    std::promise<shadowless::AmbientField> coarsePromise;
    std::future<shadowless::AmbientField> coarse;
  };
  std::unique_ptr<Job> job;
  FieldKey storeKey; // the key of the field StoreComputedField() takes
  // A precompute that was aborted or failed is not restarted for the same state (no
  // retry loop, and an abort stays an abort): the next change of its inputs retries.
  FieldKey failedKey;
  bool hasFailedKey = false;
  std::string failedError;
  /// Remembers that the precompute for `k` was aborted or failed with `error`.
  void fail(const FieldKey& k, std::string error)
  {
    failedKey = k;
    hasFailedKey = true;
    failedError = std::move(error);
  }
  vtkWeakPointer<vtkRenderWindowInteractor> interactor;
  bool interactorGiven = false; // SetPrecomputeInteractor() was called: Render() keeps out
  vtkWeakPointer<vtkRenderWindowInteractor> timerInteractor;
  int timerId = -1;
  unsigned long timerObserver = 0;

  // Key-light shadows: the media they are swept through (the data and the opacity on the
  // field's grid, and for camera lights on one twice as coarse), and one shadow volume per
  // light slot, each kept while its direction and grid hold.
  struct ShadowMedium
  {
    shadowless::ClassifiedMedium medium;
    std::tuple<const void*, const void*, vtkMTimeType, std::uint64_t, int> key{};
    bool valid = false;
  };
  std::array<ShadowMedium, 2> shadowMedia; // [0] the field's grid, [1] camera lights'
  struct ShadowSlot
  {
    shadowless::ShadowVolume volume;
    int divisor = 0;
    unsigned long version = 0;
    bool valid = false;
  };
  std::array<ShadowSlot, lim::KeyLightsMax> shadows;
  std::vector<bool> followsCamera; // this frame's lights: camera lights (vtkLightKit's)
  unsigned long shadowCounter = 0;
  bool warnedLightCount = false;
};

vtkAmbientFieldVolumeMapper::vtkAmbientFieldVolumeMapper()
  : NumberOfLights(lim::NumberOfLightsDefault)
  , LightSet(ANTIPODAL)
  , DiscRadiusScale(lim::DiscRadiusScaleDefault)
  , F0(lim::F0Default)
  , Epsilon(lim::EpsilonDefault)
  , SpawnEpsilon(lim::SpawnEpsilonDefault)
  , ReflectionGenerations(lim::ReflectionGenerationsDefault)
  , FieldResolutionScale(1.0 / lim::FieldResolutionDivisorDefault)
  , FieldPrecision(FLOAT32)
  , FieldSampling(static_cast<int>(shadowless::AmbientFieldParams{}.sampling))
  , AmbientInterpolation(
      shadowless::RenderParams{}.interpolation == shadowless::AmbientInterpolation::MaskedTrilinear
        ? MASKED_TRILINEAR
        : INVERSE_DISTANCE)
  , Dim1(lim::Dim1Default)
  , Dim2(lim::Dim2Default)
  , Exposure(lim::ExposureDefault)
  , QualityPreset(BALANCED)
  , SampleDistance(lim::SampleDistanceDefault)
  , EarlyTerminationThreshold(lim::EarlyTerminationThresholdDefault)
  , ShadingMode(FUSION)
  , RenderBackend(GPU)
  , NumberOfThreads(0)
  , AsynchronousPrecompute(0)
  , ProgressiveRefinement(lim::ProgressiveRefinementDefault)
  , RenderedFieldStage(NO_FIELD)
  , CoarseStageCount(0)
  , LastCoarseStageSeconds(0.0)
  , ClampColorToOpacity(0)
  , KeyLights(lim::KeyLightsDefault ? 1 : 0)
  , TransmittedReading(HEADLIGHT)
  , ShadowComputeCount(0)
  , LastShadowSeconds(0.0)
  , MemoryLimitGiB(lim::MemoryLimitGiBDefault)
  , MaxFieldError(lim::MaxFieldErrorDefault)
  , LastPredictedFieldError(-1.0)
  , LastBudgetNumberOfLights(0)
  , LastBudgetFieldResolutionScale(0.0)
  , LastBudgetFieldPrecision(-1)
  , LightCutFaces(lim::LightCutFacesDefault)
  , AutoAdjustSampleDistances(0)
  , LockSampleDistanceToInputSpacing(0)
  , UseJittering(0)
  , LastPrecomputeSeconds(0.0)
  , FieldMemoryBytes(0)
  , PrecomputeCount(0)
  , Internal(new Internals)
{
  this->FieldDimensions[0] = this->FieldDimensions[1] = this->FieldDimensions[2] = 0;
  this->FieldSpacing[0] = this->FieldSpacing[1] = this->FieldSpacing[2] = 0.0;
  this->FieldOrigin[0] = this->FieldOrigin[1] = this->FieldOrigin[2] = 0.0;
}

vtkAmbientFieldVolumeMapper::~vtkAmbientFieldVolumeMapper()
{
  this->CancelPrecompute(); // joins the worker: it reads the job's own copies only
  this->StopPrecomputeTimer();
}

const char* vtkAmbientFieldVolumeMapper::GetLastErrorText()
{
  return this->Internal->lastError.c_str();
}

void vtkAmbientFieldVolumeMapper::SetLastError(const std::string& text)
{
  this->Internal->lastError = text;
  if (!text.empty())
  {
    vtkErrorMacro(<< text);
  }
}

namespace
{
const char* const AbortedText = "vtkAmbientFieldVolumeMapper: the field precompute was cancelled "
                                "(it is not restarted until something the field depends on changes)";

shadowless::AmbientFieldParams fieldParams(vtkAmbientFieldVolumeMapper* m)
{
  shadowless::AmbientFieldParams p;
  p.numberOfLights = m->GetNumberOfLights();
  // The mapper's constants are the core enums' values (Enums.h, Testing/Python/test_rules.py).
  p.lightSet = static_cast<shadowless::LightSet>(m->GetLightSet());
  p.discRadiusScale = m->GetDiscRadiusScale();
  p.f0 = m->GetF0();
  p.epsilon = m->GetEpsilon();
  p.spawnEpsilon = m->GetSpawnEpsilon();
  p.reflectionGenerations = m->GetReflectionGenerations();
  p.resolutionDivisor = static_cast<int>(std::lround(1.0 / m->GetFieldResolutionScale()));
  p.precision = static_cast<shadowless::FieldPrecision>(m->GetFieldPrecision());
  p.sampling = static_cast<shadowless::FieldSampling>(m->GetFieldSampling());
  p.threads = m->GetNumberOfThreads();
  p.memoryLimitBytes = shadowless::memoryLimitBytes(m->GetMemoryLimitGiB()); // 0: automatic, now
  return p;
}

// The coarse stage of a requested field (ProgressiveRefinement): the core's rule.
shadowless::AmbientFieldParams coarseStageParams(const shadowless::AmbientFieldParams& requested)
{
  const shadowless::CoarseStage c = shadowless::coarseStage(requested.numberOfLights, requested.resolutionDivisor);
  shadowless::AmbientFieldParams p = requested;
  p.numberOfLights = c.numberOfLights;
  p.resolutionDivisor = c.resolutionDivisor;
  p.subsamples = c.subsamples;
  p.f0 = c.reflections ? requested.f0 : 0.0;
  return p;
}

// A precompute's cost relative to others of the same volume, for progress only: per
// cell of the Eq 7 grid, the classification's sub-samples and the lights' sweeps.
double relativeCost(const shadowless::AmbientFieldParams& p)
{
  const double d = p.resolutionDivisor, k = p.subsamples > 0 ? p.subsamples : d;
  return (k * k * k + p.numberOfLights) / (d * d * d);
}

int tableWidth(vtkPiecewiseFunction* op, vtkColorTransferFunction* ctf, double r0, double r1)
{
  // VTK's rule (vtkOpenGLVolumeLookupTable): max(1024, next power of two of the TF's own
  // resolution), capped.
  int ideal = 0;
  if (op)
  {
    ideal = std::max(ideal, op->EstimateMinNumberOfSamples(r0, r1));
  }
  if (ctf)
  {
    ideal = std::max(ideal, ctf->EstimateMinNumberOfSamples(r0, r1));
  }
  return shadowless::transferTableWidth(ideal);
}

// The property's gradient opacity, when it has one that is not disabled, sampled as
// vtkOpenGLVolumeGradientOpacityTable does (VTK 9.2): over the magnitudes [0, R / 4], R
// the data range, with the width VTK estimates from the function over the data range; an
// empty function reads as VTK makes it ((r0, 0), (r1, 0.5)), without editing the user's.
// Never calls GetGradientOpacity() on a property without one (that would create one).
shadowless::GradientOpacityTable sampleGradientOpacity(vtkVolumeProperty* prop, const double range[2])
{
  if (!prop->HasGradientOpacity(0) || prop->GetDisableGradientOpacity(0))
  {
    return shadowless::GradientOpacityTable{};
  }
  vtkPiecewiseFunction* f = prop->GetGradientOpacity(0);
  const double span = range[1] - range[0];
  if (f->GetSize() < 1)
  {
    return shadowless::GradientOpacityTable({ { range[0], 0.0 }, { range[1], 0.5 } }, span);
  }
  const int w = shadowless::transferTableWidth(f->EstimateMinNumberOfSamples(range[0], range[1]));
  std::vector<float> values(w);
  f->GetTable(0.0, 0.25 * span, w, values.data());
  return shadowless::GradientOpacityTable::fromTable(std::move(values), span);
}

// The property's opacity and colour (or gray) functions sampled over the finite data
// range, as vtkGPUVolumeRayCastMapper does. Throws (the core's message) on a bad table.
shadowless::TransferTable sampleTransferFunctions(vtkVolumeProperty* prop, vtkPiecewiseFunction* opacity,
  vtkColorTransferFunction* color, vtkPiecewiseFunction* gray, const double range[2])
{
  const double r0 = range[0], r1 = shadowless::widenConstantRange(range[0], range[1]);
  const int w = tableWidth(opacity, color, r0, r1);
  std::vector<float> a(w), rgb(3 * static_cast<std::size_t>(w));
  opacity->GetTable(r0, r1, w, a.data());
  if (color)
  {
    color->GetTable(r0, r1, w, rgb.data());
  }
  else
  {
    std::vector<float> g(w);
    gray->GetTable(r0, r1, w, g.data());
    for (int i = 0; i < w; ++i)
    {
      rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g[i];
    }
  }
  shadowless::TransferTable table = shadowless::TransferTable::fromTables(
    std::move(a), std::move(rgb), r0, r1, prop->GetScalarOpacityUnitDistance(0));
  table.setGradientOpacity(sampleGradientOpacity(prop, range));
  return table;
}

// The first n values of component 0 as float.
void scalarsToFloat(vtkDataArray* scalars, vtkIdType n, float* dst)
{
  if (scalars->HasStandardMemoryLayout())
  {
    switch (scalars->GetDataType())
    {
      vtkTemplateMacro(std::transform(static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)),
        static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)) + n, dst,
        [](VTK_TT x) { return static_cast<float>(x); }));
      default:
        for (vtkIdType i = 0; i < n; ++i)
        {
          dst[i] = static_cast<float>(scalars->GetComponent(i, 0));
        }
    }
  }
  else
  {
    for (vtkIdType i = 0; i < n; ++i)
    {
      dst[i] = static_cast<float>(scalars->GetComponent(i, 0));
    }
  }
}
} // namespace

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PrepareInput(vtkVolume* vol, PreparedView& out)
{
  this->Internal->lastError.clear();
  ScalarInput input;
  if (this->DelegatesBlendMode())
  {
    // VTK's ray caster draws it from the input: no scalar copy, tables, field or occupancy.
    if (!this->ValidateInput(vol, input))
    {
      return false;
    }
    this->DescribeDelegatedView(input, out);
    return true;
  }
  if (!this->PrepareFieldInputs(vol, input) || !this->CheckUnsupportedInputs(vol))
  {
    return false;
  }
  // The field, only when the shading reads it (no work a scene does not need).
  const bool usesField = shadowless::shadingReadsField(static_cast<shadowless::ShadingMode>(this->ShadingMode),
    this->Dim1, static_cast<shadowless::BlendMode>(this->BlendMode));
  if (usesField && !this->RefreshField())
  {
    return false;
  }
  this->DescribeView(vol, usesField, out);
  this->DirectionMatrix(vol, input.image, out);
  this->ClipPlanesInData(out);
  this->DescribeCrop(out);
  this->UpdateOccupancy(out);
  return true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PrepareFieldInputs(vtkVolume* vol, ScalarInput& input)
{
  ScalarInput whole;
  return this->ValidateInput(vol, input) && this->ConvertScalars(input) &&
    this->ConvertWholeVolume(input, whole) &&
    this->UpdateTables(vol, whole.scalars ? whole.scalars : input.scalars) && this->UpdateCut(vol, input);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::ConvertWholeVolume(const ScalarInput& piece, ScalarInput& whole)
{
  Internals& in = *this->Internal;
  if (!in.whole)
  {
    return true;
  }
  if (!this->SelectScalars(in.whole, whole))
  {
    return false;
  }
  if (whole.direction != piece.direction)
  {
    // The field's lights are fixed to the world through the direction (LightRig.h).
    this->SetLastError("vtkAmbientFieldVolumeMapper: the whole volume's direction matrix is not the input's; "
                       "a piece must share its whole volume's orientation");
    return false;
  }
  // The piece's values must be the whole's at an integer offset, on the same spacing.
  for (int a = 0; a < 3; ++a)
  {
    const double offset = (piece.origin[a] - whole.origin[a]) / whole.spacing[a];
    const double rounded = std::round(offset);
    if (piece.spacing[a] != whole.spacing[a] || std::abs(offset - rounded) > 1e-6 || rounded < 0 ||
      rounded + piece.dims[a] > whole.dims[a])
    {
      std::ostringstream msg;
      msg << "vtkAmbientFieldVolumeMapper: the input (" << piece.dims[a] << " values from " << piece.origin[a]
          << ", spacing " << piece.spacing[a] << " on axis " << "xyz"[a]
          << ") is not a piece of the whole volume (" << whole.dims[a] << " values from " << whole.origin[a]
          << ", spacing " << whole.spacing[a] << ")";
      this->SetLastError(msg.str());
      return false;
    }
  }
  const vtkMTimeType time = std::max(whole.scalars->GetMTime(), in.whole->GetMTime());
  const std::size_t n = static_cast<std::size_t>(whole.dims[0]) * whole.dims[1] * whole.dims[2];
  if (in.wholeArray != whole.scalars || in.wholeTime != time || in.wholeScalars.size() != n)
  {
    in.wholeScalars.resize(n);
    scalarsToFloat(whole.scalars, static_cast<vtkIdType>(n), in.wholeScalars.data());
    in.wholeArray = whole.scalars;
    in.wholeTime = time;
  }
  shadowless::VolumeView& view = in.wholeView;
  view = in.view;
  view.data = in.wholeScalars.data();
  view.dims = { whole.dims[0], whole.dims[1], whole.dims[2] };
  view.origin = glm::dvec3(whole.origin[0], whole.origin[1], whole.origin[2]);
  return true;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::SetWholeVolume(vtkImageData* whole)
{
  if (this->Internal->whole != whole)
  {
    this->Internal->whole = whole;
    this->Modified();
  }
}

vtkImageData* vtkAmbientFieldVolumeMapper::GetWholeVolume()
{
  return this->Internal->whole;
}

//------------------------------------------------------------------------------
double vtkAmbientFieldVolumeMapper::GetFieldValueAt(double x, double y, double z)
{
  const Internals& in = *this->Internal;
  const shadowless::FieldGrid& g = in.field.grid();
  const double p[3] = { x, y, z };
  int idx[3];
  for (int a = 0; a < 3; ++a)
  {
    const double c = std::floor((p[a] - g.origin[a]) / g.spacing[a]);
    if (!in.hasField || !(c >= 0.0 && c < g.dims[a]))
    {
      return std::numeric_limits<double>::quiet_NaN();
    }
    idx[a] = static_cast<int>(c);
  }
  return in.fieldValues[in.field.index(idx[0], idx[1], idx[2])];
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::ValidateInput(vtkVolume* vol, ScalarInput& input)
{
  if (!vol)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: no vtkVolume");
    return false;
  }
  if (this->GetInputAlgorithm())
  {
    this->GetInputAlgorithm()->UpdateInformation();
    this->GetInputAlgorithm()->Update();
  }
  vtkDataSet* ds = this->GetInput();
  vtkImageData* image = vtkImageData::SafeDownCast(ds);
  if (!image)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: the input is " << (ds ? ds->GetClassName() : "missing")
        << "; it must be vtkImageData";
    this->SetLastError(msg.str());
    return false;
  }
  return this->CheckBlendMode() && this->SelectScalars(image, input);
}

//------------------------------------------------------------------------------
// Blend modes (docs/mapper.md, "Blend modes"): COMPOSITE_BLEND is the fusion ray caster's;
// the intensity projections need no lighting and are drawn by VTK's own ray caster (the
// OpenGL class's delegate), so they render exactly as vtkGPUVolumeRayCastMapper does.
namespace
{
const char* blendModeName(int mode)
{
  static const char* const names[] = { "COMPOSITE_BLEND", "MAXIMUM_INTENSITY_BLEND", "MINIMUM_INTENSITY_BLEND",
    "AVERAGE_INTENSITY_BLEND", "ADDITIVE_BLEND", "ISOSURFACE_BLEND", "SLICE_BLEND" };
  return mode >= 0 && mode <= 6 ? names[mode] : "an unknown blend mode";
}
} // namespace

static_assert(vtkVolumeMapper::COMPOSITE_BLEND == static_cast<int>(shadowless::BlendMode::Composite) &&
    vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND == static_cast<int>(shadowless::BlendMode::MaximumIntensity) &&
    vtkVolumeMapper::MINIMUM_INTENSITY_BLEND == static_cast<int>(shadowless::BlendMode::MinimumIntensity) &&
    vtkVolumeMapper::AVERAGE_INTENSITY_BLEND == static_cast<int>(shadowless::BlendMode::AverageIntensity) &&
    vtkVolumeMapper::ADDITIVE_BLEND == static_cast<int>(shadowless::BlendMode::Additive) &&
    vtkVolumeMapper::ISOSURFACE_BLEND == static_cast<int>(shadowless::BlendMode::Isosurface) &&
    vtkVolumeMapper::SLICE_BLEND == static_cast<int>(shadowless::BlendMode::Slice),
  "shadowless::BlendMode must have vtkVolumeMapper's values");

bool vtkAmbientFieldVolumeMapper::DelegatesBlendMode() const
{
  return this->BlendMode == vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND ||
    this->BlendMode == vtkVolumeMapper::MINIMUM_INTENSITY_BLEND ||
    this->BlendMode == vtkVolumeMapper::AVERAGE_INTENSITY_BLEND || this->BlendMode == vtkVolumeMapper::ADDITIVE_BLEND;
}

bool vtkAmbientFieldVolumeMapper::CheckBlendMode()
{
  if (this->BlendMode == vtkVolumeMapper::COMPOSITE_BLEND || this->DelegatesBlendMode())
  {
    return true;
  }
  std::ostringstream msg;
  msg << "vtkAmbientFieldVolumeMapper: blend mode " << blendModeName(this->BlendMode) << " (" << this->BlendMode
      << ") is not supported: the ambient field lights composited samples only (COMPOSITE_BLEND), and "
         "the intensity projections (MAXIMUM, MINIMUM, AVERAGE_INTENSITY_BLEND, ADDITIVE_BLEND) are unlit; "
         "for an isosurface use COMPOSITE_BLEND with a steep opacity step at the iso-value";
  this->SetLastError(msg.str());
  return false;
}

void vtkAmbientFieldVolumeMapper::DescribeDelegatedView(const ScalarInput& input, PreparedView& out)
{
  shadowless::VolumeView grid; // the geometry only: resolveSampleDistance reads no values
  grid.dims = { input.dims[0], input.dims[1], input.dims[2] };
  grid.spacing = glm::dvec3(input.spacing[0], input.spacing[1], input.spacing[2]);
  grid.origin = glm::dvec3(input.origin[0], input.origin[1], input.origin[2]);
  grid.direction = input.direction;
  for (int a = 0; a < 3; ++a)
  {
    out.Dims[a] = input.dims[a];
    out.Origin[a] = input.origin[a];
    out.Spacing[a] = input.spacing[a];
  }
  out.UsesField = false;
  out.SampleDistance = shadowless::resolveSampleDistance(grid, this->Internal->requestedSampleDistance);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::SelectScalars(vtkImageData* image, ScalarInput& input)
{
  int extent[6];
  image->GetExtent(extent);
  int* dims = input.dims;
  for (int a = 0; a < 3; ++a)
  {
    dims[a] = extent[2 * a + 1] - extent[2 * a] + 1;
  }
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: the input's extent (" << extent[0] << ", " << extent[1] << ", "
        << extent[2] << ", " << extent[3] << ", " << extent[4] << ", " << extent[5] << ") is empty";
    this->SetLastError(msg.str());
    return false;
  }
  int cellFlag = 0;
  vtkDataArray* scalars = vtkAbstractMapper::GetScalars(image, this->ScalarMode, this->ArrayAccessMode,
    this->ArrayId, this->ArrayName, cellFlag);
  if (!scalars)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: the input has no scalars to render (check the "
                       "scalar mode and the selected array)");
    return false;
  }
  if (scalars->GetNumberOfComponents() != 1)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: scalars '" << (scalars->GetName() ? scalars->GetName() : "")
        << "' have " << scalars->GetNumberOfComponents() << " components; only 1 is supported";
    this->SetLastError(msg.str());
    return false;
  }
  image->GetOrigin(input.origin);
  image->GetSpacing(input.spacing);
  const double* dir = image->GetDirectionMatrix()->GetData(); // row-major; glm: [column][row]
  for (int c = 0; c < 3; ++c)
  {
    for (int r = 0; r < 3; ++r)
    {
      input.direction[c][r] = dir[3 * r + c];
    }
  }
  for (int a = 0; a < 3; ++a)
  {
    input.origin[a] += extent[2 * a] * input.spacing[a];
    if (cellFlag)
    {
      // Cell data: values at cell centres, one fewer per axis.
      dims[a] = std::max(1, dims[a] - 1);
      input.origin[a] += 0.5 * input.spacing[a];
    }
  }
  const vtkIdType n = static_cast<vtkIdType>(dims[0]) * dims[1] * dims[2];
  if (scalars->GetNumberOfTuples() != n)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: scalars have " << scalars->GetNumberOfTuples()
        << " tuples; the extent needs " << n;
    this->SetLastError(msg.str());
    return false;
  }
  input.image = image;
  input.scalars = scalars;
  input.cellData = cellFlag != 0;
  this->Internal->requestedSampleDistance = this->RequestedSampleDistance(input);
  return true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::ConvertScalars(const ScalarInput& input)
{
  // Scalars as float, refreshed when the array or the image changes.
  Internals& in = *this->Internal;
  const vtkIdType n = static_cast<vtkIdType>(input.dims[0]) * input.dims[1] * input.dims[2];
  const vtkMTimeType scalarsTime = std::max(input.scalars->GetMTime(), input.image->GetMTime());
  if (in.scalarsImage != input.image || in.scalarsArray != input.scalars || in.scalarsTime != scalarsTime ||
    in.scalars.size() != static_cast<std::size_t>(n))
  {
    in.scalars.resize(static_cast<std::size_t>(n));
    scalarsToFloat(input.scalars, n, in.scalars.data());
    in.scalarsImage = input.image;
    in.scalarsArray = input.scalars;
    in.scalarsTime = scalarsTime;
    ++in.scalarsVersion;
  }
  shadowless::VolumeView& view = in.view;
  view.data = in.scalars.data();
  view.type = shadowless::ScalarType::Float32;
  view.dims = { input.dims[0], input.dims[1], input.dims[2] };
  view.spacing = glm::dvec3(input.spacing[0], input.spacing[1], input.spacing[2]);
  view.origin = glm::dvec3(input.origin[0], input.origin[1], input.origin[2]);
  view.cellCentred = input.cellData;
  view.direction = input.direction; // the light rig follows the world (LightRig.h)
  try
  {
    view.validate();
  }
  catch (const std::exception& e)
  {
    this->SetLastError(std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
    return false;
  }
  return true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::UpdateTables(vtkVolume* vol, vtkDataArray* scalars)
{
  // Transfer-function tables over the finite data range, as vtkGPUVolumeRayCastMapper.
  Internals& in = *this->Internal;
  vtkVolumeProperty* prop = vol->GetProperty();
  if (!prop)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: the volume has no vtkVolumeProperty");
    return false;
  }
  double range[2];
  scalars->GetFiniteRange(range, 0);
  if (!(std::isfinite(range[0]) && std::isfinite(range[1])) || range[0] > range[1])
  {
    range[0] = range[1] = 0.0; // no finite value: everything is transparent
  }
  vtkPiecewiseFunction* opacity = prop->GetScalarOpacity(0);
  vtkColorTransferFunction* color = prop->GetColorChannels(0) == 3 ? prop->GetRGBTransferFunction(0) : nullptr;
  vtkPiecewiseFunction* gray = color ? nullptr : prop->GetGrayTransferFunction(0);
  vtkMTimeType tableTime = std::max(prop->GetMTime(), opacity->GetMTime());
  tableTime = std::max(tableTime, color ? color->GetMTime() : gray->GetMTime());
  if (prop->HasGradientOpacity(0))
  {
    tableTime = std::max(tableTime, prop->GetStoredGradientOpacity(0)->GetMTime());
  }
  if (in.tableProperty != prop || in.tableTime != tableTime || in.tableRange[0] != range[0] ||
    in.tableRange[1] != range[1] || in.tableVersion == 0)
  {
    try
    {
      in.table = sampleTransferFunctions(prop, opacity, color, gray, range);
    }
    catch (const std::exception& e)
    {
      this->SetLastError(std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
      return false;
    }
    in.tableProperty = prop;
    in.tableTime = tableTime;
    in.tableRange[0] = range[0];
    in.tableRange[1] = range[1];
    ++in.tableVersion;
  }
  const double sd = shadowless::resolveSampleDistance(in.view, in.requestedSampleDistance);
  if (in.stepOpacityDistance != sd || in.stepOpacityTableVersion != in.tableVersion)
  {
    in.stepOpacity = in.table.correctedOpacityTable(sd);
    in.stepOpacityDistance = sd;
    in.stepOpacityTableVersion = in.tableVersion;
  }
  return true;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::DescribeView(vtkVolume* vol, bool usesField, PreparedView& out)
{
  const Internals& in = *this->Internal;
  for (int a = 0; a < 3; ++a)
  {
    out.Dims[a] = in.view.dims[a];
    out.Origin[a] = in.view.origin[a];
    out.Spacing[a] = in.view.spacing[a];
  }
  out.Scalars = in.scalars.data();
  out.ScalarsVersion = in.scalarsVersion;
  const double sd = in.stepOpacityDistance;
  out.ScalarRange[0] = in.table.rangeMin();
  out.ScalarRange[1] = in.table.rangeMax();
  out.TableWidth = in.table.width();
  out.StepOpacity = in.stepOpacity.data();
  out.Color = in.table.colorTable().data();
  const shadowless::GradientOpacityTable& gradient = in.table.gradientOpacity();
  out.CellData = in.view.cellCentred;
  out.GradientOpacity = gradient.enabled() ? gradient.values().data() : nullptr;
  out.GradientTableWidth = gradient.enabled() ? gradient.width() : 0;
  out.GradientMaxMagnitude = gradient.maxMagnitude();
  out.TableVersion = in.tableVersion * 1000003ul + static_cast<unsigned long>(sd * 1e6);
  out.LinearInterpolation = vol->GetProperty()->GetInterpolationType() == VTK_LINEAR_INTERPOLATION;
  this->RenderedFieldStage = this->ChooseFrameField(usesField);
  const bool coarse = this->RenderedFieldStage == COARSE_FIELD;
  out.UsesField = this->RenderedFieldStage != NO_FIELD;
  out.Field = out.UsesField ? (coarse ? in.coarseValues.data() : in.fieldValues.data()) : nullptr;
  out.FieldVersion = coarse ? in.coarseVersion : in.fieldVersion;
  const shadowless::FieldGrid& g = coarse ? in.coarseField.grid() : in.field.grid();
  for (int a = 0; a < 3; ++a)
  {
    out.FieldDims[a] = out.UsesField ? g.dims[a] : 1;
    out.FieldOrigin[a] = g.origin[a];
    out.FieldSpacing[a] = g.spacing[a];
  }
  out.SampleDistance = sd;
}

//------------------------------------------------------------------------------
int vtkAmbientFieldVolumeMapper::ChooseFrameField(bool usesField)
{
  Internals& in = *this->Internal;
  const FieldKey current = this->CurrentFieldKey();
  in.requestedKey = current.text();
  int stage = NO_FIELD;
  if (usesField && in.hasField && in.key == current)
  {
    stage = REQUESTED_FIELD;
  }
  else if (usesField && in.hasCoarse && in.coarseKey == current.coarse())
  {
    stage = COARSE_FIELD; // this very state's coarse stage (ProgressiveRefinement)
  }
  else if (usesField && in.hasField && in.key.sameDataAndGrid(current))
  {
    // While an asynchronous precompute runs: the previous requested field if it belongs
    // to the same data and grid (stale light, same geometry), else no ambient term yet.
    // A coarse stage is never such a fallback: it is shown only for its own state.
    stage = PREVIOUS_FIELD;
  }
  in.renderedKey = stage == NO_FIELD ? std::string() : (stage == COARSE_FIELD ? in.coarseKey : in.key).text();
  return stage;
}

const char* vtkAmbientFieldVolumeMapper::GetRenderedFieldKey()
{
  return this->Internal->renderedKey.c_str();
}

const char* vtkAmbientFieldVolumeMapper::GetRequestedFieldKey()
{
  return this->Internal->requestedKey.c_str();
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::DirectionMatrix(vtkVolume* vol, vtkImageData* image, PreparedView& out)
{
  // Dataset (unrotated: origin + spacing * index) -> world: volume matrix x direction,
  // the direction rotating about the first value's position.
  const double* origin = out.Origin;
  const double* dir = image->GetDirectionMatrix()->GetData();
  vtkNew<vtkMatrix4x4> rot;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      rot->SetElement(r, c, dir[3 * r + c]);
    }
    double t = origin[r];
    for (int c = 0; c < 3; ++c)
    {
      t -= dir[3 * r + c] * origin[c];
    }
    rot->SetElement(r, 3, t);
  }
  vtkNew<vtkMatrix4x4> d2w;
  vtkMatrix4x4::Multiply4x4(vol->GetMatrix(), rot, d2w);
  std::copy(d2w->GetData(), d2w->GetData() + 16, out.DataToWorld);
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::ClipPlanesInData(PreparedView& out)
{
  // Clipping planes, world -> dataset: plane_d = DataToWorld^T plane_w.
  // PreparedView (public header, no core include) holds the planes in a fixed array.
  static_assert(sizeof(out.ClipPlanes) / sizeof(out.ClipPlanes[0]) == shadowless::MaxClipPlanes,
    "PreparedView::ClipPlanes holds MaxClipPlanes planes");
  out.NumberOfClipPlanes = 0;
  vtkPlaneCollection* planes = this->GetClippingPlanes();
  if (!planes)
  {
    return;
  }
  vtkCollectionSimpleIterator it;
  planes->InitTraversal(it);
  while (vtkPlane* plane = planes->GetNextPlane(it))
  {
    if (out.NumberOfClipPlanes == shadowless::MaxClipPlanes)
    {
      this->SetLastError("vtkAmbientFieldVolumeMapper: more than " + std::to_string(shadowless::MaxClipPlanes) +
        " clipping planes; the rest are ignored");
      break;
    }
    double n[3], o[3];
    plane->GetNormal(n);
    plane->GetOrigin(o);
    const double pw[4] = { n[0], n[1], n[2], -(n[0] * o[0] + n[1] * o[1] + n[2] * o[2]) };
    double* pd = out.ClipPlanes[out.NumberOfClipPlanes++];
    for (int c = 0; c < 4; ++c)
    {
      pd[c] = 0.0;
      for (int r = 0; r < 4; ++r)
      {
        pd[c] += out.DataToWorld[4 * r + c] * pw[r];
      }
    }
  }
}

//------------------------------------------------------------------------------
// Settings of vtkGPUVolumeRayCastMapper Slicer calls, and inputs the fusion ray caster does
// not honour (docs/mapper.md, "Shading inputs" and "Settings Slicer calls").
void vtkAmbientFieldVolumeMapper::SetMaskInput(vtkImageData* mask)
{
  if (this->Internal->mask != mask)
  {
    this->Internal->mask = mask;
    this->Modified();
  }
}

vtkImageData* vtkAmbientFieldVolumeMapper::GetMaskInput()
{
  return this->Internal->mask;
}

double vtkAmbientFieldVolumeMapper::RequestedSampleDistance(const ScalarInput& input)
{
  if (!this->LockSampleDistanceToInputSpacing || this->AutoAdjustSampleDistances)
  {
    return this->SampleDistance;
  }
  int extent[6];
  input.image->GetExtent(extent);
  double spacing[3] = { input.spacing[0], input.spacing[1], input.spacing[2] };
  return this->SpacingAdjustedSampleDistance(spacing, extent); // as vtkOpenGLGPUVolumeRayCastMapper
}

void vtkAmbientFieldVolumeMapper::WarnOnce(const std::string& what, const std::string& text)
{
  if (this->Internal->warned.insert(what).second)
  {
    vtkWarningMacro(<< "vtkAmbientFieldVolumeMapper: " << text);
  }
}

bool vtkAmbientFieldVolumeMapper::CheckUnsupportedInputs(vtkVolume* vol)
{
  if (this->Internal->mask)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: a mask input (SetMaskInput) is not supported by the "
                       "fusion ray caster (COMPOSITE_BLEND); remove it, or mask the scalars upstream");
    return false;
  }
  vtkVolumeProperty* prop = vol->GetProperty();
  if (prop->GetTransferFunctionMode() != vtkVolumeProperty::TF_1D)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: the volume property's TransferFunctionMode is TF_2D; "
                       "only 1D transfer functions (TF_1D) are supported");
    return false;
  }
  if (this->AutoAdjustSampleDistances)
  {
    this->WarnOnce("AutoAdjustSampleDistances", "AutoAdjustSampleDistances is on but not supported by the fusion "
                                               "ray caster; it samples at SampleDistance (docs/mapper.md)");
  }
  if (this->UseJittering)
  {
    this->WarnOnce("UseJittering", "UseJittering is on but not supported by the fusion ray caster; its rays are "
                                   "not jittered (docs/mapper.md)");
  }
  return true;
}

//------------------------------------------------------------------------------
// Cropping and cut faces (docs/mapper.md, "Cropping" and "Cut faces are lit").
namespace
{
// VTK 9.2 compares a point-data sample's texel coordinate, (i + 1/2) / N for the
// continuous point index i, with the plane's point-box coordinate, i_p / (N - 1): the
// plane at index i_p acts at index i_p N / (N - 1) - 1/2. With one point the sample is at
// texel 1/2 on that axis whatever its position: the plane is then below or above it all.
double vtkTexelCentredPlane(double u, double origin, double spacing, int n)
{
  const double ip = (u - origin) / spacing;
  if (n < 2)
  {
    return 0.5 < ip ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
  }
  return origin + spacing * (ip * n / (n - 1.0) - 0.5);
}
} // namespace

bool vtkAmbientFieldVolumeMapper::CropRegionInData(const ScalarInput& input, shadowless::CropRegion& crop)
{
  vtkImageData* image = input.image;
  const double* origin = input.origin;
  crop = shadowless::CropRegion{};
  if (!this->Cropping)
  {
    return true;
  }
  const double* cp = this->CroppingRegionPlanes;
  if (!(cp[0] < cp[1] && cp[2] < cp[3] && cp[4] < cp[5]))
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: CroppingRegionPlanes (" << cp[0] << ", " << cp[1] << ", " << cp[2] << ", "
        << cp[3] << ", " << cp[4] << ", " << cp[5]
        << ") enclose no volume; each min must be below its max (nothing is drawn, as VTK's mapper draws nothing)";
    this->SetLastError(msg.str());
    return false;
  }
  // As vtkOpenGLGPUVolumeRayCastMapper (VTK 9.2): each plane clamped to the input's
  // bounds, then (plane value on its axis, 0 on the others) taken to the texture space of
  // the unrotated grid, which is our dataset space up to scale: u_a = o_a + [D^T (x - o)]_a
  // with o the first point and D the direction matrix (the identity: u_a = the plane).
  // A plane min above its max (a flipped axis) is kept so: VTK's region rule then has no
  // middle region on that axis, and CropRegion::region reproduces it.
  double bounds[6];
  image->GetBounds(bounds);
  const double* dir = image->GetDirectionMatrix()->GetData();
  double u[6];
  for (int q = 0; q < 6; ++q)
  {
    const int a = q / 2;
    double x[3] = { 0.0, 0.0, 0.0 };
    x[a] = std::min(std::max(cp[q], bounds[2 * a]), bounds[2 * a + 1]);
    u[q] = origin[a];
    for (int r = 0; r < 3; ++r)
    {
      u[q] += dir[3 * r + a] * (x[r] - origin[r]);
    }
    u[q] = input.cellData ? u[q] : vtkTexelCentredPlane(u[q], origin[a], input.spacing[a], input.dims[a]);
  }
  if (!image->GetDirectionMatrix()->IsIdentity())
  {
    this->WarnOnce("CroppingDirection",
      "cropping an image with a direction matrix: the planes act as in VTK 9.2's vtkGPUVolumeRayCastMapper, "
      "taken to the image's index axes (on a flipped axis the planes swap, so that axis has no middle "
      "region); docs/mapper.md, \"Cropping\"");
  }
  crop.enabled = true;
  crop.lo = glm::dvec3(u[0], u[2], u[4]);
  crop.hi = glm::dvec3(u[1], u[3], u[5]);
  crop.flags = this->CroppingRegionFlags;
  return true;
}

bool vtkAmbientFieldVolumeMapper::UpdateCut(vtkVolume* vol, const ScalarInput& input)
{
  Internals& in = *this->Internal;
  PreparedView scratch; // the data-to-world matrix and the planes, as PrepareInput() makes them
  std::copy(input.origin, input.origin + 3, scratch.Origin);
  this->DirectionMatrix(vol, input.image, scratch);
  this->ClipPlanesInData(scratch);
  in.cut.planes.clear();
  for (int i = 0; i < scratch.NumberOfClipPlanes; ++i)
  {
    const double* c = scratch.ClipPlanes[i];
    in.cut.planes.emplace_back(c[0], c[1], c[2], c[3]);
  }
  if (!this->CropRegionInData(input, in.cut.crop))
  {
    return false;
  }
  in.lightingCut = this->LightCutFaces ? in.cut : shadowless::CutRegion{};
  return true;
}

void vtkAmbientFieldVolumeMapper::DescribeCrop(PreparedView& out)
{
  const shadowless::CropRegion& crop = this->Internal->cut.crop;
  out.Cropping = crop.enabled ? 1 : 0;
  out.CropFlags = crop.flags;
  for (int a = 0; a < 3; ++a)
  {
    out.CropLo[a] = crop.lo[a];
    out.CropHi[a] = crop.hi[a];
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::UpdateOccupancy(PreparedView& out)
{
  // Occupancy of blocks (exact empty-space skipping): the core's, shared with the GL host.
  Internals& in = *this->Internal;
  constexpr int B = shadowless::DefaultOccupancyBlockSize;
  if (in.occupancyScalars != in.scalarsVersion || in.occupancyTable != in.tableVersion)
  {
    const shadowless::OccupancyGrid grid = shadowless::computeOccupancy(in.view, in.table, B);
    for (int a = 0; a < 3; ++a)
    {
      in.blockDims[a] = grid.dims[a];
    }
    in.occupancy.assign(grid.occupied.begin(), grid.occupied.end());
    in.occupancyScalars = in.scalarsVersion;
    in.occupancyTable = in.tableVersion;
    ++in.occupancyVersion;
  }
  out.BlockSize = B;
  for (int a = 0; a < 3; ++a)
  {
    out.BlockDims[a] = in.blockDims[a];
  }
  out.Occupancy = in.occupancy.data();
  out.OccupancyVersion = in.occupancyVersion;
}

//------------------------------------------------------------------------------
vtkAmbientFieldVolumeMapper::FieldKey vtkAmbientFieldVolumeMapper::CurrentFieldKey()
{
  const Internals& in = *this->Internal;
  FieldKey k;
  k.image = in.scalarsImage;
  k.array = in.scalarsArray;
  k.dataTime = in.scalarsTime;
  k.opacityHash = in.table.opacityHash();
  k.parameters = fieldParameterValues(this);
  k.whole = in.whole.GetPointer();
  k.wholeArray = in.whole ? in.wholeArray : nullptr;
  k.wholeTime = in.whole ? in.wholeTime : 0;
  k.cut = in.lightingCut.values();
  k.direction = in.fieldVolume().direction;
  return k;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::FieldNeedsUpdate(vtkVolume* vol)
{
  ScalarInput input;
  if (!this->PrepareFieldInputs(vol, input))
  {
    return true;
  }
  const Internals& in = *this->Internal;
  return !(in.hasField && this->CurrentFieldKey() == in.key);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PrepareForRender(vtkVolume* vol)
{
  PreparedView view;
  return this->PrepareInput(vol, view);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::UpdateField(vtkVolume* vol)
{
  this->Internal->lastError.clear();
  ScalarInput input;
  return this->PrepareFieldInputs(vol, input) && this->RefreshField();
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::RefreshField()
{
  Internals& in = *this->Internal;
  const FieldKey key = this->CurrentFieldKey();
  if (in.hasField && key == in.key) // what FieldNeedsUpdate() says, without a second key
  {
    this->CancelPrecompute(); // a pending field for a state that is no longer wanted
    return true;
  }
  if (in.hasFailedKey && in.failedKey == key)
  {
    in.lastError = in.failedError; // aborted or failed for this very state (logged then)
    return false;
  }
  if (this->AsynchronousPrecompute && in.interactor)
  {
    this->StartPrecomputeJob(key);
    return true; // renders meanwhile with what there is
  }
  return this->ComputeFieldNow(key);
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::StartPrecomputeJob(const FieldKey& key)
{
  Internals& in = *this->Internal;
  if (in.job && in.job->key == key)
  {
    return; // already computing this field
  }
  this->CancelPrecompute(); // an older change's field: the latest wins
  this->AbortExecute = 0;   // an abort counts from the start of this precompute
  auto job = std::make_unique<Internals::Job>();
  job->key = key;
  job->scalars = in.whole ? in.wholeScalars : in.scalars;
  job->view = in.fieldVolume();
  job->view.data = job->scalars.data();
  job->table = in.table;
  Internals::Job* j = job.get();
  shadowless::AmbientFieldParams p = fieldParams(this);
  p.cut = in.lightingCut;
  this->ApplyErrorBudget(p, job->view, job->table);
  if (this->NumberOfThreads == 0)
  {
    // Leave one core to the thread that keeps drawing (and to a software rasteriser).
    const unsigned hw = std::thread::hardware_concurrency();
    p.threads = hw > 1 ? static_cast<int>(hw) - 1 : 1;
  }
  // ProgressiveRefinement: a coarse stage first, unless this state's is already there.
  j->progressive = this->ProgressiveRefinement && !(in.hasCoarse && in.coarseKey == key.coarse());
  shadowless::AmbientFieldParams pc = coarseStageParams(p);
  const double w = j->progressive ? relativeCost(pc) / (relativeCost(pc) + relativeCost(p)) : 0.0;
  pc.progress = [j, w](double f)
  {
    j->progress = w * f;
    return !j->cancel.load();
  };
  p.progress = [j, w](double f)
  {
    j->progress = w + (1.0 - w) * f;
    return !j->cancel.load();
  };
  j->coarse = j->coarsePromise.get_future();
  job->result = std::async(std::launch::async,
    [j, p, pc]()
    {
      if (j->progressive)
      {
        try
        {
          j->coarsePromise.set_value(shadowless::computeAmbientField(j->view, j->table, pc));
        }
        catch (...)
        {
          j->coarsePromise.set_exception(std::current_exception()); // the requested field reports
        }
      }
      return shadowless::computeAmbientField(j->view, j->table, p);
    });
  in.job = std::move(job);
  this->InvokeEvent(vtkCommand::StartEvent, nullptr);
  if (!in.timerInteractor)
  {
    // The event loop's thread polls the worker (every 100 ms) and re-renders.
    vtkRenderWindowInteractor* iren = in.interactor;
    in.timerObserver =
      iren->AddObserver(vtkCommand::TimerEvent, this, &vtkAmbientFieldVolumeMapper::OnPrecomputeTimer);
    in.timerId = iren->CreateRepeatingTimer(100);
    in.timerInteractor = iren;
  }
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::ComputeFieldNow(const FieldKey& key)
{
  Internals& in = *this->Internal;
  shadowless::AmbientFieldParams p = fieldParams(this);
  p.cut = in.lightingCut;
  this->ApplyErrorBudget(p, in.fieldVolume(), in.table);
  this->AbortExecute = 0;
  p.progress = [this](double f)
  {
    this->UpdateProgress(f); // observers may SetAbortExecute(1)
    return !this->AbortExecute;
  };
  std::string error;
  try
  {
    this->InvokeEvent(vtkCommand::StartEvent, nullptr);
    in.field = shadowless::computeAmbientField(in.fieldVolume(), in.table, p);
  }
  catch (const shadowless::Cancelled&)
  {
    this->AbortExecute = 0;
    error = AbortedText;
  }
  catch (const std::exception& e)
  {
    error = std::string("vtkAmbientFieldVolumeMapper: ") + e.what();
  }
  if (!error.empty())
  {
    in.hasField = false;
    in.fail(key, error);
    this->SetLastError(error);
    return false;
  }
  in.hasFailedKey = false;
  in.storeKey = key;
  this->StoreComputedField();
  this->InvokeEvent(vtkCommand::EndEvent, nullptr); // after the count and times are updated
  return true;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::StoreComputedField()
{
  Internals& in = *this->Internal;
  in.keepInputCells(in.field);
  in.fieldValues = in.field.toFloat32();
  for (int a = 0; a < 3; ++a)
  {
    this->FieldDimensions[a] = in.field.grid().dims[a];
    this->FieldSpacing[a] = in.field.grid().spacing[a];
    this->FieldOrigin[a] = in.field.grid().origin[a];
  }
  in.hasField = true;
  in.key = in.storeKey;
  in.fieldVersion = ++in.fieldCounter;
  in.hasCoarse = false; // the requested field replaces any coarse stage
  in.coarseField = shadowless::AmbientField();
  in.coarseValues = std::vector<float>();
  ++this->PrecomputeCount;
  this->LastPrecomputeSeconds = in.field.seconds;
  this->FieldMemoryBytes = static_cast<vtkIdType>(in.field.bytes());
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::ApplyErrorBudget(
  shadowless::AmbientFieldParams& p, const shadowless::VolumeView& view, const shadowless::TransferTable& table)
{
  if (this->MaxFieldError <= 0.0)
  {
    this->LastPredictedFieldError = -1.0;
    this->LastBudgetNumberOfLights = 0;
    this->LastBudgetFieldResolutionScale = 0.0;
    this->LastBudgetFieldPrecision = -1;
    return;
  }
  const shadowless::ErrorBudgetChoice c = shadowless::chooseFieldSetting(this->MaxFieldError, view, table, p.sampling);
  p.numberOfLights = c.setting.lights;
  p.resolutionDivisor = c.setting.divisor;
  p.precision = c.setting.precision;
  this->LastPredictedFieldError = c.predictedError;
  this->LastBudgetNumberOfLights = c.setting.lights;
  this->LastBudgetFieldResolutionScale = 1.0 / c.setting.divisor;
  this->LastBudgetFieldPrecision = static_cast<int>(c.setting.precision);
  if (!c.met)
  {
    vtkWarningMacro("MaxFieldError " << this->MaxFieldError << ": no setting is predicted to meet it; using the "
                                     << "most accurate (" << c.setting.lights << " lights, field scale "
                                     << 1.0 / c.setting.divisor << "), predicted " << c.predictedError);
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::SetMemoryLimitGiB(double value)
{
  const double v = std::min(std::max(value, lim::MemoryLimitGiBMin), lim::MemoryLimitGiBMax);
  if (this->MemoryLimitGiB != v)
  {
    this->MemoryLimitGiB = v;
    this->Internal->hasFailedKey = false; // a precompute refused under the old limit may fit now
    this->Modified();
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::SetPrecomputeInteractor(vtkRenderWindowInteractor* interactor)
{
  this->Internal->interactor = interactor;
  this->Internal->interactorGiven = true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::IsPrecomputePending()
{
  return this->Internal->job != nullptr;
}

//------------------------------------------------------------------------------
double vtkAmbientFieldVolumeMapper::GetPrecomputeProgress()
{
  return this->Internal->job ? this->Internal->job->progress.load() : 1.0;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PollPrecompute()
{
  Internals& in = *this->Internal;
  if (!in.job)
  {
    return false;
  }
  if (in.job->result.wait_for(std::chrono::seconds(0)) == std::future_status::ready)
  {
    return this->WaitForPrecompute(); // the requested field (a coarse stage not yet shown is skipped)
  }
  return this->TakeCoarseStage();
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::TakeCoarseStage()
{
  Internals& in = *this->Internal;
  Internals::Job& job = *in.job;
  if (!job.progressive || job.coarseTaken ||
    job.coarse.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
  {
    return false;
  }
  job.coarseTaken = true;
  try
  {
    in.coarseField = job.coarse.get();
  }
  catch (const std::exception&)
  {
    return false; // cancelled or failed: the requested field's own precompute reports it
  }
  in.keepInputCells(in.coarseField);
  in.coarseValues = in.coarseField.toFloat32();
  in.coarseKey = job.key.coarse();
  in.hasCoarse = true;
  in.coarseVersion = ++in.fieldCounter;
  ++this->CoarseStageCount;
  this->LastCoarseStageSeconds = in.coarseField.seconds;
  return true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::WaitForPrecompute()
{
  Internals& in = *this->Internal;
  if (!in.job)
  {
    return true;
  }
  std::unique_ptr<Internals::Job> job = std::move(in.job);
  try
  {
    in.field = job->result.get();
  }
  catch (const shadowless::Cancelled&)
  {
    // Only an abort cancels a job that is then taken (OnPrecomputeTimer); CancelPrecompute()
    // drops its job. An abort stays one for this state, as in the synchronous path.
    this->AbortExecute = 0;
    in.fail(job->key, AbortedText);
    this->SetLastError(in.failedError);
    return false;
  }
  catch (const std::exception& e)
  {
    in.fail(job->key, std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
    this->SetLastError(in.failedError);
    return false;
  }
  in.hasFailedKey = false;
  in.storeKey = job->key;
  this->StoreComputedField();
  this->InvokeEvent(vtkCommand::EndEvent, nullptr);
  return true;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::CancelPrecompute()
{
  Internals& in = *this->Internal;
  if (!in.job)
  {
    return;
  }
  in.job->cancel = true;
  in.job->result.wait(); // one slice of the sweep at most
  in.job.reset();
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::WatchPrecompute(vtkRenderer* ren)
{
  Internals& in = *this->Internal;
  vtkRenderWindow* window = ren ? ren->GetRenderWindow() : nullptr;
  if (!in.interactorGiven && window && window->GetInteractor())
  {
    in.interactor = window->GetInteractor();
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::OnPrecomputeTimer(vtkObject*, unsigned long, void* data)
{
  Internals& in = *this->Internal;
  if (!data || *static_cast<int*>(data) != in.timerId)
  {
    return; // another timer of this interactor
  }
  if (!in.job)
  {
    this->StopPrecomputeTimer();
    return;
  }
  this->UpdateProgress(in.job->progress.load()); // on the event loop's thread
  if (this->AbortExecute && in.job) // the observer may have cancelled the job itself
  {
    in.job->cancel = true; // an observer aborted it: the worker stops at its next slice
  }
  if (this->PollPrecompute() || !in.job)
  {
    vtkRenderWindowInteractor* iren = in.timerInteractor;
    if (!in.job) // else a coarse stage came: keep polling for the requested field
    {
      this->StopPrecomputeTimer();
    }
    if (iren)
    {
      iren->Render(); // RenderEvent too: ParaView renders its view through it
    }
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::StopPrecomputeTimer()
{
  Internals& in = *this->Internal;
  if (in.timerInteractor)
  {
    if (in.timerId >= 0)
    {
      in.timerInteractor->DestroyTimer(in.timerId);
    }
    in.timerInteractor->RemoveObserver(in.timerObserver);
  }
  in.timerInteractor = nullptr;
  in.timerId = -1;
  in.timerObserver = 0;
}

bool vtkAmbientFieldVolumeMapper::RenderCPU(
  vtkRenderer* ren, vtkVolume* vol, float* rgba, int width, int height, const float* depth)
{
  PreparedView v;
  if (!ren || !rgba || width < 1 || height < 1)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper::RenderCPU: needs a renderer and an image buffer");
    return false;
  }
  if (this->DelegatesBlendMode())
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: blend mode " << blendModeName(this->BlendMode) << " (" << this->BlendMode
        << ") renders with RenderBackend GPU only (VTK's own ray caster draws it); the CPU backend composites";
    this->SetLastError(msg.str());
    return false;
  }
  if (!this->PrepareInput(vol, v))
  {
    return false;
  }
  Internals& in = *this->Internal;
  shadowless::Camera cam;
  vtkMatrix4x4* w2n =
    ren->GetActiveCamera()->GetCompositeProjectionTransformMatrix(static_cast<double>(width) / height, -1, 1);
  cam.useWorldToNdc = true;
  cam.worldToNdc = shadowless::matrixFromRowMajor(w2n->GetData());
  shadowless::RenderParams rp;
  rp.width = width;
  rp.height = height;
  rp.dim1 = this->Dim1;
  rp.dim2 = this->Dim2;
  rp.exposure = this->Exposure;
  rp.sampleDistance = v.SampleDistance;
  rp.earlyTermination = this->EarlyTerminationThreshold;
  rp.mode = static_cast<shadowless::ShadingMode>(this->ShadingMode);
  rp.interpolation = static_cast<shadowless::AmbientInterpolation>(this->AmbientInterpolation);
  rp.linearScalars = v.LinearInterpolation;
  rp.threads = this->NumberOfThreads;
  rp.worldToData = glm::inverse(shadowless::matrixFromRowMajor(v.DataToWorld));
  if (depth)
  {
    rp.depth.assign(depth, depth + static_cast<std::size_t>(width) * height);
  }
  for (int i = 0; i < v.NumberOfClipPlanes; ++i)
  {
    rp.clipPlanes.emplace_back(v.ClipPlanes[i][0], v.ClipPlanes[i][1], v.ClipPlanes[i][2], v.ClipPlanes[i][3]);
  }
  rp.crop = in.cut.crop;
  shadowless::KeyLightFrame lights;
  if (!this->PrepareKeyLights(ren, vol, v, lights))
  {
    return false;
  }
  rp.keyLights = lights.lights;
  rp.shade = lights.shade;
  rp.material = lights.material;
  rp.transmitted = lights.transmitted;
  try
  {
    const shadowless::Image img =
      shadowless::renderFusion(in.view, in.table, v.UsesField ? &in.field : nullptr, cam, rp);
    std::copy(img.rgba.begin(), img.rgba.end(), rgba);
    for (std::size_t i = 0; this->ClampColorToOpacity && i < img.rgba.size(); i += 4)
    {
      for (int c = 0; c < 3; ++c)
      {
        rgba[i + c] = std::min(rgba[i + c], rgba[i + 3]);
      }
    }
  }
  catch (const std::exception& e)
  {
    this->SetLastError(std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
    return false;
  }
  return true;
}

//------------------------------------------------------------------------------
// Key lights (shadowless/KeyLights.h).
bool vtkAmbientFieldVolumeMapper::PrepareKeyLights(
  vtkRenderer* ren, vtkVolume* vol, const PreparedView& view, shadowless::KeyLightFrame& frame)
{
  Internals& in = *this->Internal;
  vtkVolumeProperty* prop = vol->GetProperty();
  frame = shadowless::KeyLightFrame{};
  frame.shade = prop->GetShade(0) != 0;
  frame.material.ambient = prop->GetAmbient(0);
  frame.material.diffuse = prop->GetDiffuse(0);
  frame.material.specular = prop->GetSpecular(0);
  frame.material.specularPower = prop->GetSpecularPower(0);
  frame.transmitted = static_cast<shadowless::TransmittedReading>(this->TransmittedReading);
  frame.interfaceWeight = shadowless::InterfaceWeight::forRange(in.tableRange[1] - in.tableRange[0]);
  this->LastShadowSeconds = 0.0;
  if (!this->KeyLights || !ren)
  {
    return true;
  }
  this->CollectKeyLights(ren, view, frame);
  try
  {
    this->UpdateShadows(frame);
  }
  catch (const std::exception& e)
  {
    this->SetLastError(std::string("vtkAmbientFieldVolumeMapper: key-light shadows: ") + e.what());
    return false;
  }
  return true;
}

void vtkAmbientFieldVolumeMapper::CollectKeyLights(
  vtkRenderer* ren, const PreparedView& view, shadowless::KeyLightFrame& frame)
{
  // World -> dataset for directions: the inverse of the linear part of DataToWorld.
  const glm::dmat4 dataToWorld = shadowless::matrixFromRowMajor(view.DataToWorld);
  const glm::dmat3 toData = glm::inverse(glm::dmat3(dataToWorld));
  const glm::dvec3 centreData = this->Internal->view.pointBox().center();
  const glm::dvec3 centreWorld = glm::dvec3(dataToWorld * glm::dvec4(centreData, 1.0));
  this->Internal->followsCamera.clear();
  vtkLightCollection* lights = ren->GetLights();
  vtkCollectionSimpleIterator it;
  lights->InitTraversal(it);
  int skipped = 0;
  while (vtkLight* l = lights->GetNextLight(it))
  {
    if (!l->GetSwitch() || !(l->GetIntensity() > 0.0))
    {
      continue;
    }
    if (frame.lights.size() >= static_cast<std::size_t>(lim::KeyLightsMax))
    {
      ++skipped;
      continue;
    }
    shadowless::KeyLight k;
    const double* c = l->GetDiffuseColor();
    k.color = glm::dvec3(c[0], c[1], c[2]) * l->GetIntensity();
    k.headlight = l->LightTypeIsHeadlight();
    double p[3], f[3];
    l->GetTransformedPosition(p);
    l->GetTransformedFocalPoint(f);
    const glm::dvec3 pos(p[0], p[1], p[2]);
    const glm::dvec3 toLight = l->GetPositional() ? pos - centreWorld : pos - glm::dvec3(f[0], f[1], f[2]);
    const glm::dvec3 d = toData * toLight;
    if (!k.headlight && !(glm::length(d) > 0.0))
    {
      continue; // a light at its focal point has no direction
    }
    k.direction = k.headlight ? glm::dvec3(0.0, 0.0, 1.0) : glm::normalize(d);
    frame.lights.push_back(k);
    this->Internal->followsCamera.push_back(l->LightTypeIsCameraLight());
  }
  if (skipped > 0 && !this->Internal->warnedLightCount)
  {
    vtkWarningMacro(<< "the renderer has " << frame.lights.size() + skipped << " lights switched on; key lights use the first "
                    << lim::KeyLightsMax);
    this->Internal->warnedLightCount = true;
  }
}

void vtkAmbientFieldVolumeMapper::UpdateShadows(shadowless::KeyLightFrame& frame)
{
  Internals& in = *this->Internal;
  // Scene lights on the field's grid; camera lights, swept again on every camera move, on
  // one twice as coarse (an eighth of the cells, docs/core.md "Key lights").
  const int fieldDivisor = static_cast<int>(std::lround(1.0 / this->FieldResolutionScale));
  const int divisors[2] = { fieldDivisor, std::min(2 * fieldDivisor, lim::FieldResolutionDivisorMax) };
  auto medium = [&](int which) -> const shadowless::ClassifiedMedium&
  {
    Internals::ShadowMedium& m = in.shadowMedia[which];
    const auto key =
      std::make_tuple(in.scalarsImage, in.scalarsArray, in.scalarsTime, in.table.opacityHash(), divisors[which]);
    if (!m.valid || m.key != key)
    {
      m.medium = shadowless::classifyShadowMedium(in.view, in.table, divisors[which], this->NumberOfThreads);
      m.key = key;
      m.valid = true;
      for (std::size_t k = 0; k < in.shadows.size(); ++k)
      {
        in.shadows[k].valid = in.shadows[k].valid && in.shadows[k].divisor != divisors[which];
      }
    }
    return m.medium;
  };
  frame.versions.assign(frame.lights.size(), 0);
  for (std::size_t k = 0; k < frame.lights.size(); ++k)
  {
    shadowless::KeyLight& l = frame.lights[k];
    if (l.headlight)
    {
      continue; // its shadow is the ray's own transmittance
    }
    const int which = in.followsCamera[k] && divisors[1] != divisors[0] ? 1 : 0;
    const shadowless::ClassifiedMedium& m = medium(which);
    Internals::ShadowSlot& slot = in.shadows[k];
    if (!slot.valid || slot.divisor != divisors[which] || glm::length(slot.volume.omega - l.direction) > 1e-9)
    {
      slot.volume = shadowless::computeShadowVolume(m, l.direction, this->NumberOfThreads);
      slot.divisor = divisors[which];
      slot.version = ++in.shadowCounter;
      slot.valid = true;
      ++this->ShadowComputeCount;
      this->LastShadowSeconds += slot.volume.seconds;
    }
    l.shadow = &slot.volume;
    frame.versions[k] = slot.version;
  }
}

double* vtkAmbientFieldVolumeMapper::GetBounds()
{
  this->Superclass::GetBounds(); // the input's point bounds, into this->Bounds
  vtkImageData* image = vtkImageData::SafeDownCast(this->GetDataSetInput());
  if (!image || !vtkMath::AreBoundsInitialized(this->Bounds))
  {
    return this->Bounds;
  }
  int extent[6];
  image->GetExtent(extent);
  const double* spacing = image->GetSpacing();
  const double* dir = image->GetDirectionMatrix()->GetData();
  for (int a = 0; a < 3; ++a)
  {
    if (extent[2 * a] != extent[2 * a + 1])
    {
      continue;
    }
    // Half a spacing either side along the image's axis a, in world axes.
    for (int r = 0; r < 3; ++r)
    {
      const double pad = 0.5 * std::abs(spacing[a] * dir[3 * r + a]);
      this->Bounds[2 * r] -= pad;
      this->Bounds[2 * r + 1] += pad;
    }
  }
  return this->Bounds;
}

void vtkAmbientFieldVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfLights: " << this->NumberOfLights << "\n";
  os << indent << "LightSet: " << (this->LightSet == ANTIPODAL ? "Antipodal" : "Fibonacci") << "\n";
  os << indent << "DiscRadiusScale: " << this->DiscRadiusScale << "\n";
  os << indent << "F0: " << this->F0 << "\n";
  os << indent << "Epsilon: " << this->Epsilon << "\n";
  os << indent << "SpawnEpsilon: " << this->SpawnEpsilon << "\n";
  os << indent << "ReflectionGenerations: " << this->ReflectionGenerations << "\n";
  os << indent << "FieldResolutionScale: " << this->FieldResolutionScale << "\n";
  os << indent << "FieldPrecision: " << (this->FieldPrecision == FLOAT32 ? "Float32" : "Float16") << "\n";
  os << indent << "FieldSampling: " << shadowless::fieldSamplingSpec().nameOf(this->FieldSampling) << "\n";
  os << indent << "AmbientInterpolation: " << this->AmbientInterpolation << "\n";
  os << indent << "Dim1: " << this->Dim1 << "\n";
  os << indent << "Dim2: " << this->Dim2 << "\n";
  os << indent << "Exposure: " << this->Exposure << "\n";
  os << indent << "QualityPreset: " << this->QualityPreset << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "EarlyTerminationThreshold: " << this->EarlyTerminationThreshold << "\n";
  os << indent << "ShadingMode: " << this->ShadingMode << "\n";
  os << indent << "AsynchronousPrecompute: " << this->AsynchronousPrecompute
     << (this->Internal->job ? " (a precompute is pending)" : "") << "\n";
  os << indent << "ProgressiveRefinement: " << this->ProgressiveRefinement << "\n";
  os << indent << "RenderedFieldStage: " << this->RenderedFieldStage << "\n";
  os << indent << "CoarseStageCount: " << this->CoarseStageCount << "\n";
  os << indent << "LastCoarseStageSeconds: " << this->LastCoarseStageSeconds << "\n";
  os << indent << "RenderBackend: " << (this->RenderBackend == GPU ? "GPU" : "CPU") << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "MaxFieldError: " << this->MaxFieldError << (this->MaxFieldError > 0 ? "" : " (off)") << "\n";
  os << indent << "LastPredictedFieldError: " << this->LastPredictedFieldError << "\n";
  os << indent << "MemoryLimitGiB: " << this->MemoryLimitGiB << (this->MemoryLimitGiB > 0 ? "" : " (automatic)")
     << "\n";
  os << indent << "ClampColorToOpacity: " << this->ClampColorToOpacity << "\n";
  os << indent << "WholeVolume: " << this->Internal->whole.GetPointer() << "\n";
  os << indent << "FieldOrigin: " << this->FieldOrigin[0] << " " << this->FieldOrigin[1] << " "
     << this->FieldOrigin[2] << "\n";
  os << indent << "LightCutFaces: " << this->LightCutFaces << "\n";
  os << indent << "AutoAdjustSampleDistances: " << this->AutoAdjustSampleDistances << "\n";
  os << indent << "LockSampleDistanceToInputSpacing: " << this->LockSampleDistanceToInputSpacing << "\n";
  os << indent << "UseJittering: " << this->UseJittering << "\n";
  os << indent << "MaskInput: " << this->Internal->mask.Get() << "\n";
  os << indent << "LastPrecomputeSeconds: " << this->LastPrecomputeSeconds << "\n";
  os << indent << "FieldMemoryBytes: " << this->FieldMemoryBytes << "\n";
  os << indent << "PrecomputeCount: " << this->PrecomputeCount << "\n";
  os << indent << "KeyLights: " << this->KeyLights << "\n";
  os << indent << "TransmittedReading: "
     << shadowless::transmittedReadingName(static_cast<shadowless::TransmittedReading>(this->TransmittedReading))
     << "\n";
  os << indent << "ShadowComputeCount: " << this->ShadowComputeCount << "\n";
  os << indent << "LastShadowSeconds: " << this->LastShadowSeconds << "\n";
}

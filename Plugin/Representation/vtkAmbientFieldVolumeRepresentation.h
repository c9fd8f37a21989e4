/**
 * @class   vtkAmbientFieldVolumeRepresentation
 * @brief   ParaView's "Shadowless Volume": image data volume-rendered with a precomputed
 *          ambient light field
 *
 * vtkAmbientFieldVolumeRepresentation is vtkImageVolumeRepresentation (ParaView's Volume
 * representation of image data) with vtkAmbientFieldVolumeMapper in place of ParaView's
 * volume mapper. Everything the Volume representation shares through the server-manager
 * XML keeps working: the colour map (LookupTable), the opacity map
 * (ScalarOpacityFunction), ScalarOpacityUnitDistance, the coloured array, point or cell
 * data, the actor transform. The mapper's own properties are forwarded one-to-one by
 * setters named as the mapper's (SetNumberOfLights() calls
 * vtkAmbientFieldVolumeMapper::SetNumberOfLights(), and so on).
 *
 * The field precompute runs in the view's render-request pass
 * (ProcessViewRequest(REQUEST_RENDER)), before the draw, and its progress is reported as
 * this algorithm's progress, which ParaView's progress handler shows in the progress bar.
 * It runs only when something the field depends on changed (see
 * vtkAmbientFieldVolumeMapper::FieldNeedsUpdate()): colour-map edits, camera moves and the
 * fusion weights never recompute it; opacity edits do.
 *
 * In parallel runs (pvbatch or pvserver under MPI) each rank holds a piece of the volume;
 * the ranks exchange the pieces of the rendered array over ParaView's controller
 * (vtkMultiProcessController) and every rank computes the field of the whole volume,
 * keeping the part its piece renders with, so each piece is lit as in one process
 * (docs/distributed.md).
 *
 * @warning The precompute is synchronous: the process that holds the data (the builtin
 * server of the GUI, pvserver, each pvbatch rank) is busy until it finishes.
 * The view's lights (the Light Inspector's light kit and headlight) reach the mapper
 * through the renderer; with KeyLights on they light the volume, and the Volume
 * representation's Shade, Ambient, Diffuse, Specular and SpecularPower (set on the shared
 * vtkVolumeProperty) shape them. The properties of the Volume representation that only
 * ParaView's mappers understand (VolumeRenderingMode, GlobalIlluminationReach,
 * VolumetricScatteringBlending, 2D transfer functions, cropping) have no effect here; a blend mode other than composite
 * is reported as an error and draws nothing.
 */
#ifndef vtkAmbientFieldVolumeRepresentation_h
#define vtkAmbientFieldVolumeRepresentation_h

#include "shadowlessParaViewRepresentationModule.h" // for export macro
#include "vtkImageVolumeRepresentation.h"
#include "vtkSmartPointer.h" // for vtkSmartPointer

#include <vector> // for std::vector

class vtkAmbientFieldVolumeMapper;
class vtkImageData;
class vtkOpenGLAmbientFieldVolumeMapper;
class vtkPVView;

class SHADOWLESSPARAVIEWREPRESENTATION_EXPORT vtkAmbientFieldVolumeRepresentation
  : public vtkImageVolumeRepresentation
{
public:
  static vtkAmbientFieldVolumeRepresentation* New();
  vtkTypeMacro(vtkAmbientFieldVolumeRepresentation, vtkImageVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * Runs the field precompute, when needed, in the REQUEST_RENDER pass (see the class
   * description); the other passes are the superclass's.
   */
  int ProcessViewRequest(vtkInformationRequestKey* request_type, vtkInformation* inInfo,
    vtkInformation* outInfo) override;

  /**
   * The mapper this representation renders with.
   */
  vtkAmbientFieldVolumeMapper* GetAmbientFieldMapper();

  ///@{
  /**
   * Forwarded to vtkAmbientFieldVolumeMapper (same names, same clamps and defaults; see
   * its documentation and Rendering/Core/shadowless/Limits.h).
   */
  void SetNumberOfLights(int value);
  int GetNumberOfLights();
  void SetLightSet(int value);
  int GetLightSet();
  void SetDiscRadiusScale(double value);
  double GetDiscRadiusScale();
  void SetF0(double value);
  double GetF0();
  void SetEpsilon(double value);
  double GetEpsilon();
  void SetSpawnEpsilon(double value);
  double GetSpawnEpsilon();
  void SetReflectionGenerations(int value);
  int GetReflectionGenerations();
  void SetFieldResolutionScale(double value);
  double GetFieldResolutionScale();
  void SetFieldPrecision(int value);
  int GetFieldPrecision();
  void SetFieldSampling(int value);
  int GetFieldSampling();
  void SetAmbientInterpolation(int value);
  int GetAmbientInterpolation();
  void SetDim1(double value);
  double GetDim1();
  void SetDim2(double value);
  double GetDim2();
  void SetExposure(double value);
  double GetExposure();
  void SetQualityPreset(int value);
  int GetQualityPreset();
  void SetSampleDistance(double value);
  double GetSampleDistance();
  void SetEarlyTerminationThreshold(double value);
  double GetEarlyTerminationThreshold();
  void SetLightCutFaces(int value);
  int GetLightCutFaces();
  void SetShadingMode(int value);
  int GetShadingMode();
  void SetRenderBackend(int value);
  int GetRenderBackend();
  void SetNumberOfThreads(int value);
  int GetNumberOfThreads();
  void SetMemoryLimitGiB(double value);
  double GetMemoryLimitGiB();
  void SetMaxFieldError(double value);
  double GetMaxFieldError();
  void SetKeyLights(int value);
  int GetKeyLights();
  void SetTransmittedReading(int value);
  int GetTransmittedReading();
  ///@}

  ///@{
  /**
   * Compute the field on a worker thread in views with an interactor (the GUI's), so the
   * GUI stays usable during a precompute: the view redraws with the previous field until
   * the new one arrives, then once more. On by default here (off by default on the
   * mapper); views without an interactor (pvpython, pvbatch, servers) always compute
   * synchronously, so scripts never capture an unfinished image.
   */
  void SetAsynchronousPrecompute(int value);
  int GetAsynchronousPrecompute();
  ///@}

  ///@{
  /**
   * With AsynchronousPrecompute: a coarse field first after a change that needs a new
   * one, then the requested field (vtkAmbientFieldVolumeMapper::SetProgressiveRefinement;
   * on by default).
   */
  void SetProgressiveRefinement(int value);
  int GetProgressiveRefinement();
  ///@}

  ///@{
  /**
   * Read-only, from the mapper: how many precomputes it has run, the wall time of the
   * last one in seconds, and the bytes of the stored field.
   */
  int GetPrecomputeCount();
  double GetLastPrecomputeSeconds();
  vtkIdType GetFieldMemoryBytes();
  ///@}

  /**
   * Parallel runs: wall time of the last gathering of the whole volume on this rank
   * (0 before any, and in one process).
   */
  double GetLastGatherSeconds();

protected:
  vtkAmbientFieldVolumeRepresentation();
  ~vtkAmbientFieldVolumeRepresentation() override;

  void UpdateMapperParameters() override;

  /**
   * Brings the mapper's field up to date on a process that holds a non-empty image
   * (ranks without data render only the outline); errors are reported by the mapper.
   */
  void PrepareField(vtkPVView* view);

  /**
   * Parallel runs, on every rank together: when any rank's piece (the image, its rendered
   * array or their MTime) changed, gathers the pieces of the rendered array over the
   * global vtkMultiProcessController into the whole extent (the pipeline's WHOLE_EXTENT)
   * and gives the result to the mapper (vtkAmbientFieldVolumeMapper::SetWholeVolume),
   * so that every rank computes the field of the whole volume. `piece` is nullptr on a
   * rank without data. Returns false, with the error reported, when the pieces cannot be
   * assembled (the mapper then lights the piece alone).
   */
  bool UpdateWholeVolume(vtkImageData* piece);

  vtkSmartPointer<vtkOpenGLAmbientFieldVolumeMapper> Mapper;
  /// The image the mapper renders: kept while re-delivered pieces hold the same data.
  vtkSmartPointer<vtkImageData> StableInput;
  /// Parallel runs: the whole volume gathered from the pieces, and what was gathered.
  vtkSmartPointer<vtkImageData> WholeVolume;
  const void* GatheredPiece = nullptr;
  const void* GatheredArray = nullptr;
  vtkMTimeType GatheredTime = 0;
  bool GatherFailed = false;
  double GatherSeconds = 0.0;

private:
  vtkAmbientFieldVolumeRepresentation(const vtkAmbientFieldVolumeRepresentation&) = delete;
  void operator=(const vtkAmbientFieldVolumeRepresentation&) = delete;

  void OnMapperEvent(vtkObject* caller, unsigned long event, void* data);
  bool InPrepare = false;              // in PrepareForRender(): a synchronous precompute
  bool AsyncPrecomputeRunning = false; // an asynchronous one was started and has not ended
  int LoggedPrecomputeCount = 0;       // the mapper's count at the last precompute's end
  std::vector<unsigned long> ObserverTags;
};

#endif

/**
 * @class   vtkAmbientFieldVolumeMapper
 * @brief   volume mapper with a precomputed low-frequency ambient light field
 *
 * vtkAmbientFieldVolumeMapper renders vtkImageData like vtkGPUVolumeRayCastMapper in
 * composite mode, lit by an ambient light field that is precomputed from many disc
 * lights arranged on a sphere around the volume (the "shadowless surgical lamp" of
 * Yuan et al., PLoS ONE 19(10) e0312339, 2024) and fused, per sample, with the light
 * transmitted from the camera:
 *
 *   C = c(s) * (Dim1 * A(p) + Dim2 * (1 - alpha_accumulated))
 *
 * The field is computed on the CPU (all cores) whenever something it depends on changes
 * (progress through vtkCommand::ProgressEvent; SetAbortExecute(1) from an observer
 * cancels it, and the render then draws nothing; an aborted or failed precompute is not
 * restarted for the same state, only once something it depends on changes):
 * the input data or scalar array, the scalar opacity transfer function, its unit
 * distance, the light count, light set, disc radius, F0, epsilons, reflection
 * generations, field resolution scale or precision. Camera moves, colour-only transfer
 * function edits, Dim1/Dim2, the sample distance, the shading mode and the window size
 * never recompute it (see FieldNeedsUpdate()).
 *
 * With AsynchronousPrecompute on and an interactor attached to the render window, the
 * precompute runs on a worker thread instead, so an interactive application stays
 * usable: renders meanwhile use the previous field of the same data (stale ambient light)
 * or, before the first one, no ambient term; a repeating interactor timer polls the
 * worker, reports its progress and calls the interactor's Render() when the field is
 * ready. A newer change cancels a running precompute (the latest wins).
 *
 * New() returns the OpenGL implementation (vtkOpenGLAmbientFieldVolumeMapper) once the
 * Shadowless::RenderingVolumeOpenGL2 module is loaded (C++: link it and call
 * vtk_module_autoinit; Python: `import shadowless`).
 *
 * It reads what VTK users set: the vtkVolumeProperty's colour and scalar opacity
 * transfer functions, ScalarOpacityUnitDistance and InterpolationType; the mapper's
 * scalar mode and array selection; the vtkVolume's matrix; the image's origin, spacing
 * and direction; the mapper's clipping planes (up to 6). Cropping is not supported.
 *
 * @warning Only single-component scalars and the composite blend mode are supported;
 * other blend modes report an error and render nothing.
 */
#ifndef vtkAmbientFieldVolumeMapper_h
#define vtkAmbientFieldVolumeMapper_h

#include "shadowlessRenderingVolumeModule.h" // for export macro
#include "vtkVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class vtkRenderWindowInteractor;
class vtkDataArray;
class vtkImageData;
class vtkRenderer;
class vtkVolume;

class SHADOWLESSRENDERINGVOLUME_EXPORT vtkAmbientFieldVolumeMapper : public vtkVolumeMapper
{
public:
  static vtkAmbientFieldVolumeMapper* New();
  vtkTypeMacro(vtkAmbientFieldVolumeMapper, vtkVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum LightSets
  {
    ANTIPODAL = 0, ///< N/2 relaxed points plus their antipodes (every hemisphere holds N/2)
    FIBONACCI = 1  ///< the Fibonacci sphere
  };
  enum FieldPrecisions
  {
    FLOAT32 = 0,
    FLOAT16 = 1
  };
  enum AmbientInterpolations
  {
    INVERSE_DISTANCE = 0, ///< Eq 13: inverse-distance weights, zero neighbours excluded
    MASKED_TRILINEAR = 1, ///< trilinear over the non-zero neighbours, renormalised
    TRILINEAR = 2         ///< plain trilinear (darkens surfaces; for comparison)
  };
  enum ShadingModes
  {
    FUSION = 0,           ///< Dim1 * ambient + Dim2 * transmitted (Eq 15)
    AMBIENT_ONLY = 1,     ///< Dim2 treated as 0
    TRANSMITTED_ONLY = 2, ///< Dim1 treated as 0 (no field needed)
    PLAIN_DVR = 3         ///< emission-absorption, as vtkGPUVolumeRayCastMapper unshaded
  };
  enum RenderBackends
  {
    GPU = 0, ///< the fusion shader (OpenGL)
    CPU = 1  ///< the core's CPU reference ray caster, drawn as an image
  };
  enum QualityPresets
  {
    INTERACTIVE = 0, ///< a cheap field (fewest lights, coarsest grid) for fast precomputes
    BALANCED = 1,    ///< the defaults
    HIGH = 2         ///< the field closest to the reference, at the highest cost
  };

  ///@{
  /**
   * Quality preset: INTERACTIVE, BALANCED (default: the defaults) or HIGH. Selecting one
   * sets NumberOfLights, FieldResolutionScale, FieldPrecision, AmbientInterpolation and
   * SampleDistance to the preset's values (shadowless::qualityPresets(), Limits.h; their
   * measured error and cost are in docs/tradeoff.md) through their setters, so the field
   * is recomputed only if one of those changes. Precedence: a preset applies its values
   * when it is selected, and any of those properties set afterwards wins (as with
   * vtkVolumeProperty); GetQualityPreset() returns the preset last selected, whether or
   * not a property was changed since. Selecting the preset already selected re-applies it.
   */
  virtual void SetQualityPreset(int);
  vtkGetMacro(QualityPreset, int);
  void SetQualityPresetToInteractive() { this->SetQualityPreset(INTERACTIVE); }
  void SetQualityPresetToBalanced() { this->SetQualityPreset(BALANCED); }
  void SetQualityPresetToHigh() { this->SetQualityPreset(HIGH); }
  ///@}

  ///@{
  /**
   * Number of disc lights on the sphere, 1 to 4096 (default 72). Invalidates the field.
   */
  virtual void SetNumberOfLights(int);
  vtkGetMacro(NumberOfLights, int);
  static int GetNumberOfLightsMinValue();
  static int GetNumberOfLightsMaxValue();
  ///@}

  ///@{
  /**
   * Placement of the light directions: ANTIPODAL (default) or FIBONACCI. Invalidates the field.
   */
  virtual void SetLightSet(int);
  vtkGetMacro(LightSet, int);
  void SetLightSetToAntipodal() { this->SetLightSet(ANTIPODAL); }
  void SetLightSetToFibonacci() { this->SetLightSet(FIBONACCI); }
  ///@}

  ///@{
  /**
   * Disc radius relative to the radius of the volume's bounding sphere, 0.01 to 4
   * (default 1.001). Below 1 the rim of the volume is left unlit by some lights, as in
   * the paper's Figs 5 and 9. Invalidates the field.
   */
  virtual void SetDiscRadiusScale(double);
  vtkGetMacro(DiscRadiusScale, double);
  static double GetDiscRadiusScaleMinValue();
  static double GetDiscRadiusScaleMaxValue();
  ///@}

  ///@{
  /**
   * Schlick reflectance at normal incidence for the reflected rays of the precompute,
   * 0 to 1 (default 0: no reflection pass). Invalidates the field.
   */
  virtual void SetF0(double);
  vtkGetMacro(F0, double);
  static double GetF0MinValue();
  static double GetF0MaxValue();
  ///@}

  ///@{
  /**
   * Intensity below which a reflected ray stops, 1e-6 to 0.5 (default 1e-3).
   * Invalidates the field when F0 > 0.
   */
  virtual void SetEpsilon(double);
  vtkGetMacro(Epsilon, double);
  static double GetEpsilonMinValue();
  static double GetEpsilonMaxValue();
  ///@}

  ///@{
  /**
   * Reflected intensity below which no secondary ray is spawned, 1e-6 to 0.5
   * (default 1e-2). Invalidates the field when F0 > 0.
   */
  virtual void SetSpawnEpsilon(double);
  vtkGetMacro(SpawnEpsilon, double);
  static double GetSpawnEpsilonMinValue();
  static double GetSpawnEpsilonMaxValue();
  ///@}

  ///@{
  /**
   * Generations of reflected rays, 1 to 4 (default 1). Invalidates the field when F0 > 0.
   */
  virtual void SetReflectionGenerations(int);
  vtkGetMacro(ReflectionGenerations, int);
  static int GetReflectionGenerationsMinValue();
  static int GetReflectionGenerationsMaxValue();
  ///@}

  ///@{
  /**
   * Resolution of the field relative to the grid of the paper's Eq 7 (isotropic cells of
   * the in-plane pixel spacing): 1 (default), 0.5 or 0.25; other values snap to the
   * nearest of these. 0.5 computes 4 to 6 times faster in 8 times less memory, at a
   * measured loss of 9 to 16 dB PSNR at opaque surfaces (docs/tradeoff.md). Invalidates
   * the field.
   */
  virtual void SetFieldResolutionScale(double);
  vtkGetMacro(FieldResolutionScale, double);
  static double GetFieldResolutionScaleMinValue();
  static double GetFieldResolutionScaleMaxValue();
  ///@}

  ///@{
  /**
   * Storage of the field: FLOAT32 (default) or FLOAT16 (half the memory). Invalidates the field.
   */
  virtual void SetFieldPrecision(int);
  vtkGetMacro(FieldPrecision, int);
  void SetFieldPrecisionToFloat32() { this->SetFieldPrecision(FLOAT32); }
  void SetFieldPrecisionToFloat16() { this->SetFieldPrecision(FLOAT16); }
  ///@}

  ///@{
  /**
   * Interpolation of the field at a sample: MASKED_TRILINEAR (default), INVERSE_DISTANCE
   * (the paper's Eq 13) or TRILINEAR. Does not invalidate the field.
   */
  virtual void SetAmbientInterpolation(int);
  vtkGetMacro(AmbientInterpolation, int);
  ///@}

  ///@{
  /**
   * Fusion weights of Eq 15: Dim1 for the ambient field, Dim2 for the light transmitted
   * from the camera, each 0 to 8 (defaults 0.6 and 0.4). Do not invalidate the field.
   */
  virtual void SetDim1(double);
  vtkGetMacro(Dim1, double);
  virtual void SetDim2(double);
  vtkGetMacro(Dim2, double);
  static double GetDim1MinValue();
  static double GetDim1MaxValue();
  static double GetDim2MinValue();
  static double GetDim2MaxValue();
  ///@}

  ///@{
  /**
   * Exposure, 0 to 16 (default 1.5, shadowless::limits::ExposureDefault): one scale on the lit
   * colour of each pixel before it is composited over the background, so that opacity
   * and the background stay as they are. It brightens the fusion, whose opaque surfaces
   * are about half as bright as plain DVR of the same transfer function
   * (docs/tradeoff.md measures it); PLAIN_DVR is not scaled. Does not invalidate the field.
   */
  virtual void SetExposure(double);
  vtkGetMacro(Exposure, double);
  static double GetExposureMinValue();
  static double GetExposureMaxValue();
  ///@}

  ///@{
  /**
   * Distance between samples along a ray in dataset units, 0 to 1000; 0 (default)
   * chooses half the smallest in-plane spacing, at most a quarter of the volume's
   * thinnest extent (shadowless::resolveSampleDistance). Does not invalidate the field.
   */
  virtual void SetSampleDistance(double);
  vtkGetMacro(SampleDistance, double);
  static double GetSampleDistanceMinValue();
  static double GetSampleDistanceMaxValue();
  ///@}

  ///@{
  /**
   * Accumulated opacity at which a ray stops, 0.5 to 1 (default 1 - 1/255, as VTK).
   */
  virtual void SetEarlyTerminationThreshold(double);
  vtkGetMacro(EarlyTerminationThreshold, double);
  static double GetEarlyTerminationThresholdMinValue();
  static double GetEarlyTerminationThresholdMaxValue();
  ///@}

  ///@{
  /**
   * FUSION (default), AMBIENT_ONLY, TRANSMITTED_ONLY or PLAIN_DVR.
   */
  virtual void SetShadingMode(int);
  vtkGetMacro(ShadingMode, int);
  ///@}

  ///@{
  /**
   * GPU (default): the fusion shader; CPU: the core's reference ray caster, for comparison.
   */
  virtual void SetRenderBackend(int);
  vtkGetMacro(RenderBackend, int);
  void SetRenderBackendToGPU() { this->SetRenderBackend(GPU); }
  void SetRenderBackendToCPU() { this->SetRenderBackend(CPU); }
  ///@}

  ///@{
  /**
   * Threads for the precompute and the CPU backend; 0 (default) uses every core.
   */
  vtkSetClampMacro(NumberOfThreads, int, 0, 256);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /**
   * Memory one precompute may take, in GiB, 0 to 16384 (shadowless/Limits.h). 0 (default)
   * chooses min(8 GiB, half the memory available when the precompute starts),
   * shadowless::automaticMemoryLimitBytes(). A field whose estimated need is over the
   * limit is not computed: the render draws nothing and GetLastErrorText() says how to
   * fit (a lower FieldResolutionScale or a higher limit). Does not invalidate the field
   * (it decides whether a precompute may run, not what it computes); a change retries a
   * precompute that failed or was cancelled.
   */
  virtual void SetMemoryLimitGiB(double);
  vtkGetMacro(MemoryLimitGiB, double);
  static double GetMemoryLimitGiBMinValue();
  static double GetMemoryLimitGiBMaxValue();
  ///@}

  ///@{
  /**
   * Run the precompute on a worker thread (default off). It is asynchronous only when an
   * interactor is known (the render window's, noted by Render(), or one given with
   * SetPrecomputeInteractor()): its event loop's timers poll the worker and re-render.
   * Without one the precompute stays synchronous, so the first image after a change is
   * the finished one. Turn it on only where that interactor's event loop runs. With
   * NumberOfThreads 0 an asynchronous precompute uses all cores but one.
   */
  vtkSetMacro(AsynchronousPrecompute, vtkTypeBool);
  vtkGetMacro(AsynchronousPrecompute, vtkTypeBool);
  vtkBooleanMacro(AsynchronousPrecompute, vtkTypeBool);
  ///@}

  /**
   * The interactor whose timers poll an asynchronous precompute and whose Render() is
   * called when it finishes; its event loop must be running (Start(), or a GUI toolkit's
   * loop). By default Render() takes the render window's interactor; once this is called
   * (nullptr included: always synchronous) the given one is used instead. ParaView's
   * representation passes the GUI's Qt interactor and nullptr in pvpython and pvbatch,
   * whose interactors run no loop. Held weakly.
   */
  void SetPrecomputeInteractor(vtkRenderWindowInteractor* interactor);

  /**
   * Whether an asynchronous precompute is running (or has finished and not yet been
   * taken by PollPrecompute() or a render).
   */
  bool IsPrecomputePending();

  /**
   * Fraction done of the pending precompute, 1 when none is pending.
   */
  double GetPrecomputeProgress();

  /**
   * If the pending precompute has finished, take its field (the next render uses it)
   * and return true. Call from the thread that renders. The interactor timer calls it.
   */
  bool PollPrecompute();

  /**
   * Block until the pending precompute (if any) has finished and take its field.
   * Returns false when it failed or was cancelled (see GetLastErrorText()).
   */
  bool WaitForPrecompute();

  /**
   * Cancel the pending precompute (if any) and wait for its worker to stop.
   */
  void CancelPrecompute();

  ///@{
  /**
   * Read-only: wall time of the last precompute, bytes of the stored field, how many
   * precomputes this mapper has run (tests use it to prove what does not recompute).
   */
  vtkGetMacro(LastPrecomputeSeconds, double);
  vtkGetMacro(FieldMemoryBytes, vtkIdType);
  vtkGetMacro(PrecomputeCount, int);
  ///@}

  /**
   * Cells per axis of the current field (the Eq 7 grid times FieldResolutionScale);
   * 0 0 0 before the first precompute.
   */
  vtkGetVector3Macro(FieldDimensions, int);
  /// Cell size per axis of the current field, dataset units.
  vtkGetVector3Macro(FieldSpacing, double);

  /**
   * Whether the field must be recomputed for this volume as it is now: its property's
   * opacity, the input data and the mapper's parameters are read afresh, so an edit made
   * since the last render counts. The field depends on the values of the parameters whose
   * entry of shadowless::parameterSpecs() or shadowless::enumSpecs() says
   * invalidatesField (one with an enabledBy entry only while that parameter is > 0), the
   * input image and scalar array (identity and MTime) and the opacity table. An input
   * that cannot be rendered reports its error and counts as out of date.
   */
  bool FieldNeedsUpdate(vtkVolume* vol);

  /**
   * Compute the field for this volume as it is now if it is out of date (Render() does
   * the same), so a caller can precompute ahead of a render. Returns false and reports an
   * error when the input cannot be rendered or the precompute fails.
   */
  bool UpdateField(vtkVolume* vol);

  /**
   * Do what Render() does before it draws, and draw nothing: validate the input, refresh
   * the transfer-function tables and, when the shading mode reads the field, recompute it
   * if it is out of date. The Render() that follows finds everything current and only
   * draws. Lets a host run the precompute outside the OpenGL draw, where its progress can
   * be reported (ParaView's "Shadowless Volume" representation calls it in its
   * render-request pass). Returns false, with the error reported and kept in
   * GetLastErrorText(), when the input cannot be rendered.
   */
  bool PrepareForRender(vtkVolume* vol);

  /**
   * Render with the CPU reference into a float RGBA buffer (premultiplied over the
   * renderer's background colour, rows bottom to top) of the renderer's size.
   * Returns false on error. Used by the CPU backend and by tests.
   */
  bool RenderCPU(vtkRenderer* ren, vtkVolume* vol, float* rgba, int width, int height,
    const float* depth = nullptr);

  /**
   * The last error message (empty when the last render succeeded).
   */
  const char* GetLastErrorText();

  ///@{
  /**
   * The input's bounds, widened on every axis that has a single point to the slab one
   * spacing thick that the ray caster renders there (VolumeView::pointBox). Without it a
   * 1-point-thick volume has flat bounds: the renderer's clipping range squeezes onto
   * that plane and its culler drops the volume, so nothing is drawn.
   */
  using Superclass::GetBounds;
  double* GetBounds() VTK_SIZEHINT(6) override;
  ///@}

protected:
  vtkAmbientFieldVolumeMapper();
  ~vtkAmbientFieldVolumeMapper() override;

  /// What the OpenGL implementation needs to draw, filled by PrepareInput(). Pointers
  /// stay valid until the next PrepareInput(), FieldNeedsUpdate() or UpdateField() call.
  struct PreparedView
  {
    int Dims[3];
    double Origin[3], Spacing[3];
    double DataToWorld[16];      ///< row-major: unrotated dataset coordinates -> world
    const float* Scalars;        ///< raw values as float, x fastest
    unsigned long ScalarsVersion; ///< changes whenever Scalars change
    double ScalarRange[2];        ///< the TF tables' range
    int TableWidth;
    const float* StepOpacity;     ///< W entries, corrected for SampleDistance
    const float* Color;           ///< 3 W entries
    unsigned long TableVersion;   ///< changes whenever the tables change
    bool LinearInterpolation;
    bool UsesField;
    int FieldDims[3];
    double FieldOrigin[3], FieldSpacing[3]; ///< grid min corner and cell size
    const float* Field;           ///< float32 values; nullptr when !UsesField
    unsigned long FieldVersion;   ///< changes whenever the field changes
    double SampleDistance;        ///< resolved (automatic mode applied)
    int NumberOfClipPlanes;       ///< up to shadowless::MaxClipPlanes (6)
    double ClipPlanes[6][4];      ///< dataset coordinates: keep a x + b y + c z + d >= 0
    int BlockSize;                ///< empty-space skipping: points per block edge
    int BlockDims[3];
    const unsigned char* Occupancy; ///< 1 where a block can have non-zero opacity
    unsigned long OccupancyVersion;
  };
  /// Validates the input and the volume property, builds the TF tables and, when the
  /// shading needs it, the field. Returns false (error reported) when nothing can render.
  bool PrepareInput(vtkVolume* vol, PreparedView& view);
  void SetLastError(const std::string& text);
  /// Render() calls it first: notes the window's interactor and, when a precompute is
  /// pending, makes sure a timer polls it.
  void WatchPrecompute(vtkRenderer* ren);

  int NumberOfLights;
  int LightSet;
  double DiscRadiusScale;
  double F0;
  double Epsilon;
  double SpawnEpsilon;
  int ReflectionGenerations;
  double FieldResolutionScale;
  int FieldPrecision;
  int AmbientInterpolation;
  double Dim1;
  double Dim2;
  double Exposure;
  int QualityPreset;
  double SampleDistance;
  double EarlyTerminationThreshold;
  int ShadingMode;
  int RenderBackend;
  int NumberOfThreads;
  vtkTypeBool AsynchronousPrecompute;
  double MemoryLimitGiB;
  double LastPrecomputeSeconds;
  vtkIdType FieldMemoryBytes;
  int PrecomputeCount;
  int FieldDimensions[3];
  double FieldSpacing[3];

private:
  vtkAmbientFieldVolumeMapper(const vtkAmbientFieldVolumeMapper&) = delete;
  void operator=(const vtkAmbientFieldVolumeMapper&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Internal;
  struct ScalarInput; // the input image, its scalar array and the grid of its values
  struct FieldKey;    // everything the field depends on

  // The steps of PrepareInput(), in order. Those returning bool report the error and
  // return false when the input cannot be rendered.
  bool ValidateInput(vtkVolume* vol, ScalarInput& input);
  bool SelectScalars(vtkImageData* image, ScalarInput& input);
  bool ConvertScalars(const ScalarInput& input);
  bool UpdateTables(vtkVolume* vol, vtkDataArray* scalars);
  /// ValidateInput() to UpdateTables(): everything the field is computed from, current.
  bool PrepareFieldInputs(vtkVolume* vol, ScalarInput& input);
  /// The field of the current inputs: kept, computed now, or started on a worker.
  bool RefreshField();
  void DescribeView(vtkVolume* vol, bool usesField, PreparedView& out);
  void DirectionMatrix(vtkVolume* vol, vtkImageData* image, PreparedView& out);
  void ClipPlanesInData(PreparedView& out);
  void UpdateOccupancy(PreparedView& out);

  /// The key of the inputs PrepareFieldInputs() made current.
  FieldKey CurrentFieldKey();
  /// RefreshField()'s two ways to a new field: on this thread, or on a worker thread.
  bool ComputeFieldNow(const FieldKey& key);
  void StartPrecomputeJob(const FieldKey& key);
  void OnPrecomputeTimer(vtkObject* caller, unsigned long event, void* data);
  void StopPrecomputeTimer();
  /// Takes the field now in the internals' `field` as the current one (both paths).
  void StoreComputedField();
};

#endif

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
 * and, with KeyLights on, with the renderer's vtkLights, each casting a shadow
 * (SetKeyLights(); shadowless/KeyLights.h).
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
 * and direction; the mapper's clipping planes (up to 6) and cropping (Cropping,
 * CroppingRegionPlanes, CroppingRegionFlags, as vtkGPUVolumeRayCastMapper draws them).
 * With LightCutFaces on (the default) what the planes and the cropping remove is empty to
 * the precompute too, so a cut face is lit as if the data beyond it were removed.
 *
 * The blend modes MAXIMUM_INTENSITY_BLEND, MINIMUM_INTENSITY_BLEND, AVERAGE_INTENSITY_BLEND
 * and ADDITIVE_BLEND are drawn by VTK's own GPU ray caster (see DelegatesBlendMode()).
 *
 * @warning Only single-component scalars are supported; ISOSURFACE_BLEND and SLICE_BLEND
 * report an error and render nothing.
 */
#ifndef vtkAmbientFieldVolumeMapper_h
#define vtkAmbientFieldVolumeMapper_h

#include "shadowlessRenderingVolumeModule.h" // for export macro
#include "vtkVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

namespace shadowless
{
struct KeyLightFrame;
struct AmbientFieldParams;
struct VolumeView;
class TransferTable;
}
class vtkRenderWindowInteractor;
class vtkDataArray;
class vtkImageData;
class vtkRenderer;
class vtkVolume;
namespace shadowless
{
struct CropRegion;
}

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
  enum FieldSamplings
  {
    SLAB_ENTRY = 0,      ///< the light entering a cell's slab (the rule before the surface bias was measured)
    ENTRY_EXIT_MEAN = 1, ///< the mean of the light entering and leaving it
    CELL_CENTRE = 2,     ///< the light at the cell centre
    SLAB_MEAN = 3,       ///< the light averaged over the slab's path
    VISIBLE_DEPTH = 4    ///< weighted as a viewer along the sweep axis sees the slab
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
  enum TransmittedReadings
  {
    HEADLIGHT = 0, ///< 1 - A: Eq 14 as the paper reads it (no shape cue)
    SCHLICK = 1,   ///< (1 - A)(1 - g (1 - |n.v|)^5): Schlick at F0 = 0 on the scalar gradient
    LAMBERT = 2    ///< (1 - A)|n.v|: a Lambert headlight on the scalar gradient
  };

  enum FieldStages
  {
    NO_FIELD = 0,       ///< the frame read no field (none yet, or the shading needs none)
    PREVIOUS_FIELD = 1, ///< the previous field of the same data and grid, while a new one is computed
    COARSE_FIELD = 2,   ///< the coarse stage of the field for this state (ProgressiveRefinement)
    REQUESTED_FIELD = 3 ///< the field for this state, as the synchronous path computes it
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
   * Error budget: the largest relative error of the field at the visible points to accept,
   * 0 to 1 (0.01 = 1%; default 0, off). Above 0 every precompute uses the cheapest light
   * count, field scale and precision that the error model fitted on the trade study
   * predicts to meet it for the current volume and transfer function
   * (shadowless::chooseFieldSetting, docs/tradeoff.md "The error budget"), in place of
   * NumberOfLights, FieldResolutionScale and FieldPrecision, whatever set those (the
   * quality preset or the properties); the properties keep their values and apply again
   * at 0. When no setting is predicted to meet it the most accurate one is used with a
   * warning. GetLastPredictedFieldError() and GetLastBudget*() report the choice.
   * Invalidates the field.
   */
  virtual void SetMaxFieldError(double);
  vtkGetMacro(MaxFieldError, double);
  static double GetMaxFieldErrorMinValue();
  static double GetMaxFieldErrorMaxValue();
  ///@}

  ///@{
  /**
   * Read-only, after a precompute with MaxFieldError > 0 (else -1, 0, 0, -1): the error
   * model's prediction for the setting the budget chose, and that setting.
   */
  vtkGetMacro(LastPredictedFieldError, double);
  vtkGetMacro(LastBudgetNumberOfLights, int);
  vtkGetMacro(LastBudgetFieldResolutionScale, double);
  vtkGetMacro(LastBudgetFieldPrecision, int);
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
   * What a field cell records of each light's path through it (default: the core's,
   * shadowless::AmbientFieldParams::sampling): SLAB_ENTRY the light entering the cell's
   * slab (1.4x too bright at opaque surfaces whose penetration depth is below a field
   * cell, docs/core.md "The surface bias"); ENTRY_EXIT_MEAN the mean of the light
   * entering and leaving it, which the viewer's samples there read to within a few
   * percent; CELL_CENTRE,
   * SLAB_MEAN and VISIBLE_DEPTH, the alternatives that section measures. Invalidates the
   * field.
   */
  virtual void SetFieldSampling(int);
  vtkGetMacro(FieldSampling, int);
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
   * Key lights (default off, shadowless::limits::KeyLightsDefault): the renderer's
   * switched-on vtkLights light the volume too, each with its colour times its intensity
   * and a shadow: C = c (Dim1 A + sum_l col_l T_l s_l + Dim2 (1 - A) r) + specular
   * (shadowless/KeyLights.h). A headlight's shadow is the ray's own transmittance (free);
   * every other light's is a transmittance volume on the field's grid, swept like the
   * field for one direction (positional lights count as directional, from the volume's
   * centre towards their position). It is recomputed only when the light's direction
   * relative to the volume, the opacity transfer function or the data change: scene
   * lights never on camera moves, camera lights (vtkLightKit's) on every camera move, on
   * a grid twice as coarse as the field's (at most FieldResolutionScale 0.25) so that the
   * sweep costs an eighth (GetLastShadowSeconds(); docs/core.md, "Key lights"). At most
   * shadowless::limits::KeyLightsMax lights are used (a warning names the rest). With
   * the volume property's Shade on, they shade with two-sided Blinn-Phong on the scalar
   * gradient (its Ambient, Diffuse, Specular and SpecularPower), else isotropically; Shade
   * has no other effect. Does not invalidate the field.
   */
  vtkSetMacro(KeyLights, vtkTypeBool);
  vtkGetMacro(KeyLights, vtkTypeBool);
  vtkBooleanMacro(KeyLights, vtkTypeBool);
  ///@}

  ///@{
  /**
   * The reading of the transmitted term Dim2 (1 - A) r: HEADLIGHT (default, r = 1),
   * SCHLICK (r = 1 - g (1 - |n.v|)^5, g the reflection pass's interface weight) or LAMBERT
   * (r = |n.v|), n the scalar gradient (docs/core.md, "The transmitted term"). Does not
   * invalidate the field.
   */
  virtual void SetTransmittedReading(int);
  vtkGetMacro(TransmittedReading, int);
  void SetTransmittedReadingToHeadlight() { this->SetTransmittedReading(HEADLIGHT); }
  void SetTransmittedReadingToSchlick() { this->SetTransmittedReading(SCHLICK); }
  void SetTransmittedReadingToLambert() { this->SetTransmittedReading(LAMBERT); }
  ///@}

  ///@{
  /**
   * Read-only: shadow volumes swept so far (tests use it to prove what does not
   * recompute) and the wall time of the last frame's sweeps (0 when it swept none).
   */
  vtkGetMacro(ShadowComputeCount, int);
  vtkGetMacro(LastShadowSeconds, double);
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
   * Whether clipping planes and cropping cut the light too (default on): the region they
   * remove is empty to the precompute as well, so a cut face is lit as if the data beyond
   * it were removed (its ambient term that of the remaining data), instead of showing the
   * dark inside of the tissue. The cut region then enters the field key (in dataset
   * coordinates: a camera move changes nothing, a plane or crop change recomputes the
   * field, asynchronously with AsynchronousPrecompute). Off: only the rays are cut and the
   * field ignores the planes (no recompute on a plane change). Toggling it recomputes only
   * where something is cut.
   */
  virtual void SetLightCutFaces(vtkTypeBool);
  vtkGetMacro(LightCutFaces, vtkTypeBool);
  vtkBooleanMacro(LightCutFaces, vtkTypeBool);
  static vtkTypeBool GetLightCutFacesMinValue();
  static vtkTypeBool GetLightCutFacesMaxValue();
  ///@}

  ///@{
  /**
   * Settings of vtkGPUVolumeRayCastMapper that Slicer's volume-rendering displayable
   * manager sets (docs/mapper.md, "Settings Slicer calls"). With the blend modes VTK's ray
   * caster draws (DelegatesBlendMode()) each is handed to it and behaves as there. On the
   * fusion ray caster (COMPOSITE_BLEND):
   * - LockSampleDistanceToInputSpacing (default off) is honoured as VTK does it: while
   *   AutoAdjustSampleDistances is off, the rays sample at
   *   vtkVolumeMapper::SpacingAdjustedSampleDistance() of the input instead of SampleDistance;
   * - AutoAdjustSampleDistances (default off here; on in VTK) and UseJittering (default off)
   *   are not supported: turned on, they warn once per mapper and the rays sample at the
   *   fixed distance, unjittered (the field and the GPU = CPU agreement rest on it);
   * - a mask (SetMaskInput) is refused: the render reports an error and draws nothing,
   *   rather than drawing the unmasked volume.
   */
  vtkSetMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkGetMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkSetMacro(LockSampleDistanceToInputSpacing, vtkTypeBool);
  vtkGetMacro(LockSampleDistanceToInputSpacing, vtkTypeBool);
  vtkBooleanMacro(LockSampleDistanceToInputSpacing, vtkTypeBool);
  vtkSetMacro(UseJittering, vtkTypeBool);
  vtkGetMacro(UseJittering, vtkTypeBool);
  vtkBooleanMacro(UseJittering, vtkTypeBool);
  void SetMaskInput(vtkImageData* mask);
  vtkImageData* GetMaskInput();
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

  ///@{
  /**
   * Progressive refinement of an asynchronous precompute (default on,
   * shadowless::limits::ProgressiveRefinementDefault; effective only while the
   * precompute is asynchronous, see SetAsynchronousPrecompute()): after a change that
   * needs a new field (an opacity edit, a cut, new data) the worker first computes a
   * coarse stage (at most limits::ProgressiveLights lights, a grid twice as coarse, one
   * classification sub-sample per cell, no reflection pass: shadowless::coarseStage(),
   * Limits.h)
   * and renders show it as soon as the timer takes it; the requested field, computed
   * next on the same worker, replaces it. A newer change cancels both stages. The
   * coarse stage is shown only for the state it was computed for (never as the previous
   * field of a later edit), and the final image equals the synchronous one. Off: one
   * stage, as before. Does not invalidate the field.
   */
  vtkSetMacro(ProgressiveRefinement, vtkTypeBool);
  vtkGetMacro(ProgressiveRefinement, vtkTypeBool);
  vtkBooleanMacro(ProgressiveRefinement, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Read-only, for tests and hosts: which field the last prepared frame read (a
   * FieldStages value), the key of that field as text ("" when none: its stage, the
   * opacity table's hash, the data's MTime, the field parameters and the cut) and the
   * key of the field that frame's state asks for (stage "requested"). A frame of
   * stage PREVIOUS_FIELD reads a field of another key: that is the documented fallback.
   */
  vtkGetMacro(RenderedFieldStage, int);
  const char* GetRenderedFieldKey();
  const char* GetRequestedFieldKey();
  ///@}

  ///@{
  /**
   * Read-only: coarse stages taken so far (PrecomputeCount counts the requested fields
   * only) and the wall time of the last one's precompute.
   */
  vtkGetMacro(CoarseStageCount, int);
  vtkGetMacro(LastCoarseStageSeconds, double);
  ///@}

  ///@{
  /**
   * Clamp each pixel's colour to its opacity, so the image is valid premultiplied RGBA
   * (default off). The ambient term reaches 2 (V / AmbientNormalisation), so a bright,
   * partly transparent pixel can be brighter than its opacity; one window clamps it at 1,
   * but a host compositing 8-bit premultiplied images (IceT in ParaView's parallel
   * rendering) adds the images behind it and overflows: such pixels wrap and show cyan.
   * ParaView's representation turns it on when the volume is split across ranks.
   */
  vtkSetMacro(ClampColorToOpacity, vtkTypeBool);
  vtkGetMacro(ClampColorToOpacity, vtkTypeBool);
  vtkBooleanMacro(ClampColorToOpacity, vtkTypeBool);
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
   * Cells per axis of the current field: the box of the Eq 7 grid (times
   * FieldResolutionScale) that the opacity makes non-transparent, plus one cell (the
   * field's crop, docs/core.md), or the whole grid when DiscRadiusScale < 1; 0 0 0 before
   * the first precompute.
   */
  vtkGetVector3Macro(FieldDimensions, int);
  /// Cell size per axis of the current field, dataset units.
  vtkGetVector3Macro(FieldSpacing, double);
  /// Min corner of the current field's grid, dataset units (of the part kept with a
  /// whole volume, see SetWholeVolume()).
  vtkGetVector3Macro(FieldOrigin, double);

  ///@{
  /**
   * Distributed rendering (a rank of a ParaView MPI run): the whole volume of which the
   * input is a piece, on the same grid (same spacing; the input's values are the whole's
   * at the input's extent). The field is then the whole volume's, computed here from
   * this image exactly as one process would, and the mapper keeps its cells that cover
   * the input plus one cell (all that interpolation reads there); the transfer-function
   * tables span the whole volume's scalar range, as in one process. Changing it (another
   * image, or its array's MTime) recomputes the field. nullptr (default): the field of
   * the input itself. A whole volume the input is not a piece of, or of another
   * direction matrix, is an error.
   */
  void SetWholeVolume(vtkImageData* whole);
  vtkImageData* GetWholeVolume();
  ///@}

  /**
   * The current field's value in the cell of its grid that contains the dataset point
   * (x, y, z); NaN without a field or outside its grid. Lets tests compare the fields of
   * different processes (the whole-volume field in one process and its pieces).
   */
  double GetFieldValueAt(double x, double y, double z);

  /**
   * Whether the field must be recomputed for this volume as it is now: its property's
   * opacity, the input data and the mapper's parameters are read afresh, so an edit made
   * since the last render counts. The field depends on the values of the parameters whose
   * entry of shadowless::parameterSpecs() or shadowless::enumSpecs() says
   * invalidatesField (one with an enabledBy entry only while that parameter is > 0), the
   * input image and scalar array (identity and MTime), the opacity table and, with
   * LightCutFaces on, the region the clipping planes and the cropping remove. An input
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
   * Whether the blend mode is one VTK's own ray caster draws for this mapper:
   * MAXIMUM_INTENSITY_BLEND, MINIMUM_INTENSITY_BLEND, AVERAGE_INTENSITY_BLEND and
   * ADDITIVE_BLEND (unlit intensity projections, which need no field: none is computed).
   * The OpenGL class renders them through an internal vtkOpenGLGPUVolumeRayCastMapper
   * given this mapper's input, scalar selection, sample distance, clipping planes and
   * cropping, so they look exactly as with vtkGPUVolumeRayCastMapper; RenderBackend CPU
   * refuses them with an error. COMPOSITE_BLEND is the fusion ray caster's; the
   * ISOSURFACE_BLEND and SLICE_BLEND modes report an error and draw nothing.
   */
  bool DelegatesBlendMode() const;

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
    bool CellData;                ///< the values are cell data (the gradient's stencil)
    const float* GradientOpacity; ///< the gradient opacity table; nullptr when none is set
    int GradientTableWidth;
    double GradientMaxMagnitude;  ///< the magnitude of its last entry (a quarter of the range)
    bool LinearInterpolation;
    bool UsesField;
    int FieldDims[3];
    double FieldOrigin[3], FieldSpacing[3]; ///< grid min corner and cell size
    const float* Field;           ///< float32 values; nullptr when !UsesField
    unsigned long FieldVersion;   ///< changes whenever the field changes
    double SampleDistance;        ///< resolved (automatic mode applied)
    int NumberOfClipPlanes;       ///< up to shadowless::MaxClipPlanes (6)
    double ClipPlanes[6][4];      ///< dataset coordinates: keep a x + b y + c z + d >= 0
    int Cropping;                 ///< 1: skip samples in the regions CropFlags leaves out
    double CropLo[3], CropHi[3];  ///< the cropping planes, dataset coordinates
    int CropFlags;                ///< bit r kept (shadowless::CropRegion)
    int BlockSize;                ///< empty-space skipping: points per block edge
    int BlockDims[3];
    const unsigned char* Occupancy; ///< 1 where a block can have non-zero opacity
    unsigned long OccupancyVersion;
  };
  /// Validates the input and the volume property, builds the TF tables and, when the
  /// shading needs it, the field. Returns false (error reported) when nothing can render.
  /// With DelegatesBlendMode() it only validates: then only Dims, Origin, Spacing,
  /// UsesField (false) and SampleDistance of the view are filled.
  bool PrepareInput(vtkVolume* vol, PreparedView& view);
  void SetLastError(const std::string& text);
  /// The key lights of this frame (KeyLights on; empty when off or without a renderer)
  /// with their shadow volumes brought up to date, Shade, the material and the
  /// transmitted reading. Call after PrepareInput(). Returns false (error reported) when
  /// a shadow cannot be computed.
  bool PrepareKeyLights(vtkRenderer* ren, vtkVolume* vol, const PreparedView& view, shadowless::KeyLightFrame& frame);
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
  int FieldSampling;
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
  vtkTypeBool ProgressiveRefinement;
  int RenderedFieldStage;
  int CoarseStageCount;
  double LastCoarseStageSeconds;
  vtkTypeBool ClampColorToOpacity;
  vtkTypeBool KeyLights;
  int TransmittedReading;
  int ShadowComputeCount;
  double LastShadowSeconds;
  double MemoryLimitGiB;
  double MaxFieldError;
  double LastPredictedFieldError;
  int LastBudgetNumberOfLights;
  double LastBudgetFieldResolutionScale;
  int LastBudgetFieldPrecision;
  vtkTypeBool LightCutFaces;
  vtkTypeBool AutoAdjustSampleDistances;
  vtkTypeBool LockSampleDistanceToInputSpacing;
  vtkTypeBool UseJittering;
  double LastPrecomputeSeconds;
  vtkIdType FieldMemoryBytes;
  int PrecomputeCount;
  int FieldDimensions[3];
  double FieldSpacing[3];
  double FieldOrigin[3];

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
  /// A blend mode this mapper draws (composite, or one DelegatesBlendMode()); else the error.
  bool CheckBlendMode();
  /// PrepareInput() for a delegated blend mode: the grid and the resolved sample distance only.
  void DescribeDelegatedView(const ScalarInput& input, PreparedView& out);
  bool SelectScalars(vtkImageData* image, ScalarInput& input);
  bool ConvertScalars(const ScalarInput& input);
  bool UpdateTables(vtkVolume* vol, vtkDataArray* scalars);
  /// With a whole volume: checks that the input is its piece and converts its scalars.
  bool ConvertWholeVolume(const ScalarInput& piece, ScalarInput& whole);
  /// ValidateInput() to UpdateTables(): everything the field is computed from, current.
  bool PrepareFieldInputs(vtkVolume* vol, ScalarInput& input);
  /// The field of the current inputs: kept, computed now, or started on a worker.
  bool RefreshField();
  void DescribeView(vtkVolume* vol, bool usesField, PreparedView& out);
  void DirectionMatrix(vtkVolume* vol, vtkImageData* image, PreparedView& out);
  void ClipPlanesInData(PreparedView& out);
  void UpdateOccupancy(PreparedView& out);
  /// The clipping planes and the cropping in dataset coordinates (Internals::cut), and the
  /// part of them the precompute sees (LightCutFaces); false when the cropping is invalid.
  bool UpdateCut(vtkVolume* vol, const ScalarInput& input);
  /// vtkVolumeMapper's cropping as VTK's GPU mapper applies it, in dataset coordinates.
  bool CropRegionInData(const ScalarInput& input, shadowless::CropRegion& crop);
  void DescribeCrop(PreparedView& out);
  /// The sample distance asked for: SampleDistance, or VTK's spacing-adjusted one while
  /// LockSampleDistanceToInputSpacing (0: automatic, resolveSampleDistance).
  double RequestedSampleDistance(const ScalarInput& input);
  /// The fusion ray caster's checks of the inputs it does not honour (docs/mapper.md):
  /// a warning once for each unsupported setting, false (error) for a mask.
  bool CheckUnsupportedInputs(vtkVolume* vol);
  void WarnOnce(const std::string& what, const std::string& text);
  /// PrepareKeyLights()'s steps: the renderer's lights in dataset coordinates, and the
  /// shadow volume of each (the classified medium, then one sweep per moved light).
  void CollectKeyLights(vtkRenderer* ren, const PreparedView& view, shadowless::KeyLightFrame& frame);
  void UpdateShadows(shadowless::KeyLightFrame& frame);

  /// The key of the inputs PrepareFieldInputs() made current.
  FieldKey CurrentFieldKey();
  /// RefreshField()'s two ways to a new field: on this thread, or on a worker thread.
  bool ComputeFieldNow(const FieldKey& key);
  void StartPrecomputeJob(const FieldKey& key);
  /// MaxFieldError > 0: the budget's lights, divisor and precision into p (both paths).
  void ApplyErrorBudget(
    shadowless::AmbientFieldParams& p, const shadowless::VolumeView& view, const shadowless::TransferTable& table);
  void OnPrecomputeTimer(vtkObject* caller, unsigned long event, void* data);
  void StopPrecomputeTimer();
  /// Takes the field now in the internals' `field` as the current one (both paths).
  void StoreComputedField();
  /// PollPrecompute()'s first step with ProgressiveRefinement: takes the job's coarse
  /// stage once it is ready; true when it did.
  bool TakeCoarseStage();
  /// DescribeView()'s choice of the field a frame reads (a FieldStages value).
  int ChooseFrameField(bool usesField);
};

#endif

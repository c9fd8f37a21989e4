// Shadowless: transfer functions and their sampled tables (post-classification, A21).
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace shadowless
{
struct OpacityPoint
{
  double x; ///< scalar value
  double a; ///< opacity per unit distance, in [0, 1]
};

struct ColorPoint
{
  double x;
  double r, g, b; ///< in [0, 1]
};

/**
 * Piecewise-linear scalar opacity and RGB colour, with the semantics of
 * vtkPiecewiseFunction and vtkColorTransferFunction with clamping on: values below the
 * first node take the first node's value, above the last the last's. An empty opacity
 * function is transparent everywhere, an empty colour function white. Nodes may come in
 * any order; a node at the same x as an earlier one replaces it, as
 * vtkPiecewiseFunction::AddPoint does (AllowDuplicateScalars off, VTK's default).
 *
 * Opacity is per unit distance (vtkVolumeProperty's ScalarOpacityUnitDistance, in
 * dataset units; 1 mm for CT): a step of length d has opacity 1 - (1 - a)^(d / unit)
 * (algorithm.md A9).
 */
struct TransferFunction
{
  std::vector<OpacityPoint> opacity;
  std::vector<ColorPoint> color;
  double unitDistance = 1.0;
  /// vtkVolumeProperty's gradient opacity: x is the gradient magnitude in data units per
  /// average spacing (GradientOpacity.h, gradientMagnitude), a the factor the step opacity
  /// is multiplied by (not step corrected, as in VTK). Empty: none.
  std::vector<OpacityPoint> gradientOpacity;

  /// Checks the nodes; throws std::invalid_argument naming the bad node.
  void validate() const;
  double opacityAt(double x) const;
  glm::dvec3 colorAt(double x) const;

  /// Parse "x:a,x:a,..." and "x:r:g:b,..." (the command line's syntax) into the nodes in
  /// effect: sorted by x, a later node at the same x replacing an earlier one.
  static std::vector<OpacityPoint> parseOpacity(const std::string& text);
  static std::vector<ColorPoint> parseColor(const std::string& text);
};

/**
 * The gradient opacity table as VTK 9.2's vtkOpenGLVolumeGradientOpacityTable builds it:
 * W entries of the function at i M / (W - 1), M = maxMagnitude() = a quarter of the
 * data range (VTK assumes the magnitudes lie in [0, R / 4]), looked up at the normalised
 * magnitude clamp(m / M, 0, 1) with GL texel-centre addressing, linear or nearest as the
 * scalar table. The factor multiplies the step-corrected scalar opacity of a sample.
 *
 * A table that is 1 everywhere is no gradient opacity (enabled() is false): it changes
 * nothing, so none of the gradient work is done and images are those without it.
 */
class GradientOpacityTable
{
public:
  GradientOpacityTable() = default;
  /// The nodes sampled over [0, dataSpan / 4]; width 0 chooses VTK's rule (the function's
  /// EstimateMinNumberOfSamples over the data range, as VTK estimates it). Throws
  /// std::invalid_argument naming a bad node.
  GradientOpacityTable(const std::vector<OpacityPoint>& nodes, double dataSpan, int width = 0);
  /// A table sampled elsewhere (vtkPiecewiseFunction::GetTable over [0, dataSpan / 4]).
  static GradientOpacityTable fromTable(std::vector<float> values, double dataSpan);

  bool enabled() const { return this->Enabled; }
  int width() const { return static_cast<int>(this->Values.size()); }
  /// M: the magnitude the last entry stands for, dataSpan / 4 (1 / 4 for a constant volume).
  double maxMagnitude() const { return this->MaxMagnitude; }
  const std::vector<float>& values() const { return this->Values; }
  /// The factor for a gradient magnitude m (>= 0; NaN reads as 0), texel-centre lookup.
  float factor(double magnitude, bool linear) const;
  std::uint64_t hash(std::uint64_t h) const;

private:
  void finish();
  std::vector<float> Values;
  double MaxMagnitude = 0.25;
  bool Enabled = false;
};

/**
 * Width of a transfer-function table for a TF whose finest feature needs `idealSamples`
 * entries over the table's range: VTK's rule (vtkOpenGLVolumeLookupTable), max(1024, the
 * next power of two of idealSamples clamped to [1, TransferTableWidthMax]). The core's
 * TransferTable and the VTK mapper (which gets idealSamples from VTK's own
 * EstimateMinNumberOfSamples) both size their tables with it.
 */
int transferTableWidth(int idealSamples);

/**
 * The range a table spans for data range [r0, r1] (r0 <= r1): unchanged unless constant,
 * which VTK widens by 1e-6; the widening is relative as well so that the arithmetic stays
 * well conditioned for any magnitude. Returns the new r1.
 */
inline double widenConstantRange(double r0, double r1)
{
  if (r1 > r0)
  {
    return r1;
  }
  const double a = r0 < 0.0 ? -r0 : r0;
  return r0 + (a * 1e-6 > 1e-6 ? a * 1e-6 : 1e-6);
}

/**
 * The continuous table coordinate of a normalised scalar s under GL texel-centre
 * addressing (GL_LINEAR, GL_CLAMP_TO_EDGE) in a table of `width` entries: s W - 0.5,
 * clamped to [0, W - 1]; a linear lookup blends entries floor(c) and floor(c) + 1.
 * The one rule for TransferTable's lookups, the CPU ray caster and the occupancy grid
 * (the GPU shader gets it from the texture unit).
 */
inline double texelCoordinate(double s, int width)
{
  const double c = s * width - 0.5;
  return c < 0.0 ? 0.0 : (c > width - 1 ? width - 1 : c);
}

/**
 * The transfer function sampled into tables over a scalar range [r0, r1] (by default
 * the volume's finite data range), exactly as VTK's GPU ray caster builds them
 * (vtk-volume-conventions.md section 2): W entries at r0 + i (r1 - r0) / (W - 1),
 * W = max(1024, next power of two of the TF's own resolution), looked up with GL
 * texel-centre addressing (texelCoordinate) for normalised s = (v - r0) / (r1 - r0).
 *
 * Non-finite scalars classify as transparent.
 */
class TransferTable
{
public:
  TransferTable() = default;
  /// width 0 chooses VTK's rule.
  TransferTable(const TransferFunction& tf, double r0, double r1, int width = 0);
  /// Tables sampled elsewhere (e.g. by vtkPiecewiseFunction::GetTable and
  /// vtkColorTransferFunction::GetTable, which honour midpoints and sharpness):
  /// opacity per unit distance (W entries) and RGB (3 W), at r0 + i (r1 - r0) / (W - 1).
  static TransferTable fromTables(std::vector<float> opacity, std::vector<float> rgb, double r0, double r1,
    double unitDistance);

  int width() const { return static_cast<int>(this->Opacity.size()); }
  double rangeMin() const { return this->R0; }
  double rangeMax() const { return this->R1; }
  double unitDistance() const { return this->UnitDistance; }

  /// Normalised scalar s in [0, 1] (clamped) for a data value.
  float normalized(double v) const
  {
    return static_cast<float>((v - this->R0) * this->InvRange);
  }
  /// Opacity per unit distance for a data value (linear table lookup); 0 for NaN/Inf.
  float opacity(double v) const;
  /// Colour for a data value (linear table lookup); black for NaN/Inf.
  glm::vec3 color(double v) const;
  /// Opacity of a step of length `step` for a data value (A9 step correction).
  float stepOpacity(double v, double step) const;

  /// Raw tables, as uploaded to the GPU: opacity per unit distance (W) and RGB (3 W).
  const std::vector<float>& opacityTable() const { return this->Opacity; }
  const std::vector<float>& colorTable() const { return this->Color; }
  /// The opacity table corrected for a step: 1 - (1 - a)^(step / unitDistance).
  std::vector<float> correctedOpacityTable(double step) const;

  /// Hashes of what the field depends on (opacity table, unit distance, range) and of
  /// the colour table alone; used by the field cache.
  std::uint64_t opacityHash() const;
  std::uint64_t colorHash() const;

  /// True when every entry of the opacity table is 0.
  bool fullyTransparent() const;

  /// The gradient opacity (disabled by default); opacityHash() covers it when enabled.
  const GradientOpacityTable& gradientOpacity() const { return this->Gradient; }
  void setGradientOpacity(GradientOpacityTable gradient) { this->Gradient = std::move(gradient); }

private:
  double R0 = 0.0;
  double R1 = 1.0;
  double InvRange = 1.0;
  double UnitDistance = 1.0;
  std::vector<float> Opacity;
  std::vector<float> Color;
  GradientOpacityTable Gradient;
  int lookupIndex(double v, float& frac) const;
};

/// Named presets for the command line, examples and plugin: ct-bone, ct-skin, ct-lung,
/// ct-soft-tissue (Hounsfield units) and mr-default (relative to the data range).
std::vector<std::string> presetNames();
/// Build a preset; dataRange is used by relative presets. Throws std::invalid_argument
/// naming the unknown preset and listing the known ones.
TransferFunction preset(const std::string& name, double dataMin, double dataMax);
} // namespace shadowless

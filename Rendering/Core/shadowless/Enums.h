// Shadowless: the one spelling table of each enumeration a user picks from.
//
// Light set, field precision, ambient interpolation, shading mode and render backend:
// each value with the VTK mapper's constant (vtkAmbientFieldVolumeMapper::AMBIENT_ONLY,
// the ParaView XML's EnumerationDomain values) and the name the command line and the
// Python module use (--mode ambient, render(mode="ambient")). The core's xxxName and
// xxxFromName functions read these tables, the Python module exports them
// (shadowless.core.enum_specs()) and the command line builds its choices from that;
// Testing/Python/test_enums.py and Plugin/Testing/Python/test_plugin_xml.py check the
// mapper's constants and the XML against them.
#pragma once

#include <string>
#include <vector>

namespace shadowless
{
struct EnumEntry
{
  int value;           ///< the core enum's value, equal to the mapper's constant
  const char* vtkName; ///< the mapper's constant: "AMBIENT_ONLY"
  const char* name;    ///< the command line's and Python's spelling: "ambient"
};

struct EnumSpec
{
  const char* property; ///< the mapper's property: "ShadingMode" (SetShadingMode)
  const char* what;     ///< how a message names it: "shading mode"
  std::vector<EnumEntry> entries; ///< in value order 0, 1, ...
  bool invalidatesField = false;  ///< whether changing it requires a new precompute

  /// The name of a value; "unknown" for a value outside the table.
  const char* nameOf(int value) const;
  /// The value of a name; throws std::invalid_argument naming it and the known names.
  int valueOf(const std::string& name) const;
  /// The known names, comma separated: "fusion, ambient, transmitted, dvr".
  std::string names() const;
};

const EnumSpec& lightSetSpec();
const EnumSpec& fieldPrecisionSpec();
/// Where the field records a light along its path through a cell (FieldSampling).
const EnumSpec& fieldSamplingSpec();
const EnumSpec& ambientInterpolationSpec();
const EnumSpec& shadingModeSpec();
/// The mapper's RenderBackend: GPU (the fusion shader) or CPU (the core's ray caster).
const EnumSpec& renderBackendSpec();

/// The reading of Eq 14's transmitted term (KeyLights.h, TransmittedReading): the
/// headlight 1 - A, Schlick at F0 = 0 or a Lambert headlight on the scalar gradient.
const EnumSpec& transmittedReadingSpec();

/// The mapper's QualityPreset: INTERACTIVE, BALANCED (the defaults) or HIGH; the values
/// each sets are limits' qualityPresets() (Limits.h). Selecting one does not itself
/// invalidate the field; the knobs it sets may.
const EnumSpec& qualityPresetSpec();

/// All the tables above, in that order.
std::vector<const EnumSpec*> enumSpecs();
} // namespace shadowless

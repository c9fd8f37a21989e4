// Shadowless: the one set of ranges and defaults for every user-facing parameter.
//
// The VTK mapper's clamp macros, the ParaView XML, the Python documentation and the
// command line all take their limits from here; tests check that each copy agrees
// (algorithm.md section 2.0 gives the defaults and why).
#pragma once

#include <string>
#include <vector>

namespace shadowless
{
namespace limits
{
// Number of disc lights on the sphere (Eq 6). The paper uses 72.
constexpr int NumberOfLightsMin = 1;
constexpr int NumberOfLightsMax = 4096;
constexpr int NumberOfLightsDefault = 72;

// Disc radius relative to the bounding-sphere radius (Eq 6, A3). Below 1 the discs
// leave the volume's rim unlit, as in the paper's Figs 5 and 9.
constexpr double DiscRadiusScaleMin = 0.01;
constexpr double DiscRadiusScaleMax = 4.0;
constexpr double DiscRadiusScaleDefault = 1.001;

// Schlick reflectance at normal incidence (Eq 9). 0 skips the reflection pass.
constexpr double F0Min = 0.0;
constexpr double F0Max = 1.0;
constexpr double F0Default = 0.0;

// Photon cut-off: a reflected ray stops when its intensity falls below this (A12).
constexpr double EpsilonMin = 1e-6;
constexpr double EpsilonMax = 0.5;
constexpr double EpsilonDefault = 1e-3;

// Minimum reflected intensity that spawns a secondary ray (A12).
constexpr double SpawnEpsilonMin = 1e-6;
constexpr double SpawnEpsilonMax = 0.5;
constexpr double SpawnEpsilonDefault = 1e-2;

// Generations of reflected rays (G_max, A12).
constexpr int ReflectionGenerationsMin = 1;
constexpr int ReflectionGenerationsMax = 4;
constexpr int ReflectionGenerationsDefault = 1;

// Field resolution as a divisor of the Eq 7 grid: 1 (full), 2 (half), 4 (quarter).
constexpr int FieldResolutionDivisorMin = 1;
constexpr int FieldResolutionDivisorMax = 4;
constexpr int FieldResolutionDivisorDefault = 2;

// Fusion weights of Eq 15 (A16): dim1 * ambient + dim2 * transmitted.
constexpr double DimMin = 0.0;
constexpr double DimMax = 8.0;
constexpr double Dim1Default = 0.6;
constexpr double Dim2Default = 0.4;

// Ray-casting step in dataset units; 0 means automatic: half the Eq 7 voxel, i.e. half
// the smallest in-plane pixel spacing (Dr = h/2, algorithm.md 2.0).
constexpr double SampleDistanceMin = 0.0;
constexpr double SampleDistanceMax = 1000.0;
constexpr double SampleDistanceDefault = 0.0;

// Early ray termination: stop when accumulated opacity exceeds this (VTK uses 1 - 1/255).
constexpr double EarlyTerminationThresholdMin = 0.5;
constexpr double EarlyTerminationThresholdMax = 1.0;
constexpr double EarlyTerminationThresholdDefault = 1.0 - 1.0 / 255.0;

// Normalisation of the ambient term: Ahat = V / VNorm (A5): an exposed flat opaque
// surface sees half the lights, so it gets Ahat close to 1.
constexpr double AmbientNormalisation = 0.5;

// Volume spacing, every axis, in dataset units. The sweep keeps slab lengths in float
// and stands -1e30 per unit length in for a fully opaque cell, which must still
// extinguish the thinnest slab (-1e30 x 1e-20 is far below float's e^-87); the products
// of spacings the core forms (cell volumes and areas, squared box sizes) stay far inside
// double's range.
constexpr double SpacingMin = 1e-20;
constexpr double SpacingMax = 1e20;

// Upper bound on the memory one precompute may take, unless the caller raises it.
constexpr double MemoryLimitGiBDefault = 8.0;
} // namespace limits

/// One user-facing parameter: its name as the VTK setter spells it, range, default.
struct ParameterSpec
{
  std::string name;
  double min;
  double max;
  double defaultValue;
  bool integer;
  bool invalidatesField; ///< whether changing it requires a new precompute
  std::string doc;
};

/// The table of all parameters, built from the constants above (one source of truth).
const std::vector<ParameterSpec>& parameterSpecs();

/// Look up a parameter by name; throws std::out_of_range naming it when unknown.
const ParameterSpec& parameterSpec(const std::string& name);
} // namespace shadowless

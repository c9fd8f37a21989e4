// Shadowless core fuzzing: the random case generator (docs/reliability.md, "Fuzzing").
//
// A case is everything one call sequence of the core needs: a small volume of any
// scalar type, a transfer function, field parameters and a CPU render. Case `index` of
// run `seed` is a pure function of (seed, index, profile), so any case can be replayed
// alone.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <cstdint>
#include <string>
#include <vector>

namespace shadowless_fuzz
{
/// SplitMix64: small, fast and the same on every platform (the <random> distributions
/// are not), so a seed names the same case everywhere.
class Rng
{
public:
  explicit Rng(std::uint64_t seed)
    : State(seed)
  {
  }
  std::uint64_t next();
  double uniform();                               ///< in [0, 1)
  double uniform(double lo, double hi);           ///< in [lo, hi)
  double logUniform(double lo, double hi);        ///< lo, hi > 0
  int integer(int lo, int hi);                    ///< in [lo, hi], inclusive
  bool chance(double p) { return this->uniform() < p; }

private:
  std::uint64_t State;
};

/// How much work one case may take. "ci" keeps 10,000 cases under the sanitizers to a few
/// minutes on two cores; "full" draws the reflection parameters over their whole ranges.
struct Profile
{
  const char* name;
  double maxFieldCells;    ///< cells of the field grid
  double maxSweepWork;     ///< lights x field cells
  int maxAntipodalLights;  ///< the antipodal rig's relaxation grows with lights^2 (LightRig.cpp)
  double maxRenderSamples; ///< pixels x samples per ray
  int reflectionLights;    ///< light cap when F0 > 0
  int reflectionGenerations;
  double reflectionSpawnEpsilonMin;
  double reflectionEpsilonMin;
};
const Profile& ciProfile();
const Profile& fullProfile();

/// A volume that owns its scalars (8-byte aligned storage for every scalar type).
struct FuzzVolume
{
  FuzzVolume() = default;
  FuzzVolume(FuzzVolume&&) = default; // moving the storage keeps view.data valid
  FuzzVolume& operator=(FuzzVolume&&) = default;
  FuzzVolume(const FuzzVolume&) = delete;
  std::vector<std::uint64_t> storage;
  shadowless::VolumeView view;
  std::string pattern;
  double nonFiniteFraction = 0.0;
};

struct FuzzCase
{
  std::uint64_t seed = 0;
  long index = 0;
  FuzzVolume volume;
  shadowless::TransferFunction tf;
  std::string tfKind;
  double tableRange[2] = { 0.0, 1.0 };
  int tableWidth = 0; ///< 0: VTK's rule
  shadowless::AmbientFieldParams field;
  shadowless::Camera camera;
  shadowless::RenderParams render;

  /// One line naming every drawn input, for a failure report.
  std::string describe() const;
};

/// Case `index` of the run with `seed`.
FuzzCase generateCase(std::uint64_t seed, long index, const Profile& profile);
} // namespace shadowless_fuzz

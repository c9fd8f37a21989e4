// Shadowless internal: what the field precompute's stages share (not installed).
#pragma once

#include "shadowless/AmbientField.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <functional>
#include <vector>

namespace shadowless
{
namespace detail
{
/**
 * What a field cell records of one light (FieldSampling, AmbientFieldParams::sampling):
 * from the light entering its slab, up = T_up, and lt = l t <= 0 (minus the slab's
 * optical depth along the light), with out set to the light leaving it, T_up e^(lt);
 * mu is the light's cosine to the sweep axis. SlabEntry and EntryExitMean cost one
 * exponential, as the sweep itself. The sweep calls it with its vectorised float
 * exponential, the gather reference (Testing/Core/Reference.cpp) in double.
 */
template <FieldSampling Sampling, typename Real, typename Exp>
inline Real recordLight(Real up, Real lt, Real mu, Real& out, const Exp& ex)
{
  const Real one(1), half(0.5);
  if (Sampling == FieldSampling::CellCentre)
  {
    const Real h = ex(half * lt);
    const Real mid = up * h;
    out = mid * h;
    return mid;
  }
  const Real e = ex(lt);
  out = up * e;
  if (Sampling == FieldSampling::EntryExitMean)
  {
    return half * (up + out);
  }
  if (Sampling == FieldSampling::SlabMean)
  {
    return lt > Real(-1e-4) ? up * (one + half * lt) : up * (one - e) / (-lt);
  }
  if (Sampling == FieldSampling::VisibleDepth)
  {
    const Real ea = ex(lt * mu);
    return ea > Real(0.9999) ? up * (one + half * lt) : up * (mu / (one + mu)) * (one - ea * e) / (one - ea);
  }
  return up;
}

/// recordLight for a sampling chosen at run time (the references).
template <typename Real, typename Exp>
inline Real recordLight(FieldSampling s, Real up, Real lt, Real mu, Real& out, const Exp& ex)
{
  switch (s)
  {
    case FieldSampling::EntryExitMean:
      return recordLight<FieldSampling::EntryExitMean>(up, lt, mu, out, ex);
    case FieldSampling::CellCentre:
      return recordLight<FieldSampling::CellCentre>(up, lt, mu, out, ex);
    case FieldSampling::SlabMean:
      return recordLight<FieldSampling::SlabMean>(up, lt, mu, out, ex);
    case FieldSampling::VisibleDepth:
      return recordLight<FieldSampling::VisibleDepth>(up, lt, mu, out, ex);
    default:
      return recordLight<FieldSampling::SlabEntry>(up, lt, mu, out, ex);
  }
}

/// Per-cell interface data for reflected rays (only built when F0 > 0): unit gradient
/// normal and the interface weight g = smoothstep(tau0, tau1, |grad s|) (A6).
struct InterfaceField
{
  std::vector<float> nx, ny, nz, g;
};
InterfaceField computeInterfaces(const VolumeView& volume, const FieldGrid& grid, int threads);

/// Reflectance of a cell for a photon travelling along d (Eq 9 with A6/A7).
inline float cellReflectance(const InterfaceField& f, std::size_t cell, const glm::dvec3& d, double f0)
{
  const float g = f.g[cell];
  if (g <= 0.0f)
  {
    return 0.0f;
  }
  double c = f.nx[cell] * d.x + f.ny[cell] * d.y + f.nz[cell] * d.z;
  c = c < 0.0 ? -c : c;
  c = c > 1.0 ? 1.0 : c;
  return static_cast<float>(g * schlick(f0, c));
}

/// A reflected ray: start point (dataset coordinates), direction, flux, generation, and
/// the light of its group that spawned it (generation 1 only).
struct ReflectedRay
{
  glm::dvec3 origin;
  glm::dvec3 direction;
  double flux;
  int generation;
  int light = 0;
};

/// Rays in one or more lists, taken in order as one (a group's first generation comes
/// one list per light).
using RayParts = std::vector<std::vector<ReflectedRay>>;

/**
 * Reflected rays under a budget (docs/core.md, "Ray budget"): a list that holds at most
 * `capacity` rays. When one more would not fit, its threshold doubles until the list is
 * at most half full (so refilling it takes as many rays as it holds), and the rays below
 * the threshold are terminated: dropped, their flux summed in terminated(). Rays offered
 * below the threshold are terminated too. With parts > 1 the rays are kept in one list
 * per part (ray.light), in the order they came, sharing the one budget. Which rays
 * survive depends only on the order they are offered in.
 */
class RayBudget
{
public:
  RayBudget() = default;
  RayBudget(double threshold, std::size_t capacity, int parts = 1);
  void add(const ReflectedRay& ray);
  /// Offers other's rays to this list (add), in order, and takes over what other
  /// terminated; leaves other empty.
  void absorb(RayBudget& other);
  /// The rays, part after part; leaves the list empty.
  RayParts take();
  double threshold() const { return this->Threshold; }
  double terminated() const { return this->Terminated; }
  /// Raises the threshold to `threshold` (if higher), terminating the rays below it.
  void raiseTo(double threshold);
  /// Rays it terminated whose flux was at or above the threshold it was made with: the
  /// ones the budget cost.
  std::uint64_t dropped() const { return this->Dropped; }
  std::size_t size() const { return this->Count; }

private:
  std::vector<ReflectedRay>& partOf(const ReflectedRay& ray);
  void terminate(const ReflectedRay& ray);
  void makeRoom();
  RayParts Parts{ 1 };
  double Threshold = 0.0;
  std::size_t Capacity = 0;
  std::size_t Count = 0;
  double Terminated = 0.0;
  double Base = 0.0;
  std::uint64_t Dropped = 0;
};

/// Whether a rig's discs are narrower than the sphere around the volume (DiscRadiusScale
/// < 1): cells outside a beam then get none of its light (the sweep's rim path).
inline bool discsHaveRim(const LightRig& rig)
{
  return rig.discRadius() < rig.boundingRadius() * (1.0 - 1e-12);
}

/// Bytes of the precompute besides the reflected rays (estimatePrecomputeBytes is this
/// plus the rays at their budget).
double fieldWorkingBytes(const FieldGrid& grid, const AmbientFieldParams& params);

/// The tracer's per-thread fixed-point fluence grids: (threads - 1) grids when they take
/// at most a quarter of the memory limit, else none (the threads then add atomically).
double privateFluenceBytes(const FieldGrid& grid, const AmbientFieldParams& params);

/// The most rays one generation of a group's reflections holds (docs/core.md, "Ray
/// budget"): one per field cell and at least 2^16, lowered to what fits in the memory
/// limit beside fieldWorkingBytes, but never below 2^16 (the memory check refuses then).
/// `cells` counts the field cells the budget is sized by when not 0: a cropped field's
/// budget is the whole grid's (ClassifiedMedium::budgetCells), so that the crop keeps
/// every ray the whole grid would.
std::size_t reflectedRayBudget(const FieldGrid& grid, const AmbientFieldParams& params, std::size_t cells = 0);

/// Row blocks of a slice whose spawns the sweep keeps apart (whole blocks to a thread).
constexpr int SpawnBlocks = 64;

/// Spawns one row block of a slice may hold in a step: a 256th of the budget, at least
/// 1024 (more than a block's cells times a group's lights on the usual grids and rigs).
std::size_t spawnBlockBudget(std::size_t budget);

/// Bytes the reflected rays may hold at once under `budget`: while a group's first
/// generation is gathered, the group's list and one slice's spawns; while generations
/// are traced, the generation, and for more than one the next one and a wave's children.
double reflectedRayBytes(std::size_t budget, int generations);

/// Trace reflected rays through the classified medium (Eqs 8 to 11), splatting their
/// fluence into `fluence` (fixed point, 2^-32 units, so the sum is order independent)
/// and adding their fate to the audit. Children are traced breadth-first, each
/// generation under reflectedRayBudget, in waves of rays; between two waves
/// `keepGoing` (when set) is asked whether to go on. Returns false when it said no.
bool traceReflectedRays(RayParts rays, const ClassifiedMedium& medium,
  const InterfaceField& interfaces, const AmbientFieldParams& params,
  std::vector<std::int64_t>& fluence, EnergyAudit& audit, int threads,
  const std::function<bool()>& keepGoing = {});

constexpr double FluenceFixedPointScale = 4294967296.0; // 2^32
} // namespace detail
} // namespace shadowless

namespace shadowless
{
namespace detail
{
/// Sweep every light through the medium (algorithm.md 2.2.2). Adds sum_j of the
/// incident intensity into `incident` (native layout, one float per cell), reflected
/// fluence into `fluence` when F0 > 0, and the energy balance into `audit`.
/// Returns false when the progress callback cancelled.
bool sweepLights(const ClassifiedMedium& medium, const LightRig& rig, const AmbientFieldParams& params,
  const InterfaceField* interfaces, std::vector<float>& incident, std::vector<std::int64_t>* fluence,
  EnergyAudit& audit, int threads, double* reflectSeconds = nullptr);

/// Trilinear scalar sampler with VTK's clamp-to-edge, specialised per scalar type.
template <typename T>
struct ScalarSampler
{
  const T* data;
  int nx, ny, nz;
  glm::dvec3 origin, invSpacing;

  double operator()(const glm::dvec3& p) const { return this->atIndex((p - origin) * invSpacing); }

  /// The sample at continuous point index q (points at integers).
  double atIndex(const glm::dvec3& q) const
  {
    int i[3];
    double f[3];
    const int n[3] = { nx, ny, nz };
    for (int a = 0; a < 3; ++a)
    {
      double c = q[a];
      const double hi = n[a] - 1;
      c = c < 0.0 ? 0.0 : (c > hi ? hi : c);
      int i0 = static_cast<int>(c);
      if (i0 > n[a] - 2)
      {
        i0 = n[a] >= 2 ? n[a] - 2 : 0;
      }
      i[a] = i0;
      f[a] = n[a] >= 2 ? c - i0 : 0.0;
    }
    const std::size_t sx = 1, sy = static_cast<std::size_t>(nx), sz = static_cast<std::size_t>(nx) * ny;
    const std::size_t dx = nx >= 2 ? sx : 0, dy = ny >= 2 ? sy : 0, dz = nz >= 2 ? sz : 0;
    const std::size_t b = i[0] * sx + i[1] * sy + i[2] * sz;
    auto v = [&](std::size_t o) { return static_cast<double>(data[b + o]); };
    const double c00 = v(0) + f[0] * (v(dx) - v(0));
    const double c10 = v(dy) + f[0] * (v(dy + dx) - v(dy));
    const double c01 = v(dz) + f[0] * (v(dz + dx) - v(dz));
    const double c11 = v(dz + dy) + f[0] * (v(dz + dy + dx) - v(dz + dy));
    const double c0 = c00 + f[1] * (c10 - c00);
    const double c1 = c01 + f[1] * (c11 - c01);
    return c0 + f[2] * (c1 - c0);
  }
};

template <typename T>
ScalarSampler<T> makeSampler(const VolumeView& v, const T* data)
{
  return ScalarSampler<T>{ data, v.dims[0], v.dims[1], v.dims[2], v.origin, 1.0 / v.spacing };
}
} // namespace detail
} // namespace shadowless

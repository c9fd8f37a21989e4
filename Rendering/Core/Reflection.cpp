// Reflected (secondary) rays of Eqs 8 to 11 when F0 > 0 (algorithm.md 2.2.2, A6, A7, A12).

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

namespace shadowless
{
namespace detail
{
InterfaceField computeInterfaces(const VolumeView& volume, const FieldGrid& grid, int threads)
{
  InterfaceField f;
  const std::size_t n = grid.cellCount();
  f.nx.assign(n, 0.0f);
  f.ny.assign(n, 0.0f);
  f.nz.assign(n, 0.0f);
  f.g.assign(n, 0.0f);
  const auto range = volume.finiteRange();
  const double span = range[1] - range[0];
  if (!(span > 0.0))
  {
    return f; // a constant volume has no interfaces
  }
  const InterfaceWeight weight = InterfaceWeight::forRange(span);
  dispatchScalars(volume,
    [&](const auto* data)
    {
      const auto sample = makeSampler(volume, data);
      parallelFor(threads, static_cast<std::size_t>(grid.dims[2]) * grid.dims[1], 16,
        [&](std::size_t b, std::size_t e)
        {
          for (std::size_t row = b; row < e; ++row)
          {
            const int j = static_cast<int>(row % grid.dims[1]);
            const int k = static_cast<int>(row / grid.dims[1]);
            for (int i = 0; i < grid.dims[0]; ++i)
            {
              const glm::dvec3 c = grid.cellCenter(i, j, k);
              glm::dvec3 grad;
              for (int a = 0; a < 3; ++a)
              {
                glm::dvec3 o(0.0);
                o[a] = grid.spacing[a];
                grad[a] = (sample(c + o) - sample(c - o)) / (2.0 * grid.spacing[a]);
              }
              const double m = glm::length(grad);
              if (!std::isfinite(m) || m <= 0.0)
              {
                continue;
              }
              const std::size_t idx = row * grid.dims[0] + i;
              f.g[idx] = static_cast<float>(weight(m));
              f.nx[idx] = static_cast<float>(grad.x / m);
              f.ny[idx] = static_cast<float>(grad.y / m);
              f.nz[idx] = static_cast<float>(grad.z / m);
            }
          }
        });
    });
  return f;
}

RayBudget::RayBudget(double threshold, std::size_t capacity, int parts)
  : Parts(static_cast<std::size_t>(std::max(parts, 1)))
  , Threshold(threshold)
  , Capacity(std::max<std::size_t>(capacity, 1))
  , Base(threshold)
{
}

std::vector<ReflectedRay>& RayBudget::partOf(const ReflectedRay& ray)
{
  return this->Parts.size() > 1 ? this->Parts[ray.light] : this->Parts[0];
}

void RayBudget::terminate(const ReflectedRay& ray)
{
  this->Terminated += ray.flux;
  this->Dropped += ray.flux >= this->Base ? 1 : 0;
}

void RayBudget::add(const ReflectedRay& ray)
{
  if (!(ray.flux >= this->Threshold))
  {
    this->terminate(ray);
    return;
  }
  if (this->Count == this->Capacity)
  {
    this->makeRoom();
    if (!(ray.flux >= this->Threshold))
    {
      this->terminate(ray);
      return;
    }
  }
  this->partOf(ray).push_back(ray);
  ++this->Count;
}

void RayBudget::absorb(RayBudget& other)
{
  this->Terminated += other.Terminated;
  this->Dropped += other.Dropped;
  for (auto& part : other.Parts)
  {
    for (const ReflectedRay& ray : part)
    {
      this->add(ray);
    }
    std::vector<ReflectedRay>().swap(part);
  }
  other.Count = 0;
  other.Terminated = 0.0;
  other.Dropped = 0;
}

RayParts RayBudget::take()
{
  RayParts out(this->Parts.size());
  out.swap(this->Parts);
  this->Count = 0;
  return out;
}

void RayBudget::raiseTo(double threshold)
{
  if (!(threshold > this->Threshold))
  {
    return;
  }
  this->Threshold = threshold;
  for (auto& part : this->Parts)
  {
    auto keep = part.begin();
    for (const ReflectedRay& ray : part)
    {
      if (ray.flux >= threshold)
      {
        *keep++ = ray;
      }
      else
      {
        this->terminate(ray);
      }
    }
    this->Count -= static_cast<std::size_t>(part.end() - keep);
    part.erase(keep, part.end());
  }
}

void RayBudget::makeRoom()
{
  double t = this->Threshold > 0.0 ? this->Threshold : std::numeric_limits<double>::min();
  while (this->Count > this->Capacity / 2 && std::isfinite(t)) // fluxes are finite
  {
    t *= 2.0;
    this->raiseTo(t);
  }
}

std::size_t spawnBlockBudget(std::size_t budget)
{
  return std::max<std::size_t>(1024, budget / (4 * SpawnBlocks));
}

double reflectedRayBytes(std::size_t budget, int generations)
{
  const double m = static_cast<double>(budget);
  const double gathering = m + SpawnBlocks * static_cast<double>(spawnBlockBudget(budget));
  const double tracing = generations > 1 ? 3.0 * m : m;
  return std::max(gathering, tracing) * sizeof(ReflectedRay);
}

std::size_t reflectedRayBudget(const FieldGrid& grid, const AmbientFieldParams& params, std::size_t cells)
{
  const std::size_t least = std::size_t(1) << 16;
  const double room = params.memoryLimitBytes - fieldWorkingBytes(grid, params);
  auto fits = [&](std::size_t m) { return reflectedRayBytes(m, params.reflectionGenerations) <= room; };
  std::size_t lo = least, hi = std::max(least, cells > 0 ? cells : grid.cellCount());
  if (fits(hi) || !fits(lo))
  {
    return fits(hi) ? hi : least;
  }
  while (hi - lo > 1) // the largest budget that fits: the bytes grow with it
  {
    const std::size_t mid = lo + (hi - lo) / 2;
    (fits(mid) ? lo : hi) = mid;
  }
  return lo;
}

namespace
{
constexpr std::size_t ChunkSize = 256; // rays per task
constexpr std::size_t WaveChunks = 64; // tasks between two merges (and cancellation checks)

struct ChunkResult
{
  EnergyAudit audit;
  RayBudget children;
};

template <bool Atomic>
void splat(const FieldGrid& grid, std::int64_t* fluence, const glm::dvec3& p, double value)
{
  const glm::dvec3 g = grid.continuousIndex(p);
  int i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a)
  {
    const double fl = std::floor(g[a]);
    i0[a] = static_cast<int>(fl);
    f[a] = g[a] - fl;
  }
  for (int corner = 0; corner < 8; ++corner)
  {
    double w = 1.0;
    int idx[3];
    for (int a = 0; a < 3; ++a)
    {
      const int bit = (corner >> a) & 1;
      w *= bit ? f[a] : 1.0 - f[a];
      int ii = i0[a] + bit;
      ii = ii < 0 ? 0 : (ii >= grid.dims[a] ? grid.dims[a] - 1 : ii);
      idx[a] = ii;
    }
    if (w <= 0.0)
    {
      continue;
    }
    const std::size_t cell = (static_cast<std::size_t>(idx[2]) * grid.dims[1] + idx[1]) * grid.dims[0] + idx[0];
    // value >= 0: truncating x + 0.5 rounds to nearest without a libm call.
    const auto q = static_cast<std::int64_t>(w * value * FluenceFixedPointScale + 0.5);
    if (Atomic)
    {
      __atomic_fetch_add(&fluence[cell], q, __ATOMIC_RELAXED);
    }
    else
    {
      fluence[cell] += q;
    }
  }
}

// What every ray of a pass shares: the medium, the thresholds of A12, and the map of
// empty blocks of 8^3 cells (no opacity: nothing interacts there), which a ray crosses
// in one jump; that is most of a CT under a bone or skin TF.
struct TraceContext
{
  static constexpr int B = 8;
  const FieldGrid& grid;
  const ClassifiedMedium& medium;
  const InterfaceField& interfaces;
  const AmbientFieldParams& params;
  double dp, stopFlux, spawnFlux, cellVolume;
  Box box;
  glm::dvec3 invSpacing;
  int nb[3];
  std::vector<std::uint8_t> occupied;
  std::size_t budget;      // rays one generation may hold
  std::size_t childBudget; // children one chunk may hold
  bool privateGrids;       // each thread splats into its own fluence grid

  TraceContext(const ClassifiedMedium& m, const InterfaceField& f, const AmbientFieldParams& p)
    : grid(m.grid)
    , medium(m)
    , interfaces(f)
    , params(p)
  {
    const double h = std::min({ grid.spacing.x, grid.spacing.y, grid.spacing.z });
    this->dp = h;
    this->stopFlux = p.epsilon * h * h;
    this->spawnFlux = p.spawnEpsilon * h * h;
    this->cellVolume = grid.spacing.x * grid.spacing.y * grid.spacing.z;
    this->box = grid.box();
    this->invSpacing = 1.0 / grid.spacing;
    this->budget = reflectedRayBudget(grid, p, m.budgetCells);
    this->childBudget = this->budget / WaveChunks;
    this->privateGrids = privateFluenceBytes(grid, p) > 0.0;
    for (int a = 0; a < 3; ++a)
    {
      this->nb[a] = (grid.dims[a] + B - 1) / B;
    }
    this->occupied.assign(static_cast<std::size_t>(nb[0]) * nb[1] * nb[2], 0);
    for (int k = 0; k < grid.dims[2]; ++k)
      for (int j = 0; j < grid.dims[1]; ++j)
        for (int i = 0; i < grid.dims[0]; ++i)
        {
          if (m.mask[(static_cast<std::size_t>(k) * grid.dims[1] + j) * grid.dims[0] + i])
          {
            this->occupied[(static_cast<std::size_t>(k / B) * nb[1] + j / B) * nb[0] + i / B] = 1;
          }
        }
  }

  bool outside(const glm::dvec3& p) const
  {
    return p.x < box.min.x || p.y < box.min.y || p.z < box.min.z || p.x > box.max.x || p.y > box.max.y ||
      p.z > box.max.z;
  }

  // Moves p to just past the exit face of its empty block; false if the block is occupied.
  bool skipEmptyBlock(glm::dvec3& p, const glm::dvec3& d, const int ijk[3]) const
  {
    const std::size_t block = (static_cast<std::size_t>(ijk[2] / B) * nb[1] + ijk[1] / B) * nb[0] + ijk[0] / B;
    if (this->occupied[block])
    {
      return false;
    }
    double tExit = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
    {
      const int b0 = (ijk[a] / B) * B;
      if (d[a] > 1e-12)
      {
        tExit = std::min(tExit, (grid.origin[a] + std::min(b0 + B, grid.dims[a]) * grid.spacing[a] - p[a]) / d[a]);
      }
      else if (d[a] < -1e-12)
      {
        tExit = std::min(tExit, (grid.origin[a] + b0 * grid.spacing[a] - p[a]) / d[a]);
      }
    }
    p += std::max(tExit, 0.0) * d;
    return true;
  }
};

// One ray until it leaves the grid or falls below the cut-off (Eqs 8 to 11): absorbs,
// splats its fluence, and offers a child at every interface step.
void traceRay(const TraceContext& c, const ReflectedRay& ray, std::int64_t* target, bool atomic, ChunkResult& res)
{
  const FieldGrid& grid = c.grid;
  glm::dvec3 p = ray.origin;
  const glm::dvec3 d = ray.direction;
  double phi = ray.flux;
  for (;;)
  {
    p += c.dp * d;
    if (c.outside(p))
    {
      res.audit.exited += phi;
      return;
    }
    int ijk[3];
    for (int a = 0; a < 3; ++a)
    {
      int ii = static_cast<int>(std::floor((p[a] - grid.origin[a]) * c.invSpacing[a]));
      ijk[a] = ii < 0 ? 0 : (ii >= grid.dims[a] ? grid.dims[a] - 1 : ii);
    }
    if (c.skipEmptyBlock(p, d, ijk))
    {
      continue;
    }
    const std::size_t cell = (static_cast<std::size_t>(ijk[2]) * grid.dims[1] + ijk[1]) * grid.dims[0] + ijk[0];
    const double l = c.medium.logTransmittance[cell];
    if (l < 0.0)
    {
      const double a = 1.0 - std::exp(l * c.dp);
      // Fluence of the incident flux over this step (intensity units, Eq 11).
      if (atomic)
      {
        splat<true>(grid, target, p, phi * c.dp / c.cellVolume);
      }
      else
      {
        splat<false>(grid, target, p, phi * c.dp / c.cellVolume);
      }
      const double f = cellReflectance(c.interfaces, cell, d, c.params.f0);
      const double reflected = a * f * phi;
      res.audit.absorbed += a * (1.0 - f) * phi;
      phi *= 1.0 - a;
      if (reflected >= c.spawnFlux && ray.generation < c.params.reflectionGenerations)
      {
        const glm::dvec3 n(c.interfaces.nx[cell], c.interfaces.ny[cell], c.interfaces.nz[cell]);
        res.children.add({ p, glm::normalize(d - 2.0 * glm::dot(d, n) * n), reflected, ray.generation + 1 });
      }
      else if (reflected >= c.spawnFlux)
      {
        res.audit.capped += reflected;
      }
      else
      {
        res.audit.terminated += reflected;
      }
    }
    if (phi < c.stopFlux)
    {
      res.audit.terminated += phi;
      return;
    }
  }
}

// The parts of a generation indexed as one list.
class Concatenation
{
public:
  explicit Concatenation(const RayParts& parts)
    : Parts(parts)
  {
    for (const auto& part : parts)
    {
      this->Start.push_back(this->Start.back() + part.size());
    }
  }
  std::size_t size() const { return this->Start.back(); }
  /// f(ray) for the rays [b, e) in order.
  template <typename F>
  void forEach(std::size_t b, std::size_t e, F&& f) const
  {
    std::size_t p = static_cast<std::size_t>(std::upper_bound(this->Start.begin(), this->Start.end(), b) - this->Start.begin()) - 1;
    for (std::size_t i = b; i < e; ++i)
    {
      while (i >= this->Start[p + 1])
      {
        ++p;
      }
      f(this->Parts[p][i - this->Start[p]]);
    }
  }

private:
  const RayParts& Parts;
  std::vector<std::size_t> Start{ 0 }; // each part's first ray
};

// Thread 0, after a wave: the wave's audit and children, in chunk order.
void mergeWave(std::vector<ChunkResult>& results, std::size_t count, RayBudget& next, EnergyAudit& audit)
{
  for (std::size_t i = 0; i < count; ++i)
  {
    ChunkResult& res = results[i];
    audit.absorbed += res.audit.absorbed;
    audit.exited += res.audit.exited;
    audit.terminated += res.audit.terminated;
    audit.capped += res.audit.capped;
    next.absorb(res.children);
  }
}

// One generation, in waves of WaveChunks chunks of rays claimed by the team; after each
// wave (the last included) thread 0 merges it and asks keepGoing. Each thread splats into its own fixed-point
// grid (thread 0 into the result) when memory allows, else all share the result with
// atomic adds; integer sums do not depend on the order, so the field is the same either
// way. Returns false when keepGoing said no.
bool traceGeneration(const TraceContext& c, const RayParts& parts, std::vector<std::int64_t>& fluence, RayBudget& next,
  EnergyAudit& audit, int threads, const std::function<bool()>& keepGoing)
{
  const Concatenation rays(parts);
  const std::size_t count = rays.size();
  const std::size_t chunks = (count + ChunkSize - 1) / ChunkSize;
  const int team = static_cast<int>(std::min<std::size_t>(std::max(threads, 1), chunks));
  const bool privateGrids = team > 1 && c.privateGrids;
  std::vector<std::vector<std::int64_t>> grids(privateGrids ? team - 1 : 0);
  std::vector<ChunkResult> results(std::min(chunks, WaveChunks));
  std::atomic<std::size_t> nextChunk{ 0 };
  std::size_t waveBegin = 0; // written by thread 0 between the barriers only
  bool stop = false, cancelled = false;
  Barrier barrier(team);
  runTeam(team,
    [&](int thread, int)
    {
      std::int64_t* target = fluence.data();
      if (privateGrids && thread > 0)
      {
        grids[thread - 1].assign(fluence.size(), 0);
        target = grids[thread - 1].data();
      }
      const bool atomic = team > 1 && !privateGrids;
      while (!stop)
      {
        const std::size_t waveEnd = std::min(chunks, waveBegin + WaveChunks);
        for (std::size_t ch = nextChunk++; ch < waveEnd; ch = nextChunk++)
        {
          ChunkResult& res = results[ch - waveBegin];
          res = ChunkResult{ EnergyAudit{}, RayBudget(c.spawnFlux, c.childBudget) };
          rays.forEach(ch * ChunkSize, std::min(count, (ch + 1) * ChunkSize),
            [&](const ReflectedRay& ray) { traceRay(c, ray, target, atomic, res); });
        }
        barrier.wait();
        if (thread == 0)
        {
          mergeWave(results, waveEnd - waveBegin, next, audit);
          waveBegin = waveEnd;
          nextChunk = waveBegin;
          cancelled = keepGoing && !keepGoing();
          stop = waveEnd >= chunks || cancelled;
        }
        barrier.wait();
      }
    });
  for (const auto& g : grids)
  {
    for (std::size_t i = 0; i < g.size(); ++i)
    {
      fluence[i] += g[i];
    }
  }
  return !cancelled;
}
} // namespace

bool traceReflectedRays(RayParts rays, const ClassifiedMedium& medium, const InterfaceField& interfaces,
  const AmbientFieldParams& params, std::vector<std::int64_t>& fluence, EnergyAudit& audit, int threads,
  const std::function<bool()>& keepGoing)
{
  const TraceContext c(medium, interfaces, params);
  auto count = [](const RayParts& parts)
  {
    std::size_t n = 0;
    for (const auto& part : parts)
    {
      n += part.size();
    }
    return n;
  };
  for (std::size_t n = count(rays); n > 0; n = count(rays))
  {
    RayBudget next(c.spawnFlux, c.budget);
    if (!traceGeneration(c, rays, fluence, next, audit, threads, keepGoing))
    {
      return false;
    }
    audit.reflectedRays += n;
    audit.terminated += next.terminated();
    audit.budgetDroppedRays += next.dropped();
    rays = next.take();
  }
  return true;
}
} // namespace detail
} // namespace shadowless

// The per-light slice sweep of algorithm.md 2.2.2.
//
// Each light is a collimated beam along d = -omega. Its sweep axis a (the dominant axis
// of omega in cell units, sweepAxis) orders the field's slices from the light side; the
// upstream point x + t omega (t = h_a/|omega_a|) of every cell lies in the previous slice
// at the same in-plane offset for every cell, at most one cell away, so the bilinear
// lookup is a fixed 2x2 stencil with constant weights: a shifted convolution that
// vectorises. Transmittance T then follows Eq 10 along the beam,
// T(x) = T_up(x) (1 - alpha_t(x)), and the field records the incident T_up (Eq 11).
//
// Lights sharing (axis, sign) sweep the slices in the same order and are processed
// together, slice by slice, so each slice of the medium and the accumulator is read
// from memory once per group instead of once per light. x-dominant lights use
// transposed copies so that every slice has a contiguous row direction.
//
// Bilinear weights sum to one both for each reader and for each source cell, so flux
// is conserved exactly inside the grid; the audit counts what enters and leaves at the
// borders and closes to rounding.
//
// The code follows those steps: groupLights (the stencil of each light), a GroupSweep
// per group (its layout, buffers, interface index), sweepGroupThread (sweepRow for each
// row of a thread's row blocks, then finishStep: spawn gathering under the ray budget,
// the audit, progress), then traceGroupReflections, and finally addFromXZY
// un-transposes the x-dominant sums.

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace shadowless
{
namespace detail
{
namespace
{
// Border cells around every slice buffer, all 1: what a stencil reads outside the grid
// is light entering unoccluded from outside. Slicing along sweepAxis bounds the stencil
// offset by one cell, so reads span rows (and columns) -2 ... n + 1 at most; the
// alternative, slicing along omega's dominant axis, puts the upstream point of a slab
// one cell thin up to h_in / h_thin cells away (past any fixed halo, and t then exceeds
// the light's path through the slab), see docs/core.md, "Thin axes".
constexpr int Halo = 2;

// e^x for x <= 0 (x = -inf gives 0), Cephes-style, about 2 ulp; branch-free so that the
// row loop vectorises. Rounding uses the 1.5 * 2^23 trick (no fast-math needed).
inline float expNonPositive(float x)
{
  const float xc = std::max(x, -87.0f);
  const float n = (xc * 1.44269504088896341f + 12582912.0f) - 12582912.0f;
  const float r = xc - n * 0.693359375f + n * 2.12194440e-4f;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  const std::int32_t bits = (static_cast<std::int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  // Below e^-87 (and for -inf, fully opaque) the beam is extinguished.
  const float keep = static_cast<float>(x >= -87.0f);
  return p * scale * keep;
}

struct Stencil
{
  int orow, ocol;           // integer offset of the upstream point's lower corner
  float w00, w01, w10, w11; // bilinear weights (row, col)
};

// ThreadSanitizer instruments the ifunc resolver of target_clones, which the loader runs
// before the sanitizer's runtime is up (GCC 12: a crash at load): one version under TSan.
#if defined(__SANITIZE_THREAD__)
#define SHADOWLESS_TARGET_CLONES
#else
#define SHADOWLESS_TARGET_CLONES __attribute__((target_clones("avx2", "default")))
#endif

// What a cell records of one light: recordLight (SweepInternal.h) with the sweep's
// vectorisable exponential.
struct SweepExp
{
  float operator()(float x) const { return expNonPositive(x); }
};

template <FieldSampling Sampling>
inline float recordAndPass(float up, float lt, float mu, float& out)
{
  return recordLight<Sampling>(up, lt, mu, out, SweepExp{});
}

// The hot loop: T_cur = T_up * e^(l t), V += what the cell records, for one row of one light.
template <FieldSampling Sampling>
inline __attribute__((always_inline)) void rowPlainT(const float* __restrict p0,
  const float* __restrict p1, const Stencil& s, const float* __restrict logT, float t,
  float* __restrict out, float* __restrict acc, int n, float mu)
{
  const float w00 = s.w00, w01 = s.w01, w10 = s.w10, w11 = s.w11;
  for (int c = 0; c < n; ++c)
  {
    const float up = w00 * p0[c] + w01 * p0[c + 1] + w10 * p1[c] + w11 * p1[c + 1];
    acc[c] += recordAndPass<Sampling>(up, logT[c] * t, mu, out[c]);
  }
}

SHADOWLESS_TARGET_CLONES void rowPlain(FieldSampling sampling, const float* __restrict p0,
  const float* __restrict p1, const Stencil& s, const float* __restrict logT, float t, float* __restrict out,
  float* __restrict acc, int n, float mu)
{
  switch (sampling)
  {
    case FieldSampling::EntryExitMean:
      rowPlainT<FieldSampling::EntryExitMean>(p0, p1, s, logT, t, out, acc, n, mu);
      break;
    case FieldSampling::CellCentre:
      rowPlainT<FieldSampling::CellCentre>(p0, p1, s, logT, t, out, acc, n, mu);
      break;
    case FieldSampling::SlabMean:
      rowPlainT<FieldSampling::SlabMean>(p0, p1, s, logT, t, out, acc, n, mu);
      break;
    case FieldSampling::VisibleDepth:
      rowPlainT<FieldSampling::VisibleDepth>(p0, p1, s, logT, t, out, acc, n, mu);
      break;
    default:
      rowPlainT<FieldSampling::SlabEntry>(p0, p1, s, logT, t, out, acc, n, mu);
  }
}

// Rim-aware variant for disc radius scale < 1 and for reflections: cells outside the
// disc's beam get no light, and T_up is kept for the reflection pass.
template <FieldSampling Sampling>
void rowGeneralT(const float* __restrict p0, const float* __restrict p1, const Stencil& s,
  const float* __restrict logT, float t, float* __restrict out, float* __restrict acc,
  float* __restrict upOut, const std::uint8_t* __restrict covered, int n, float mu)
{
  for (int c = 0; c < n; ++c)
  {
    float up = s.w00 * p0[c] + s.w01 * p0[c + 1] + s.w10 * p1[c] + s.w11 * p1[c + 1];
    if (covered && !covered[c])
    {
      up = 0.0f;
    }
    acc[c] += recordAndPass<Sampling>(up, logT[c] * t, mu, out[c]);
    upOut[c] = up;
  }
}

void rowGeneral(FieldSampling sampling, const float* p0, const float* p1, const Stencil& s, const float* logT,
  float t, float* out, float* acc, float* upOut, const std::uint8_t* covered, int n, float mu)
{
  switch (sampling)
  {
    case FieldSampling::EntryExitMean:
      rowGeneralT<FieldSampling::EntryExitMean>(p0, p1, s, logT, t, out, acc, upOut, covered, n, mu);
      break;
    case FieldSampling::CellCentre:
      rowGeneralT<FieldSampling::CellCentre>(p0, p1, s, logT, t, out, acc, upOut, covered, n, mu);
      break;
    case FieldSampling::SlabMean:
      rowGeneralT<FieldSampling::SlabMean>(p0, p1, s, logT, t, out, acc, upOut, covered, n, mu);
      break;
    case FieldSampling::VisibleDepth:
      rowGeneralT<FieldSampling::VisibleDepth>(p0, p1, s, logT, t, out, acc, upOut, covered, n, mu);
      break;
    default:
      rowGeneralT<FieldSampling::SlabEntry>(p0, p1, s, logT, t, out, acc, upOut, covered, n, mu);
  }
}

// How the slices of one group lie in memory: slice axis a, then rows, then contiguous
// columns. z- and y-dominant lights read the native layout; x-dominant lights read a
// transposed copy indexed [x][z][y] so that their rows are contiguous too.
struct SliceLayout
{
  int axis;    // slice axis a
  int rowAxis; // dataset axis of rows
  int colAxis; // dataset axis of columns (contiguous)
  int slices, rows, cols;
  std::size_t sliceStride, rowStride;
  bool transposed;
};

SliceLayout layoutFor(int axis, const FieldGrid& g)
{
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  if (axis == 2)
  {
    return { 2, 1, 0, nz, ny, nx, static_cast<std::size_t>(nx) * ny, static_cast<std::size_t>(nx), false };
  }
  if (axis == 1)
  {
    return { 1, 2, 0, ny, nz, nx, static_cast<std::size_t>(nx), static_cast<std::size_t>(nx) * ny, false };
  }
  return { 0, 2, 1, nx, nz, ny, static_cast<std::size_t>(nz) * ny, static_cast<std::size_t>(ny), true };
}

struct GroupLight
{
  int index; // in the rig
  glm::dvec3 omega;
  float t; // slab thickness along the beam (slabStep)
  float mu; // |omega_a| / |omega| in cell units: the cosine to the sweep axis
  Stencil stencil;
  double fluxArea; // h_r h_c |omega_a|: flux per unit intensity through one slice cell
};

// The upstream point x + t omega of every cell, in the previous slice, as a fixed 2x2
// bilinear stencil (row, column offsets and weights).
GroupLight makeGroupLight(int index, const glm::dvec3& w, int a, const FieldGrid& grid)
{
  const SliceLayout L = layoutFor(a, grid);
  const double t = slabStep(grid, w);
  const double dr = t * w[L.rowAxis] / grid.spacing[L.rowAxis];
  const double dc = t * w[L.colAxis] / grid.spacing[L.colAxis];
  const double fr0 = std::floor(dr), fc0 = std::floor(dc);
  const double fr = dr - fr0, fc = dc - fc0;
  GroupLight gl;
  gl.index = index;
  gl.omega = w;
  gl.t = static_cast<float>(t);
  gl.mu = static_cast<float>(grid.spacing[a] / t);
  gl.stencil = { static_cast<int>(fr0), static_cast<int>(fc0), static_cast<float>((1 - fr) * (1 - fc)),
    static_cast<float>((1 - fr) * fc), static_cast<float>(fr * (1 - fc)), static_cast<float>(fr * fc) };
  gl.fluxArea = grid.spacing[L.rowAxis] * grid.spacing[L.colAxis] * std::abs(w[a]);
  // |dr|, |dc| <= 1 by the choice of a (rounding may give 1 + ulp: floor 1, still in).
  auto inHalo = [](int o) { return o >= -Halo && o <= Halo - 1; };
  if (!inHalo(gl.stencil.orow) || !inHalo(gl.stencil.ocol))
  {
    throw std::logic_error("sweep stencil offset outside the halo: the sweep axis is not the beam's fastest");
  }
  return gl;
}

// Lights that sweep the slices in the same order: groups[a][1] holds the lights whose
// sweep axis is a with omega_a > 0 (swept from the last slice), groups[a][0] the rest.
using LightGroups = std::array<std::array<std::vector<GroupLight>, 2>, 3>;

LightGroups groupLights(const LightRig& rig, const FieldGrid& grid)
{
  LightGroups groups;
  for (int j = 0; j < rig.count(); ++j)
  {
    const glm::dvec3 w = rig.light(j).omega;
    const int a = sweepAxis(grid, w);
    groups[a][w[a] > 0 ? 1 : 0].push_back(makeGroupLight(j, w, a, grid));
  }
  return groups;
}

// Native [z][y][x] to the x-dominant layout [x][z][y].
std::vector<float> transposeToXZY(const std::vector<float>& native, const FieldGrid& grid, int threads)
{
  const int nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
  std::vector<float> out(grid.cellCount());
  parallelFor(threads, static_cast<std::size_t>(nx), 4,
    [&](std::size_t b, std::size_t e)
    {
      for (std::size_t i = b; i < e; ++i)
        for (int k = 0; k < nz; ++k)
          for (int j = 0; j < ny; ++j)
          {
            out[(i * nz + k) * ny + j] = native[(static_cast<std::size_t>(k) * ny + j) * nx + i];
          }
    });
  return out;
}

// Adds an [x][z][y] accumulator into the native one.
void addFromXZY(const std::vector<float>& xzy, std::vector<float>& native, const FieldGrid& grid, int threads)
{
  const int nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
  parallelFor(threads, static_cast<std::size_t>(nz), 4,
    [&](std::size_t b, std::size_t e)
    {
      for (std::size_t k = b; k < e; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i)
          {
            native[(k * ny + j) * nx + i] += xzy[(static_cast<std::size_t>(i) * nz + k) * ny + j];
          }
    });
}

// Whether a point q (relative to the rig centre) lies in the beam cylinder of a light
// along omega whose disc has squared radius rL2 (A3).
inline bool inBeam(const glm::dvec3& q, const glm::dvec3& omega, double rL2)
{
  const double along = glm::dot(q, omega);
  return (glm::dot(q, q) - along * along) <= rL2;
}

constexpr int NotCancelled = std::numeric_limits<int>::max();

// What every group of one sweep shares: the inputs, the rules derived from them, and
// the progress and cancellation state.
struct SweepState
{
  const ClassifiedMedium& medium;
  const FieldGrid& grid;
  const LightRig& rig;
  const AmbientFieldParams& params;
  const InterfaceField* interfaces; // set when reflected rays are traced
  std::vector<std::int64_t>* fluence;
  EnergyAudit& audit;
  int threads;
  bool reflect, rim, doAudit;
  double rL2;            // squared disc radius
  double spawnThreshold; // SpawnEpsilon h^2: the least reflected flux that spawns a ray
  std::size_t totalWork = 0, doneWork = 0; // light-slices
  // Cancellation is requested by thread 0 for a given slice step and honoured by every
  // thread after that step's last barrier: a thread that reads the flag late (after an
  // earlier barrier) must not leave one step before the others, or they would wait at a
  // barrier forever.
  std::atomic<int> cancelStep{ NotCancelled };
};

// Interface cells of a layout, per (slice, row): the only cells that reflect.
struct InterfaceRows
{
  std::vector<std::uint32_t> rowStart, cols;
};

struct GroupSweep;
InterfaceRows indexInterfaces(const GroupSweep& g);

// One group in flight: its layout, its lights' transmittance buffers and their spawns.
struct GroupSweep
{
  SweepState& s;
  const std::vector<GroupLight>& lights;
  SliceLayout L;
  int sign;
  const float* logT; // the medium in this layout
  float* acc;        // the accumulator in this layout
  std::size_t pitch, bufSize;
  // Two transmittance buffers per light, ones everywhere (the halo stays 1: light
  // enters unoccluded from outside the grid).
  std::vector<float> buffers;
  // The rows of a slice fall in `blocks` fixed blocks, whole blocks to a thread, so that
  // a block's spawns, and what the budget keeps of them, do not depend on the threads.
  int blocks;
  int team; // threads sweeping the group (no more than blocks)
  InterfaceRows iface;
  std::size_t blockBudget = 0;        // spawnBlockBudget of the group's ray budget
  std::vector<RayBudget> blockSpawns; // [block], one step, each under blockBudget
  RayBudget groupSpawns;              // one part per light, all steps, under the budget

  GroupSweep(SweepState& state, const std::vector<GroupLight>& groupLights, const SliceLayout& layout, int sgn,
    const float* medium, float* accumulator)
    : s(state)
    , lights(groupLights)
    , L(layout)
    , sign(sgn)
    , logT(medium)
    , acc(accumulator)
    , pitch(static_cast<std::size_t>(layout.cols) + 2 * Halo)
    , bufSize(pitch * (static_cast<std::size_t>(layout.rows) + 2 * Halo))
    , buffers(2 * bufSize * groupLights.size(), 1.0f)
    , blocks(std::min(layout.rows, SpawnBlocks))
    , team(std::max(1, std::min(state.threads, blocks)))
  {
    if (state.reflect)
    {
      const std::size_t budget = reflectedRayBudget(state.grid, state.params, state.medium.budgetCells);
      this->groupSpawns = RayBudget(state.spawnThreshold, budget, static_cast<int>(groupLights.size()));
      this->blockBudget = spawnBlockBudget(budget);
      this->blockSpawns.assign(this->blocks, RayBudget(state.spawnThreshold, this->blockBudget));
      this->iface = indexInterfaces(*this);
    }
  }
  std::size_t blockBegin(int block) const { return static_cast<std::size_t>(this->L.rows) * block / this->blocks; }
  float* buffer(int l, int parity) { return this->buffers.data() + (2 * l + parity) * this->bufSize; }
  int sliceOfStep(int step) const { return this->sign ? this->L.slices - 1 - step : step; }
  // Cell centre relative to the rig centre.
  glm::dvec3 cellPos(int slice, int row, int col) const
  {
    glm::dvec3 idx;
    idx[this->L.axis] = slice;
    idx[this->L.rowAxis] = row;
    idx[this->L.colAxis] = col;
    return this->s.grid.origin + (idx + 0.5) * this->s.grid.spacing - this->s.rig.center();
  }
  std::size_t nativeIndex(int slice, int row, int col) const
  {
    int ijk[3];
    ijk[this->L.axis] = slice;
    ijk[this->L.rowAxis] = row;
    ijk[this->L.colAxis] = col;
    return (static_cast<std::size_t>(ijk[2]) * this->s.grid.dims[1] + ijk[1]) * this->s.grid.dims[0] + ijk[0];
  }
};

InterfaceRows indexInterfaces(const GroupSweep& g)
{
  InterfaceRows iface;
  const int R = g.L.rows, C = g.L.cols;
  iface.rowStart.assign(static_cast<std::size_t>(g.L.slices) * R + 1, 0);
  for (int sl = 0; sl < g.L.slices; ++sl)
    for (int r = 0; r < R; ++r)
    {
      for (int c = 0; c < C; ++c)
      {
        const std::size_t cell = g.nativeIndex(sl, r, c);
        if (g.s.medium.mask[cell] && g.s.interfaces->g[cell] > 0.0f)
        {
          iface.cols.push_back(static_cast<std::uint32_t>(c));
        }
      }
      iface.rowStart[static_cast<std::size_t>(sl) * R + r + 1] = static_cast<std::uint32_t>(iface.cols.size());
    }
  return iface;
}

// Where a row of one light reads the previous slice and writes the current one.
struct RowBuffers
{
  const float* p0; // previous slice, stencil row orow
  const float* p1; // previous slice, stencil row orow + 1
  float* out;      // current slice
};

RowBuffers rowBuffers(GroupSweep& g, int l, int parity, std::size_t r)
{
  const Stencil& s = g.lights[l].stencil;
  const float* prev = g.buffer(l, parity);
  float* cur = g.buffer(l, parity ^ 1);
  const float* p0 = prev + (r + Halo + s.orow) * g.pitch + Halo + s.ocol;
  return { p0, p0 + g.pitch, cur + (r + Halo) * g.pitch + Halo };
}

// Per-thread scratch rows for the rim and reflection paths.
struct RowScratch
{
  std::vector<float> up;             // T_up of the row
  std::vector<std::uint8_t> covered; // 1 where the cell lies in the light's beam
};

void markCovered(const GroupSweep& g, const GroupLight& gl, int slice, int r, std::uint8_t* covered)
{
  const glm::dvec3 q0 = g.cellPos(slice, r, 0);
  glm::dvec3 e(0.0);
  e[g.L.colAxis] = g.s.grid.spacing[g.L.colAxis];
  for (int c = 0; c < g.L.cols; ++c)
  {
    covered[c] = inBeam(q0 + double(c) * e, gl.omega, g.s.rL2) ? 1 : 0;
  }
}

// Spawn the reflected rays of one row of light l (Eq 9): only interface cells (mask and
// g > 0) can reflect, so only those are visited.
void spawnFromRow(GroupSweep& g, int block, int l, int slice, std::size_t r, const RowBuffers& b, const float* upRow)
{
  const GroupLight& gl = g.lights[l];
  const Stencil& s = gl.stencil;
  const glm::dvec3 d = -gl.omega;
  const InterfaceField& f = *g.s.interfaces;
  RayBudget& spawns = g.blockSpawns[block];
  const std::size_t rowId = static_cast<std::size_t>(slice) * g.L.rows + r;
  for (std::uint32_t q = g.iface.rowStart[rowId]; q < g.iface.rowStart[rowId + 1]; ++q)
  {
    const int c = static_cast<int>(g.iface.cols[q]);
    const std::size_t cell = g.nativeIndex(slice, static_cast<int>(r), c);
    const float up = upRow ? upRow[c] : s.w00 * b.p0[c] + s.w01 * b.p0[c + 1] + s.w10 * b.p1[c] + s.w11 * b.p1[c + 1];
    const double dPhi = gl.fluxArea * (static_cast<double>(up) - b.out[c]);
    const double phiR = cellReflectance(f, cell, d, g.s.params.f0) * dPhi;
    if (phiR >= g.s.spawnThreshold)
    {
      const glm::dvec3 n(f.nx[cell], f.ny[cell], f.nz[cell]);
      ReflectedRay ray;
      ray.origin = g.cellPos(slice, static_cast<int>(r), c) + g.s.rig.center();
      ray.direction = glm::normalize(d - 2.0 * glm::dot(d, n) * n);
      ray.flux = phiR;
      ray.generation = 1;
      ray.light = l;
      spawns.add(ray);
    }
  }
}

// One row of every light of the group (rows outside, lights inside: the accumulator and
// medium rows stay in L1 while every light updates them).
void sweepRow(GroupSweep& g, int block, int slice, int parity, std::size_t r, RowScratch& scratch)
{
  const std::size_t offset = slice * g.L.sliceStride + r * g.L.rowStride;
  const float* lt = g.logT + offset;
  float* ac = g.acc + offset;
  const int C = g.L.cols;
  for (int l = 0; l < static_cast<int>(g.lights.size()); ++l)
  {
    const GroupLight& gl = g.lights[l];
    const RowBuffers b = rowBuffers(g, l, parity, r);
    if (g.s.rim)
    {
      markCovered(g, gl, slice, static_cast<int>(r), scratch.covered.data());
      rowGeneral(g.s.params.sampling, b.p0, b.p1, gl.stencil, lt, gl.t, b.out, ac, scratch.up.data(), scratch.covered.data(), C, gl.mu);
    }
    else
    {
      rowPlain(g.s.params.sampling, b.p0, b.p1, gl.stencil, lt, gl.t, b.out, ac, C, gl.mu);
    }
    if (g.s.reflect)
    {
      spawnFromRow(g, block, l, slice, r, b, g.s.rim ? scratch.up.data() : nullptr);
    }
  }
}

// Energy audit of light l at one step (algorithm.md 2.2.2): emission (stencil reads that
// fall in the halo, inside the beam), rim clipping, absorption and sub-threshold
// reflection T_up - T, and exits (flux whose readers fall outside the grid).
void auditCells(GroupSweep& g, int l, int step, int slice, int parity)
{
  static const int dro[4] = { 0, 0, 1, 1 }, dco[4] = { 0, 1, 0, 1 };
  SweepState& s = g.s;
  const GroupLight& gl = g.lights[l];
  const Stencil& st = gl.stencil;
  const float* prev = g.buffer(l, parity);
  const float* cur = g.buffer(l, parity ^ 1);
  const double A = gl.fluxArea;
  const double w[4] = { st.w00, st.w01, st.w10, st.w11 };
  const int R = g.L.rows, C = g.L.cols;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c)
    {
      double halo = 0.0, inner = 0.0;
      for (int k = 0; k < 4; ++k)
      {
        const int rr = r + st.orow + dro[k], cc = c + st.ocol + dco[k];
        if (step == 0 || rr < 0 || rr >= R || cc < 0 || cc >= C)
        {
          halo += w[k];
        }
        else
        {
          inner += w[k] * prev[(rr + Halo) * g.pitch + Halo + cc];
        }
      }
      if (s.rim && !inBeam(g.cellPos(slice, r, c), gl.omega, s.rL2))
      {
        s.audit.clipped += A * inner;
        continue;
      }
      s.audit.emitted += A * halo;
      const double lost = halo + inner - cur[(r + Halo) * g.pitch + Halo + c];
      double f = 0.0;
      if (s.reflect)
      {
        const std::size_t cell = g.nativeIndex(slice, r, c);
        if (s.medium.mask[cell])
        {
          f = cellReflectance(*s.interfaces, cell, -gl.omega, s.params.f0);
        }
        const double phiR = f * A * lost;
        if (phiR < s.spawnThreshold)
        {
          s.audit.terminated += phiR;
        }
      }
      s.audit.absorbed += (1.0 - f) * A * lost;
    }
}

void auditExits(GroupSweep& g, int l, int step, int parity)
{
  static const int dro[4] = { 0, 0, 1, 1 }, dco[4] = { 0, 1, 0, 1 };
  const Stencil& st = g.lights[l].stencil;
  const double A = g.lights[l].fluxArea;
  const double w[4] = { st.w00, st.w01, st.w10, st.w11 };
  const int R = g.L.rows, C = g.L.cols;
  if (step > 0)
  {
    // Flux of the previous slice whose readers fall outside the grid.
    const float* prev = g.buffer(l, parity);
    for (int r = 0; r < R; ++r)
      for (int c = 0; c < C; ++c)
      {
        const double v = prev[(r + Halo) * g.pitch + Halo + c];
        for (int k = 0; k < 4; ++k)
        {
          const int rr = r - st.orow - dro[k], cc = c - st.ocol - dco[k];
          if (rr < 0 || rr >= R || cc < 0 || cc >= C)
          {
            g.s.audit.exited += A * w[k] * v;
          }
        }
      }
  }
  if (step == g.L.slices - 1)
  {
    // What leaves through the last slice.
    const float* cur = g.buffer(l, parity ^ 1);
    for (int r = 0; r < R; ++r)
      for (int c = 0; c < C; ++c)
      {
        g.s.audit.exited += A * cur[(r + Halo) * g.pitch + Halo + c];
      }
  }
}

// Moves one step's spawns to the group's lists, block after block (so each light's rays
// stay in row order), and opens the next step's block lists at the group's threshold.
void gatherSpawns(GroupSweep& g)
{
  for (RayBudget& block : g.blockSpawns)
  {
    g.groupSpawns.absorb(block);
    block = RayBudget(g.s.spawnThreshold, g.blockBudget);
    block.raiseTo(g.groupSpawns.threshold());
  }
}

// Thread 0, after a step: records progress and requests cancellation when the callback
// returns false.
void reportProgress(SweepState& s, std::size_t lights, int step)
{
  if (!s.params.progress)
  {
    return;
  }
  s.doneWork += lights;
  if (!s.params.progress(static_cast<double>(s.doneWork) / s.totalWork))
  {
    s.cancelStep = step;
  }
}

// Thread 0, between the two barriers of a step: the serial part (spawn gathering in a
// fixed order, the audit, progress).
void finishStep(GroupSweep& g, int step, int slice, int parity)
{
  if (g.s.reflect)
  {
    gatherSpawns(g);
  }
  for (int l = 0; g.s.doAudit && l < static_cast<int>(g.lights.size()); ++l)
  {
    auditCells(g, l, step, slice, parity);
    auditExits(g, l, step, parity);
  }
  reportProgress(g.s, g.lights.size(), step);
}

// One thread of the group's team: its rows of every slice, step by step. Without the
// audit and reflections a step needs one barrier; with them, thread 0 finishes the step
// alone between two.
void sweepGroupThread(GroupSweep& g, Barrier& barrier, int thread)
{
  const bool serialPhase = g.s.doAudit || g.s.reflect;
  const auto myBlocks = partition(static_cast<std::size_t>(g.blocks), thread, g.team);
  RowScratch scratch;
  scratch.up.resize(g.L.cols);
  scratch.covered.resize(g.s.rim ? g.L.cols : 0);
  for (int step = 0; step < g.L.slices; ++step)
  {
    const int slice = g.sliceOfStep(step);
    const int parity = step & 1;
    for (std::size_t b = myBlocks.first; b < myBlocks.second; ++b)
    {
      for (std::size_t r = g.blockBegin(b); r < g.blockBegin(b + 1); ++r)
      {
        sweepRow(g, static_cast<int>(b), slice, parity, r, scratch);
      }
    }
    if (thread == 0 && !serialPhase)
    {
      reportProgress(g.s, g.lights.size(), step); // before the barrier: every thread reads the flag after it
    }
    barrier.wait();
    if (serialPhase)
    {
      if (thread == 0)
      {
        finishStep(g, step, slice, parity);
      }
      barrier.wait();
    }
    if (g.s.cancelStep.load() <= step)
    {
      return;
    }
  }
}

// Traces the group's reflected rays (Eqs 8 to 11) after its sweep, in light order; the
// progress callback, asked between waves of rays, may cancel. Returns false then.
bool traceGroupReflections(GroupSweep& g, double* reflectSeconds)
{
  SweepState& s = g.s;
  s.audit.terminated += g.groupSpawns.terminated(); // first-generation rays the budget dropped
  s.audit.budgetDroppedRays += g.groupSpawns.dropped();
  const auto t0 = std::chrono::steady_clock::now();
  const bool done = traceReflectedRays(g.groupSpawns.take(), s.medium, *s.interfaces, s.params, *s.fluence, s.audit,
    s.threads, [&s] { return !s.params.progress || s.params.progress(static_cast<double>(s.doneWork) / s.totalWork); });
  if (reflectSeconds)
  {
    *reflectSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return done;
}
} // namespace

bool sweepLights(const ClassifiedMedium& medium, const LightRig& rig, const AmbientFieldParams& params,
  const InterfaceField* interfaces, std::vector<float>& incident, std::vector<std::int64_t>* fluence,
  EnergyAudit& audit, int threads, double* reflectSeconds)
{
  const FieldGrid& grid = medium.grid;
  const double hMin = std::min({ grid.spacing.x, grid.spacing.y, grid.spacing.z });
  SweepState s{ medium, grid, rig, params, interfaces, fluence, audit, threads,
    /* reflect */ interfaces != nullptr && params.f0 > 0.0,
    /* rim */ discsHaveRim(rig),
    /* doAudit */ params.energyAudit,
    /* rL2 */ rig.discRadius() * rig.discRadius(),
    /* spawnThreshold */ params.spawnEpsilon * hMin * hMin };
  const LightGroups groups = groupLights(rig, grid);
  for (int a = 0; a < 3; ++a)
    for (int sgn = 0; sgn < 2; ++sgn)
    {
      s.totalWork += groups[a][sgn].size() * static_cast<std::size_t>(layoutFor(a, grid).slices);
    }
  // The transposed medium and accumulator of the x-dominant lights.
  const bool needXZY = !groups[0][0].empty() || !groups[0][1].empty();
  std::vector<float> logTxzy, accXzy;
  if (needXZY)
  {
    logTxzy = transposeToXZY(medium.logTransmittance, grid, threads);
    accXzy.assign(grid.cellCount(), 0.0f);
  }
  for (int a = 2; a >= 0; --a)
    for (int sgn = 0; sgn < 2; ++sgn)
    {
      if (groups[a][sgn].empty())
      {
        continue;
      }
      const SliceLayout L = layoutFor(a, grid);
      GroupSweep g{ s, groups[a][sgn], L, sgn, L.transposed ? logTxzy.data() : medium.logTransmittance.data(),
        L.transposed ? accXzy.data() : incident.data() };
      Barrier barrier(g.team);
      runTeam(g.team, [&](int thread, int) { sweepGroupThread(g, barrier, thread); });
      if (s.cancelStep.load() != NotCancelled)
      {
        return false;
      }
      if (s.reflect && !traceGroupReflections(g, reflectSeconds))
      {
        return false;
      }
    }
  if (needXZY)
  {
    addFromXZY(accXzy, incident, grid, threads);
  }
  return true;
}
} // namespace detail
} // namespace shadowless

// The per-light slice sweep of algorithm.md 2.2.2.
//
// Each light is a collimated beam along d = -omega. Its dominant axis a orders the
// field's slices from the light side; the upstream point x + t omega (t = h_a/|omega_a|)
// of every cell lies in the previous slice at the same in-plane offset for every cell,
// so the bilinear lookup is a fixed 2x2 stencil with constant weights: a shifted
// convolution that vectorises. Transmittance T then follows Eq 10 along the beam,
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

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

namespace shadowless
{
namespace detail
{
namespace
{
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

// The hot loop: T_cur = T_up * e^(l t), V += T_up, for one row of one light.
SHADOWLESS_TARGET_CLONES void rowPlain(const float* __restrict p0,
  const float* __restrict p1, const Stencil& s, const float* __restrict logT, float t,
  float* __restrict out, float* __restrict acc, int n)
{
  const float w00 = s.w00, w01 = s.w01, w10 = s.w10, w11 = s.w11;
  for (int c = 0; c < n; ++c)
  {
    const float up = w00 * p0[c] + w01 * p0[c + 1] + w10 * p1[c] + w11 * p1[c + 1];
    out[c] = up * expNonPositive(logT[c] * t);
    acc[c] += up;
  }
}

// Rim-aware variant for disc radius scale < 1 and for reflections: cells outside the
// disc's beam get no light, and T_up is kept for the reflection pass.
void rowGeneral(const float* __restrict p0, const float* __restrict p1, const Stencil& s,
  const float* __restrict logT, float t, float* __restrict out, float* __restrict acc,
  float* __restrict upOut, const std::uint8_t* __restrict covered, int n)
{
  for (int c = 0; c < n; ++c)
  {
    float up = s.w00 * p0[c] + s.w01 * p0[c + 1] + s.w10 * p1[c] + s.w11 * p1[c + 1];
    if (covered && !covered[c])
    {
      up = 0.0f;
    }
    out[c] = up * expNonPositive(logT[c] * t);
    acc[c] += up;
    upOut[c] = up;
  }
}

struct SliceLayout
{
  int axis;      // slice axis a
  int rowAxis;   // dataset axis of rows
  int colAxis;   // dataset axis of columns (contiguous)
  int slices, rows, cols;
  std::size_t sliceStride, rowStride;
  bool transposed;
};

SliceLayout layoutFor(int axis, const FieldGrid& g)
{
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  SliceLayout L;
  L.axis = axis;
  if (axis == 2)
  {
    L = { 2, 1, 0, nz, ny, nx, static_cast<std::size_t>(nx) * ny, static_cast<std::size_t>(nx), false };
  }
  else if (axis == 1)
  {
    L = { 1, 2, 0, ny, nz, nx, static_cast<std::size_t>(nx), static_cast<std::size_t>(nx) * ny, false };
  }
  else
  {
    // Transposed copy, index [x][z][y].
    L = { 0, 2, 1, nx, nz, ny, static_cast<std::size_t>(nz) * ny, static_cast<std::size_t>(ny), true };
  }
  return L;
}

struct GroupLight
{
  int index;  // in the rig
  glm::dvec3 omega;
  float t;
  Stencil stencil;
  double fluxArea; // h_r h_c |omega_a|: flux per unit intensity through one slice cell
  // cover: rho^2(col) = q0 + q1 col + q2 col^2 per row (computed per row)
};

struct RowGeometry
{
  // Cell centre of (slice, row, col=0) relative to the rig centre, and column step.
  glm::dvec3 base;
  glm::dvec3 colStep;
};
} // namespace

bool sweepLights(const ClassifiedMedium& medium, const LightRig& rig, const AmbientFieldParams& params,
  const InterfaceField* interfaces, std::vector<float>& incident, std::vector<std::int64_t>* fluence,
  EnergyAudit& audit, int threads, double* reflectSeconds)
{
  const FieldGrid& grid = medium.grid;
  const int nx = grid.dims[0], ny = grid.dims[1];
  const bool reflect = interfaces != nullptr && params.f0 > 0.0;
  const bool rim = rig.discRadius() < rig.boundingRadius() * (1.0 - 1e-12);
  const bool doAudit = params.energyAudit;
  const double rL2 = rig.discRadius() * rig.discRadius();
  const double hMin = std::min({ grid.spacing.x, grid.spacing.y, grid.spacing.z });
  const double spawnThreshold = params.spawnEpsilon * hMin * hMin;

  // Group lights by (dominant axis, sign of omega along it).
  std::vector<GroupLight> groups[3][2];
  for (int j = 0; j < rig.count(); ++j)
  {
    const glm::dvec3 w = rig.light(j).omega;
    int a = 0;
    for (int k = 1; k < 3; ++k)
    {
      if (std::abs(w[k]) > std::abs(w[a]))
      {
        a = k;
      }
    }
    const SliceLayout L = layoutFor(a, grid);
    const double t = grid.spacing[a] / std::abs(w[a]);
    const double dr = t * w[L.rowAxis] / grid.spacing[L.rowAxis];
    const double dc = t * w[L.colAxis] / grid.spacing[L.colAxis];
    GroupLight gl;
    gl.index = j;
    gl.omega = w;
    gl.t = static_cast<float>(t);
    const double fr0 = std::floor(dr), fc0 = std::floor(dc);
    const double fr = dr - fr0, fc = dc - fc0;
    gl.stencil = { static_cast<int>(fr0), static_cast<int>(fc0), static_cast<float>((1 - fr) * (1 - fc)),
      static_cast<float>((1 - fr) * fc), static_cast<float>(fr * (1 - fc)), static_cast<float>(fr * fc) };
    gl.fluxArea = grid.spacing[L.rowAxis] * grid.spacing[L.colAxis] * std::abs(w[a]);
    groups[a][w[a] > 0 ? 1 : 0].push_back(gl);
  }

  // Transposed medium and accumulator for x-dominant lights.
  const bool needT = !groups[0][0].empty() || !groups[0][1].empty();
  std::vector<float> logT_t, acc_t;
  if (needT)
  {
    const int nz = grid.dims[2];
    logT_t.resize(grid.cellCount());
    acc_t.assign(grid.cellCount(), 0.0f);
    parallelFor(threads, static_cast<std::size_t>(nx), 4,
      [&](std::size_t b, std::size_t e)
      {
        for (std::size_t i = b; i < e; ++i)
          for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
            {
              logT_t[(i * nz + k) * ny + j] = medium.logTransmittance[(static_cast<std::size_t>(k) * ny + j) * nx + i];
            }
      });
  }

  std::size_t totalWork = 0, doneWork = 0;
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s)
    {
      totalWork += groups[a][s].size() * static_cast<std::size_t>(layoutFor(a, grid).slices);
    }
  // Cancellation is requested by thread 0 for a given slice step and honoured by every
  // thread after that step's last barrier: a thread that reads the flag late (after an
  // earlier barrier) must not leave one step before the others, or they would wait at a
  // barrier forever.
  constexpr int NotCancelled = std::numeric_limits<int>::max();
  std::atomic<int> cancelStep{ NotCancelled };

  for (int a = 2; a >= 0; --a)
  {
    for (int sgn = 0; sgn < 2; ++sgn)
    {
      auto& lights = groups[a][sgn];
      if (lights.empty())
      {
        continue;
      }
      const SliceLayout L = layoutFor(a, grid);
      const float* logT = L.transposed ? logT_t.data() : medium.logTransmittance.data();
      float* acc = L.transposed ? acc_t.data() : incident.data();
      const int R = L.rows, C = L.cols;
      const std::size_t pitch = static_cast<std::size_t>(C) + 2 * Halo;
      const std::size_t bufSize = pitch * (static_cast<std::size_t>(R) + 2 * Halo);
      const int nl = static_cast<int>(lights.size());
      // Two transmittance buffers per light, ones everywhere (the halo stays 1: light
      // enters unoccluded from outside the grid).
      std::vector<float> buffers(2 * bufSize * nl, 1.0f);
      auto buf = [&](int l, int parity) { return buffers.data() + (2 * l + parity) * bufSize; };
      const int teamThreads = std::max(1, std::min(threads, R));
      // Per-light, per-thread spawned rays of the current slice; per-thread scratch rows.
      std::vector<std::vector<std::vector<ReflectedRay>>> sliceSpawns(
        reflect ? nl : 0, std::vector<std::vector<ReflectedRay>>(teamThreads));
      std::vector<std::vector<ReflectedRay>> groupSpawns(reflect ? nl : 0);
      const bool serialPhase = doAudit || reflect;
      Barrier barrier(teamThreads);

      // Cell centre of (slice, row, 0) relative to the rig centre; cell index in native layout.
      auto cellPos = [&](int slice, int row, int col)
      {
        glm::dvec3 idx;
        idx[L.axis] = slice;
        idx[L.rowAxis] = row;
        idx[L.colAxis] = col;
        return grid.origin + (idx + 0.5) * grid.spacing - rig.center();
      };
      auto nativeIndex = [&](int slice, int row, int col)
      {
        int ijk[3];
        ijk[L.axis] = slice;
        ijk[L.rowAxis] = row;
        ijk[L.colAxis] = col;
        return (static_cast<std::size_t>(ijk[2]) * ny + ijk[1]) * nx + ijk[0];
      };

      // Interface cells of this layout, per (slice, row): the only cells that reflect.
      struct InterfaceRows
      {
        std::vector<std::uint32_t> rowStart, cols;
      } iface;
      if (reflect)
      {
        iface.rowStart.assign(static_cast<std::size_t>(L.slices) * R + 1, 0);
        for (int sl = 0; sl < L.slices; ++sl)
          for (int r = 0; r < R; ++r)
          {
            for (int c = 0; c < C; ++c)
            {
              const std::size_t cell = nativeIndex(sl, r, c);
              if (medium.mask[cell] && interfaces->g[cell] > 0.0f)
              {
                iface.cols.push_back(static_cast<std::uint32_t>(c));
              }
            }
            iface.rowStart[static_cast<std::size_t>(sl) * R + r + 1] = static_cast<std::uint32_t>(iface.cols.size());
          }
      }

      runTeam(teamThreads,
        [&](int thread, int)
        {
          const auto rows = partition(static_cast<std::size_t>(R), thread, teamThreads);
          std::vector<float> upRow(C), coverRow(0);
          std::vector<std::uint8_t> covered(rim ? C : 0);
          for (int step = 0; step < L.slices; ++step)
          {
            const int slice = sgn ? L.slices - 1 - step : step;
            const int parity = step & 1;
            const std::size_t sliceOff = slice * L.sliceStride;
            // Rows outside, lights inside: the accumulator and medium rows stay in L1
            // while every light of the group updates them.
            for (std::size_t r = rows.first; r < rows.second; ++r)
            {
              const float* lt = logT + sliceOff + r * L.rowStride;
              float* ac = acc + sliceOff + r * L.rowStride;
              for (int l = 0; l < nl; ++l)
              {
                const GroupLight& gl = lights[l];
                const float* prev = buf(l, parity);
                float* cur = buf(l, parity ^ 1);
                const Stencil& s = gl.stencil;
                const glm::dvec3 d = -gl.omega;
                const float* p0 = prev + (r + Halo + s.orow) * pitch + Halo + s.ocol;
                const float* p1 = p0 + pitch;
                float* out = cur + (r + Halo) * pitch + Halo;
                if (!rim && !reflect)
                {
                  rowPlain(p0, p1, s, lt, gl.t, out, ac, C);
                  continue;
                }
                if (rim)
                {
                  const glm::dvec3 q0 = cellPos(slice, static_cast<int>(r), 0);
                  glm::dvec3 e(0.0);
                  e[L.colAxis] = grid.spacing[L.colAxis];
                  for (int c = 0; c < C; ++c)
                  {
                    const glm::dvec3 q = q0 + double(c) * e;
                    const double along = glm::dot(q, gl.omega);
                    covered[c] = (glm::dot(q, q) - along * along) <= rL2 ? 1 : 0;
                  }
                }
                if (rim)
                {
                  rowGeneral(p0, p1, s, lt, gl.t, out, ac, upRow.data(), covered.data(), C);
                }
                else
                {
                  rowPlain(p0, p1, s, lt, gl.t, out, ac, C);
                }
                if (reflect)
                {
                  // Only interface cells (mask and g > 0) can reflect: visit just those.
                  auto& spawns = sliceSpawns[l][thread];
                  const std::size_t rowId = static_cast<std::size_t>(slice) * R + r;
                  for (std::uint32_t q = iface.rowStart[rowId]; q < iface.rowStart[rowId + 1]; ++q)
                  {
                    const int c = static_cast<int>(iface.cols[q]);
                    const std::size_t cell = nativeIndex(slice, static_cast<int>(r), c);
                    const float up = rim ? upRow[c]
                                         : s.w00 * p0[c] + s.w01 * p0[c + 1] + s.w10 * p1[c] + s.w11 * p1[c + 1];
                    const double dPhi = gl.fluxArea * (static_cast<double>(up) - out[c]);
                    const double phiR = cellReflectance(*interfaces, cell, d, params.f0) * dPhi;
                    if (phiR >= spawnThreshold)
                    {
                      const glm::dvec3 n(interfaces->nx[cell], interfaces->ny[cell], interfaces->nz[cell]);
                      ReflectedRay ray;
                      ray.origin = cellPos(slice, static_cast<int>(r), c) + rig.center();
                      ray.direction = glm::normalize(d - 2.0 * glm::dot(d, n) * n);
                      ray.flux = phiR;
                      ray.generation = 1;
                      spawns.push_back(ray);
                    }
                  }
                }
              }
            }
            if (thread == 0 && params.progress && !serialPhase)
            {
              // Before the barrier: every thread reads the flag after it.
              doneWork += nl;
              if (!params.progress(static_cast<double>(doneWork) / totalWork))
              {
                cancelStep = step;
              }
            }
            barrier.wait();
            if (serialPhase)
            {
              if (thread == 0)
              {
                for (int l = 0; l < nl; ++l)
                {
                  const GroupLight& gl = lights[l];
                  const float* prev = buf(l, parity);
                  const float* cur = buf(l, parity ^ 1);
                  const Stencil& s = gl.stencil;
                  const glm::dvec3 d = -gl.omega;
                  if (reflect)
                  {
                    for (auto& v : sliceSpawns[l])
                    {
                      groupSpawns[l].insert(groupSpawns[l].end(), v.begin(), v.end());
                      v.clear();
                    }
                  }
                  if (!doAudit)
                  {
                    continue;
                  }
                  const double A = gl.fluxArea;
                  const int dro[4] = { 0, 0, 1, 1 }, dco[4] = { 0, 1, 0, 1 };
                  const double w[4] = { s.w00, s.w01, s.w10, s.w11 };
                  for (int r = 0; r < R; ++r)
                    for (int c = 0; c < C; ++c)
                    {
                      double halo = 0.0, inner = 0.0;
                      for (int k = 0; k < 4; ++k)
                      {
                        const int rr = r + s.orow + dro[k], cc = c + s.ocol + dco[k];
                        const bool outside = step == 0 || rr < 0 || rr >= R || cc < 0 || cc >= C;
                        if (outside)
                        {
                          halo += w[k];
                        }
                        else
                        {
                          inner += w[k] * prev[(rr + Halo) * pitch + Halo + cc];
                        }
                      }
                      bool cov = true;
                      if (rim)
                      {
                        const glm::dvec3 q = cellPos(slice, r, c);
                        const double along = glm::dot(q, gl.omega);
                        cov = (glm::dot(q, q) - along * along) <= rL2;
                      }
                      if (!cov)
                      {
                        audit.clipped += A * inner;
                        continue;
                      }
                      audit.emitted += A * halo;
                      const double up = halo + inner;
                      const double lost = up - cur[(r + Halo) * pitch + Halo + c];
                      double f = 0.0;
                      if (reflect)
                      {
                        const std::size_t cell = nativeIndex(slice, r, c);
                        if (medium.mask[cell])
                        {
                          f = cellReflectance(*interfaces, cell, d, params.f0);
                        }
                        const double phiR = f * A * lost;
                        if (phiR < spawnThreshold)
                        {
                          audit.terminated += phiR;
                        }
                      }
                      audit.absorbed += (1.0 - f) * A * lost;
                    }
                  if (step > 0)
                  {
                    // Flux of the previous slice whose readers fall outside the grid.
                    for (int r = 0; r < R; ++r)
                      for (int c = 0; c < C; ++c)
                      {
                        const double v = prev[(r + Halo) * pitch + Halo + c];
                        for (int k = 0; k < 4; ++k)
                        {
                          const int rr = r - s.orow - dro[k], cc = c - s.ocol - dco[k];
                          if (rr < 0 || rr >= R || cc < 0 || cc >= C)
                          {
                            audit.exited += A * w[k] * v;
                          }
                        }
                      }
                  }
                  if (step == L.slices - 1)
                  {
                    for (int r = 0; r < R; ++r)
                      for (int c = 0; c < C; ++c)
                      {
                        audit.exited += A * cur[(r + Halo) * pitch + Halo + c];
                      }
                  }
                }
                if (params.progress)
                {
                  doneWork += nl;
                  if (!params.progress(static_cast<double>(doneWork) / totalWork))
                  {
                    cancelStep = step;
                  }
                }
              }
              barrier.wait();
            }
            if (cancelStep.load() <= step)
            {
              return;
            }
          }
        });
      if (cancelStep.load() != NotCancelled)
      {
        return false;
      }
      if (reflect)
      {
        std::vector<ReflectedRay> rays;
        for (auto& v : groupSpawns)
        {
          rays.insert(rays.end(), v.begin(), v.end());
          std::vector<ReflectedRay>().swap(v);
        }
        const auto t0 = std::chrono::steady_clock::now();
        traceReflectedRays(std::move(rays), medium, *interfaces, params, *fluence, audit, threads);
        if (reflectSeconds)
        {
          *reflectSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
      }
    }
  }

  if (needT)
  {
    const int nz = grid.dims[2];
    parallelFor(threads, static_cast<std::size_t>(nz), 4,
      [&](std::size_t b, std::size_t e)
      {
        for (std::size_t k = b; k < e; ++k)
          for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i)
            {
              incident[(k * ny + j) * nx + i] += acc_t[(static_cast<std::size_t>(i) * nz + k) * ny + j];
            }
      });
  }
  return true;
}
} // namespace detail
} // namespace shadowless

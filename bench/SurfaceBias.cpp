// shadowless-surface-bias: the ambient field's error at the points the viewer sees and
// in the tissue, against a field-free ground truth (Testing/Core/SurfaceBias.h), for
// field scales and sampling rules; one JSON line per configuration on stdout.
//
//   shadowless-surface-bias --raw FILE --type int16|float32 --dims NX,NY,NZ
//       --spacing SX,SY,SZ [--opacity X:A,...] [--scales 1,0.5,0.25]
//       [--samplings slab-entry,cell-centre] [--pixels 24] [--points 500]
//       [--directions 128] [--views AZ:EL,...] [--lights 72]
//       [--ripple-view AZ:EL [--ripple-pixels 192] [--image PREFIX]]
//       [--interpolation masked-trilinear|idw|trilinear]
//
// bench/bench_surface_bias.py reads the NRRD volumes, writes the raw file and the
// report (docs/bench-surface-bias.md).

#include "SurfaceBias.h"

#include "shadowless/AmbientField.h"
#include "shadowless/Enums.h"
#include "shadowless/TransferFunction.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
std::vector<std::string> split(const std::string& s, char sep)
{
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
  {
    out.push_back(item);
  }
  return out;
}

glm::dvec3 vec3Arg(const std::string& s)
{
  const auto v = split(s, ',');
  if (v.size() != 3)
  {
    throw std::invalid_argument("expected three comma-separated numbers, got '" + s + "'");
  }
  return { std::stod(v[0]), std::stod(v[1]), std::stod(v[2]) };
}

struct Args
{
  std::map<std::string, std::string> kv;
  std::string get(const std::string& k, const std::string& def) const
  {
    const auto it = kv.find(k);
    return it == kv.end() ? def : it->second;
  }
};

struct RawVolume
{
  std::vector<char> bytes;
  VolumeView view;
};

RawVolume readRaw(const Args& a)
{
  RawVolume v;
  const glm::dvec3 dims = vec3Arg(a.get("--dims", ""));
  v.view.dims = { static_cast<int>(dims.x), static_cast<int>(dims.y), static_cast<int>(dims.z) };
  v.view.spacing = vec3Arg(a.get("--spacing", "1,1,1"));
  v.view.origin = glm::dvec3(0.0);
  const std::string type = a.get("--type", "int16");
  v.view.type = type == "float32" ? ScalarType::Float32 : ScalarType::Int16;
  const std::size_t n = static_cast<std::size_t>(v.view.dims[0]) * v.view.dims[1] * v.view.dims[2];
  v.bytes.resize(n * (type == "float32" ? 4 : 2));
  std::ifstream f(a.get("--raw", ""), std::ios::binary);
  if (!f.read(v.bytes.data(), static_cast<std::streamsize>(v.bytes.size())))
  {
    throw std::invalid_argument("cannot read " + std::to_string(v.bytes.size()) + " bytes from --raw");
  }
  v.view.data = v.bytes.data();
  return v;
}

std::vector<Camera> cameras(const std::string& views, const Box& box)
{
  std::vector<Camera> out;
  for (const std::string& v : split(views, ','))
  {
    const auto ae = split(v, ':');
    out.push_back(Camera::framing(box, std::stod(ae.at(0)), std::stod(ae.at(1))));
  }
  return out;
}

// The field's ambient term per pixel of one view (compositing-weighted mean over the
// pixel's samples), as an 8-bit PGM scaled so that 1 / AmbientNormalisation is white.
void writeAmbientImage(const std::string& path, const std::vector<WeightedSample>& samples, const AmbientField& field,
  int pixels)
{
  std::vector<double> f, t;
  visibleAmbient(samples, std::vector<double>(samples.size(), 0.0), field, AmbientInterpolation::MaskedTrilinear,
    pixels * pixels, f, t);
  std::ofstream out(path, std::ios::binary);
  out << "P5\n" << pixels << " " << pixels << "\n255\n";
  for (int y = pixels - 1; y >= 0; --y)
    for (int x = 0; x < pixels; ++x)
    {
      const double v = f[y * pixels + x] / limits::AmbientNormalisation;
      out.put(static_cast<char>(static_cast<unsigned char>(std::lround(255.0 * std::clamp(v, 0.0, 1.0)))));
    }
}

void printFigure(const char* name, const BiasFigure& f)
{
  std::printf("\"%s\": {\"relative_l2\": %.5f, \"ratio\": %.5f, \"count\": %d}", name, f.relativeL2, f.ratio, f.count);
}
} // namespace

int main(int argc, char** argv)
{
  try
  {
    Args a;
    for (int i = 1; i + 1 < argc; i += 2)
    {
      a.kv[argv[i]] = argv[i + 1];
    }
    RawVolume vol = readRaw(a);
    const std::array<double, 2> range = vol.view.finiteRange();
    const double lo = range[0], hi = range[1];
    TransferFunction tf;
    tf.opacity = TransferFunction::parseOpacity(a.get("--opacity", "0:0,1:1"));
    tf.color = { { lo, 1.0, 1.0, 1.0 } };
    const TransferTable table(tf, lo, hi);
    const auto t0 = std::chrono::steady_clock::now();
    const BiasProbe probe = makeBiasProbe(vol.view, table, cameras(a.get("--views", "0:0"), vol.view.pointBox()),
      std::stoi(a.get("--pixels", "24")), std::stoi(a.get("--points", "500")),
      std::stoi(a.get("--directions", "128")));
    const double probeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "probe: %zu interior points, %zu samples of %d pixels, %.1f s\n",
      probe.interiorPoints.size(), probe.samples.size(), probe.pixels, probeSeconds);
    // Optional: a line of pixels through the middle of one view for the ripple, and the
    // ambient image of that view (--ripple-view AZ:EL, --ripple-pixels N, --image PREFIX).
    const std::string rippleView = a.get("--ripple-view", "");
    const int ripplePixels = std::stoi(a.get("--ripple-pixels", "192"));
    std::vector<WeightedSample> line, image;
    std::vector<double> lineTruth;
    if (!rippleView.empty())
    {
      const Camera cam = cameras(rippleView, vol.view.pointBox()).at(0);
      const double dr = resolveSampleDistance(vol.view, 0.0);
      line = visibleSamples(vol.view, table, cam, ripplePixels, dr, 1e-3, ripplePixels / 2);
      for (WeightedSample& w : line)
      {
        w.pixel -= (ripplePixels / 2) * ripplePixels;
      }
      lineTruth = groundTruthAt(vol.view, table, line, std::stoi(a.get("--directions", "128")));
      if (!a.get("--image", "").empty())
      {
        image = visibleSamples(vol.view, table, cam, ripplePixels, dr, 1e-3);
      }
    }
    const AmbientInterpolation interpolation = interpolationFromName(a.get("--interpolation", "masked-trilinear"));
    for (const std::string& scale : split(a.get("--scales", "1,0.5,0.25"), ','))
      for (const std::string& sampling : split(a.get("--samplings", "slab-entry"), ','))
      {
        AmbientFieldParams p;
        p.numberOfLights = std::stoi(a.get("--lights", "72"));
        p.resolutionDivisor = static_cast<int>(std::lround(1.0 / std::stod(scale)));
        p.sampling = static_cast<FieldSampling>(fieldSamplingSpec().valueOf(sampling));
        const AmbientField field = computeAmbientField(vol.view, table, p);
        const SurfaceBias b = measureSurfaceBias(probe, field, interpolation);
        std::printf("{\"scale\": %s, \"sampling\": \"%s\", \"precompute_seconds\": %.4f, \"field_bytes\": %zu, ",
          scale.c_str(), sampling.c_str(), field.seconds, field.bytes());
        printFigure("interior", b.interior);
        std::printf(", ");
        printFigure("visible", b.visible);
        if (!line.empty())
        {
          std::vector<double> f, t;
          visibleAmbient(line, lineTruth, field, interpolation, ripplePixels, f, t);
          std::printf(", \"ripple\": %.5f", contourRipple(f, t, 9));
        }
        if (!image.empty())
        {
          writeAmbientImage(a.get("--image", "") + "-" + scale + "-" + sampling + ".pgm", image, field, ripplePixels);
        }
        std::printf("}\n");
        std::fflush(stdout);
      }
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "shadowless-surface-bias: %s\n", e.what());
    return 1;
  }
  return 0;
}

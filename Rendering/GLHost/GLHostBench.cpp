// shadowless-glhost-bench: frame times of the fusion shader through the VTK-free GL host.
//
//   shadowless-glhost-bench --input CT.nrrd [--backend auto|egl|osmesa] [--sizes 512,1024]
//     [--frames 10] [--modes fusion,ambient,transmitted] [--preset ct-bone] [--lights 72]
//     [--field-scale 0.5] [--azimuth 0] [--elevation 0] [--json out.json] [--png-dir DIR]
//   shadowless-glhost-bench --phantom 64 ...        (a smooth ball, no input file)
//   shadowless-glhost-bench --probe                 (which backends work here)
//
// It loads the volume (NRRD: raw or gzip encoding; short, ushort, uchar, float), computes
// the ambient field with the core, renders each mode at each size (one first frame, then
// --frames timed draw + glFinish frames), and prints the GL renderer and a table of median
// frame times. Exit status 2 on bad input, 1 on a GL or backend failure.
#include "shadowless/gl/Host.h"

#include "shadowless/AmbientField.h"
#include "shadowless/Limits.h"
#include "shadowless/TransferFunction.h"

#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{
using shadowless::ScalarType;

struct BadInput : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

struct Volume
{
  std::vector<char> bytes;
  shadowless::VolumeView view;
};

std::string trim(std::string s)
{
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::vector<double> numbersIn(const std::string& s)
{
  std::vector<double> out;
  std::string t = s;
  for (char& c : t)
  {
    if (c == '(' || c == ')' || c == ',')
      c = ' ';
  }
  std::istringstream in(t);
  std::string tok;
  while (in >> tok)
  {
    try
    {
      out.push_back(std::stod(tok));
    }
    catch (const std::exception&)
    {
      // "none" in space directions and the like
    }
  }
  return out;
}

Volume readNrrd(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
  {
    throw BadInput("input '" + path + "' cannot be opened");
  }
  std::string line;
  std::getline(f, line);
  if (line.rfind("NRRD", 0) != 0)
  {
    throw BadInput("input '" + path + "' is not a NRRD file (no NRRD magic)");
  }
  std::map<std::string, std::string> h;
  while (std::getline(f, line))
  {
    line = trim(line);
    if (line.empty())
      break; // the data follow the blank line
    if (line[0] == '#')
      continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos)
      continue;
    std::string key = trim(line.substr(0, colon));
    std::string value = trim(line.substr(colon + 1));
    if (!value.empty() && value[0] == '=')
      value = trim(value.substr(1));
    h[key] = value;
  }
  if (h.count("data file"))
  {
    throw BadInput("input '" + path + "': detached NRRD data files are not supported");
  }
  Volume v;
  const std::string type = h["type"];
  std::size_t elem = 0;
  if (type == "short" || type == "int16" || type == "signed short" || type == "int16_t")
  {
    v.view.type = ScalarType::Int16;
    elem = 2;
  }
  else if (type == "ushort" || type == "uint16" || type == "unsigned short" || type == "uint16_t")
  {
    v.view.type = ScalarType::UInt16;
    elem = 2;
  }
  else if (type == "uchar" || type == "uint8" || type == "unsigned char" || type == "uint8_t")
  {
    v.view.type = ScalarType::UInt8;
    elem = 1;
  }
  else if (type == "float")
  {
    v.view.type = ScalarType::Float32;
    elem = 4;
  }
  else
  {
    throw BadInput("input '" + path + "': NRRD type '" + type + "' is not supported (short, ushort, uchar, float)");
  }
  const std::vector<double> sizes = numbersIn(h["sizes"]);
  if (h["dimension"] != "3" || sizes.size() != 3)
  {
    throw BadInput("input '" + path + "': only 3D NRRD volumes are supported (dimension " + h["dimension"] + ")");
  }
  for (int a = 0; a < 3; ++a)
  {
    v.view.dims[a] = static_cast<int>(sizes[a]);
  }
  if (h.count("space directions"))
  {
    const std::vector<double> d = numbersIn(h["space directions"]);
    if (d.size() == 9)
    {
      for (int a = 0; a < 3; ++a)
      {
        v.view.spacing[a] = std::sqrt(d[3 * a] * d[3 * a] + d[3 * a + 1] * d[3 * a + 1] + d[3 * a + 2] * d[3 * a + 2]);
      }
    }
  }
  else if (h.count("spacings"))
  {
    const std::vector<double> s = numbersIn(h["spacings"]);
    for (int a = 0; a < 3 && a < static_cast<int>(s.size()); ++a)
      v.view.spacing[a] = s[a];
  }
  if (h.count("space origin"))
  {
    const std::vector<double> o = numbersIn(h["space origin"]);
    for (int a = 0; a < 3 && a < static_cast<int>(o.size()); ++a)
      v.view.origin[a] = o[a];
  }
  if (elem > 1 && h.count("endian") && h["endian"] != "little")
  {
    throw BadInput("input '" + path + "': big-endian NRRD data are not supported");
  }
  const std::size_t n = static_cast<std::size_t>(v.view.dims[0]) * v.view.dims[1] * v.view.dims[2] * elem;
  std::vector<char> rest((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::string enc = h["encoding"];
  if (enc == "raw")
  {
    if (rest.size() < n)
      throw BadInput("input '" + path + "': " + std::to_string(rest.size()) + " data bytes, the header needs " +
        std::to_string(n));
    v.bytes.assign(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(n));
  }
  else if (enc == "gzip" || enc == "gz")
  {
    v.bytes.resize(n);
    z_stream z{};
    if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK)
      throw std::runtime_error("zlib inflateInit2 failed");
    z.next_in = reinterpret_cast<Bytef*>(rest.data());
    z.avail_in = static_cast<uInt>(rest.size());
    z.next_out = reinterpret_cast<Bytef*>(v.bytes.data());
    z.avail_out = static_cast<uInt>(n);
    const int rc = inflate(&z, Z_FINISH);
    const std::size_t got = n - z.avail_out;
    inflateEnd(&z);
    if (got != n || (rc != Z_STREAM_END && rc != Z_OK && rc != Z_BUF_ERROR))
      throw BadInput("input '" + path + "': the gzip data gave " + std::to_string(got) + " bytes, the header needs " +
        std::to_string(n));
  }
  else
  {
    throw BadInput("input '" + path + "': NRRD encoding '" + enc + "' is not supported (raw, gzip)");
  }
  v.view.data = v.bytes.data();
  v.view.validate();
  return v;
}

Volume phantom(int n)
{
  if (n < 2 || n > 1024)
    throw BadInput("--phantom " + std::to_string(n) + ": the size must be in [2, 1024]");
  Volume v;
  v.bytes.resize(sizeof(float) * static_cast<std::size_t>(n) * n * n);
  float* d = reinterpret_cast<float*>(v.bytes.data());
  const double c = 0.5 * (n - 1), radius = 0.35 * n;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        const double r = std::sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c));
        d[(static_cast<std::size_t>(k) * n + j) * n + i] = static_cast<float>(0.5 * (1.0 - std::tanh((r - radius) / 1.5)));
      }
  v.view.type = ScalarType::Float32;
  v.view.dims = { n, n, n };
  v.view.data = d;
  return v;
}

std::vector<std::string> split(const std::string& s)
{
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string t;
  while (std::getline(in, t, ','))
  {
    if (!t.empty())
      out.push_back(t);
  }
  return out;
}

std::string jsonString(const std::string& s)
{
  std::string o = "\"";
  for (char c : s)
  {
    if (c == '"' || c == '\\')
      o += '\\';
    if (static_cast<unsigned char>(c) < 0x20)
      continue;
    o += c;
  }
  return o + "\"";
}

void writePpm(const std::string& path, const shadowless::gl::FrameResult& r)
{
  std::ofstream f(path, std::ios::binary);
  f << "P6\n" << r.image.width << " " << r.image.height << "\n255\n";
  for (int y = r.image.height - 1; y >= 0; --y) // rows top to bottom
    for (int x = 0; x < r.image.width; ++x)
      f.write(reinterpret_cast<const char*>(&r.rgba8[4 * (static_cast<std::size_t>(y) * r.image.width + x)]), 3);
}

int usage(const std::string& why)
{
  std::cerr << "shadowless-glhost-bench: error: " << why << "\n"
            << "usage: shadowless-glhost-bench (--input CT.nrrd | --phantom N | --probe) [--backend auto|egl|osmesa]\n"
            << "  [--sizes 512,1024] [--frames 10] [--modes fusion,ambient,transmitted,dvr] [--preset ct-bone]\n"
            << "  [--lights 72] [--field-scale 0.5] [--azimuth DEG] [--elevation DEG] [--json FILE] [--png-dir DIR]\n";
  return 2;
}
} // namespace

int main(int argc, char** argv)
{
  namespace gl = shadowless::gl;
  std::map<std::string, std::string> opt = { { "--backend", "auto" }, { "--sizes", "512,1024" },
    { "--frames", "10" }, { "--modes", "fusion,ambient,transmitted" }, { "--preset", "ct-bone" },
    { "--lights", "72" }, { "--field-scale", "0.5" }, { "--azimuth", "0" }, { "--elevation", "0" } };
  bool probe = false;
  bool presetGiven = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--probe")
    {
      probe = true;
      continue;
    }
    if (a == "-h" || a == "--help")
    {
      usage("help");
      return 0;
    }
    static const char* known[] = { "--input", "--phantom", "--backend", "--sizes", "--frames", "--modes", "--preset",
      "--lights", "--field-scale", "--azimuth", "--elevation", "--json", "--png-dir" };
    if (std::find_if(std::begin(known), std::end(known), [&](const char* k) { return a == k; }) == std::end(known))
      return usage("unknown option '" + a + "'");
    if (i + 1 >= argc)
      return usage("option " + a + " needs a value");
    presetGiven = presetGiven || a == "--preset";
    opt[a] = argv[++i];
  }
  try
  {
    if (probe)
    {
      int ok = 0;
      for (const gl::BackendStatus& s : gl::probeBackends())
      {
        std::cout << gl::backendName(s.backend) << ": " << (s.available ? "available: " : "unavailable: ")
                  << s.description << "\n";
        ok += s.available;
      }
      return ok ? 0 : 1;
    }
    const gl::Backend backend = gl::backendFromName(opt["--backend"]);
    std::vector<int> sizes;
    for (const std::string& s : split(opt["--sizes"]))
    {
      const int v = std::stoi(s);
      if (v < 1 || v > 16384)
        throw BadInput("--sizes: " + s + " is outside 1..16384");
      sizes.push_back(v);
    }
    const int frames = std::stoi(opt["--frames"]);
    if (frames < 1 || frames > 1000)
      throw BadInput("--frames " + opt["--frames"] + " is outside 1..1000");
    std::vector<shadowless::ShadingMode> modes;
    for (const std::string& m : split(opt["--modes"]))
      modes.push_back(shadowless::shadingModeFromName(m == "transmitted-only" ? "transmitted" : m));

    Volume vol;
    std::string source;
    if (opt.count("--input"))
    {
      vol = readNrrd(opt["--input"]);
      source = opt["--input"];
    }
    else if (opt.count("--phantom"))
    {
      vol = phantom(std::stoi(opt["--phantom"]));
      source = "phantom " + opt["--phantom"];
    }
    else
      return usage("give --input, --phantom or --probe");
    const auto range = vol.view.finiteRange();
    shadowless::TransferFunction tf = opt.count("--phantom") && !presetGiven
      ? shadowless::TransferFunction{ { { 0.0, 0.0 }, { 1.0, 0.3 } }, { { 0.0, 1.0, 0.9, 0.8 } }, 1.0 }
      : shadowless::preset(opt["--preset"], range[0], range[1]);
    tf.validate();
    const shadowless::TransferTable table(tf, range[0], range[1]);

    auto host = gl::Host::create(backend);
    const gl::ContextInfo& info = host->info();
    std::cout << "GL host    : " << info.describe() << "\n"
              << "GL_VENDOR  : " << info.vendor << "\nGL_RENDERER: " << info.renderer
              << "\nGL_VERSION : " << info.version << "\n";
    if (info.backend == gl::Backend::Egl && info.eglPlatform == "device")
      std::cout << "EGL device : " << info.eglDeviceIndex << " of " << info.eglDeviceCount << " ["
                << info.eglDeviceExtensions << "]\n";
    for (const std::string& a : info.attempts)
      std::cout << "fell back  : " << a << "\n";

    shadowless::AmbientFieldParams fp;
    fp.numberOfLights = std::stoi(opt["--lights"]);
    fp.resolutionDivisor = static_cast<int>(std::lround(1.0 / std::stod(opt["--field-scale"])));
    fp.validate();
    const double dim1 = shadowless::RenderParams{}.dim1; // the bench renders with the defaults
    const bool needField = std::any_of(modes.begin(), modes.end(),
      [dim1](shadowless::ShadingMode m) { return shadowless::shadingReadsField(m, dim1); });
    shadowless::AmbientField field;
    if (needField)
    {
      field = shadowless::computeAmbientField(vol.view, table, fp);
      std::cout << "field      : " << field.grid().dims[0] << "x" << field.grid().dims[1] << "x"
                << field.grid().dims[2] << ", " << fp.numberOfLights << " lights, " << std::fixed
                << std::setprecision(3) << field.seconds << " s\n";
    }
    std::cout << "volume     : " << source << ", " << vol.view.dims[0] << "x" << vol.view.dims[1] << "x"
              << vol.view.dims[2] << " " << shadowless::scalarTypeName(vol.view.type) << "\n"
              << "frames     : 1 first + " << frames << " timed (draw + glFinish) per mode and size\n\n";
    std::cout << std::left << std::setw(13) << "mode" << std::setw(11) << "size" << std::right << std::setw(12)
              << "median ms" << std::setw(10) << "min ms" << std::setw(10) << "max ms" << std::setw(12)
              << "first ms" << std::setw(12) << "upload ms" << "\n";
    std::ostringstream json;
    json << "{\n  \"tool\": \"shadowless-glhost-bench\",\n  \"input\": " << jsonString(source)
         << ",\n  \"dims\": [" << vol.view.dims[0] << ", " << vol.view.dims[1] << ", " << vol.view.dims[2] << "]"
         << ",\n  \"backend\": " << jsonString(gl::backendName(info.backend))
         << ",\n  \"egl_platform\": " << jsonString(info.eglPlatform)
         << ",\n  \"gl_vendor\": " << jsonString(info.vendor) << ",\n  \"gl_renderer\": " << jsonString(info.renderer)
         << ",\n  \"gl_version\": " << jsonString(info.version) << ",\n  \"lights\": " << fp.numberOfLights
         << ",\n  \"field_seconds\": " << (needField ? field.seconds : 0.0) << ",\n  \"frames\": " << frames
         << ",\n  \"results\": [";
    bool firstRow = true;
    for (int size : sizes)
    {
      for (shadowless::ShadingMode mode : modes)
      {
        shadowless::RenderParams rp;
        rp.width = rp.height = size;
        rp.mode = mode;
        const shadowless::Camera cam = shadowless::Camera::framing(
          vol.view.pointBox(), std::stod(opt["--azimuth"]), std::stod(opt["--elevation"]));
        const gl::FrameResult r = host->renderFusion(vol.view, needField ? &field : nullptr, table, cam, rp, frames);
        const auto& t = r.timings;
        const double med = 1e3 * t.medianDrawSeconds();
        const double mn = 1e3 * *std::min_element(t.drawSeconds.begin(), t.drawSeconds.end());
        const double mx = 1e3 * *std::max_element(t.drawSeconds.begin(), t.drawSeconds.end());
        std::cout << std::left << std::setw(13) << shadowless::shadingModeName(mode) << std::setw(11)
                  << (std::to_string(size) + "x" + std::to_string(size)) << std::right << std::fixed
                  << std::setprecision(2) << std::setw(12) << med << std::setw(10) << mn << std::setw(10) << mx
                  << std::setw(12) << 1e3 * t.firstDrawSeconds << std::setw(12) << 1e3 * t.uploadSeconds << "\n";
        json << (firstRow ? "" : ",") << "\n    {\"mode\": " << jsonString(shadowless::shadingModeName(mode))
             << ", \"size\": " << size << ", \"median_ms\": " << med << ", \"min_ms\": " << mn
             << ", \"max_ms\": " << mx << ", \"first_ms\": " << 1e3 * t.firstDrawSeconds
             << ", \"upload_ms\": " << 1e3 * t.uploadSeconds << ", \"draw_ms\": [";
        for (std::size_t i = 0; i < t.drawSeconds.size(); ++i)
          json << (i ? ", " : "") << 1e3 * t.drawSeconds[i];
        json << "]}";
        firstRow = false;
        if (opt.count("--png-dir"))
          writePpm(opt["--png-dir"] + "/" + shadowless::shadingModeName(mode) + "_" + std::to_string(size) + ".ppm", r);
      }
    }
    json << "\n  ]\n}\n";
    if (opt.count("--json"))
    {
      std::ofstream jf(opt["--json"]);
      if (!jf)
        throw BadInput("--json '" + opt["--json"] + "' cannot be written");
      jf << json.str();
      std::cout << "\nwrote " << opt["--json"] << "\n";
    }
    return 0;
  }
  catch (const BadInput& e)
  {
    return usage(e.what());
  }
  catch (const std::invalid_argument& e)
  {
    return usage(e.what());
  }
  catch (const std::exception& e)
  {
    std::cerr << "shadowless-glhost-bench: error: " << e.what() << "\n";
    return 1;
  }
}

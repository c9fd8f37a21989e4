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

using NrrdHeader = std::map<std::string, std::string>;

/// A header field's value, "" when absent.
std::string headerValue(const NrrdHeader& h, const std::string& key)
{
  const auto it = h.find(key);
  return it == h.end() ? std::string() : it->second;
}

/// The magic line and the "key: value" lines up to the blank line before the data.
NrrdHeader readNrrdHeader(std::istream& f, const std::string& path)
{
  std::string line;
  std::getline(f, line);
  if (line.rfind("NRRD", 0) != 0)
  {
    throw BadInput("input '" + path + "' is not a NRRD file (no NRRD magic)");
  }
  NrrdHeader h;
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
  return h;
}

/// The scalar type of a NRRD type name; returns its size in bytes.
std::size_t nrrdScalarType(const std::string& type, const std::string& path, ScalarType& out)
{
  if (type == "short" || type == "int16" || type == "signed short" || type == "int16_t")
  {
    out = ScalarType::Int16;
    return 2;
  }
  if (type == "ushort" || type == "uint16" || type == "unsigned short" || type == "uint16_t")
  {
    out = ScalarType::UInt16;
    return 2;
  }
  if (type == "uchar" || type == "uint8" || type == "unsigned char" || type == "uint8_t")
  {
    out = ScalarType::UInt8;
    return 1;
  }
  if (type == "float")
  {
    out = ScalarType::Float32;
    return 4;
  }
  throw BadInput("input '" + path + "': NRRD type '" + type + "' is not supported (short, ushort, uchar, float)");
}

/// Dims, spacing (the lengths of the space directions, else the spacings) and origin.
void nrrdGeometry(const NrrdHeader& h, const std::string& path, shadowless::VolumeView& view)
{
  const std::vector<double> sizes = numbersIn(headerValue(h, "sizes"));
  if (headerValue(h, "dimension") != "3" || sizes.size() != 3)
  {
    throw BadInput(
      "input '" + path + "': only 3D NRRD volumes are supported (dimension " + headerValue(h, "dimension") + ")");
  }
  for (int a = 0; a < 3; ++a)
  {
    view.dims[a] = static_cast<int>(sizes[a]);
  }
  if (h.count("space directions"))
  {
    const std::vector<double> d = numbersIn(headerValue(h, "space directions"));
    if (d.size() == 9)
    {
      for (int a = 0; a < 3; ++a)
      {
        view.spacing[a] = std::sqrt(d[3 * a] * d[3 * a] + d[3 * a + 1] * d[3 * a + 1] + d[3 * a + 2] * d[3 * a + 2]);
      }
    }
  }
  else if (h.count("spacings"))
  {
    const std::vector<double> s = numbersIn(headerValue(h, "spacings"));
    for (int a = 0; a < 3 && a < static_cast<int>(s.size()); ++a)
      view.spacing[a] = s[a];
  }
  const std::vector<double> o = numbersIn(headerValue(h, "space origin"));
  for (int a = 0; a < 3 && a < static_cast<int>(o.size()); ++a)
    view.origin[a] = o[a];
}

/// Inflates gzip data into exactly `bytes.size()` bytes.
void inflateGzip(std::vector<char>& packed, std::vector<char>& bytes, const std::string& path)
{
  const std::size_t n = bytes.size();
  z_stream z{};
  if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK)
    throw std::runtime_error("zlib inflateInit2 failed");
  z.next_in = reinterpret_cast<Bytef*>(packed.data());
  z.avail_in = static_cast<uInt>(packed.size());
  z.next_out = reinterpret_cast<Bytef*>(bytes.data());
  z.avail_out = static_cast<uInt>(n);
  const int rc = inflate(&z, Z_FINISH);
  const std::size_t got = n - z.avail_out;
  inflateEnd(&z);
  if (got != n || (rc != Z_STREAM_END && rc != Z_OK && rc != Z_BUF_ERROR))
    throw BadInput("input '" + path + "': the gzip data gave " + std::to_string(got) + " bytes, the header needs " +
      std::to_string(n));
}

/// The n data bytes after the header, raw or gzip encoded.
std::vector<char> readNrrdData(std::istream& f, const std::string& encoding, std::size_t n, const std::string& path)
{
  std::vector<char> rest((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<char> bytes;
  if (encoding == "raw")
  {
    if (rest.size() < n)
      throw BadInput("input '" + path + "': " + std::to_string(rest.size()) + " data bytes, the header needs " +
        std::to_string(n));
    bytes.assign(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(n));
  }
  else if (encoding == "gzip" || encoding == "gz")
  {
    bytes.resize(n);
    inflateGzip(rest, bytes, path);
  }
  else
  {
    throw BadInput("input '" + path + "': NRRD encoding '" + encoding + "' is not supported (raw, gzip)");
  }
  return bytes;
}

/// A 3-D NRRD volume with attached data (raw or gzip; short, ushort, uchar, float).
Volume readNrrd(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
  {
    throw BadInput("input '" + path + "' cannot be opened");
  }
  const NrrdHeader h = readNrrdHeader(f, path);
  Volume v;
  const std::size_t elem = nrrdScalarType(headerValue(h, "type"), path, v.view.type);
  nrrdGeometry(h, path, v.view);
  if (elem > 1 && h.count("endian") && headerValue(h, "endian") != "little")
  {
    throw BadInput("input '" + path + "': big-endian NRRD data are not supported");
  }
  const std::size_t n = static_cast<std::size_t>(v.view.dims[0]) * v.view.dims[1] * v.view.dims[2] * elem;
  v.bytes = readNrrdData(f, headerValue(h, "encoding"), n, path);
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

// ---- The command line ----------------------------------------------------------------

/// The options as given: each "--name value", --probe, and whether --preset was given.
struct Arguments
{
  std::map<std::string, std::string> values = { { "--backend", "auto" }, { "--sizes", "512,1024" },
    { "--frames", "10" }, { "--modes", "fusion,ambient,transmitted" }, { "--preset", "ct-bone" },
    { "--lights", "72" }, { "--field-scale", "0.5" }, { "--azimuth", "0" }, { "--elevation", "0" } };
  bool probe = false;
  bool presetGiven = false;

  bool has(const std::string& name) const { return this->values.count(name) != 0; }
  const std::string& operator[](const std::string& name) const { return this->values.at(name); }
};

/// Reads argv into `args`; -1 to go on, else the exit status (help, an unknown option, a
/// missing value).
int parseArguments(int argc, char** argv, Arguments& args)
{
  static const char* known[] = { "--input", "--phantom", "--backend", "--sizes", "--frames", "--modes", "--preset",
    "--lights", "--field-scale", "--azimuth", "--elevation", "--json", "--png-dir" };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--probe")
    {
      args.probe = true;
      continue;
    }
    if (a == "-h" || a == "--help")
    {
      usage("help");
      return 0;
    }
    if (std::find_if(std::begin(known), std::end(known), [&](const char* k) { return a == k; }) == std::end(known))
      return usage("unknown option '" + a + "'");
    if (i + 1 >= argc)
      return usage("option " + a + " needs a value");
    args.presetGiven = args.presetGiven || a == "--preset";
    args.values[a] = argv[++i];
  }
  return -1;
}

/// The whole of `text` as a number, or BadInput naming the option and the text (std::stod
/// alone would say only "stod" and accept "12abc").
double parseNumber(const std::string& option, const std::string& text)
{
  std::size_t used = 0;
  double v = 0.0;
  try
  {
    v = std::stod(text, &used);
  }
  catch (const std::exception&)
  {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw BadInput(option + ": '" + text + "' is not a finite number");
  return v;
}

int parseInteger(const std::string& option, const std::string& text)
{
  const double v = parseNumber(option, text);
  if (v != std::floor(v) || std::abs(v) > 1e9)
    throw BadInput(option + ": '" + text + "' is not an integer");
  return static_cast<int>(v);
}

/// The option values of a timing run, checked (BadInput or std::invalid_argument).
struct RunOptions
{
  shadowless::gl::Backend backend = shadowless::gl::Backend::Auto;
  std::vector<int> sizes;
  int frames = 0;
  std::vector<shadowless::ShadingMode> modes;
  shadowless::AmbientFieldParams field;
  double azimuth = 0.0;
  double elevation = 0.0;

  explicit RunOptions(const Arguments& args)
    : backend(shadowless::gl::backendFromName(args["--backend"]))
  {
    for (const std::string& s : split(args["--sizes"]))
    {
      const int v = parseInteger("--sizes", s);
      if (v < 1 || v > 16384)
        throw BadInput("--sizes: " + s + " is outside 1..16384");
      this->sizes.push_back(v);
    }
    this->frames = parseInteger("--frames", args["--frames"]);
    if (this->frames < 1 || this->frames > 1000)
      throw BadInput("--frames " + args["--frames"] + " is outside 1..1000");
    for (const std::string& m : split(args["--modes"]))
      this->modes.push_back(shadowless::shadingModeFromName(m == "transmitted-only" ? "transmitted" : m));
    this->field.numberOfLights = parseInteger("--lights", args["--lights"]);
    const double scale = parseNumber("--field-scale", args["--field-scale"]);
    if (!(scale >= 0.25 && scale <= 1.0))
      throw BadInput("--field-scale " + args["--field-scale"] + " is outside 0.25..1");
    this->field.resolutionDivisor = static_cast<int>(std::lround(1.0 / scale));
    this->field.validate();
    this->azimuth = parseNumber("--azimuth", args["--azimuth"]);
    this->elevation = parseNumber("--elevation", args["--elevation"]);
  }
};

// ---- The data ------------------------------------------------------------------------

/// The volume of --input or --phantom, its transfer table and, when a mode reads it, its
/// ambient field.
struct BenchData
{
  Volume volume;
  std::string source;
  shadowless::TransferTable table;
  bool needField = false;
  shadowless::AmbientField field;
};

Volume loadVolume(const Arguments& args, std::string& source)
{
  if (args.has("--input"))
  {
    source = args["--input"];
    return readNrrd(args["--input"]);
  }
  if (args.has("--phantom"))
  {
    Volume v = phantom(parseInteger("--phantom", args["--phantom"]));
    source = "phantom " + args["--phantom"];
    return v;
  }
  throw BadInput("give --input, --phantom or --probe");
}

/// The phantom's own ramp unless --preset is given, else the preset over the data range.
shadowless::TransferTable transferTable(const Arguments& args, const Volume& vol)
{
  const auto range = vol.view.finiteRange();
  shadowless::TransferFunction tf = args.has("--phantom") && !args.presetGiven
    ? shadowless::TransferFunction{ { { 0.0, 0.0 }, { 1.0, 0.3 } }, { { 0.0, 1.0, 0.9, 0.8 } }, 1.0 }
    : shadowless::preset(args["--preset"], range[0], range[1]);
  tf.validate();
  return shadowless::TransferTable(tf, range[0], range[1]);
}

/// Computes the field when a mode reads it (with the default dim1 the bench renders with).
void computeFieldIfRead(const RunOptions& o, BenchData& data)
{
  const double dim1 = shadowless::RenderParams{}.dim1;
  data.needField = std::any_of(o.modes.begin(), o.modes.end(),
    [dim1](shadowless::ShadingMode m) { return shadowless::shadingReadsField(m, dim1); });
  if (!data.needField)
  {
    return;
  }
  data.field = shadowless::computeAmbientField(data.volume.view, data.table, o.field);
  const auto& dims = data.field.grid().dims;
  std::cout << "field      : " << dims[0] << "x" << dims[1] << "x" << dims[2] << ", " << o.field.numberOfLights
            << " lights, " << std::fixed << std::setprecision(3) << data.field.seconds << " s\n";
}

// ---- The output: a table on stdout and a JSON document ---------------------------------

void printContext(const shadowless::gl::ContextInfo& info)
{
  std::cout << "GL host    : " << info.describe() << "\n"
            << "GL_VENDOR  : " << info.vendor << "\nGL_RENDERER: " << info.renderer
            << "\nGL_VERSION : " << info.version << "\n";
  if (info.backend == shadowless::gl::Backend::Egl && info.eglPlatform == "device")
    std::cout << "EGL device : " << info.eglDeviceIndex << " of " << info.eglDeviceCount << " ["
              << info.eglDeviceExtensions << "]\n";
  for (const std::string& a : info.attempts)
    std::cout << "fell back  : " << a << "\n";
}

void printTableHead(const BenchData& data, int frames)
{
  const auto& dims = data.volume.view.dims;
  std::cout << "volume     : " << data.source << ", " << dims[0] << "x" << dims[1] << "x" << dims[2] << " "
            << shadowless::scalarTypeName(data.volume.view.type) << "\n"
            << "frames     : 1 first + " << frames << " timed (draw + glFinish) per mode and size\n\n";
  std::cout << std::left << std::setw(13) << "mode" << std::setw(11) << "size" << std::right << std::setw(12)
            << "median ms" << std::setw(10) << "min ms" << std::setw(10) << "max ms" << std::setw(12)
            << "first ms" << std::setw(12) << "upload ms" << "\n";
}

/// The JSON document up to the results array.
void jsonHead(std::ostream& json, const BenchData& data, const shadowless::gl::ContextInfo& info,
  const RunOptions& o)
{
  const auto& dims = data.volume.view.dims;
  json << "{\n  \"tool\": \"shadowless-glhost-bench\",\n  \"input\": " << jsonString(data.source)
       << ",\n  \"dims\": [" << dims[0] << ", " << dims[1] << ", " << dims[2] << "]"
       << ",\n  \"backend\": " << jsonString(shadowless::gl::backendName(info.backend))
       << ",\n  \"egl_platform\": " << jsonString(info.eglPlatform)
       << ",\n  \"gl_vendor\": " << jsonString(info.vendor) << ",\n  \"gl_renderer\": " << jsonString(info.renderer)
       << ",\n  \"gl_version\": " << jsonString(info.version) << ",\n  \"lights\": " << o.field.numberOfLights
       << ",\n  \"field_seconds\": " << (data.needField ? data.field.seconds : 0.0) << ",\n  \"frames\": " << o.frames
       << ",\n  \"results\": [";
}

/// One mode and size: a table row and a JSON result.
void reportFrame(shadowless::ShadingMode mode, int size, const shadowless::gl::FrameTimings& t, bool firstRow,
  std::ostream& json)
{
  const double med = 1e3 * t.medianDrawSeconds();
  const double mn = 1e3 * *std::min_element(t.drawSeconds.begin(), t.drawSeconds.end());
  const double mx = 1e3 * *std::max_element(t.drawSeconds.begin(), t.drawSeconds.end());
  std::cout << std::left << std::setw(13) << shadowless::shadingModeName(mode) << std::setw(11)
            << (std::to_string(size) + "x" + std::to_string(size)) << std::right << std::fixed
            << std::setprecision(2) << std::setw(12) << med << std::setw(10) << mn << std::setw(10) << mx
            << std::setw(12) << 1e3 * t.firstDrawSeconds << std::setw(12) << 1e3 * t.uploadSeconds << "\n";
  json << (firstRow ? "" : ",") << "\n    {\"mode\": " << jsonString(shadowless::shadingModeName(mode))
       << ", \"size\": " << size << ", \"median_ms\": " << med << ", \"min_ms\": " << mn << ", \"max_ms\": " << mx
       << ", \"first_ms\": " << 1e3 * t.firstDrawSeconds << ", \"upload_ms\": " << 1e3 * t.uploadSeconds
       << ", \"draw_ms\": [";
  for (std::size_t i = 0; i < t.drawSeconds.size(); ++i)
    json << (i ? ", " : "") << 1e3 * t.drawSeconds[i];
  json << "]}";
}

// ---- The timing ------------------------------------------------------------------------

/// Every mode at every size: one first frame, then the timed frames; each reported, and
/// its image written to --png-dir when given.
void timeModes(shadowless::gl::Host& host, const Arguments& args, const RunOptions& o, const BenchData& data,
  std::ostream& json)
{
  const shadowless::Camera cam = shadowless::Camera::framing(data.volume.view.pointBox(), o.azimuth, o.elevation);
  bool firstRow = true;
  for (int size : o.sizes)
  {
    for (shadowless::ShadingMode mode : o.modes)
    {
      shadowless::RenderParams rp;
      rp.width = rp.height = size;
      rp.mode = mode;
      const shadowless::gl::FrameResult r =
        host.renderFusion(data.volume.view, data.needField ? &data.field : nullptr, data.table, cam, rp, o.frames);
      reportFrame(mode, size, r.timings, firstRow, json);
      firstRow = false;
      if (args.has("--png-dir"))
        writePpm(args["--png-dir"] + "/" + shadowless::shadingModeName(mode) + "_" + std::to_string(size) + ".ppm", r);
    }
  }
}

void writeJson(const Arguments& args, const std::string& text)
{
  if (!args.has("--json"))
  {
    return;
  }
  std::ofstream jf(args["--json"]);
  if (!jf)
    throw BadInput("--json '" + args["--json"] + "' cannot be written");
  jf << text;
  std::cout << "\nwrote " << args["--json"] << "\n";
}

/// Lists which backends work here; exit status 0 when one does.
int probe()
{
  int ok = 0;
  for (const shadowless::gl::BackendStatus& s : shadowless::gl::probeBackends())
  {
    std::cout << shadowless::gl::backendName(s.backend) << ": " << (s.available ? "available: " : "unavailable: ")
              << s.description << "\n";
    ok += s.available;
  }
  return ok ? 0 : 1;
}

/// The timing run: load, classify, open the GL host, precompute, time, report.
int bench(const Arguments& args)
{
  const RunOptions o(args);
  BenchData data;
  data.volume = loadVolume(args, data.source);
  data.table = transferTable(args, data.volume);
  auto host = shadowless::gl::Host::create(o.backend);
  printContext(host->info());
  computeFieldIfRead(o, data);
  printTableHead(data, o.frames);
  std::ostringstream json;
  jsonHead(json, data, host->info(), o);
  timeModes(*host, args, o, data, json);
  json << "\n  ]\n}\n";
  writeJson(args, json.str());
  return 0;
}
} // namespace

int main(int argc, char** argv)
{
  Arguments args;
  const int status = parseArguments(argc, argv, args);
  if (status >= 0)
  {
    return status;
  }
  try
  {
    return args.probe ? probe() : bench(args);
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

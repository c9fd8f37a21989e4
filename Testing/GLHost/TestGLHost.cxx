// Tests of the VTK-free GL host (Rendering/GLHost), one ctest entry per subcommand:
//   identical  OSMesa, EGL device and EGL surfaceless give byte-identical images
//   cpu        the host's images equal the core's CPU reference (renderFusion)
//   missing    a missing libEGL / libOSMesa gives an error naming it and the packages;
//              auto falls back from EGL to OSMesa
//   badinput   bad inputs are refused with a clear message, and the host still renders
//   shader     the compiled source is the mapper's .glsl with the core's constants and
//              VTK's substitutions
// Run with DISPLAY unset (the ctest command does so): no X is needed.
#include "shadowless/gl/Host.h"

#include "Phantoms.h"

#include "shadowless/AmbientField.h"
#include "shadowless/FusionPass.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

namespace
{
namespace gl = shadowless::gl;
using shadowless::ShadingMode;

int failures = 0;

void check(bool ok, const std::string& what)
{
  std::cout << (ok ? "  ok    " : "  FAIL  ") << what << "\n";
  if (!ok)
  {
    ++failures;
  }
}

bool contains(const std::string& text, const std::string& part)
{
  return text.find(part) != std::string::npos;
}

/// A small scene: a smooth ball, anisotropic spacing and an offset origin.
struct Scene
{
  shadowless_test::Phantom phantom = shadowless_test::ballPhantom(36, 14.0);
  shadowless::TransferTable table;
  shadowless::AmbientField field;

  Scene()
  {
    this->phantom.view.spacing = glm::dvec3(1.0, 1.25, 0.8);
    this->phantom.view.origin = glm::dvec3(-7.0, 3.0, 11.0);
    shadowless::TransferFunction tf;
    tf.opacity = { { 0.0, 0.0 }, { 0.3, 0.0 }, { 1.0, 0.35 } };
    tf.color = { { 0.0, 0.2, 0.4, 1.0 }, { 0.6, 1.0, 0.8, 0.5 }, { 1.0, 1.0, 1.0, 1.0 } };
    this->table = shadowless::TransferTable(tf, 0.0, 1.0);
    this->field = shadowless::computeAmbientField(this->phantom.view, this->table, shadowless_test::fieldParams(24, 2));
  }
  shadowless::Camera camera(double azimuth = 30.0, double elevation = 20.0) const
  {
    return shadowless::Camera::framing(this->phantom.view.pointBox(), azimuth, elevation);
  }
};

struct Variant
{
  std::string name;
  shadowless::RenderParams params;
  shadowless::Camera camera;
};

std::vector<Variant> variants(const Scene& s)
{
  std::vector<Variant> out;
  for (ShadingMode m : { ShadingMode::Fusion, ShadingMode::AmbientOnly, ShadingMode::TransmittedOnly,
         ShadingMode::PlainDVR })
  {
    Variant v;
    v.name = shadingModeName(m);
    v.params.width = 72;
    v.params.height = 56;
    v.params.mode = m;
    v.camera = s.camera();
    out.push_back(v);
  }
  Variant idw = out[0];
  idw.name = "fusion, Eq 13 (idw), nearest scalars, background";
  idw.params.interpolation = shadowless::AmbientInterpolation::InverseDistance;
  idw.params.linearScalars = false;
  idw.params.background = glm::dvec3(0.1, 0.2, 0.3);
  out.push_back(idw);
  Variant clip = out[0];
  clip.name = "fusion, clipping plane, geometry depth, parallel camera";
  clip.params.clipPlanes.push_back(glm::dvec4(1.0, 0.0, 0.0, 3.0)); // keep x >= -3
  clip.params.depth.assign(static_cast<std::size_t>(clip.params.width) * clip.params.height, 1.0f);
  for (int y = 20; y < 40; ++y)
    for (int x = 30; x < 50; ++x)
      clip.params.depth[static_cast<std::size_t>(y) * clip.params.width + x] = 0.45f;
  clip.camera.parallel = true;
  clip.camera.parallelScale = 22.0;
  out.push_back(clip);
  Variant inside = out[3];
  inside.name = "dvr, camera inside the volume";
  inside.camera.position = s.phantom.view.pointBox().center() + glm::dvec3(2.0, 1.0, 3.0);
  inside.camera.nearPlane = 0.5;
  inside.camera.farPlane = 200.0;
  out.push_back(inside);
  return out;
}

std::vector<std::vector<std::uint8_t>> renderAll(gl::Host& host, const Scene& s)
{
  std::vector<std::vector<std::uint8_t>> out;
  for (const Variant& v : variants(s))
  {
    out.push_back(host.renderFusion(s.phantom.view, &s.field, s.table, v.camera, v.params).rgba8);
  }
  return out;
}

int testIdentical()
{
  const Scene s;
  struct Config
  {
    const char* label;
    gl::Backend backend;
    const char* platform;
  };
  const Config configs[] = { { "osmesa", gl::Backend::OSMesa, "" }, { "egl device", gl::Backend::Egl, "device" },
    { "egl surfaceless", gl::Backend::Egl, "surfaceless" } };
  std::vector<std::vector<std::uint8_t>> reference;
  for (const Config& c : configs)
  {
    setenv("SHADOWLESS_EGL_PLATFORM", c.platform, 1);
    std::unique_ptr<gl::Host> host = gl::Host::create(c.backend);
    std::cout << c.label << ": " << host->info().describe() << "\n";
    if (c.backend == gl::Backend::Egl)
    {
      check(host->info().eglPlatform == c.platform, std::string("EGL platform is ") + c.platform);
    }
    const auto images = renderAll(*host, s);
    if (reference.empty())
    {
      reference = images;
      std::size_t lit = 0;
      for (std::size_t i = 3; i < images[0].size(); i += 4)
        lit += images[0][i] > 0;
      check(lit > images[0].size() / 4 / 20, "the fusion image shows the phantom (" + std::to_string(lit) + " pixels)");
      continue;
    }
    const auto names = variants(s);
    for (std::size_t i = 0; i < images.size(); ++i)
    {
      check(images[i] == reference[i], std::string(c.label) + " == osmesa, byte for byte: " + names[i].name);
    }
  }
  unsetenv("SHADOWLESS_EGL_PLATFORM");
  return failures;
}

int testCpu()
{
  const Scene s;
  std::unique_ptr<gl::Host> host = gl::Host::create(gl::Backend::Auto);
  std::cout << host->info().describe() << "\n";
  for (const Variant& v : variants(s))
  {
    const gl::FrameResult g = host->renderFusion(s.phantom.view, &s.field, s.table, v.camera, v.params, 2);
    const shadowless::Image c = shadowless::renderFusion(s.phantom.view, s.table, &s.field, v.camera, v.params);
    double sum = 0.0, worst = 0.0;
    for (std::size_t i = 0; i < c.rgba.size(); ++i)
    {
      const double d = std::abs(double(g.image.rgba[i]) - double(c.rgba[i]));
      sum += d;
      worst = std::max(worst, d);
    }
    const double mean = sum / c.rgba.size();
    std::cout << "  " << v.name << ": mean |GL - CPU| " << 255.0 * mean << "/255, max " << 255.0 * worst
              << "/255, median frame " << 1e3 * g.timings.medianDrawSeconds() << " ms\n";
    check(mean * 255.0 <= 0.05 && worst * 255.0 <= 2.0, "GL host = CPU reference: " + v.name);
    check(g.timings.drawSeconds.size() == 2 && g.timings.firstDrawSeconds > 0.0, "two timed draws after the first");
  }
  return failures;
}

std::string errorOf(gl::Backend b)
{
  try
  {
    gl::Host::create(b);
  }
  catch (const gl::UnavailableError& e)
  {
    return e.what();
  }
  return std::string();
}

int testMissing()
{
  setenv("SHADOWLESS_LIBEGL", "libEGL_shadowless_missing.so.1", 1);
  std::string e = errorOf(gl::Backend::Egl);
  std::cout << "  EGL: " << e << "\n";
  check(contains(e, "libEGL_shadowless_missing.so.1") && contains(e, "libegl1 libegl-mesa0 libgl1-mesa-dri"),
    "a missing libEGL names the library and libegl1 libegl-mesa0 libgl1-mesa-dri");
  {
    std::unique_ptr<gl::Host> host = gl::Host::create(gl::Backend::Auto);
    check(host->info().backend == gl::Backend::OSMesa && !host->info().attempts.empty() &&
        contains(host->info().attempts[0], "libEGL_shadowless_missing.so.1"),
      "auto falls back from the missing EGL to OSMesa and says why");
    const Scene s;
    Variant v = variants(s)[0];
    const gl::FrameResult r = host->renderFusion(s.phantom.view, &s.field, s.table, v.camera, v.params);
    check(r.image.width == v.params.width, "the OSMesa fallback renders");
  }
  setenv("SHADOWLESS_LIBOSMESA", "libOSMesa_shadowless_missing.so.8", 1);
  e = errorOf(gl::Backend::OSMesa);
  std::cout << "  OSMesa: " << e << "\n";
  check(contains(e, "libOSMesa_shadowless_missing.so.8") && contains(e, "libosmesa6"),
    "a missing libOSMesa names the library and libosmesa6");
  e = errorOf(gl::Backend::Auto);
  std::cout << "  auto: " << e << "\n";
  check(contains(e, "libegl1") && contains(e, "libosmesa6"), "auto with neither names both packages");
  unsetenv("SHADOWLESS_LIBEGL");
  unsetenv("SHADOWLESS_LIBOSMESA");
  setenv("SHADOWLESS_EGL_PLATFORM", "wayland", 1);
  bool refused = false;
  try
  {
    gl::Host::create(gl::Backend::Egl);
  }
  catch (const std::invalid_argument& ex)
  {
    refused = contains(ex.what(), "SHADOWLESS_EGL_PLATFORM='wayland'");
  }
  check(refused, "an unknown SHADOWLESS_EGL_PLATFORM is refused by name");
  unsetenv("SHADOWLESS_EGL_PLATFORM");
  check(gl::backendFromName("osmesa") == gl::Backend::OSMesa, "backendFromName");
  bool unknown = false;
  try
  {
    gl::backendFromName("vulkan");
  }
  catch (const std::invalid_argument& ex)
  {
    unknown = contains(ex.what(), "'vulkan'") && contains(ex.what(), "auto, egl, osmesa");
  }
  check(unknown, "an unknown backend name is refused, listing the known ones");
  return failures;
}

template <typename F>
std::string invalid(F&& f)
{
  try
  {
    f();
  }
  catch (const std::invalid_argument& e)
  {
    return e.what();
  }
  catch (const std::exception& e)
  {
    return std::string("wrong exception type: ") + e.what();
  }
  return std::string();
}

int testBadInput()
{
  const Scene s;
  std::unique_ptr<gl::Host> host = gl::Host::create(gl::Backend::Auto);
  Variant v = variants(s)[0];
  auto render = [&](const shadowless::RenderParams& p, const shadowless::AmbientField* f, int frames = 0)
  { return host->renderFusion(s.phantom.view, f, s.table, v.camera, p, frames); };
  std::string e = invalid([&] { render(v.params, nullptr); });
  check(contains(e, "needs an ambient field"), "fusion without a field: " + e);
  shadowless::RenderParams p = v.params;
  p.depth.assign(10, 1.0f);
  e = invalid([&] { render(p, &s.field); });
  check(contains(e, "depth image has 10 values"), "wrong depth size: " + e);
  p = v.params;
  p.clipPlanes.assign(7, glm::dvec4(1.0, 0.0, 0.0, 0.0));
  e = invalid([&] { render(p, &s.field); });
  check(contains(e, "7 clipping planes") && contains(e, "at most 6"), "seven clipping planes: " + e);
  p = v.params;
  p.width = 0;
  e = invalid([&] { render(p, &s.field); });
  check(contains(e, "image size 0x56"), "zero width: " + e);
  e = invalid([&] { render(v.params, &s.field, -1); });
  check(contains(e, "timedFrames is -1"), "negative frame count: " + e);
  shadowless::VolumeView bad = s.phantom.view;
  bad.dims[0] = 0;
  e = invalid([&] { host->renderFusion(bad, &s.field, s.table, v.camera, v.params); });
  check(!e.empty(), "an empty volume: " + e);
  // A volume beyond GL_MAX_3D_TEXTURE_SIZE is refused before any upload (a view only:
  // nothing is read).
  const int big = host->info().max3DTextureSize + 1;
  std::vector<float> line(static_cast<std::size_t>(big), 0.0f);
  shadowless::VolumeView wide;
  wide.data = line.data();
  wide.dims = { big, 1, 1 };
  shadowless::RenderParams dvr = v.params;
  dvr.mode = ShadingMode::PlainDVR;
  e = invalid([&] { host->renderFusion(wide, nullptr, s.table, v.camera, dvr); });
  check(contains(e, std::to_string(big) + "x1x1") && contains(e, "limited to"), "a too-wide volume: " + e);
  // Still usable afterwards.
  const gl::FrameResult r = render(v.params, &s.field);
  std::size_t lit = 0;
  for (std::size_t i = 3; i < r.rgba8.size(); i += 4)
    lit += r.rgba8[i] > 0;
  check(lit > 0, "the host renders after the refused calls");
  return failures;
}

int testShader()
{
  const gl::ShaderSources src = gl::fusionShaderSources();
  check(src.fragment.rfind("#version 150\n", 0) == 0, "the fragment shader starts with VTK 9.2's #version 150");
  check(src.vertex.rfind("#version 150\n", 0) == 0, "the vertex shader starts with #version 150");
  check(!contains(src.fragment, "//VTK::") && !contains(src.vertex, "//VTK::"), "no VTK template token is left");
  check(!contains(src.fragment, "gl_FragData") && contains(src.fragment, "out vec4 fragOutput0;") &&
      contains(src.fragment, "fragOutput0 = vec4(C, A);"),
    "gl_FragData[0] became fragOutput0, declared once");
  check(contains(src.fragment, "uniform sampler3D in_occupancy;") && contains(src.fragment, "float ambientAt(vec3 p)"),
    "the text is the mapper's shadowlessFusionFS.glsl");
  check(!contains(src.fragment, shadowless::FusionConstantsMarker) &&
      contains(src.fragment, "#version 150\n") && contains(src.fragment, "\n#define AMBIENT_TRILINEAR 2\n") &&
      src.fragment.find("#define SHADING_FUSION") > src.fragment.find("#version 150"),
    "the core's constants replace the marker, after the #version line");
  return failures;
}
} // namespace

int main(int argc, char** argv)
{
  const std::string what = argc > 1 ? argv[1] : "";
  try
  {
    if (what == "identical")
      return testIdentical() ? 1 : 0;
    if (what == "cpu")
      return testCpu() ? 1 : 0;
    if (what == "missing")
      return testMissing() ? 1 : 0;
    if (what == "badinput")
      return testBadInput() ? 1 : 0;
    if (what == "shader")
      return testShader() ? 1 : 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "TestGLHost " << what << ": unexpected exception: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "usage: TestGLHost identical|cpu|missing|badinput|shader\n";
  return 2;
}

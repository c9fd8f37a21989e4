// Shadowless: the headless OpenGL backends (EGL, OSMesa), their libraries and packages.
// VTK-free; shared by the GL host (Rendering/GLHost) and the VTK headless window
// (Rendering/Headless), so both name a backend, its library and its packages one way.
#pragma once

#include <stdexcept>
#include <string>

namespace shadowless
{
namespace gl
{
enum class Backend
{
  Auto,  ///< EGL, else OSMesa
  Egl,   ///< EGL: device platform (hardware first, then software), then surfaceless
  OSMesa ///< Mesa's off-screen library (llvmpipe)
};
/// "auto", "egl", "osmesa".
const char* backendName(Backend b);
/// Throws std::invalid_argument naming the value and the known names.
Backend backendFromName(const std::string& name);

/// The library a backend opens (the environment variables SHADOWLESS_LIBEGL and
/// SHADOWLESS_LIBOSMESA override "libEGL.so.1" and "libOSMesa.so.8").
std::string backendLibrary(Backend b);
/// The Debian packages that provide a backend at run time.
const char* backendPackages(Backend b);

/// A backend cannot give a context here: the message names the library, what failed
/// and the packages to install.
class UnavailableError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// Throws UnavailableError: "<backend> backend unavailable (<library>): <what>. Install the
/// Debian packages <packages>[ (or an NVIDIA driver with its EGL vendor library)]".
[[noreturn]] void throwUnavailable(Backend b, const std::string& library, const std::string& what);
} // namespace gl
} // namespace shadowless

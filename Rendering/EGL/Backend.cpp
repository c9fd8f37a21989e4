#include "shadowless/gl/Backend.h"

#include <cstdlib>
#include <sstream>

namespace shadowless
{
namespace gl
{
const char* backendName(Backend b)
{
  switch (b)
  {
    case Backend::Auto:
      return "auto";
    case Backend::Egl:
      return "egl";
    case Backend::OSMesa:
      return "osmesa";
  }
  return "unknown";
}

Backend backendFromName(const std::string& name)
{
  for (Backend b : { Backend::Auto, Backend::Egl, Backend::OSMesa })
  {
    if (name == backendName(b))
    {
      return b;
    }
  }
  throw std::invalid_argument("unknown GL backend '" + name + "'; known: auto, egl, osmesa");
}

std::string backendLibrary(Backend b)
{
  const char* var = b == Backend::OSMesa ? "SHADOWLESS_LIBOSMESA" : "SHADOWLESS_LIBEGL";
  const char* v = std::getenv(var);
  if (v && *v)
  {
    return v;
  }
  return b == Backend::OSMesa ? "libOSMesa.so.8" : "libEGL.so.1";
}

const char* backendPackages(Backend b)
{
  switch (b)
  {
    case Backend::Egl:
      return "libegl1 libegl-mesa0 libgl1-mesa-dri";
    case Backend::OSMesa:
      return "libosmesa6";
    case Backend::Auto:
    default:
      return "libegl1 libegl-mesa0 libgl1-mesa-dri (EGL) or libosmesa6 (OSMesa)";
  }
}

void throwUnavailable(Backend b, const std::string& library, const std::string& what)
{
  std::ostringstream msg;
  msg << backendName(b) << " backend unavailable (" << library << "): " << what
      << ". Install the Debian packages " << backendPackages(b)
      << (b == Backend::Egl ? " (or an NVIDIA driver with its EGL vendor library)" : "");
  throw UnavailableError(msg.str());
}
} // namespace gl
} // namespace shadowless

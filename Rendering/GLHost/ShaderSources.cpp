// The fusion shader as VTK 9.2 compiles it, from the mapper's own .glsl text.
#include "shadowless/gl/Host.h"

#include "shadowless/FusionPass.h"

#include "shadowlessGLHostShaders.h" // generated from Rendering/VolumeOpenGL2/glsl

#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace gl
{
namespace
{
// vtkOpenGLShaderCache::ReplaceShaderValues (VTK 9.2) for a desktop context of 3.2 or
// later: "#version 150" and these defines (checked against VTK's own output by
// Testing/GLHost/test_glhost_mapper.py).
const char* const VertexPrelude = "#version 150\n"
                                  "#ifndef GL_ES\n"
                                  "#define highp\n"
                                  "#define mediump\n"
                                  "#define lowp\n"
                                  "#endif // GL_ES\n"
                                  "#define attribute in\n"
                                  "#define varying out\n";

const char* const FragmentPrelude = "#version 150\n"
                                    "#ifdef GL_ES\n"
                                    "#ifdef GL_FRAGMENT_PRECISION_HIGH\n"
                                    "precision highp float;\n"
                                    "precision highp sampler2D;\n"
                                    "precision highp sampler3D;\n"
                                    "#else\n"
                                    "precision mediump float;\n"
                                    "precision mediump sampler2D;\n"
                                    "precision mediump sampler3D;\n"
                                    "#endif\n"
                                    "#define texelFetchBuffer texelFetch\n"
                                    "#define texture1D texture\n"
                                    "#define texture2D texture\n"
                                    "#define texture3D texture\n"
                                    "#else // GL_ES\n"
                                    "#define highp\n"
                                    "#define mediump\n"
                                    "#define lowp\n"
                                    "#if __VERSION__ == 150\n"
                                    "#define texelFetchBuffer texelFetch\n"
                                    "#define texture1D texture\n"
                                    "#define texture2D texture\n"
                                    "#define texture3D texture\n"
                                    "#endif\n"
                                    "#endif // GL_ES\n"
                                    "#define varying in\n";

// vtkOpenGLQuadHelper's default vertex shader (its //VTK::TCoord::Flip line is empty
// without flipY).
const char* const QuadVertexShader = "//VTK::System::Dec\n"
                                     "in vec4 ndCoordIn;\n"
                                     "in vec2 texCoordIn;\n"
                                     "out vec2 texCoord;\n"
                                     "void main()\n"
                                     "{\n"
                                     "  gl_Position = ndCoordIn;\n"
                                     "  texCoord = texCoordIn;\n"
                                     "  \n"
                                     "}\n";

/// vtkShaderProgram::Substitute with all = true; returns whether anything was replaced.
bool substitute(std::string& s, const std::string& what, const std::string& with)
{
  bool any = false;
  for (std::size_t pos = s.find(what); pos != std::string::npos; pos = s.find(what, pos + with.size()))
  {
    s.replace(pos, what.size(), with);
    any = true;
  }
  return any;
}
} // namespace

ShaderSources fusionShaderSources()
{
  ShaderSources out;
  out.vertex = QuadVertexShader;
  out.fragment = fusionShaderSource(shader::shadowlessFusionFS); // the core's constants, as the mapper
  if (!substitute(out.vertex, "//VTK::System::Dec", VertexPrelude) ||
    !substitute(out.fragment, "//VTK::System::Dec", FragmentPrelude))
  {
    throw std::logic_error("the fusion shader has no //VTK::System::Dec line");
  }
  // Fragment outputs, as VTK numbers them.
  std::string decls;
  for (int i = 0;; ++i)
  {
    std::ostringstream src, dst;
    src << "gl_FragData[" << i << "]";
    dst << "fragOutput" << i;
    if (!substitute(out.fragment, src.str(), dst.str()))
    {
      break;
    }
    decls += "out vec4 " + dst.str() + ";\n";
  }
  substitute(out.fragment, "//VTK::Output::Dec", decls);
  return out;
}
} // namespace gl
} // namespace shadowless

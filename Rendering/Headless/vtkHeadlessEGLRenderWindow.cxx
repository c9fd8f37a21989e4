#include "vtkHeadlessEGLRenderWindow.h"

#include "vtkHeadlessEGLObjectFactory.h"

#include "vtkObjectFactory.h"
#include "vtkRendererCollection.h"
#include "vtkVersionMacros.h"
#include "vtk_glew.h"

#include "shadowless/gl/EglContext.h"

#include <cstdlib>
#include <cstring>
#include <exception>

namespace
{
constexpr const char* kX11Hint = "; or run under an X server (xvfb-run)";
}

// ---------------------------------------------------------------------------------------
struct vtkHeadlessEGLRenderWindow::EGLState
{
  // The VTK-free EGL context (Rendering/EGL), shared with the GL host.
  std::unique_ptr<shadowless::gl::EglContext> Context;
  bool Failed = false; // creation failed once: do not retry on every render
};

vtkStandardNewMacro(vtkHeadlessEGLRenderWindow);

//------------------------------------------------------------------------------
vtkHeadlessEGLRenderWindow::vtkHeadlessEGLRenderWindow()
  : DeviceIndex(-1)
  , EGL(new EGLState)
{
  this->ShowWindow = false;
  this->UseOffScreenBuffers = true;
  // Ready to be asked: the context is made on the first Render() (or ReadPixels()). Hosts
  // that check it before rendering (ParaView's vtkSMViewProxy::IsContextReadyForRendering)
  // would otherwise never render. It turns false if the context cannot be made.
  this->ReadyForRendering = true;
  this->OwnContext = 1;
  this->SetWindowName("Shadowless headless EGL");
}

//------------------------------------------------------------------------------
vtkHeadlessEGLRenderWindow::~vtkHeadlessEGLRenderWindow()
{
  this->Finalize();
  // vtkRenderWindow's destructor releases the renderers; they must not touch GL then.
  vtkRenderer* ren;
  vtkCollectionSimpleIterator rit;
  this->Renderers->InitTraversal(rit);
  while ((ren = this->Renderers->GetNextRenderer(rit)))
  {
    ren->SetRenderWindow(nullptr);
  }
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::IsDefaultForThisProcess()
{
  const char* force = std::getenv("SHADOWLESS_EGL");
  if (force && *force)
  {
    return std::strcmp(force, "0") != 0;
  }
  const char* display = std::getenv("DISPLAY");
  return display == nullptr || *display == '\0';
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::InstallAsDefault()
{
  vtkHeadlessEGLObjectFactory::Install();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Fail(const std::string& message)
{
  this->LastErrorText = message;
  this->EGL->Failed = true;
  this->ReadyForRendering = false;
  vtkErrorMacro(<< message);
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::CreateContext()
{
  shadowless::gl::EglContextOptions options;
  options.deviceIndex = this->DeviceIndex;
  options.pbufferWidth = this->Size[0] > 0 ? this->Size[0] : 300;
  options.pbufferHeight = this->Size[1] > 0 ? this->Size[1] : 300;
  options.depthBits = 24;     // VTK's depth tests and vtkOpenGLRenderWindow's depth queries
  options.allowCore32 = true; // VTK 9.2 needs 3.2; 4.5 is asked for first
  try
  {
    this->EGL->Context = shadowless::gl::EglContext::create(options);
  }
  catch (const std::exception& e)
  {
    this->Fail(std::string("headless EGL window: ") + e.what() + kX11Hint);
    return false;
  }
  this->ContextDescription = this->EGL->Context->describe();
  this->LastErrorText.clear();
  return true;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::DestroyContext()
{
  this->EGL->Context.reset();
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::InitializeContext()
{
  this->Initialize();
  return this->EGL->Context && this->ReadyForRendering;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Initialize()
{
  if (!this->EGL->Context)
  {
    if (this->EGL->Failed || !this->CreateContext())
    {
      return;
    }
  }
  this->MakeCurrent();
  if (!this->Initialized)
  {
    this->ReadyForRendering = true;
    this->OpenGLInit();
    if (!this->Initialized)
    {
      this->Fail("headless EGL window: VTK could not initialise OpenGL on " +
        this->ContextDescription + " (see the errors above)");
      this->DestroyContext();
      return;
    }
  }
  this->ReadyForRendering = true;
}

//------------------------------------------------------------------------------
// GLEW under EGL. Debian's libGLEW.so.2.2 is a GLX build: glewInit() first runs
// glewContextInit(), which loads every GL entry point and GLEW_VERSION_x flag (through
// glvnd's dispatch, which reaches whichever vendor's context is current, so EGL's), and
// then glxewInit(), which returns GLEW_ERROR_NO_GLX_DISPLAY because no GLX display is
// current. vtkOpenGLRenderWindow::OpenGLInitContext() treats any glewInit() failure as
// fatal: it logs "GLEW could not be initialized: Unknown error" on every render, leaves
// Initialized false (GetOpenGLVersion() says 2.0) and skips the line-width query.
//
// This override does what VTK 9.2's OpenGLInitContext() does when the context is new
// (read from vtkOpenGLRenderWindow.cxx 9.2 and its disassembly in ParaView 5.11's
// library: glewInit, the 3.1/3.2 check, Initialized = true, the line-width range query),
// accepting GLEW_ERROR_NO_GLX_DISPLAY as the GLX-only step it is, then lets the
// superclass do the rest (with Initialized set, that is only the context time stamp).
// An interposed glewInit() cannot do this in Python: extension modules are loaded with
// RTLD_NOW, so libvtkRenderingOpenGL2 binds libGLEW's glewInit before this library loads.
#if !(VTK_MAJOR_VERSION == 9 && VTK_MINOR_VERSION == 2)
#error "vtkHeadlessEGLRenderWindow::OpenGLInitContext mirrors VTK 9.2; check it against this VTK"
#endif
void vtkHeadlessEGLRenderWindow::OpenGLInitContext()
{
  if (!this->Initialized && this->IsCurrent())
  {
    constexpr GLenum kGlewErrorNoGLXDisplay = 4; // GLEW_ERROR_NO_GLX_DISPLAY (glew.h 2.x)
    const GLenum result = glewInit();
    this->GlewInitValid = result == GLEW_OK || result == kGlewErrorNoGLXDisplay;
    if (!this->GlewInitValid)
    {
      vtkErrorMacro("GLEW could not be initialized on " << this->ContextDescription << ": "
                                                        << glewGetErrorString(result));
      return;
    }
    if (!GLEW_VERSION_3_2 && !GLEW_VERSION_3_1)
    {
      vtkErrorMacro("the EGL context (" << this->ContextDescription
                                        << ") has no OpenGL 3.2: VTK 9.2 needs 3.2 or later");
      return;
    }
    this->Initialized = true;
    this->MaximumHardwareLineWidth = 1.0f;
    GLfloat range[2] = { 1.0f, 1.0f };
    glGetFloatv(this->LineSmoothing ? GL_SMOOTH_LINE_WIDTH_RANGE : GL_ALIASED_LINE_WIDTH_RANGE,
      range);
    if (glGetError() == GL_NO_ERROR)
    {
      this->MaximumHardwareLineWidth = range[1];
    }
  }
  this->Superclass::OpenGLInitContext();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Finalize()
{
  if (this->EGL->Context)
  {
    this->MakeCurrent();
    if (this->IsCurrent())
    {
      this->ReleaseGraphicsResources(this);
    }
  }
  this->DestroyContext();
  this->ReadyForRendering = !this->EGL->Failed; // a new context on the next Render()
  this->Initialized = false;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Render()
{
  if (!this->EGL->Context || !this->Initialized)
  {
    this->Initialize();
  }
  if (!this->ReadyForRendering)
  {
    return; // the error was reported once, when creation failed
  }
  this->Superclass::Render();
}

//------------------------------------------------------------------------------
int vtkHeadlessEGLRenderWindow::ReadPixels(
  const vtkRecti& rect, int front, int glFormat, int glType, void* data, int right)
{
  if (!this->EGL->Context)
  {
    this->Initialize();
  }
  return this->Superclass::ReadPixels(rect, front, glFormat, glType, data, right);
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::MakeCurrent()
{
  if (!this->EGL->Context)
  {
    return;
  }
  try
  {
    this->EGL->Context->makeCurrent();
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro(<< e.what());
  }
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::ReleaseCurrent()
{
  if (this->EGL->Context)
  {
    this->EGL->Context->releaseCurrent();
  }
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::IsCurrent()
{
  return this->EGL->Context && this->EGL->Context->isCurrent();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Frame()
{
  // VTK has resolved the frame into its own framebuffers; a pbuffer has nothing to show,
  // so there is no swap. The superclass invokes WindowFrameEvent for observers.
  this->Superclass::Frame();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::SetSize(int width, int height)
{
  if (width <= 0 || height <= 0)
  {
    vtkErrorMacro("SetSize(" << width << ", " << height
                             << "): both sizes must be at least 1 pixel; size unchanged");
    return;
  }
  if (this->EGL->Context)
  {
    try
    {
      this->EGL->Context->resizePbuffer(width, height);
    }
    catch (const std::exception& e)
    {
      vtkErrorMacro("SetSize(" << width << ", " << height << "): " << e.what()
                               << "; size unchanged");
      return;
    }
  }
  this->Superclass::SetSize(width, height);
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::SetShowWindow(bool)
{
  // Always off screen: there is no window system to show anything on.
  if (this->ShowWindow)
  {
    this->ShowWindow = false;
    this->Modified();
  }
}

//------------------------------------------------------------------------------
void* vtkHeadlessEGLRenderWindow::GetGenericContext()
{
  return this->EGL->Context ? this->EGL->Context->context() : nullptr;
}

//------------------------------------------------------------------------------
void* vtkHeadlessEGLRenderWindow::GetGenericDisplayId()
{
  return this->EGL->Context ? this->EGL->Context->display() : nullptr;
}

//------------------------------------------------------------------------------
void* vtkHeadlessEGLRenderWindow::GetGenericDrawable()
{
  return this->EGL->Context ? this->EGL->Context->surface() : nullptr;
}

//------------------------------------------------------------------------------
int vtkHeadlessEGLRenderWindow::SupportsOpenGL()
{
  return this->InitializeContext() ? 1 : 0;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "DeviceIndex: " << this->DeviceIndex << "\n";
  os << indent << "ContextDescription: "
     << (this->ContextDescription.empty() ? "(none)" : this->ContextDescription) << "\n";
  os << indent << "LastErrorText: "
     << (this->LastErrorText.empty() ? "(none)" : this->LastErrorText) << "\n";
}

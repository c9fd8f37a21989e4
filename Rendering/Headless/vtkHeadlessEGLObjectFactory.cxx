#include "vtkHeadlessEGLObjectFactory.h"

#include "vtkGenericRenderWindowInteractor.h"
#include "vtkHeadlessEGLRenderWindow.h"
#include "vtkObjectFactoryCollection.h"
#include "vtkVersion.h"

vtkStandardNewMacro(vtkHeadlessEGLObjectFactory);

VTK_CREATE_CREATE_FUNCTION(vtkHeadlessEGLRenderWindow)
VTK_CREATE_CREATE_FUNCTION(vtkGenericRenderWindowInteractor)

//------------------------------------------------------------------------------
vtkHeadlessEGLObjectFactory::vtkHeadlessEGLObjectFactory()
{
  this->RegisterOverride("vtkRenderWindow", "vtkHeadlessEGLRenderWindow",
    "Headless EGL render window (Shadowless::RenderingHeadless)", 1,
    vtkObjectFactoryCreatevtkHeadlessEGLRenderWindow);
  this->RegisterOverride("vtkRenderWindowInteractor", "vtkGenericRenderWindowInteractor",
    "Interactor without a window system (Shadowless::RenderingHeadless)", 1,
    vtkObjectFactoryCreatevtkGenericRenderWindowInteractor);
}

//------------------------------------------------------------------------------
const char* vtkHeadlessEGLObjectFactory::GetVTKSourceVersion()
{
  return VTK_SOURCE_VERSION;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLObjectFactory::Install()
{
  static bool installed = false;
  if (!installed)
  {
    installed = true;
    vtkHeadlessEGLObjectFactory* factory = vtkHeadlessEGLObjectFactory::New();
    vtkObjectFactory::RegisterFactory(factory); // keeps a reference
    factory->Delete();
  }
  // CreateInstance takes the first registered factory that can make the class, so the X
  // overrides registered before this one would win: switch them off. Factories that
  // register later come after this one and do not matter. Repeated on every call, since
  // an X factory may have been registered since the last one.
  vtkObjectFactory::SetAllEnableFlags(0, "vtkRenderWindow", "vtkXOpenGLRenderWindow");
  vtkObjectFactory::SetAllEnableFlags(0, "vtkRenderWindowInteractor", "vtkXRenderWindowInteractor");
  vtkObjectFactory::SetAllEnableFlags(1, "vtkRenderWindow", "vtkHeadlessEGLRenderWindow");
  vtkObjectFactory::SetAllEnableFlags(
    1, "vtkRenderWindowInteractor", "vtkGenericRenderWindowInteractor");
}

//------------------------------------------------------------------------------
// The module's autoinit (VTK_MODULE_AUTOINIT of a module that IMPLEMENTS VTK::RenderingCore
// calls it, as does importing the Python wrapper): headless only without a display.
static unsigned int shadowlessRenderingHeadlessCount = 0;

SHADOWLESSRENDERINGHEADLESS_EXPORT void shadowlessRenderingHeadless_AutoInit_Construct()
{
  if (++shadowlessRenderingHeadlessCount == 1 &&
    vtkHeadlessEGLRenderWindow::IsDefaultForThisProcess())
  {
    vtkHeadlessEGLObjectFactory::Install();
  }
}

/**
 * @class   vtkHeadlessEGLObjectFactory
 * @brief   Makes vtkRenderWindow::New() headless: vtkHeadlessEGLRenderWindow
 *
 * Private to Shadowless::RenderingHeadless. Overrides vtkRenderWindow with
 * vtkHeadlessEGLRenderWindow and vtkRenderWindowInteractor with
 * vtkGenericRenderWindowInteractor (the X interactor would open a display), and disables
 * the X classes' overrides that vtkRenderingOpenGL2 / vtkRenderingUI registered, whichever
 * registered first. The module's autoinit installs it when
 * vtkHeadlessEGLRenderWindow::IsDefaultForThisProcess() is true.
 */
#ifndef vtkHeadlessEGLObjectFactory_h
#define vtkHeadlessEGLObjectFactory_h

#include "shadowlessRenderingHeadlessModule.h" // for export macro
#include "vtkObjectFactory.h"

class SHADOWLESSRENDERINGHEADLESS_NO_EXPORT vtkHeadlessEGLObjectFactory : public vtkObjectFactory
{
public:
  static vtkHeadlessEGLObjectFactory* New();
  vtkTypeMacro(vtkHeadlessEGLObjectFactory, vtkObjectFactory);

  const char* GetVTKSourceVersion() override;
  const char* GetDescription() override { return "Shadowless headless EGL render window"; }

  /**
   * Register the factory (once per process) and disable the X overrides.
   */
  static void Install();

protected:
  vtkHeadlessEGLObjectFactory();
  ~vtkHeadlessEGLObjectFactory() override = default;

private:
  vtkHeadlessEGLObjectFactory(const vtkHeadlessEGLObjectFactory&) = delete;
  void operator=(const vtkHeadlessEGLObjectFactory&) = delete;
};

#endif

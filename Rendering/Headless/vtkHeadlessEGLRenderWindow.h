/**
 * @class   vtkHeadlessEGLRenderWindow
 * @brief   OpenGL render window on a headless EGL context: no X server, no DISPLAY
 *
 * ParaView 5.11's VTK is built for X only (no VTK_OPENGL_HAS_EGL, no OSMesa), so every
 * render needs an X server. This window creates and owns its own EGL context instead:
 *
 * - The context is the project's VTK-free shadowless::gl::EglContext (Rendering/EGL),
 *   the one the headless GL host uses too. libEGL.so.1 (glvnd) is opened at run time; a
 *   machine without it gets an error that names the Debian packages to install
 *   (libegl1 libegl-mesa0 libgl1-mesa-dri), never a loader failure or a crash.
 * - Display: the EGL device platform (EGL_EXT_platform_device), preferring the first
 *   hardware device (for example NVIDIA's, through glvnd's vendor files) over Mesa's
 *   software device, then Mesa's surfaceless platform. SetDeviceIndex() picks one device.
 * - Context: desktop OpenGL 4.5 core (else 3.2 core), made current on a pbuffer surface
 *   of the window's size; SetSize() re-creates the pbuffer. VTK renders into its own
 *   framebuffer objects as with any off-screen window, so the pbuffer only has to exist.
 * - GLEW: Debian's libGLEW is a GLX build whose glewInit() fails with
 *   GLEW_ERROR_NO_GLX_DISPLAY when no GLX display is current, after it has loaded every
 *   GL entry point; VTK treats that as fatal. OpenGLInitContext() is overridden to accept
 *   that one error, so VTK initialises fully: no error is logged and GetOpenGLVersion()
 *   reports the context's version (4.5 on Mesa).
 *
 * When the process has no DISPLAY, loading this module (its autoinit, or importing
 * shadowless.shadowlessRenderingHeadless in Python) makes vtkRenderWindow::New() return
 * this class and vtkRenderWindowInteractor::New() a vtkGenericRenderWindowInteractor, so
 * unchanged VTK code renders headless. The environment variable SHADOWLESS_EGL overrides
 * the choice: 1 always uses EGL, 0 never does. See IsDefaultForThisProcess().
 *
 * Errors (no libEGL, no display, no config, no context) are reported once through
 * vtkErrorMacro and GetLastErrorText(); the window then renders nothing and reads back
 * nothing (ReadyForRendering turns false), and InitializeContext() returns false.
 * ReadyForRendering is true until then: the context is made on the first Render().
 */
#ifndef vtkHeadlessEGLRenderWindow_h
#define vtkHeadlessEGLRenderWindow_h

#include "shadowlessRenderingHeadlessModule.h" // for export macro
#include "vtkGenericOpenGLRenderWindow.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class SHADOWLESSRENDERINGHEADLESS_EXPORT vtkHeadlessEGLRenderWindow
  : public vtkGenericOpenGLRenderWindow
{
public:
  static vtkHeadlessEGLRenderWindow* New();
  vtkTypeMacro(vtkHeadlessEGLRenderWindow, vtkGenericOpenGLRenderWindow);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * The EGL device to use, as an index into eglQueryDevicesEXT's list, or -1 (the
   * default) for the first hardware device, else the first device, else the surfaceless
   * platform. Takes effect when the context is created.
   */
  vtkSetClampMacro(DeviceIndex, int, -1, 1023);
  vtkGetMacro(DeviceIndex, int);
  ///@}

  /**
   * Create the EGL context now (Render() does it on first use). Returns true when a
   * context is current; false with GetLastErrorText() saying why. Safe to call again.
   */
  bool InitializeContext();

  /**
   * Why the context could not be created (empty when it was, or before the first try).
   */
  const char* GetLastErrorText() { return this->LastErrorText.c_str(); }

  /**
   * How the context was made, for logs: for example
   * "EGL device 0 of 1 (EGL_MESA_device_software), OpenGL 4.5 core" or
   * "EGL surfaceless (Mesa), OpenGL 4.5 core". Empty before the context exists.
   */
  const char* GetContextDescription() { return this->ContextDescription.c_str(); }

  /**
   * True when this process should use this window instead of the X one: SHADOWLESS_EGL=1,
   * or DISPLAY unset or empty and SHADOWLESS_EGL not 0.
   */
  static bool IsDefaultForThisProcess();

  /**
   * Make vtkRenderWindow::New() return this class (and vtkRenderWindowInteractor::New() a
   * vtkGenericRenderWindowInteractor) from now on, whatever the environment. The module's
   * autoinit calls it when IsDefaultForThisProcess() is true. Idempotent.
   */
  static void InstallAsDefault();

  ///@{
  /**
   * vtkGenericOpenGLRenderWindow signals the application through events for these; this
   * window owns its context and does the work itself.
   */
  void Initialize() override;
  void Finalize() override;
  void MakeCurrent() override;
  void ReleaseCurrent() override;
  bool IsCurrent() override;
  void Frame() override;
  void Render() override;
  void SetSize(int width, int height) override;
  void SetSize(int a[2]) override { this->SetSize(a[0], a[1]); }
  void* GetGenericContext() override;
  void* GetGenericDisplayId() override;
  void* GetGenericDrawable() override;
  int SupportsOpenGL() override;
  vtkTypeBool IsDirect() override { return 1; }
  ///@}

  /**
   * There is no on-screen window: showing is ignored (the window is always off screen).
   */
  void SetShowWindow(bool) override;

protected:
  vtkHeadlessEGLRenderWindow();
  void OpenGLInitContext() override;
  int ReadPixels(
    const vtkRecti& rect, int front, int glFormat, int glType, void* data, int right) override;
  ~vtkHeadlessEGLRenderWindow() override;

  int DeviceIndex;
  std::string LastErrorText;
  std::string ContextDescription;

private:
  vtkHeadlessEGLRenderWindow(const vtkHeadlessEGLRenderWindow&) = delete;
  void operator=(const vtkHeadlessEGLRenderWindow&) = delete;

  bool CreateContext();
  void DestroyContext();
  void Fail(const std::string& message);

  struct EGLState;
  std::unique_ptr<EGLState> EGL;
};

#endif

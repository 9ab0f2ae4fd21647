#pragma once
// An OpenGL context of our own for offscreen rendering: OSMesa (Mesa's software rasteriser,
// llvmpipe), no window, no display server; works with DISPLAY unset.
//
// How MuJoCo 2.2.2 (Debian's libmujoco, which links no GL library) finds OpenGL: mjr_makeContext
// runs its bundled glad loader, which looks through the libraries already loaded into the process
// (dl_iterate_phdr) for libGLX / libGL / libEGL / libOSMesa and takes that library's
// GetProcAddress (glXGetProcAddressARB, eglGetProcAddress, OSMesaGetProcAddress). So a context
// must be current before mjr_makeContext, and libOSMesa must be loaded: this class dlopens it
// (RTLD_GLOBAL) when the first context is made, so that only a process that renders pays for
// loading it and its LLVM. No GLEW/glad symbol has to be provided.
// If a process also loads libGL (a GUI toolkit), Mesa's shared dispatch still routes MuJoCo's
// calls to the current OSMesa context (checked on Debian 12, Mesa 22.3); our own GL queries go
// through OSMesaGetProcAddress for the same reason.
//
// A context is current on one thread at a time: make_current() before drawing from a thread.
// The colour buffer OSMesa needs is a token 16 x 16 pixels; MuJoCo draws into its own
// framebuffer object (mjFB_OFFSCREEN) whose size comes from the model.
#include <string>
#include <vector>

namespace otsimu::render {

class OffscreenContext {
 public:
  // Creates an RGBA context (24-bit depth, 8-bit stencil) and makes it current on this thread.
  // Throws RenderError when OSMesa cannot create or bind it.
  OffscreenContext();
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  // Binds the context to the calling thread. Throws RenderError if OSMesa refuses.
  void make_current();
  bool is_current() const;

  // GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)", "4.5 (Compatibility
  // Profile) Mesa 22.3.6".
  const std::string& renderer() const noexcept { return renderer_; }
  const std::string& version() const noexcept { return version_; }
  // Largest width or height of an offscreen framebuffer: min(GL_MAX_RENDERBUFFER_SIZE,
  // GL_MAX_VIEWPORT_DIMS) [px].
  int max_framebuffer_size() const noexcept { return max_framebuffer_size_; }

 private:
  void* context_ = nullptr;             // OSMesaContext
  std::vector<unsigned char> buffer_;   // OSMesa's (unused) window colour buffer
  std::string renderer_, version_;
  int max_framebuffer_size_ = 0;
};

}  // namespace otsimu::render

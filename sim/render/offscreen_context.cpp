#include "sim/render/offscreen_context.hpp"

#include <GL/osmesa.h>
#include <dlfcn.h>

#include <algorithm>
#include <type_traits>
#include <string>

#include "sim/render/render_error.hpp"

namespace otsimu::render {
namespace {

constexpr int kTokenSize = 16;  // OSMesa's window buffer; MuJoCo renders into its own FBO

#ifndef GL_MAX_RENDERBUFFER_SIZE
#define GL_MAX_RENDERBUFFER_SIZE 0x84E8
#endif

OSMesaContext handle(void* p) { return static_cast<OSMesaContext>(p); }

// libOSMesa is loaded when the first context is made, not when otsimu starts: it brings in
// LLVM (libLLVM-15, some 450 000 relocations), which cost every otsimu process 30-40 ms before
// main() whether it renders or not. RTLD_GLOBAL and a library that stays loaded, so that
// MuJoCo's glad loader finds it among the process's libraries as before.
struct OsMesa {
  decltype(&OSMesaCreateContextExt) create_context_ext = nullptr;
  decltype(&OSMesaMakeCurrent) make_current = nullptr;
  decltype(&OSMesaDestroyContext) destroy_context = nullptr;
  decltype(&OSMesaGetCurrentContext) get_current_context = nullptr;
  decltype(&OSMesaGetProcAddress) get_proc_address = nullptr;
  std::string error;  // why it could not be loaded; empty when it was

  static const OsMesa& get() {
    static const OsMesa instance = load();
    if (!instance.error.empty()) throw RenderError(instance.error);
    return instance;
  }

 private:
  static OsMesa load() {
    OsMesa m;
    void* lib = dlopen(OTSIMU_OSMESA_SONAME, RTLD_NOW | RTLD_GLOBAL);
    if (lib == nullptr) {
      const char* why = dlerror();
      m.error = std::string("OSMesa: cannot load " OTSIMU_OSMESA_SONAME " (Debian package libosmesa6): ") +
                (why ? why : "unknown error");
      return m;
    }
    auto bind = [&](auto& fn, const char* name) {
      fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(dlsym(lib, name));
      if (fn == nullptr && m.error.empty()) m.error = std::string("OSMesa: " OTSIMU_OSMESA_SONAME " has no ") + name;
    };
    bind(m.create_context_ext, "OSMesaCreateContextExt");
    bind(m.make_current, "OSMesaMakeCurrent");
    bind(m.destroy_context, "OSMesaDestroyContext");
    bind(m.get_current_context, "OSMesaGetCurrentContext");
    bind(m.get_proc_address, "OSMesaGetProcAddress");
    return m;
  }
};

// Our GL queries go through OSMesa's own entry points, not whatever libGL the linker bound.
template <typename Fn>
Fn gl_function(const char* name) {
  const OSMESAproc p = OsMesa::get().get_proc_address(name);
  if (p == nullptr) throw RenderError(std::string("OSMesa: OpenGL function ") + name + " is not available");
  return reinterpret_cast<Fn>(p);
}

}  // namespace

OffscreenContext::OffscreenContext() : buffer_(4 * kTokenSize * kTokenSize, 0) {
  const OsMesa& osmesa = OsMesa::get();
  context_ = osmesa.create_context_ext(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (context_ == nullptr) {
    throw RenderError("OSMesa: OSMesaCreateContextExt(OSMESA_RGBA, depth 24, stencil 8) failed");
  }
  try {
    make_current();
    using GetString = const GLubyte* (*)(GLenum);
    using GetIntegerv = void (*)(GLenum, GLint*);
    const auto get_string = gl_function<GetString>("glGetString");
    const auto get_integerv = gl_function<GetIntegerv>("glGetIntegerv");
    auto text = [&](GLenum e) {
      const GLubyte* s = get_string(e);
      return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("(unknown)");
    };
    renderer_ = text(GL_RENDERER);
    version_ = text(GL_VERSION);
    GLint renderbuffer = 0;
    GLint viewport[2] = {0, 0};
    get_integerv(GL_MAX_RENDERBUFFER_SIZE, &renderbuffer);
    get_integerv(GL_MAX_VIEWPORT_DIMS, viewport);
    max_framebuffer_size_ = std::min({renderbuffer, viewport[0], viewport[1]});
    if (max_framebuffer_size_ <= 0) {
      throw RenderError("OSMesa: the context reports no usable framebuffer size (GL_MAX_RENDERBUFFER_SIZE " +
                        std::to_string(renderbuffer) + ", GL_MAX_VIEWPORT_DIMS " + std::to_string(viewport[0]) +
                        " x " + std::to_string(viewport[1]) + ")");
    }
  } catch (...) {
    osmesa.make_current(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    osmesa.destroy_context(handle(context_));
    throw;
  }
}

OffscreenContext::~OffscreenContext() {
  if (context_ == nullptr) return;
  const OsMesa& osmesa = OsMesa::get();  // loaded: this context was made with it
  if (is_current()) osmesa.make_current(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
  osmesa.destroy_context(handle(context_));
}

void OffscreenContext::make_current() {
  if (!OsMesa::get().make_current(handle(context_), buffer_.data(), GL_UNSIGNED_BYTE, kTokenSize, kTokenSize)) {
    throw RenderError("OSMesa: OSMesaMakeCurrent failed for a " + std::to_string(kTokenSize) + " x " +
                      std::to_string(kTokenSize) + " RGBA buffer");
  }
}

bool OffscreenContext::is_current() const { return OsMesa::get().get_current_context() == handle(context_); }

}  // namespace otsimu::render

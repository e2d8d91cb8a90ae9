// OpenGL contexts for gmm-splat: a headless one through EGL (no window system, no X) and the
// GL function loader (libepoxy). The window path (GLFW) lives in splat/viewer.cpp.
//
// Headless platforms (docs/building.md §5.5): the EGL device platform (EGL_EXT_platform_device) is
// what finds an NVIDIA GPU on a GPU machine, and Mesa's software device (llvmpipe) elsewhere;
// Mesa's surfaceless platform (EGL_MESA_platform_surfaceless) is the fallback. Both ignore a
// stale $DISPLAY. We render into our own framebuffer object, never into an EGL surface.
#pragma once
#include <string>

namespace vp {

enum class EglPlatform { Auto, Device, Surfaceless };
EglPlatform parse_egl_platform(const std::string &name);  // "auto", "device", "surfaceless"

struct GlInfo {
    std::string platform;  // "EGL device 0 (hardware)", "EGL surfaceless", "GLFW window"...
    std::string vendor, renderer, version, glsl;
    std::string summary() const;  // one line for messages and metadata
};

// The strings of the current context (GL_VENDOR, ...).
GlInfo query_gl_info(const std::string &platform);

// A current OpenGL core context (4.5 requested, 3.3 accepted) with no default framebuffer.
// device: index into eglQueryDevicesEXT's list, or -1 for the first hardware device (else the
// software one). Throws Error with every attempt's failure when no context can be made.
class HeadlessGl {
public:
    explicit HeadlessGl(EglPlatform platform = EglPlatform::Auto, int device = -1);
    ~HeadlessGl();
    HeadlessGl(const HeadlessGl &) = delete;
    HeadlessGl &operator=(const HeadlessGl &) = delete;
    const GlInfo &info() const { return info_; }

private:
    bool try_display(void *display, const std::string &name, std::string &why);
    void *display_ = nullptr;
    void *context_ = nullptr;
    GlInfo info_;
};

}  // namespace vp

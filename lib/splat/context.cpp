// epoxy/gl.h must come before anything that includes KHR/khrplatform.h (docs/building.md §5.4).
#include <epoxy/gl.h>
#include <epoxy/egl.h>

#include "splat/context.h"

#include <cstring>
#include <vector>

#include "util/error.h"

namespace vp {

EglPlatform parse_egl_platform(const std::string &name) {
    if (name == "auto") return EglPlatform::Auto;
    if (name == "device") return EglPlatform::Device;
    if (name == "surfaceless") return EglPlatform::Surfaceless;
    fail("unknown EGL platform '%s' (auto, device, surfaceless)", name.c_str());
}

std::string GlInfo::summary() const { return renderer + " | OpenGL " + version + " | " + platform; }

GlInfo query_gl_info(const std::string &platform) {
    auto str = [](GLenum e) {
        const GLubyte *s = glGetString(e);
        return s ? std::string(reinterpret_cast<const char *>(s)) : std::string("?");
    };
    GlInfo i;
    i.platform = platform;
    i.vendor = str(GL_VENDOR);
    i.renderer = str(GL_RENDERER);
    i.version = str(GL_VERSION);
    i.glsl = str(GL_SHADING_LANGUAGE_VERSION);
    return i;
}

namespace {

bool has_extension(const char *list, const char *name) {
    if (!list) return false;
    size_t n = std::strlen(name);
    for (const char *p = list; (p = std::strstr(p, name)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::string egl_error_name(EGLint e) {
    switch (e) {
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return strprintf("EGL error 0x%04x", unsigned(e));
    }
}

struct Device {
    EGLDeviceEXT handle;
    bool software;
};

std::vector<Device> query_devices() {
    std::vector<Device> out;
    const char *client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_extension(client, "EGL_EXT_device_enumeration") && !has_extension(client, "EGL_EXT_device_base"))
        return out;
    EGLint n = 0;
    if (!eglQueryDevicesEXT(0, nullptr, &n) || n <= 0) return out;
    std::vector<EGLDeviceEXT> devs(static_cast<size_t>(n));
    if (!eglQueryDevicesEXT(n, devs.data(), &n)) return out;
    for (EGLint i = 0; i < n; ++i) {
        const char *ext = has_extension(client, "EGL_EXT_device_query")
                              ? eglQueryDeviceStringEXT(devs[size_t(i)], EGL_EXTENSIONS)
                              : nullptr;
        out.push_back({devs[size_t(i)], has_extension(ext, "EGL_MESA_device_software")});
    }
    return out;
}

}  // namespace

bool HeadlessGl::try_display(void *display, const std::string &name, std::string &why) {
    EGLDisplay dpy = display;
    EGLint major = 0, minor = 0;
    if (dpy == EGL_NO_DISPLAY) {
        why += "\n  " + name + ": no display (" + egl_error_name(eglGetError()) + ")";
        return false;
    }
    if (!eglInitialize(dpy, &major, &minor)) {
        why += "\n  " + name + ": eglInitialize failed (" + egl_error_name(eglGetError()) + ")";
        return false;
    }
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                     EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    bool have_config = eglChooseConfig(dpy, config_attribs, &config, 1, &count) && count > 0;
    if (!eglBindAPI(EGL_OPENGL_API)) {
        why += "\n  " + name + ": no desktop OpenGL (" + egl_error_name(eglGetError()) + ")";
        eglTerminate(dpy);
        return false;
    }
    // 4.5 core first, then 3.3 core (softpipe and old drivers offer only 3.3).
    EGLContext ctx = EGL_NO_CONTEXT;
    for (EGLint want_minor : {5, 3}) {
        EGLint want_major = want_minor == 5 ? 4 : 3;
        const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      want_major,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      want_minor,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
        ctx = eglCreateContext(dpy, have_config ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, ctx_attribs);
        if (ctx != EGL_NO_CONTEXT) break;
    }
    if (ctx == EGL_NO_CONTEXT) {
        why += "\n  " + name + ": eglCreateContext failed (" + egl_error_name(eglGetError()) + ")";
        eglTerminate(dpy);
        return false;
    }
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        why += "\n  " + name + ": eglMakeCurrent without a surface failed (" + egl_error_name(eglGetError()) +
               ")";
        eglDestroyContext(dpy, ctx);
        eglTerminate(dpy);
        return false;
    }
    display_ = dpy;
    context_ = ctx;
    info_ = query_gl_info(name);
    return true;
}

HeadlessGl::HeadlessGl(EglPlatform platform, int device) {
    const char *client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    std::string why;
    if (platform != EglPlatform::Surfaceless) {
        if (!has_extension(client, "EGL_EXT_platform_device")) {
            why += "\n  device platform: EGL_EXT_platform_device not offered";
        } else {
            std::vector<Device> devs = query_devices();
            std::vector<size_t> order;
            if (device >= 0) {
                if (size_t(device) >= devs.size())
                    fail("EGL device %d requested but %zu found", device, devs.size());
                order.push_back(size_t(device));
            } else {
                for (size_t i = 0; i < devs.size(); ++i)
                    if (!devs[i].software) order.push_back(i);
                for (size_t i = 0; i < devs.size(); ++i)
                    if (devs[i].software) order.push_back(i);
            }
            if (devs.empty()) why += "\n  device platform: no EGL devices";
            for (size_t i : order) {
                std::string name =
                    strprintf("EGL device %zu (%s)", i, devs[i].software ? "software" : "hardware");
                EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devs[i].handle, nullptr);
                if (try_display(d, name, why)) return;
            }
        }
    }
    if (platform != EglPlatform::Device) {
        if (!has_extension(client, "EGL_MESA_platform_surfaceless")) {
            why += "\n  surfaceless platform: EGL_MESA_platform_surfaceless not offered";
        } else {
            EGLDisplay d =
                eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
            if (try_display(d, "EGL surfaceless", why)) return;
        }
    }
    fail("cannot create a headless OpenGL context:%s", why.c_str());
}

HeadlessGl::~HeadlessGl() {
    if (!display_) return;
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    eglTerminate(display_);
}

}  // namespace vp

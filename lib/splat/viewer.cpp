// The interactive window of gmm-splat (GLFW, OpenGL 3.3 core). Controls are listed in
// kHelp; scripted runs (--keys) feed the same handlers one event per frame, which is how the
// window path is tested under Xvfb.
#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include "util/log.h"
#include "io/stream.h"
#include "util/error.h"
#include "splat/app.h"
#include "splat/controls.h"
#include "splat/source.h"

namespace vp {

namespace {

const char *kHelp =
    "controls:\n"
    "  left drag          orbit about the target (fly: look around)\n"
    "  right drag, shift+left drag   pan\n"
    "  scroll             orbit: move closer / farther;  fly: speed\n"
    "  Tab or F           switch orbit / fly\n"
    "  W A S D, Q E       fly forward, left, back, right, down, up (Shift: 4x)\n"
    "  + / -              exposure +/- half a stop;   0  auto exposure from this frame\n"
    "  ] / [, PgUp/PgDn   GMM tree: one level finer / coarser;   L  the leaves\n"
    "  Right / Left       next / previous frame;  Home / End  first / last;  Space  play\n"
    "  B                  toggle the screen-space blur (anti-aliasing)\n"
    "  X                  toggle exact per-pixel integrals for every Gaussian\n"
    "  C                  toggle continuous redraw (frame rate measurement)\n"
    "  V                  toggle the half-resolution preview while the view moves\n"
    "  K                  print this view as gmm-splat options on stdout\n"
    "  P                  save the frame: gmm-splat-NNN.exr and .png\n"
    "  R                  reset the camera;   H  this help;   Esc  quit\n";

std::string g_glfw_error;
void on_glfw_error(int code, const char *msg) { g_glfw_error = strprintf("%s (GLFW error %d)", msg, code); }

class Viewer {
public:
    Viewer(const SplatJob &job, const WindowOptions &w);
    ~Viewer();
    int run();

    void on_key(int key, int mods);
    bool view_key(int key);
    bool frame_key(int key);
    bool toggle_key(int key);
    bool tool_key(int key);
    void on_button(int button, int action, int mods);
    void on_cursor(double x, double y);
    void on_scroll(double steps) {
        control_.zoom(steps);
        dirty_ = true;
    }
    void on_resize(int w, int h) {
        fb_w_ = w;
        fb_h_ = h;
        dirty_ = true;
    }

private:
    SplatSource &source(size_t frame);
    void upload(const glm::dvec3 &eye);
    void draw_frame();
    void update_title();
    void apply_script_token(const std::string &token);
    void fly(double dt);
    void save(const std::string &base);
    // The last frame again without tail trimming: what an EXR holds (linear, no white).
    Image untrimmed_image();

    SplatJob job_;
    WindowOptions opt_;
    GLFWwindow *win_ = nullptr;
    std::unique_ptr<SplatRenderer> renderer_;
    CameraControl control_;
    std::map<size_t, SplatSource> cache_;
    size_t frame_ = 0;
    int level_ = -1;
    size_t uploaded_frame_ = size_t(-1);
    int uploaded_level_ = -2;
    glm::dvec3 uploaded_eye_{NAN};  // HG media: the lobes' weights are for this eye
    double exposure_, scale_ = -1;
    bool dirty_ = true, playing_ = false, continuous_;
    bool preview_ = true, moving_ = false, last_was_preview_ = false;
    bool dragging_ = false, panning_ = false;
    double last_x_ = 0, last_y_ = 0;
    int fb_w_ = 0, fb_h_ = 0;
    double frame_ms_ = 0, avg_ms_ = 0;
    std::chrono::steady_clock::time_point last_title_, last_play_, last_fly_;
    std::vector<std::string> script_;
    size_t script_pos_ = 0;
    long frames_drawn_ = 0;
    int shots_ = 0;
    bool quit_ = false;
    SplatSettings settings_;
    Camera last_camera_;
};

Viewer::Viewer(const SplatJob &job, const WindowOptions &w)
    : job_(job),
      opt_(w),
      control_(job.camera, job.camera.position + job.camera.forward),
      exposure_(job.exposure),
      continuous_(w.continuous),
      settings_(job.settings) {
    if (job_.inputs.empty()) fail("no input files");
    // Orbit about the point of the view axis nearest to the power-weighted centre.
    SplatSource &first = source(0);
    glm::dvec3 centre(0.0);
    double total = 0;
    for (const Gaussian &g : first.gaussians(-1)) {
        double p = g.power.x + g.power.y + g.power.z;
        centre += p * g.mean;
        total += p;
    }
    const Camera &c = job.camera;
    double along = total > 0 ? glm::dot(centre / total - c.position, c.forward) : 1.0;
    control_ = CameraControl(c, c.position + c.forward * std::max(along, 1e-6));
    level_ = job.level;

    std::istringstream ks(opt_.keys);
    for (std::string t; ks >> t;) script_.push_back(t);

    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit())
        fail("cannot open a window: %s (render headless with -o, or run under xvfb-run)",
             g_glfw_error.c_str());
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    win_ = glfwCreateWindow(c.width, c.height, "gmm-splat", nullptr, nullptr);
    if (!win_) {
        glfwTerminate();
        fail("cannot open a %dx%d OpenGL 3.3 core window: %s", c.width, c.height, g_glfw_error.c_str());
    }
    glfwMakeContextCurrent(win_);
    glfwSwapInterval(continuous_ ? 0 : 1);
    glfwSetWindowUserPointer(win_, this);
    glfwSetKeyCallback(win_, [](GLFWwindow *w, int key, int, int action, int mods) {
        if (action != GLFW_RELEASE) static_cast<Viewer *>(glfwGetWindowUserPointer(w))->on_key(key, mods);
    });
    glfwSetMouseButtonCallback(win_, [](GLFWwindow *w, int b, int a, int m) {
        static_cast<Viewer *>(glfwGetWindowUserPointer(w))->on_button(b, a, m);
    });
    glfwSetCursorPosCallback(win_, [](GLFWwindow *w, double x, double y) {
        static_cast<Viewer *>(glfwGetWindowUserPointer(w))->on_cursor(x, y);
    });
    glfwSetScrollCallback(win_, [](GLFWwindow *w, double, double dy) {
        static_cast<Viewer *>(glfwGetWindowUserPointer(w))->on_scroll(dy);
    });
    glfwSetFramebufferSizeCallback(win_, [](GLFWwindow *w, int fw, int fh) {
        static_cast<Viewer *>(glfwGetWindowUserPointer(w))->on_resize(fw, fh);
    });
    glfwGetFramebufferSize(win_, &fb_w_, &fb_h_);
    renderer_ = std::make_unique<SplatRenderer>(job_.projection);
    info("%s | %s projection", query_gl_info("GLFW window").summary().c_str(),
         renderer_->projection() == SplatProjection::Gpu ? "GPU" : "CPU");
    if (!quiet()) std::fputs(kHelp, stderr);
    last_title_ = last_play_ = last_fly_ = std::chrono::steady_clock::now();
}

Viewer::~Viewer() {
    renderer_.reset();  // needs the context
    if (win_) glfwDestroyWindow(win_);
    glfwTerminate();
}

SplatSource &Viewer::source(size_t frame) {
    auto it = cache_.find(frame);
    if (it == cache_.end()) it = cache_.emplace(frame, SplatSource::load(job_.inputs[frame])).first;
    return it->second;
}

void Viewer::upload(const glm::dvec3 &eye) {
    SplatSource &src = source(frame_);
    if (level_ > src.max_level()) level_ = src.max_level();
    int level = src.is_tree() ? (level_ < 0 ? src.max_level() : level_) : -1;
    // In an HG medium the splats' colours depend on the eye (make_instance): a moved camera
    // uploads them again.
    if (uploaded_frame_ == frame_ && uploaded_level_ == level && (job_.medium.g == 0 || eye == uploaded_eye_))
        return;
    try {
        renderer_->set_gaussians(make_instances(src.gaussians(level), job_.medium, eye));
    } catch (const Error &e) {
        fail("%s: %s", src.path().c_str(), e.what());
    }
    uploaded_frame_ = frame_;
    uploaded_level_ = level;
    uploaded_eye_ = eye;
}

void Viewer::update_title() {
    SplatSource &src = source(frame_);
    std::string t = "gmm-splat: " + src.path();
    if (job_.inputs.size() > 1) t += strprintf(" [frame %zu/%zu]", frame_ + 1, job_.inputs.size());
    if (src.is_tree()) t += strprintf(" | level %d/%d", uploaded_level_, src.max_level());
    t += strprintf(" | %zu Gaussians | %s | exposure %+.1f | %.1f ms (%.1f fps)", renderer_->count(),
                   control_.mode() == CameraControl::Mode::Orbit ? "orbit" : "fly", exposure_, avg_ms_,
                   avg_ms_ > 0 ? 1000.0 / avg_ms_ : 0.0);
    if (settings_.exact_within > 1e14) t += " | exact";
    if (last_was_preview_) t += " | preview 1/2";
    glfwSetWindowTitle(win_, t.c_str());
}

void Viewer::draw_frame() {
    // While the view moves, a half-resolution preview: a quarter of the fragments.
    int div = preview_ && moving_ ? 2 : 1;
    int w = (fb_w_ + div - 1) / div, h = (fb_h_ + div - 1) / div;
    last_was_preview_ = div > 1;
    control_.set_viewport(w, h);
    Camera cam = control_.camera();
    control_.set_viewport(fb_w_, fb_h_);
    upload(cam.position);
    auto t0 = std::chrono::steady_clock::now();
    renderer_->resize(w, h, job_.target);
    // Trimmed (SplatSettings::tail) against the white on screen, once the first frame,
    // untrimmed, has fixed the exposure.
    settings_.reference = scale_ > 0 ? 1.0 / (scale_ * std::pow(2.0, exposure_)) : 0.0;
    renderer_->render(cam, job_.medium, settings_);
    last_camera_ = cam;
    if (scale_ < 0) scale_ = job_.auto_exposure ? auto_exposure(renderer_->read_image()) : 1.0;
    renderer_->display(scale_ * std::pow(2.0, exposure_), fb_w_, fb_h_);
    renderer_->finish();
    frame_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    avg_ms_ = avg_ms_ == 0 ? frame_ms_ : 0.8 * avg_ms_ + 0.2 * frame_ms_;
    ++frames_drawn_;
}

Image Viewer::untrimmed_image() {
    SplatSettings s = settings_;
    s.reference = 0;
    renderer_->render(last_camera_, job_.medium, s);
    return renderer_->read_image();
}

void Viewer::save(const std::string &base) {
    Image img = untrimmed_image();
    // A screenshot is wanted now, not when the run's outputs are committed at exit.
    CommitGroup now;
    write_exr(base + ".exr", img,
              {{"software", std::string("gmm-splat ") + kVersion},
               {"input", source(frame_).path()},
               {"camera", control_.options()}});
    write_png(base + ".png", img, exposure_ + std::log2(scale_));
    now.commit();
    info("saved %s.exr and %s.png", base.c_str(), base.c_str());
}

// Exposure and the tree level shown. Returns false for a key it does not handle.
bool Viewer::view_key(int key) {
    const int max_level = source(frame_).max_level();
    const int level = level_ < 0 ? max_level : level_;
    switch (key) {
    case GLFW_KEY_EQUAL:  // '+' shares the key with '=' on US layouts
    case GLFW_KEY_KP_ADD: exposure_ += 0.5; return true;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT: exposure_ -= 0.5; return true;
    case GLFW_KEY_0:
        scale_ = auto_exposure(renderer_->read_image());
        exposure_ = 0;
        return true;
    case GLFW_KEY_RIGHT_BRACKET:
    case GLFW_KEY_PAGE_UP: level_ = std::min(level + 1, max_level); return true;
    case GLFW_KEY_LEFT_BRACKET:
    case GLFW_KEY_PAGE_DOWN: level_ = std::max(level - 1, 0); return true;
    case GLFW_KEY_L: level_ = -1; return true;
    default: return false;
    }
}

// Moving through an animation's frames. Returns false for a key it does not handle.
bool Viewer::frame_key(int key) {
    switch (key) {
    case GLFW_KEY_RIGHT: frame_ = (frame_ + 1) % job_.inputs.size(); return true;
    case GLFW_KEY_LEFT: frame_ = (frame_ + job_.inputs.size() - 1) % job_.inputs.size(); return true;
    case GLFW_KEY_HOME: frame_ = 0; return true;
    case GLFW_KEY_END: frame_ = job_.inputs.size() - 1; return true;
    case GLFW_KEY_SPACE:
        playing_ = !playing_;
        last_play_ = std::chrono::steady_clock::now();
        return true;
    default: return false;
    }
}

// Camera mode and drawing switches. Returns false for a key it does not handle.
bool Viewer::toggle_key(int key) {
    switch (key) {
    case GLFW_KEY_TAB:
    case GLFW_KEY_F:
        control_.set_mode(control_.mode() == CameraControl::Mode::Orbit ? CameraControl::Mode::Fly
                                                                        : CameraControl::Mode::Orbit);
        return true;
    case GLFW_KEY_B:
        settings_.blur = settings_.blur > 0 ? 0 : (job_.settings.blur > 0 ? job_.settings.blur : 0.3);
        return true;
    case GLFW_KEY_X:
        settings_.exact_within = settings_.exact_within > 1e14 ? job_.settings.exact_within : INFINITY;
        return true;
    case GLFW_KEY_C:
        continuous_ = !continuous_;
        glfwSwapInterval(continuous_ ? 0 : 1);
        return true;
    case GLFW_KEY_V: preview_ = !preview_; return true;
    default: return false;
    }
}

// Quitting, printing, saving, resetting, help. Returns false for a key it does not handle.
bool Viewer::tool_key(int key) {
    switch (key) {
    case GLFW_KEY_ESCAPE: quit_ = true; return true;
    case GLFW_KEY_K:
        std::printf("%s\n", control_.options().c_str());
        std::fflush(stdout);
        return true;
    case GLFW_KEY_P: save(strprintf("gmm-splat-%03d", shots_++)); return true;
    case GLFW_KEY_R: control_.reset(); return true;
    case GLFW_KEY_H:
    case GLFW_KEY_F1: std::fputs(kHelp, stderr); return true;
    default: return false;
    }
}

void Viewer::on_key(int key, int mods) {
    (void)mods;
    dirty_ = view_key(key) || frame_key(key) || toggle_key(key) || tool_key(key);
}

void Viewer::on_button(int button, int action, int mods) {
    bool down = action == GLFW_PRESS;
    if (button == GLFW_MOUSE_BUTTON_LEFT) {
        dragging_ = down && !(mods & GLFW_MOD_SHIFT);
        panning_ = down && (mods & GLFW_MOD_SHIFT);
    } else if (button == GLFW_MOUSE_BUTTON_RIGHT || button == GLFW_MOUSE_BUTTON_MIDDLE) {
        panning_ = down;
    }
    glfwGetCursorPos(win_, &last_x_, &last_y_);
}

void Viewer::on_cursor(double x, double y) {
    double dx = x - last_x_, dy = y - last_y_;
    last_x_ = x;
    last_y_ = y;
    if (dragging_) control_.rotate(dx, dy);
    if (panning_) control_.pan(dx, dy);
    if (dragging_ || panning_) dirty_ = true;
}

void Viewer::fly(double dt) {
    if (control_.mode() != CameraControl::Mode::Fly) return;
    auto held = [&](int k) { return glfwGetKey(win_, k) == GLFW_PRESS ? 1.0 : 0.0; };
    double f = held(GLFW_KEY_W) - held(GLFW_KEY_S), r = held(GLFW_KEY_D) - held(GLFW_KEY_A);
    double u = held(GLFW_KEY_E) - held(GLFW_KEY_Q);
    double boost = held(GLFW_KEY_LEFT_SHIFT) + held(GLFW_KEY_RIGHT_SHIFT) > 0 ? 4.0 : 1.0;
    if (f == 0 && r == 0 && u == 0) return;
    control_.move(f, r, u, dt * boost);
    dirty_ = moving_ = true;
}

// One scripted event: a key name (as GLFW's key tokens: Right, PageUp, Space, a, ]...), or
// drag:DX,DY (orbit/look), pan:DX,DY, scroll:N, wait.
void Viewer::apply_script_token(const std::string &t) {
    static const std::map<std::string, int> named = {
        {"Right", GLFW_KEY_RIGHT}, {"Left", GLFW_KEY_LEFT},       {"Up", GLFW_KEY_UP},
        {"Down", GLFW_KEY_DOWN},   {"PageUp", GLFW_KEY_PAGE_UP},  {"PageDown", GLFW_KEY_PAGE_DOWN},
        {"Home", GLFW_KEY_HOME},   {"End", GLFW_KEY_END},         {"Space", GLFW_KEY_SPACE},
        {"Tab", GLFW_KEY_TAB},     {"Escape", GLFW_KEY_ESCAPE},   {"Plus", GLFW_KEY_EQUAL},
        {"Minus", GLFW_KEY_MINUS}, {"]", GLFW_KEY_RIGHT_BRACKET}, {"[", GLFW_KEY_LEFT_BRACKET}};
    double a = 0, b = 0;
    if (t == "wait") return;
    if (std::sscanf(t.c_str(), "drag:%lf,%lf", &a, &b) == 2) {
        control_.rotate(a, b);
    } else if (std::sscanf(t.c_str(), "pan:%lf,%lf", &a, &b) == 2) {
        control_.pan(a, b);
    } else if (std::sscanf(t.c_str(), "scroll:%lf", &a) == 1) {
        control_.zoom(a);
    } else if (named.count(t)) {
        on_key(named.at(t), 0);
    } else if (t.size() == 1 && std::isalnum((unsigned char)t[0])) {
        on_key(std::toupper((unsigned char)t[0]), 0);  // GLFW letter and digit keys are ASCII
    } else {
        fail("--keys: unknown event '%s'", t.c_str());
    }
    dirty_ = true;
}

int Viewer::run() {
    Image last;
    while (!glfwWindowShouldClose(win_) && !quit_) {
        bool scripted = script_pos_ < script_.size();
        bool busy = continuous_ || playing_ || scripted || opt_.exit_after > 0 ||
                    control_.mode() == CameraControl::Mode::Fly;
        if (busy)
            glfwPollEvents();
        else
            glfwWaitEventsTimeout(0.25);
        if (scripted) apply_script_token(script_[script_pos_++]);
        auto now = std::chrono::steady_clock::now();
        moving_ = dragging_ || panning_;
        fly(std::chrono::duration<double>(now - last_fly_).count());
        if (!moving_ && last_was_preview_) dirty_ = true;  // the view stopped: full resolution
        last_fly_ = now;
        if (playing_ && std::chrono::duration<double>(now - last_play_).count() >= 1.0 / opt_.play_fps) {
            frame_ = (frame_ + 1) % job_.inputs.size();
            last_play_ = now;
            dirty_ = true;
        }
        // Scripted runs (--exit-after) draw every frame so that they end.
        if (!(dirty_ || continuous_ || opt_.exit_after > 0) || fb_w_ <= 0 || fb_h_ <= 0) continue;
        dirty_ = false;
        draw_frame();
        bool last_frame = opt_.exit_after > 0 && frames_drawn_ >= opt_.exit_after;
        if (last_frame && !job_.outputs.empty()) {
            const std::string &out = job_.outputs[0];
            if (has_extension(out, ".png")) {
                // What is on screen: the tone-mapped back buffer, before it is swapped away.
                std::vector<unsigned char> px(size_t(fb_w_) * size_t(fb_h_) * 3);
                glBindFramebuffer(GL_FRAMEBUFFER, 0);
                glReadBuffer(GL_BACK);
                glPixelStorei(GL_PACK_ALIGNMENT, 1);
                glReadPixels(0, 0, fb_w_, fb_h_, GL_RGB, GL_UNSIGNED_BYTE, px.data());
                last = Image(fb_w_, fb_h_);
                // Undo the display's sRGB encoding so write_png re-encodes the same bytes.
                for (int y = 0; y < fb_h_; ++y)
                    for (int x = 0; x < fb_w_; ++x)
                        for (int c = 0; c < 3; ++c) {
                            double v =
                                px[(size_t(fb_h_ - 1 - y) * size_t(fb_w_) + size_t(x)) * 3 + size_t(c)] /
                                255.0;
                            last.at(x, y)[c] =
                                float(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
                        }
                write_png(out, last, 0.0, false);
            } else {
                write_exr(out, untrimmed_image(),
                          {{"software", std::string("gmm-splat ") + kVersion},
                           {"input", source(frame_).path()},
                           {"camera", control_.options()},
                           {"command", run_command()}});
            }
        }
        glfwSwapBuffers(win_);
        if (std::chrono::duration<double>(now - last_title_).count() > 0.25 || last_frame) {
            update_title();
            last_title_ = now;
        }
        if (last_frame) break;
    }
    return 0;
}

}  // namespace

int run_window(const SplatJob &job, const WindowOptions &w) {
    Viewer v(job, w);
    return v.run();
}

}  // namespace vp

// gmm-splat: real-time anisotropic Gaussian splatting of a GMM (or a GMM tree's depth cut)
// with OpenGL, headless through EGL or in a window (GLFW).
#include <cmath>
#include <cstdio>
#include <optional>

#include "cli/tool.h"
#include "io/stream.h"
#include "util/error.h"
#include "io/metadata.h"
#include "scene/scene.h"
#include "splat/app.h"
#include "splat/scene_view.h"
#include "splat/source.h"

namespace {

// Held to the scene's coordinate limit: at x = 1e30, position + 1 == position and the camera
// would be said to coincide with what it looks at.
glm::dvec3 vec3_option(const std::string &s, const char *what) {
    auto v = vp::parse_number_list(s, 3, what);
    for (double x : v)
        if (!(std::fabs(x) <= vp::kMaxSceneCoordinate))
            throw vp::UsageError(
                vp::strprintf("%s: '%s': every coordinate must lie within +-%g (formats/scene.md)", what,
                              s.c_str(), vp::kMaxSceneCoordinate));
    return {v[0], v[1], v[2]};
}

void parse_size(const std::string &s, int &w, int &h) {
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X' && x != ',') ||
        w <= 0 || h <= 0 || w > 16384 || h > 16384)
        vp::fail("--size: '%s' is not WIDTHxHEIGHT or WIDTH,HEIGHT (1 to 16384 each)", s.c_str());
}

const char *const kAbout =
    "Draw a GMM (or a GMM tree cut at a depth) as anisotropic Gaussian splats with OpenGL:\n"
    "each Gaussian's in-scattered radiance f * power * (line integral along the view ray),\n"
    "attenuated by the medium, EWA-projected onto the image. Headless through EGL with -o,\n"
    "or interactive with --window. Same camera conventions as gmm-render (scene/camera.h).\n"
    "Several inputs (or one printf pattern such as frame%04d.gmm) make an animation: one\n"
    "output per frame, numbered like the inputs through an output pattern (out%04d.png).";

struct Args {
    std::vector<std::string> inputs;
    std::string output, frames, scene, size = "512x512", camera_pos, look_at, up = "0,1,0";
    std::string sigma_t = "0", medium_box, egl = "auto", projection = "auto";
    double fov = 40, exposure = 0, scene_frame = 0;
    bool no_auto = false, half = false, window = false;
    int device = -1;
    CLI::Option *o_up = nullptr, *o_fov = nullptr, *o_size = nullptr, *o_sigma = nullptr;
    vp::SplatJob job;
    vp::WindowOptions wopt;
};

// Inputs, outputs, and the camera and medium the scene gives or the options override.
void add_view_options(vp::Cli &cli, Args &a) {
    cli.add_threads();
    cli.add_force();
    auto &app = cli.app();
    app.add_option("inputs", a.inputs, "GMM or GMM-tree files, one per frame, or one frame pattern")
        ->required();
    app.add_option("-o,--output", a.output,
                   "Image to write: .png (tone-mapped) or .exr (linear float, '-' for stdout); a frame "
                   "pattern for several frames. With --window: the last frame when --exit-after ends it");
    app.add_option("--frames", a.frames,
                   "FIRST:LAST frame numbers of an input pattern [the consecutive "
                   "existing files from the first of 0..4]");
    app.add_option("--scene", a.scene,
                   "Scene file (formats/scene.md): its camera and default medium; the "
                   "options below override them");
    app.add_option("--frame", a.scene_frame, "Animation frame of the scene");
    app.add_option("--camera-pos", a.camera_pos,
                   "Camera position X,Y,Z [the scene's, else "
                   "framing the first frame's Gaussians]");
    app.add_option("--look-at", a.look_at, "Point the camera looks at [the centre of the Gaussians]");
    a.o_up = app.add_option("--up", a.up, "Camera up direction");
    a.o_fov =
        app.add_option("--fov", a.fov, "Vertical field of view in degrees [the scene camera's, else 40]")
            ->check(CLI::Range(0.001, 179.0));
    a.o_size = app.add_option(
        "--size", a.size,
        "Image size WIDTHxHEIGHT or W,H (as gmm-render --resolution) [the scene camera's, else 512x512]");
    a.o_sigma = app.add_option("--sigma-t", a.sigma_t,
                               "Medium extinction per unit length: S or R,G,B, homogeneous [the "
                               "scene's default medium (a grid's per splat), else 0]");
    app.add_option("--medium-box", a.medium_box,
                   "The medium fills only this box X0,Y0,Z0,X1,Y1,Z1 [the "
                   "scene's region, else everywhere]");
}

// How the splats are drawn, and the window.
void add_drawing_options(vp::Cli &cli, Args &a) {
    auto &app = cli.app();
    app.add_option("--level", a.job.level, "GMM tree: depth cut (0 = the root; -1 = the leaves)")
        ->check(CLI::Range(-1, 1 << 20));
    app.add_option("--cutoff", a.job.settings.cutoff,
                   "Splat half-width in standard deviations (EWA splats are rescaled to keep "
                   "their integral; "
                   "2 halves the fill for ~1% error; exact splats: the ellipsoid bound)")
        ->check(CLI::Range(0.5, 10.0));
    app.add_option("--blur", a.job.settings.blur,
                   "Screen-space blur variance in pixels² (0.3 smooths "
                   "sub-pixel Gaussians; it keeps each splat's integral)")
        ->check(CLI::Range(0.0, 100.0));
    app.add_option("--exact-within", a.job.settings.exact_within,
                   "Camera Mahalanobis distance under which a Gaussian is drawn by the exact per-pixel "
                   "integral instead of EWA ('inf': every Gaussian)")
        ->check(CLI::Range(0.0, double(INFINITY)));
    app.add_option("--tail", a.job.settings.tail,
                   "Window, PNG frames after the first, --bench: shrink each EWA splat's quad "
                   "to where it falls below this fraction of the white shown (the first "
                   "frame's exposure), keeping its integral (0: off; EXR: never)")
        ->check(CLI::Range(0.0, 0.1));
    app.add_option("--multires", a.job.settings.multires,
                   "Draw an EWA splat at 1/2, 1/4 or 1/8 resolution, less the blur of the B-spline "
                   "upsampling that adds it back, when its minor standard deviation still spans this "
                   "many coarse texels there: 4^L times fewer fragments, error about "
                   "6/(2 pi M)^4 of the narrowest such splat's peak (0: everything at full "
                   "resolution)")
        ->check(CLI::Range(0.0, 1000.0));
    app.add_flag("--half", a.half,
                 "Accumulate in RGBA16F (half the memory, 11-bit precision) instead of RGBA32F");
    app.add_option("--exposure", a.exposure,
                   "Exposure in stops for PNG and the window, added to auto exposure");
    app.add_flag("--no-auto-exposure", a.no_auto,
                 "Do not scale the 99th luminance percentile of the first frame to 1");
    app.add_option("--projection", a.projection,
                   "Where footprints are computed: gpu (vertex shader), cpu "
                   "(TBB; faster on llvmpipe), auto (cpu for software renderers)")
        ->check(CLI::IsMember({"auto", "gpu", "cpu"}));
    app.add_option("--egl", a.egl,
                   "Headless EGL platform: auto (device, then surfaceless), device, surfaceless")
        ->check(CLI::IsMember({"auto", "device", "surfaceless"}));
    app.add_option("--egl-device", a.device, "EGL device index [the first hardware device, else software]");
    app.add_option("--bench", a.job.bench_frames, "Headless: time N frames per input, print fps on stdout")
        ->check(CLI::Range(0, 100000));
    app.add_flag("--window", a.window, "Open the interactive window (press H there for the controls)");
    app.add_option("--play-fps", a.wopt.play_fps, "Window: animation playback rate")
        ->check(CLI::Range(0.01, 1000.0));
    app.add_flag("--continuous", a.wopt.continuous,
                 "Window: redraw every frame without vsync (measures fps)");
    app.add_option("--exit-after", a.wopt.exit_after, "Window: close after N frames (scripted runs)")
        ->check(CLI::Range(0, 1 << 30));
    app.add_option("--keys", a.wopt.keys,
                   "Window: scripted events, one per frame: key names (Right, PageUp, "
                   "Space, ], a...), drag:DX,DY, pan:DX,DY, scroll:N, wait");
}

// Inputs: a list, or one pattern with its frame numbers; outputs numbered like them.
void frames_and_outputs(Args &a) {
    std::vector<long> numbers;
    if (a.inputs.size() == 1 && vp::is_frame_pattern(a.inputs[0])) {
        std::optional<vp::FrameRange> range;
        if (!a.frames.empty()) range = vp::parse_frame_range(a.frames);
        for (const auto &f : vp::expand_frames(a.inputs[0], range)) {
            a.job.inputs.push_back(f.path);
            numbers.push_back(f.number);
        }
    } else {
        if (!a.frames.empty()) vp::fail("--frames needs a single input pattern such as frame%%04d.gmm");
        a.job.inputs = a.inputs;
        for (size_t i = 0; i < a.inputs.size(); ++i) numbers.push_back(long(i));
    }
    if (!a.output.empty()) {
        if (a.window) {
            a.job.outputs.push_back(a.output);
        } else if (a.job.inputs.size() > 1 || vp::is_frame_pattern(a.output)) {
            if (!vp::is_frame_pattern(a.output))
                vp::fail("%zu frames need an output pattern such as out%%04d.png (got '%s')",
                         a.job.inputs.size(), a.output.c_str());
            for (long n : numbers) a.job.outputs.push_back(vp::format_frame(a.output, n));
        } else {
            a.job.outputs.push_back(a.output);
        }
    }
    for (const std::string &o : a.job.outputs) {
        if (o != "-" && !vp::has_extension(o, ".png") && !vp::has_extension(o, ".exr"))
            vp::fail("%s: unknown image type (use .exr or .png, or '-' for EXR on stdout)", o.c_str());
    }
    std::vector<std::string> all_inputs = a.job.inputs;
    all_inputs.push_back(a.scene);
    vp::refuse_aliasing(all_inputs, a.job.outputs);
    if (!a.window && a.job.outputs.empty() && a.job.bench_frames == 0)
        vp::fail("nothing to do: give -o OUT.png|OUT.exr, --window or --bench N");
    if (a.window && a.job.bench_frames)
        vp::fail("--bench is for headless runs (the window shows fps in its title)");
}

std::optional<vp::Scene> load_splat_scene(const Args &a) {
    std::optional<vp::Scene> sc;
    if (!a.scene.empty()) {
        sc = vp::load_scene(a.scene, a.scene_frame);
        std::string caveat = vp::splat_scene_caveat(*sc);
        if (!caveat.empty()) vp::info("%s", caveat.c_str());
        if (sc->anisotropic() && sc->default_medium != vp::kVacuum &&
            sc->media[size_t(sc->default_medium)].g != 0)
            vp::info(
                "%s: the splats weight each Gaussian by its direction lobe toward the eye at its mean "
                "(HG medium; Gaussians without lobes show as isotropic)",
                a.scene.c_str());
    }
    return sc;
}

// The scene camera, overridden option by option; without a scene, framing the Gaussians.
void choose_camera(Args &a, const std::optional<vp::Scene> &sc) {
    int w = 512, h = 512;
    if (sc && sc->camera) {
        w = sc->camera->width;
        h = sc->camera->height;
    }
    if (a.o_size->count() || !(sc && sc->camera)) parse_size(a.size, w, h);
    if (!a.look_at.empty() && a.camera_pos.empty()) vp::fail("--look-at needs --camera-pos");
    if (sc && sc->camera && !a.o_fov->count()) a.fov = sc->camera->vfov_degrees;
    if (!a.camera_pos.empty()) {
        glm::dvec3 target =
            a.look_at.empty()
                ? vp::gaussians_centre(vp::SplatSource::load(a.job.inputs[0]).gaussians(a.job.level))
                : vec3_option(a.look_at, "--look-at");
        a.job.camera = vp::Camera(vec3_option(a.camera_pos, "--camera-pos"), target,
                                  vec3_option(a.up, "--up"), a.fov, w, h);
    } else if (sc && sc->camera) {
        const vp::Camera &c = *sc->camera;
        a.job.camera = vp::Camera(c.position, c.position + c.forward,
                                  a.o_up->count() ? vec3_option(a.up, "--up") : c.up, a.fov, w, h);
    } else {
        a.job.camera =
            vp::frame_gaussians(vp::SplatSource::load(a.job.inputs[0]).gaussians(a.job.level), a.fov, w, h);
    }
}

void choose_medium(Args &a, const std::optional<vp::Scene> &sc) {
    if (sc) a.job.medium = vp::splat_medium_of(*sc);
    if (a.o_sigma->count() || !sc) {
        auto st =
            vp::parse_number_list(a.sigma_t, a.sigma_t.find(',') == std::string::npos ? 1 : 3, "--sigma-t");
        a.job.medium.sigma_t = st.size() == 1 ? glm::dvec3(st[0]) : glm::dvec3(st[0], st[1], st[2]);
        a.job.medium.grid = nullptr;  // --sigma-t: a homogeneous medium in place of the scene's
    }
    if (glm::any(glm::lessThan(a.job.medium.sigma_t, glm::dvec3(0.0))))
        vp::fail("--sigma-t: extinction must be >= 0 (got %s)", a.sigma_t.c_str());
    if (!a.medium_box.empty()) {
        auto b = vp::parse_number_list(a.medium_box, 6, "--medium-box");
        a.job.medium.bounded = true;
        a.job.medium.box_min = {std::min(b[0], b[3]), std::min(b[1], b[4]), std::min(b[2], b[5])};
        a.job.medium.box_max = {std::max(b[0], b[3]), std::max(b[1], b[4]), std::max(b[2], b[5])};
    }
}

}  // namespace

int main(int argc, char **argv) {
    return vp::run_tool("gmm-splat", argc, argv, [&]() {
        vp::Cli cli("gmm-splat", kAbout);
        Args a;
        add_view_options(cli, a);
        add_drawing_options(cli, a);
        cli.parse(argc, argv);
        frames_and_outputs(a);
        const std::optional<vp::Scene> sc = load_splat_scene(a);
        choose_camera(a, sc);
        choose_medium(a, sc);
        a.job.target = a.half ? vp::SplatTarget::Float16 : vp::SplatTarget::Float32;
        a.job.exposure = a.exposure;
        a.job.auto_exposure = !a.no_auto;
        a.job.projection = vp::parse_splat_projection(a.projection);
        a.job.platform = vp::parse_egl_platform(a.egl);
        a.job.device = a.device;
        return a.window ? vp::run_window(a.job, a.wopt) : vp::run_headless(a.job);
    });
}

// gmm-render: render a scene's participating media from a GMM tree (level of detail), a
// plain GMM (brute force) or photons (beam radiance estimate) into a linear EXR.
#include <cmath>
#include <cstdio>
#include <unistd.h>

#include "cli/tool.h"
#include "io/origin.h"
#include "io/stream.h"
#include "render/estimator_input.h"
#include "render/render.h"
#include "scene/accel.h"
#include "scene/scene.h"
#include "util/error.h"
#include "util/progress.h"

namespace {

const char *const kAbout =
    "Render SCENE (JSON) with the in-scattered radiance of its media estimated from INPUT,\n"
    "whose kind (magic bytes) chooses the estimator: a GMM tree renders with level of\n"
    "detail, a plain GMM by brute force, a photon file with the beam radiance estimate, a\n"
    "beams file (photon-shoot --beams) with the beam x beam 1D estimator.\n"
    "Everything else is shared: eye rays through mirror and glass chains, diffuse surfaces\n"
    "with direct light (and indirect light from --surface-photons), area lights seen. Writes an\n"
    "image in the format -o's extension names: linear floats with the estimator, inputs and\n"
    "timings in its header (EXR, also for '-': stdout; TIFF, HDR) or tone-mapped (PNG, JPEG, ...).";

struct Args {
    std::string scene_path, input, output = "-", png, time_map, crop, lod = "on", bre_radius = "mitsuba";
    std::string surface_path, resolution, estimator = "input";
    vp::RenderOptions ro;
    vp::EstimatorConfig ec;
    vp::SurfacePhotonOptions so;
    double frame = 0, exposure = 0;
    bool no_boxes = false;
    bool path() const { return estimator == "path"; }
};

// Inputs, outputs and the eye paths.
void add_render_options(vp::Cli &cli, Args &a) {
    auto &app = cli.app();
    app.add_option("scene", a.scene_path, "Scene file (JSON)")->required();
    app.add_option("input", a.input,
                   "GMM tree, GMM, photon or beams file ('-': stdin); none with --estimator path");
    app.add_option("--estimator", a.estimator,
                   "input: the volume estimator INPUT's kind chooses; path: the "
                   "reference volumetric path tracer (no INPUT; unbiased, slow)")
        ->check(CLI::IsMember({"input", "path"}));
    app.add_option("--path-max-depth", a.ro.path_max_depth, "Path tracer: interactions per path")
        ->check(CLI::Range(1, 100000));
    app.add_option("-o,--output", a.output, "Output image, format by extension ('-': EXR to stdout)");
    app.add_option("--png", a.png,
                   "Also write a tone-mapped preview (auto exposure; PNG, JPEG, ... by extension)");
    app.add_option("--exposure", a.exposure, "Preview exposure in stops, on top of the auto exposure");
    app.add_option("--time-map", a.time_map, "Write the render time of every pixel [s] (.exr or .png)");
    app.add_option("--crop", a.crop,
                   "Render only pixels x0 <= x < x1, y0 <= y < y1 (x0,y0,x1,y1), written "
                   "as that data window of the full image (EXR, TIFF; others get zeros "
                   "around it), so crops add up to the whole (exr-tool add)");
    app.add_option("--resolution", a.resolution,
                   "Override the camera's resolution (W,H or WxH; same field of view)");
    app.add_option("-s,--spp", a.ro.spp, "Samples per pixel (1: pixel centres; n^2: stratified)")
        ->check(CLI::Range(1, 1 << 16));
    app.add_option("--max-depth", a.ro.max_depth, "Specular bounces per eye path")
        ->check(CLI::Range(0, 1000));
    app.add_option("--light-samples", a.ro.light_samples, "Samples per shading point for area lights")
        ->check(CLI::Range(1, 1 << 16));
    app.add_option("--frame", a.frame, "Animation frame of the scene");
}

// The volume estimators' and the surface photons' parameters.
void add_estimator_options(vp::Cli &cli, Args &a) {
    auto &app = cli.app();
    app.add_option("--lod", a.lod, "GMM tree: on (level of detail) or off (every leaf, no culling)")
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option("--kappa", a.ec.lod.kappa,
                   "LOD: use a node's Gaussian when its solid angle is below "
                   "kappa times a pixel's (0: never; e.g. 0.25 for distant Gaussians far below a pixel)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--tau", a.ec.lod.tau_t,
                   "LOD: use a node's Gaussian when the throughput to its box "
                   "is below tau (0: never)")
        ->check(CLI::Range(0.0, 1.0));
    app.add_flag("--no-boxes", a.no_boxes, "LOD: do not skip nodes whose box the ray misses");
    app.add_flag(
        "--no-lobes", a.ec.no_lobes,
        "GMM or tree in an HG medium: ignore the Gaussians' direction lobes (isotropic, for comparison)");
    app.add_option("--bre-lookup", a.ec.bre.lookup,
                   "BRE: photons per radius estimate (Mitsuba's volumeLookupSize)")
        ->check(CLI::Range(1, 100000));
    app.add_option("--bre-radius", a.bre_radius,
                   "BRE: radius extrapolation from the sqrt(k)-th neighbour: "
                   "mitsuba (r^2 ~ k) or volume (r^3 ~ k)")
        ->check(CLI::IsMember({"mitsuba", "volume"}));
    app.add_option("--beam-radius", a.ec.beams.radius,
                   "Beams: one blur radius for every beam [scene units]; 0: per beam, the distance "
                   "to the --beam-lookup-th nearest beam midpoint")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--beam-lookup", a.ec.beams.lookup, "Beams: neighbours for the per-beam radius")
        ->check(CLI::Range(2, 100000));
    app.add_option("--beam-radius-scale", a.ec.beams.radius_scale, "Beams: factor on every radius")
        ->check(CLI::PositiveNumber);
    app.add_option("--surface-photons", a.surface_path,
                   "Photon file (photon-shoot --surface-photons) whose surface "
                   "photons give the indirect light on diffuse surfaces: caustics "
                   "and the light the media and other surfaces send");
    app.add_option("--final-gather", a.ro.final_gather,
                   "Gather rays at the first diffuse hit, which see the medium "
                   "through the estimator, instead of the global photon estimate "
                   "there (0: none; needs --surface-photons)")
        ->check(CLI::Range(0, 1 << 16));
    app.add_option("--surface-k", a.so.k, "Caustic surface photons per estimate")
        ->check(CLI::Range(1, 100000));
    app.add_option("--global-k", a.so.global_k,
                   "Global surface photons per estimate (Mitsuba's globalLookupSize; "
                   "0: leave them out)")
        ->check(CLI::Range(0, 100000));
    app.add_option("--surface-max-radius", a.so.max_radius, "Largest caustic lookup radius (0: none)")
        ->check(CLI::NonNegativeNumber);
    cli.add_threads();
    cli.add_seed();
    cli.add_force();
}

// Combinations CLI11 cannot check, and the options that fill RenderOptions and EstimatorConfig.
void check_args(Args &a, const vp::CommonOptions &common) {
    vp::refuse_aliasing({a.scene_path, a.input, a.surface_path}, {a.output, a.png, a.time_map});
    if (a.output == "-" && isatty(STDOUT_FILENO) && !common.force)
        vp::fail("refusing to write an EXR image to a terminal (use -o FILE or --force)");
    if (!a.png.empty() && a.png != "-" && !vp::is_display_format(a.png))
        throw vp::UsageError("--png " + a.png + ": a preview is a display format (.png, .jpg, ...)");
    a.ro.seed = common.seed;
    a.ro.time_map = !a.time_map.empty();
    if (!a.crop.empty()) {
        auto c = vp::parse_number_list(a.crop, 4, "--crop");
        a.ro.x0 = int(c[0]), a.ro.y0 = int(c[1]), a.ro.x1 = int(c[2]), a.ro.y1 = int(c[3]);
    }
    a.ec.lod.enabled = a.lod == "on";
    a.ec.lod.use_boxes = !a.no_boxes;
    a.ec.bre.radius = a.bre_radius == "mitsuba" ? vp::BreRadius::Mitsuba : vp::BreRadius::Volume;
    if (a.path() && (!a.input.empty() || !a.surface_path.empty()))
        throw vp::UsageError(
            "--estimator path renders without photons or Gaussians: give no INPUT and no "
            "--surface-photons");
    if (!a.path() && a.input.empty()) throw vp::UsageError("input is required (or --estimator path)");
    if (a.ro.final_gather > 0 && a.surface_path.empty())
        throw vp::UsageError(
            "--final-gather needs --surface-photons (the gather rays read them where they land)");
    a.ro.path_trace = a.path();
    if (a.path()) a.ro.light_samples = 1;
}

// The scene at the frame, its camera at --resolution when given (WxH as gmm-splat --size, or W,H).
vp::Scene load_scene_at(Args &a) {
    vp::Scene scene = vp::load_scene(a.scene_path, a.frame);
    vp::Camera cam = scene.require_camera();
    if (!a.resolution.empty()) {
        std::string wh = a.resolution;
        for (char &ch : wh)
            if (ch == 'x' || ch == 'X') ch = ',';
        auto r = vp::parse_number_list(wh, 2, "--resolution");
        cam = vp::Camera(cam.position, cam.position + cam.forward, cam.up, cam.vfov_degrees, int(r[0]),
                         int(r[1]));
    }
    scene.camera = cam;
    a.ec.lod.pixel_solid_angle = cam.pixel_solid_angle();
    a.ec.bre.directions = scene.anisotropic();
    return scene;
}

std::string input_name(const Args &a) { return a.input == "-" ? "(stdin)" : a.input; }

// The volume estimator from INPUT (none for the path tracer), from this scene at this frame.
vp::LoadedEstimator load_volume(const Args &a, const vp::Scene &scene, const vp::Metadata &origin,
                                const vp::CommonOptions &common, double *cpu_seconds) {
    vp::LoadedEstimator est;
    if (a.path()) return est;
    double cpu = vp::process_cpu_seconds();
    vp::Progress bar("bre radii", 0, "photons");
    vp::EstimatorConfig ec = a.ec;
    ec.beams.media = &scene.media;
    est = vp::load_estimator(a.input, ec, [&](uint64_t d, uint64_t) { bar.set(d); });
    if (est.kind == vp::FileKind::Photons) bar.done();
    vp::check_same_origin({a.scene_path, &origin}, {input_name(a), &est.meta}, true, common.force);
    *cpu_seconds = vp::process_cpu_seconds() - cpu;
    if ((est.kind == vp::FileKind::Gmm || est.kind == vp::FileKind::GmmTree) && scene.anisotropic() &&
        !est.lobes && !a.ec.no_lobes)
        vp::warn(
            "the scene has an anisotropic (HG) medium, but the Gaussians carry no direction lobes "
            "(fitted with --lobes off, or a version 1.0 file?): it renders as if isotropic (refit, or "
            "render the photons)");
    if (est.kind == vp::FileKind::Gmm && a.lod == "off")
        vp::info("a plain GMM always renders by brute force");
    vp::info("%s: %s, %zu %s; estimator %s", input_name(a).c_str(), vp::kind_name(est.kind), est.count,
             est.kind == vp::FileKind::Photons ? "volume photons"
             : est.kind == vp::FileKind::Beams ? "beams"
                                               : "Gaussians",
             est.estimator->name().c_str());
    return est;
}

std::unique_ptr<vp::SurfacePhotonMap> load_surface(Args &a, const vp::Metadata &origin,
                                                   const vp::CommonOptions &common) {
    if (a.surface_path.empty()) return nullptr;
    a.so.pure_caustics = a.ro.final_gather > 0;
    vp::PhotonSet sp = vp::read_photons(a.surface_path);
    vp::check_same_origin({a.scene_path, &origin}, {a.surface_path, &sp.meta}, true, common.force);
    auto surface = std::make_unique<vp::SurfacePhotonMap>(std::move(sp), a.so);
    if (surface->size() == 0)
        vp::warn("%s: has no surface photons", a.surface_path.c_str());
    else if (surface->global_size() == 0)
        vp::info(
            "%s: caustic photons only (written before global surface photons, or no medium and no "
            "diffuse interreflection)",
            a.surface_path.c_str());
    return surface;
}

struct Timings {
    double scene = 0, surface = 0, cpu_estimator = 0;
};

// The estimator's settings, as the image header records them.
void describe_estimator(const Args &a, const vp::LoadedEstimator &est, vp::Metadata &meta) {
    if (a.path()) {
        meta.set("path", vp::strprintf("max_depth=%d rr_depth=%d", a.ro.path_max_depth, a.ro.path_rr_depth));
        return;
    }
    meta.set("input", a.input);
    meta.set("input_kind", vp::kind_name(est.kind));
    meta.set("input_count", std::to_string(est.count));
    const vp::EstimatorConfig &ec = a.ec;
    if (est.kind == vp::FileKind::GmmTree)
        meta.set("lod", ec.lod.enabled ? vp::strprintf("on kappa=%g tau=%g boxes=%s", ec.lod.kappa,
                                                       ec.lod.tau_t, a.no_boxes ? "no" : "yes")
                                       : "off");
    if ((est.kind == vp::FileKind::Gmm || est.kind == vp::FileKind::GmmTree) && ec.no_lobes)
        meta.set("lobes", "off");
    if (est.kind == vp::FileKind::Photons)
        meta.set("bre", vp::strprintf("lookup=%u radius=%s", ec.bre.lookup, a.bre_radius.c_str()));
    if (est.kind == vp::FileKind::Beams) {
        auto *b = static_cast<const vp::PhotonBeams *>(est.estimator.get());
        meta.set("beams", ec.beams.radius > 0
                              ? vp::strprintf("radius=%g scale=%g", ec.beams.radius, ec.beams.radius_scale)
                              : vp::strprintf("lookup=%u scale=%g mean_radius=%g", ec.beams.lookup,
                                              ec.beams.radius_scale, b->mean_radius()));
    }
}

vp::Metadata image_metadata(const Args &a, const vp::LoadedEstimator &est,
                            const vp::SurfacePhotonMap *surface, const vp::RenderResult &res,
                            const Timings &t, int threads) {
    vp::Metadata meta;
    meta.set("vpgmm_version", vp::kVersion);
    meta.set("estimator", a.path() ? "path tracer" : est.estimator->name());
    describe_estimator(a, est, meta);
    meta.set("scene", a.scene_path);
    meta.set("frame", vp::strprintf("%g", a.frame));
    if (surface) {
        meta.set("surface_photons", a.surface_path);
        meta.set("surface", vp::strprintf("caustic=%zu k=%u global=%zu global_k=%u", surface->caustic_size(),
                                          a.so.k, surface->global_size(), a.so.global_k));
    }
    meta.set("spp", std::to_string(a.ro.spp));
    meta.set("seed", std::to_string(a.ro.seed));
    meta.set("max_depth", std::to_string(a.ro.max_depth));
    if (a.ro.final_gather > 0) meta.set("final_gather", std::to_string(a.ro.final_gather));
    if (!a.crop.empty()) meta.set("crop", a.crop);
    meta.set("time_scene_s", vp::strprintf("%.3f", t.scene));
    meta.set("time_load_s", vp::strprintf("%.3f", est.load_seconds + t.surface));
    meta.set("time_prepare_s", vp::strprintf("%.3f", est.prepare_seconds));
    meta.set("time_render_s", vp::strprintf("%.3f", res.seconds));
    meta.set("cpu_load_prepare_s", vp::strprintf("%.3f", t.cpu_estimator));
    meta.set("cpu_render_s", vp::strprintf("%.3f", res.cpu_seconds));
    meta.set("threads", std::to_string(threads));
    double samples = double(std::max<uint64_t>(1, res.samples));
    meta.set("integrals_per_sample", vp::strprintf("%.2f", double(res.stats.integrals) / samples));
    meta.set("nodes_per_sample", vp::strprintf("%.2f", double(res.stats.nodes) / samples));
    for (const auto &line : est.meta.get_all("pg")) meta.add("input_provenance", line);
    meta.set("command", vp::run_command());
    return meta;
}

// The image (a crop as its data window), the preview and the time map.
void write_outputs(const Args &a, const vp::RenderResult &res, const vp::Metadata &meta) {
    const vp::RenderOptions &ro = a.ro;
    vp::Image image = res.image, times = res.time_map;
    if (!a.crop.empty()) {
        image = vp::data_window(res.image, ro.x0, ro.y0, ro.x1, ro.y1);
        if (!a.time_map.empty()) times = vp::data_window(res.time_map, ro.x0, ro.y0, ro.x1, ro.y1);
    }
    vp::write_image(a.output, image, meta, a.exposure);
    if (a.png == "-")  // a preview on stdout is a PNG
        vp::write_png(a.png, vp::to_display_window(image), a.exposure + std::log2(vp::auto_exposure(image)));
    else if (!a.png.empty())
        vp::write_image(a.png, image, {}, a.exposure);
    if (!a.time_map.empty()) {
        vp::Metadata tm = meta;
        tm.set("content", "render time per pixel [s]");
        vp::write_image(a.time_map, times, tm);
    }
}

int render(Args &a, const vp::CommonOptions &common) {
    check_args(a, common);
    Timings t;
    double t0 = vp::now_seconds();
    const vp::Scene scene = load_scene_at(a);
    const vp::Accel accel(scene);
    t.scene = vp::now_seconds() - t0;
    const vp::Metadata origin = vp::scene_origin(a.scene_path, a.frame, scene.file_crc32);
    vp::LoadedEstimator est = load_volume(a, scene, origin, common, &t.cpu_estimator);
    if (a.path()) vp::info("estimator: path tracer (reference)");
    double ts = vp::now_seconds();
    std::unique_ptr<vp::SurfacePhotonMap> surface = load_surface(a, origin, common);
    if (surface) t.surface = vp::now_seconds() - ts;

    vp::Renderer renderer(scene, accel, a.path() ? nullptr : est.estimator.get(), surface.get(), a.ro);
    vp::RenderResult res;
    {
        vp::Progress bar("render", uint64_t(scene.camera->width) * uint64_t(scene.camera->height), "px");
        res = renderer.render([&](uint64_t d, uint64_t) { bar.set(d); });
        bar.done();
    }
    write_outputs(a, res, image_metadata(a, est, surface.get(), res, t, common.threads));
    double samples = double(std::max<uint64_t>(1, res.samples));
    vp::info("%dx%d, %d spp: prepare %.2f s, render %.2f s; %.1f integrals and %.1f nodes a sample",
             scene.camera->width, scene.camera->height, a.ro.spp, est.prepare_seconds, res.seconds,
             double(res.stats.integrals) / samples, double(res.stats.nodes) / samples);
    return 0;
}

}  // namespace

int main(int argc, char **argv) {
    return vp::run_tool("gmm-render", argc, argv, [&]() {
        vp::Cli cli("gmm-render", kAbout);
        Args a;
        add_render_options(cli, a);
        add_estimator_options(cli, a);
        cli.parse(argc, argv);
        return render(a, cli.common);
    });
}

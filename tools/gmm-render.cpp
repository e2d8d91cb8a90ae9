// gmm-render: render a scene's participating media from a GMM tree (level of detail), a
// plain GMM (brute force) or photons (beam radiance estimate) into a linear EXR.
#include <cmath>
#include <cstdio>
#include <unistd.h>

#include "scene/accel.h"
#include "cli/tool.h"
#include "io/origin.h"
#include "io/stream.h"
#include "util/error.h"
#include "render/estimator_input.h"
#include "util/progress.h"
#include "render/render.h"
#include "scene/scene.h"

int main(int argc, char **argv) {
    return vp::run_tool("gmm-render", argc, argv, [&]() {
        vp::Cli cli("gmm-render",
                    "Render SCENE (JSON) with the in-scattered radiance of its media estimated from INPUT,\n"
                    "whose kind (magic bytes) chooses the estimator: a GMM tree renders with level of\n"
                    "detail, a plain GMM by brute force, a photon file with the beam radiance estimate, a\n"
                    "beams file (photon-shoot --beams) with the beam x beam 1D estimator.\n"
                    "Everything else is shared: eye rays through mirror and glass chains, diffuse surfaces\n"
                    "with direct light (and indirect light from --surface-photons), area lights seen. Writes "
                    "an image in the\n"
                    "format -o's extension names: linear floats with the estimator, inputs and timings "
                    "in its header\n"
                    "(EXR, also for '-': stdout; TIFF, HDR) or tone-mapped (PNG, JPEG, ...).");
        std::string scene_path, input, output = "-", png, time_map, crop, lod = "on", bre_radius = "mitsuba";
        std::string surface_path, resolution;
        vp::RenderOptions ro;
        vp::EstimatorConfig ec;
        vp::SurfacePhotonOptions so;
        double frame = 0, exposure = 0;
        bool no_boxes = false;
        auto &app = cli.app();
        app.add_option("scene", scene_path, "Scene file (JSON)")->required();
        std::string estimator = "input";
        app.add_option("input", input,
                       "GMM tree, GMM, photon or beams file ('-': stdin); none with --estimator path");
        app.add_option("--estimator", estimator,
                       "input: the volume estimator INPUT's kind chooses; path: the "
                       "reference volumetric path tracer (no INPUT; unbiased, slow)")
            ->check(CLI::IsMember({"input", "path"}));
        app.add_option("--path-max-depth", ro.path_max_depth, "Path tracer: interactions per path")
            ->check(CLI::Range(1, 100000));
        app.add_option("-o,--output", output, "Output image, format by extension ('-': EXR to stdout)");
        app.add_option("--png", png,
                       "Also write a tone-mapped preview (auto exposure; PNG, JPEG, ... by extension)");
        app.add_option("--exposure", exposure, "Preview exposure in stops, on top of the auto exposure");
        app.add_option("--time-map", time_map, "Write the render time of every pixel [s] (.exr or .png)");
        app.add_option("--crop", crop,
                       "Render only pixels x0 <= x < x1, y0 <= y < y1 (x0,y0,x1,y1), written "
                       "as that data window of the full image (EXR, TIFF; others get zeros "
                       "around it), so crops add up to the whole (exr-tool add)");
        app.add_option("--resolution", resolution,
                       "Override the camera's resolution (W,H or WxH; same field of view)");
        app.add_option("-s,--spp", ro.spp, "Samples per pixel (1: pixel centres; n^2: stratified)")
            ->check(CLI::Range(1, 1 << 16));
        app.add_option("--max-depth", ro.max_depth, "Specular bounces per eye path")
            ->check(CLI::Range(0, 1000));
        app.add_option("--light-samples", ro.light_samples, "Samples per shading point for area lights")
            ->check(CLI::Range(1, 1 << 16));
        app.add_option("--frame", frame, "Animation frame of the scene");
        app.add_option("--lod", lod, "GMM tree: on (level of detail) or off (every leaf, no culling)")
            ->check(CLI::IsMember({"on", "off"}));
        app.add_option("--kappa", ec.lod.kappa,
                       "LOD: use a node's Gaussian when its solid angle is below "
                       "kappa times a pixel's (0: never)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--tau", ec.lod.tau_t,
                       "LOD: use a node's Gaussian when the throughput to its box "
                       "is below tau (0: never)")
            ->check(CLI::Range(0.0, 1.0));
        app.add_flag("--no-boxes", no_boxes, "LOD: do not skip nodes whose box the ray misses");
        app.add_option("--bre-lookup", ec.bre.lookup,
                       "BRE: photons per radius estimate (Mitsuba's volumeLookupSize)")
            ->check(CLI::Range(1, 100000));
        app.add_option("--bre-radius", bre_radius,
                       "BRE: radius extrapolation from the sqrt(k)-th neighbour: "
                       "mitsuba (r^2 ~ k) or volume (r^3 ~ k)")
            ->check(CLI::IsMember({"mitsuba", "volume"}));
        app.add_option("--beam-radius", ec.beams.radius,
                       "Beams: one blur radius for every beam [scene units]; 0: per beam, the distance "
                       "to the --beam-lookup-th nearest beam midpoint")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--beam-lookup", ec.beams.lookup, "Beams: neighbours for the per-beam radius")
            ->check(CLI::Range(2, 100000));
        app.add_option("--beam-radius-scale", ec.beams.radius_scale, "Beams: factor on every radius")
            ->check(CLI::PositiveNumber);
        app.add_option("--surface-photons", surface_path,
                       "Photon file (photon-shoot --surface-photons) whose surface "
                       "photons give the indirect light on diffuse surfaces: caustics "
                       "and the light the media and other surfaces send");
        app.add_option("--final-gather", ro.final_gather,
                       "Gather rays at the first diffuse hit, which see the medium "
                       "through the estimator, instead of the global photon estimate "
                       "there (0: none; needs --surface-photons)")
            ->check(CLI::Range(0, 1 << 16));
        app.add_option("--surface-k", so.k, "Caustic surface photons per estimate")
            ->check(CLI::Range(1, 100000));
        app.add_option("--global-k", so.global_k,
                       "Global surface photons per estimate (Mitsuba's globalLookupSize; "
                       "0: leave them out)")
            ->check(CLI::Range(0, 100000));
        app.add_option("--surface-max-radius", so.max_radius, "Largest caustic lookup radius (0: none)")
            ->check(CLI::NonNegativeNumber);
        cli.add_threads();
        cli.add_seed();
        cli.add_force();
        cli.parse(argc, argv);
        vp::refuse_aliasing({scene_path, input, surface_path}, {output, png, time_map});
        if (output == "-" && isatty(STDOUT_FILENO) && !cli.common.force)
            vp::fail("refusing to write an EXR image to a terminal (use -o FILE or --force)");
        if (!png.empty() && png != "-" && !vp::is_display_format(png))
            throw vp::UsageError("--png " + png + ": a preview is a display format (.png, .jpg, ...)");
        ro.seed = cli.common.seed;
        ro.time_map = !time_map.empty();
        if (!crop.empty()) {
            auto c = vp::parse_number_list(crop, 4, "--crop");
            ro.x0 = int(c[0]), ro.y0 = int(c[1]), ro.x1 = int(c[2]), ro.y1 = int(c[3]);
        }
        ec.lod.enabled = lod == "on";
        ec.lod.use_boxes = !no_boxes;
        ec.bre.radius = bre_radius == "mitsuba" ? vp::BreRadius::Mitsuba : vp::BreRadius::Volume;

        const bool path = estimator == "path";
        if (path && (!input.empty() || !surface_path.empty()))
            throw vp::UsageError(
                "--estimator path renders without photons or Gaussians: give no INPUT and no "
                "--surface-photons");
        if (!path && input.empty()) throw vp::UsageError("input is required (or --estimator path)");
        ro.path_trace = path;
        if (path) ro.light_samples = 1;
        double t0 = vp::now_seconds();
        vp::Scene scene = vp::load_scene(scene_path, frame);
        vp::Camera cam = scene.require_camera();
        if (!resolution.empty()) {
            // WxH as gmm-splat --size, or W,H.
            std::string wh = resolution;
            for (char &ch : wh)
                if (ch == 'x' || ch == 'X') ch = ',';
            auto r = vp::parse_number_list(wh, 2, "--resolution");
            cam = vp::Camera(cam.position, cam.position + cam.forward, cam.up, cam.vfov_degrees, int(r[0]),
                             int(r[1]));
            scene.camera = cam;
        }
        ec.lod.pixel_solid_angle = cam.pixel_solid_angle();
        ec.bre.directions = scene.anisotropic();
        vp::Accel accel(scene);
        double t_scene = vp::now_seconds() - t0;

        vp::LoadedEstimator est;
        double cpu_est = vp::process_cpu_seconds();
        if (!path) {
            vp::Progress bar("bre radii", 0, "photons");
            est = vp::load_estimator(input, ec, [&](uint64_t d, uint64_t) { bar.set(d); });
            if (est.kind == vp::FileKind::Photons) bar.done();
        }
        // The input and the surface photons must come from this scene at this frame.
        const vp::Metadata origin = vp::scene_origin(scene_path, frame);
        if (!path)
            vp::check_same_origin({scene_path, &origin}, {input == "-" ? "(stdin)" : input, &est.meta}, true,
                                  cli.common.force);
        const std::string est_name = path ? "path tracer" : est.estimator->name();
        cpu_est = vp::process_cpu_seconds() - cpu_est;
        if (!path && est.kind != vp::FileKind::Photons && scene.anisotropic())
            vp::warn(
                "the scene has an anisotropic (HG) medium, but Gaussians carry no directions: "
                "it renders as if isotropic (the BRE and --estimator path render the phase function)");
        if (!path && est.kind == vp::FileKind::Gmm && lod == "off")
            vp::info("a plain GMM always renders by brute force");
        if (ro.final_gather > 0 && surface_path.empty())
            throw vp::UsageError(
                "--final-gather needs --surface-photons (the gather rays read them where they land)");
        std::unique_ptr<vp::SurfacePhotonMap> surface;
        double t_surface = 0;
        if (!surface_path.empty()) {
            double ts = vp::now_seconds();
            so.pure_caustics = ro.final_gather > 0;
            vp::PhotonSet sp = vp::read_photons(surface_path);
            vp::check_same_origin({scene_path, &origin}, {surface_path, &sp.meta}, true, cli.common.force);
            surface = std::make_unique<vp::SurfacePhotonMap>(std::move(sp), so);
            t_surface = vp::now_seconds() - ts;
            if (surface->size() == 0)
                vp::warn("%s: has no surface photons", surface_path.c_str());
            else if (surface->global_size() == 0)
                vp::info(
                    "%s: caustic photons only (written before global surface photons, or no medium and no "
                    "diffuse interreflection)",
                    surface_path.c_str());
        }
        if (path)
            vp::info("estimator: path tracer (reference)");
        else
            vp::info("%s: %s, %zu %s; estimator %s", input == "-" ? "(stdin)" : input.c_str(),
                     vp::kind_name(est.kind), est.count,
                     est.kind == vp::FileKind::Photons ? "volume photons"
                     : est.kind == vp::FileKind::Beams ? "beams"
                                                       : "Gaussians",
                     est_name.c_str());

        vp::Renderer renderer(scene, accel, path ? nullptr : est.estimator.get(), surface.get(), ro);
        vp::RenderResult res;
        {
            vp::Progress bar("render", uint64_t(cam.width) * uint64_t(cam.height), "px");
            res = renderer.render([&](uint64_t d, uint64_t) { bar.set(d); });
            bar.done();
        }
        vp::Metadata meta;
        meta.set("vpgmm_version", vp::kVersion);
        meta.set("estimator", est_name);
        if (!path) {
            meta.set("input", input);
            meta.set("input_kind", vp::kind_name(est.kind));
            meta.set("input_count", std::to_string(est.count));
        } else {
            meta.set("path", vp::strprintf("max_depth=%d rr_depth=%d", ro.path_max_depth, ro.path_rr_depth));
        }
        meta.set("scene", scene_path);
        meta.set("frame", vp::strprintf("%g", frame));
        if (!surface_path.empty()) {
            meta.set("surface_photons", surface_path);
            meta.set("surface",
                     vp::strprintf("caustic=%zu k=%u global=%zu global_k=%u", surface->caustic_size(), so.k,
                                   surface->global_size(), so.global_k));
        }
        meta.set("spp", std::to_string(ro.spp));
        meta.set("seed", std::to_string(ro.seed));
        meta.set("max_depth", std::to_string(ro.max_depth));
        if (ro.final_gather > 0) meta.set("final_gather", std::to_string(ro.final_gather));
        if (!crop.empty()) meta.set("crop", crop);
        if (!path && est.kind == vp::FileKind::GmmTree)
            meta.set("lod", ec.lod.enabled ? vp::strprintf("on kappa=%g tau=%g boxes=%s", ec.lod.kappa,
                                                           ec.lod.tau_t, no_boxes ? "no" : "yes")
                                           : "off");
        if (!path && est.kind == vp::FileKind::Photons)
            meta.set("bre", vp::strprintf("lookup=%u radius=%s", ec.bre.lookup, bre_radius.c_str()));
        if (!path && est.kind == vp::FileKind::Beams) {
            auto *b = static_cast<const vp::PhotonBeams *>(est.estimator.get());
            meta.set("beams",
                     ec.beams.radius > 0
                         ? vp::strprintf("radius=%g scale=%g", ec.beams.radius, ec.beams.radius_scale)
                         : vp::strprintf("lookup=%u scale=%g mean_radius=%g", ec.beams.lookup,
                                         ec.beams.radius_scale, b->mean_radius()));
        }
        meta.set("time_scene_s", vp::strprintf("%.3f", t_scene));
        meta.set("time_load_s", vp::strprintf("%.3f", est.load_seconds + t_surface));
        meta.set("time_prepare_s", vp::strprintf("%.3f", est.prepare_seconds));
        meta.set("time_render_s", vp::strprintf("%.3f", res.seconds));
        meta.set("cpu_load_prepare_s", vp::strprintf("%.3f", cpu_est));
        meta.set("cpu_render_s", vp::strprintf("%.3f", res.cpu_seconds));
        meta.set("threads", std::to_string(cli.common.threads));
        double samples = double(std::max<uint64_t>(1, res.samples));
        meta.set("integrals_per_sample", vp::strprintf("%.2f", double(res.stats.integrals) / samples));
        meta.set("nodes_per_sample", vp::strprintf("%.2f", double(res.stats.nodes) / samples));
        for (const auto &line : est.meta.get_all("pg")) meta.add("input_provenance", line);
        meta.set("command", vp::run_command());
        vp::Image image = res.image, times = res.time_map;
        if (!crop.empty()) {
            image = vp::data_window(res.image, ro.x0, ro.y0, ro.x1, ro.y1);
            if (!time_map.empty()) times = vp::data_window(res.time_map, ro.x0, ro.y0, ro.x1, ro.y1);
        }
        vp::write_image(output, image, meta, exposure);
        if (png == "-")  // a preview on stdout is a PNG
            vp::write_png(png, vp::to_display_window(image), exposure + std::log2(vp::auto_exposure(image)));
        else if (!png.empty())
            vp::write_image(png, image, {}, exposure);
        if (!time_map.empty()) {
            vp::Metadata tm = meta;
            tm.set("content", "render time per pixel [s]");
            vp::write_image(time_map, times, tm);
        }
        vp::info("%dx%d, %d spp: prepare %.2f s, render %.2f s; %.1f integrals and %.1f nodes a sample",
                 cam.width, cam.height, ro.spp, est.prepare_seconds, res.seconds,
                 double(res.stats.integrals) / samples, double(res.stats.nodes) / samples);
        return 0;
    });
}

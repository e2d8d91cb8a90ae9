#include "splat/app.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "util/log.h"
#include "util/error.h"
#include "io/metadata.h"
#include "util/progress.h"
#include "splat/controls.h"
#include "splat/source.h"

namespace vp {

namespace {

std::string rgb_string(const glm::dvec3 &v) { return strprintf("%.9g,%.9g,%.9g", v.x, v.y, v.z); }

Metadata exr_metadata(const SplatJob &job, const SplatSource &src, size_t count, const GlInfo &gl) {
    Metadata m;
    m.set("software", std::string("gmm-splat ") + kVersion);
    m.set("command", run_command());
    m.set("estimator", "splat");
    m.set("input", src.path());
    m.set("gaussians", std::to_string(count));
    if (src.is_tree())
        m.set("level",
              std::to_string(job.level < 0 || job.level > src.max_level() ? src.max_level() : job.level));
    m.set("camera", camera_options(job.camera, job.camera.position + job.camera.forward));
    m.set("sigma_t", rgb_string(job.medium.sigma_t));
    if (job.medium.grid) m.set("medium", "grid (sigma_t per unit density)");
    if (job.medium.bounded)
        m.set("medium_box", rgb_string(job.medium.box_min) + "," + rgb_string(job.medium.box_max));
    m.set("splat_cutoff", strprintf("%.9g", job.settings.cutoff));
    m.set("splat_blur", strprintf("%.9g", job.settings.blur));
    m.set("splat_exact_within", strprintf("%.9g", job.settings.exact_within));
    m.set("gl", gl.summary());
    if (auto u = src.meta().get("units")) m.set("units", *u);
    return m;
}

// The radiance a PNG or the window shows as white: its exposure scale's inverse.
double display_white(const SplatJob &job, double scale) {
    return 1.0 / (scale * std::pow(2.0, job.exposure));
}

// Renders `frames` timed frames (after two untimed ones) and prints the timing line. The
// frames are trimmed (SplatSettings::tail) against the white of the image as the window
// would show it, which an untimed untrimmed frame measures first.
void bench(SplatRenderer &r, const SplatJob &job, int frames) {
    SplatSettings s = job.settings;
    if (s.tail > 0) {
        r.render(job.camera, job.medium, s);
        s.reference = display_white(job, job.auto_exposure ? auto_exposure(r.read_image()) : 1.0);
    }
    for (int i = 0; i < 2; ++i) r.render(job.camera, job.medium, s);
    r.finish();
    double fragments = r.read_fragment_count();
    double cpu0 = process_cpu_seconds();
    auto t0 = std::chrono::steady_clock::now();
    double grid_ms = 0;
    for (int i = 0; i < frames; ++i) {
        r.render(job.camera, job.medium, s);
        grid_ms += r.last_local_ms();
        r.finish();
    }
    double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / frames;
    double cpu_ms = 1e3 * (process_cpu_seconds() - cpu0) / frames;
    // cpu_ms: CPU time of all threads a frame (llvmpipe renders on the CPU); with ms it shows
    // how much of the wall time other processes took.
    std::printf(
        "gaussians=%zu width=%d height=%d ms=%.3f fps=%.2f fragments=%.0f cpu_ms=%.3f "
        "projection=%s tail=%g",
        r.count(), job.camera.width, job.camera.height, ms, 1000.0 / ms, fragments, cpu_ms,
        r.projection() == SplatProjection::Gpu ? "gpu" : "cpu", s.reference > 0 ? s.tail : 0.0);
    if (r.projection() == SplatProjection::Cpu)
        std::printf(" ewa=%zu exact=%zu", r.last_ewa(), r.last_exact());
    // A grid medium: the part of ms spent on the per-splat transmittance (splat_locals).
    if (job.medium.grid) std::printf(" grid_ms=%.3f", grid_ms / frames);
    std::printf("\n");
}

}  // namespace

int run_headless(const SplatJob &job) {
    HeadlessGl gl(job.platform, job.device);
    SplatRenderer r(job.projection);
    info("%s | %s projection", gl.info().summary().c_str(),
         r.projection() == SplatProjection::Gpu ? "GPU" : "CPU");
    r.resize(job.camera.width, job.camera.height, job.target);
    double scale = -1;  // PNG exposure scale, fixed by the first frame
    // PNG frames after the first are trimmed against the white the first one fixed; EXR
    // frames (linear radiance, no white) never are.
    SplatSettings settings = job.settings;
    std::unique_ptr<Progress> progress;
    if (job.inputs.size() > 1 && job.bench_frames == 0)
        progress = std::make_unique<Progress>("gmm-splat", job.inputs.size(), "frames");
    for (size_t i = 0; i < job.inputs.size(); ++i) {
        SplatSource src = SplatSource::load(job.inputs[i]);
        std::vector<Gaussian> gs = src.gaussians(job.level);
        try {
            r.set_gaussians(make_instances(gs, job.medium, job.camera.position));
        } catch (const Error &e) {
            fail("%s: %s", job.inputs[i].c_str(), e.what());
        }
        if (job.bench_frames > 0) bench(r, job, job.bench_frames);
        const bool png = i < job.outputs.size() && has_extension(job.outputs[i], ".png");
        settings.reference = png && scale > 0 ? display_white(job, scale) : 0.0;
        r.render(job.camera, job.medium, settings);
        if (i < job.outputs.size()) {
            Image img = r.read_image();
            const std::string &out = job.outputs[i];
            if (png) {
                if (scale < 0) scale = job.auto_exposure ? auto_exposure(img) : 1.0;
                write_png(out, img, job.exposure + std::log2(scale));
            } else {
                write_exr(out, img, exr_metadata(job, src, gs.size(), gl.info()));
            }
        }
        if (progress) progress->add(1);
    }
    if (progress) progress->done();
    return 0;
}

}  // namespace vp

// photon-shoot: trace light paths through a scene and store volume photons (formats/photons.md).
#include <cstdlib>
#include <cstdio>
#include <memory>

#include "cli/tool.h"
#include "io/beam_file.h"
#include "io/origin.h"
#include "io/photon_file.h"
#include "io/stream.h"
#include "photons/shoot.h"
#include "scene/accel.h"
#include "scene/scene.h"
#include "util/error.h"
#include "util/progress.h"

namespace {

const char *const kAbout =
    "Trace light paths through a JSON scene (formats/scene.md) and write the photons stored\n"
    "at every scattering event in a medium (formats/photons.md). Output is identical for a\n"
    "given scene, frame and seed whatever the thread count.";

struct Args {
    std::string scene_path, out = "-", surface_out, beams_out;
    uint64_t photons = 1000000, paths = 0;
    bool stream = false;
    double frame = 0;
    int max_depth = 10000;
    double global_fraction = 0.25;
    CLI::Option *p_opt = nullptr;
};

void add_options(vp::Cli &cli, Args &a) {
    auto &app = cli.app();
    app.add_option("scene", a.scene_path, "Scene file (JSON)")->required();
    auto *n_opt = app.add_option("-n,--photons", a.photons, "Stop after this many stored medium photons");
    a.p_opt = app.add_option("--paths", a.paths, "Stop after this many emitted light paths instead");
    auto *s_opt =
        app.add_flag("--stream", a.stream, "Write batches until the reader closes the pipe (then exit 0)");
    n_opt->excludes(a.p_opt)->excludes(s_opt);
    a.p_opt->excludes(s_opt);
    app.add_option("-o,--output", a.out, "Photon file ('-': standard output)");
    app.add_option("--frame", a.frame, "Animation frame at which to evaluate the scene");
    app.add_option(
        "--surface-photons", a.surface_out,
        "Also write surface photons to this file: hits on diffuse surfaces after a specular bounce "
        "(caustic) or after a medium scattering or diffuse bounce (global); not the direct light");
    app.add_option("--global-fraction", a.global_fraction,
                   "Store each global surface photon with this probability, its power divided by it "
                   "(caustic photons are all stored): global light is smooth, and a quarter keeps "
                   "the map near Mitsuba's default size at a fraction of gmm-render's load and lookup time")
        ->check(CLI::Validator(
            [](std::string &v) {
                const double f = std::strtod(v.c_str(), nullptr);
                return f > 0 && f <= 1 ? std::string() : "Value " + v + " not in (0, 1]";
            },
            "in (0, 1]"))
        ->capture_default_str();
    app.add_option("--beams", a.beams_out,
                   "Also write photon beams to this file (formats/beams.md): every segment of a light "
                   "path inside a scattering medium, for gmm-render's beam x beam estimator");
    app.add_option("--max-depth", a.max_depth, "Interactions per path before it is cut")
        ->check(CLI::Range(1, 65535));
    cli.add_threads();
    cli.add_seed(1);
    cli.add_force();
}

void check_args(const Args &a) {
    vp::refuse_aliasing({a.scene_path}, {a.out, a.surface_out, a.beams_out});
    if (a.stream && a.out != "-") vp::fail("--stream writes to standard output: use -o - and a pipe");
    if (a.stream && !a.surface_out.empty()) vp::fail("--stream cannot be combined with --surface-photons");
    if (a.stream && !a.beams_out.empty()) vp::fail("--stream cannot be combined with --beams");
}

vp::ShootOptions shoot_options(const Args &a) {
    vp::ShootOptions sopt;
    if (a.stream)
        sopt.stop = vp::ShootStop::Stream, sopt.batch_photons = vp::kStreamBatchPhotons;
    else if (a.p_opt->count() > 0)
        sopt.stop = vp::ShootStop::Paths, sopt.count = a.paths;
    else
        sopt.count = a.photons;
    sopt.progress = !vp::quiet();
    return sopt;
}

// What every output's header says: scene, scene_crc32 and frame (the keys gmm-fit and gmm-render
// check inputs by), then how the photons were traced.
vp::Metadata shoot_metadata(const Args &a, const vp::Scene &scene, uint64_t seed,
                            const vp::ShootOptions &sopt) {
    vp::Metadata meta = vp::scene_origin(a.scene_path, a.frame, scene.file_crc32);
    meta.set("seed", std::to_string(seed));
    meta.set("units", scene.units);
    meta.set("max_depth", std::to_string(a.max_depth));
    meta.set("chunk_paths", std::to_string(sopt.chunk_paths));
    vp::Rgb power(0.0);
    for (const auto &l : scene.lights) power += l.power;
    meta.set("light_power", vp::strprintf("%.9g %.9g %.9g", power.x, power.y, power.z));
    // gmm-fit fits direction lobes only where some medium can use them.
    meta.set("phase", scene.anisotropic() ? "hg" : "isotropic");
    return meta;
}

// The medium photons' file, and the surface photons' and beams' when asked for.
struct Outputs {
    std::unique_ptr<vp::OutputFile> file, sfile, bfile;
    std::unique_ptr<vp::PhotonWriter> writer, swriter;
    std::unique_ptr<vp::BeamWriter> bwriter;

    Outputs(const Args &a, const vp::Metadata &meta, bool force) {
        vp::Metadata m = meta, s = meta, b = meta;
        m.set("photons", "medium");
        s.set("photons", "surface");
        s.set("global_fraction", vp::strprintf("%.9g", a.global_fraction));
        for (vp::Metadata *x : {&m, &s, &b}) x->add_provenance();
        file = std::make_unique<vp::OutputFile>(a.out, force);
        writer = std::make_unique<vp::PhotonWriter>(*file, m);
        if (!a.surface_out.empty()) {
            sfile = std::make_unique<vp::OutputFile>(a.surface_out, force);
            swriter = std::make_unique<vp::PhotonWriter>(*sfile, s);
        }
        if (!a.beams_out.empty()) {
            bfile = std::make_unique<vp::OutputFile>(a.beams_out, force);
            bwriter = std::make_unique<vp::BeamWriter>(*bfile, b);
        }
    }
    void write(const std::vector<vp::Photon> &medium, const std::vector<vp::Photon> &surface,
               uint64_t paths) {
        writer->write_batch(medium, paths);
        if (swriter) swriter->write_batch(surface, paths);
        if (file->is_stdout()) file->flush();  // a streaming reader sees each batch at once
    }
    vp::BeamSink beam_sink() {
        if (!bwriter) return {};
        return [this](const std::vector<vp::Beam> &beams, uint64_t paths) {
            bwriter->write_batch(beams, paths);
        };
    }
    void commit() {
        for (auto *f : {file.get(), sfile.get(), bfile.get()})
            if (f) f->commit();
    }
};

int shoot(const Args &a, const vp::CommonOptions &common) {
    check_args(a);
    if (a.stream) vp::closed_pipe_ends_output();
    vp::Scene scene = vp::load_scene(a.scene_path, a.frame);
    if (!a.stream && a.p_opt->count() == 0 && a.photons > 0 && !scene.has_scattering_medium())
        vp::fail("%s: no medium scatters light (sigma_s = 0 everywhere): no photon would ever be stored",
                 a.scene_path.c_str());
    vp::Accel accel(scene);
    vp::TraceOptions topt;
    topt.seed = common.seed;
    topt.max_depth = a.max_depth;
    topt.surface_photons = !a.surface_out.empty();
    topt.global_fraction = a.global_fraction;
    vp::PhotonTracer tracer(scene, accel, topt);

    vp::ShootOptions sopt = shoot_options(a);
    Outputs outputs(a, shoot_metadata(a, scene, common.seed, sopt), common.force);
    if (a.stream)
        sopt.before_chunk = [&] {
            if (outputs.file->reader_closed()) throw vp::PipeClosed();
        };
    vp::ShootStats st = vp::shoot_photons(
        tracer, sopt,
        [&](const std::vector<vp::Photon> &m, const std::vector<vp::Photon> &s, uint64_t np) {
            outputs.write(m, s, np);
        },
        outputs.beam_sink());
    outputs.commit();
    if (st.seconds > 0)
        vp::info("%llu photons (%llu surface) from %llu paths in %.2f s: %.3g photons/s",
                 (unsigned long long)st.photons, (unsigned long long)st.surface_photons,
                 (unsigned long long)st.paths, st.seconds, double(st.photons) / st.seconds);
    return 0;
}

}  // namespace

int main(int argc, char **argv) {
    return vp::run_tool("photon-shoot", argc, argv, [&]() {
        vp::Cli cli("photon-shoot", kAbout);
        Args a;
        add_options(cli, a);
        cli.parse(argc, argv);
        return shoot(a, cli.common);
    });
}

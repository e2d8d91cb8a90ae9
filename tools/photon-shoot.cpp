// photon-shoot: trace light paths through a scene and store volume photons (formats/photons.md).
#include <cstdio>
#include <memory>

#include "scene/accel.h"
#include "cli/tool.h"
#include "io/origin.h"
#include "util/error.h"
#include "io/beam_file.h"
#include "io/photon_file.h"
#include "photons/shoot.h"
#include "util/progress.h"
#include "scene/scene.h"
#include "io/stream.h"

int main(int argc, char **argv) {
    return vp::run_tool("photon-shoot", argc, argv, [&]() {
        vp::Cli cli("photon-shoot",
                    "Trace light paths through a JSON scene (formats/scene.md) and write the photons stored\n"
                    "at every scattering event in a medium (formats/photons.md). Output is identical for a\n"
                    "given scene, frame and seed whatever the thread count.");
        std::string scene_path, out = "-", surface_out, beams_out;
        uint64_t photons = 1000000, paths = 0;
        bool stream = false;
        double frame = 0;
        int max_depth = 10000;
        auto &app = cli.app();
        app.add_option("scene", scene_path, "Scene file (JSON)")->required();
        auto *n_opt = app.add_option("-n,--photons", photons, "Stop after this many stored medium photons");
        auto *p_opt = app.add_option("--paths", paths, "Stop after this many emitted light paths instead");
        auto *s_opt =
            app.add_flag("--stream", stream, "Write batches until the reader closes the pipe (then exit 0)");
        n_opt->excludes(p_opt)->excludes(s_opt);
        p_opt->excludes(s_opt);
        app.add_option("-o,--output", out, "Photon file ('-': standard output)");
        app.add_option("--frame", frame, "Animation frame at which to evaluate the scene");
        app.add_option(
            "--surface-photons", surface_out,
            "Also write surface photons to this file: hits on diffuse surfaces after a specular bounce "
            "(caustic) or after a medium scattering or diffuse bounce (global); not the direct light");
        app.add_option("--beams", beams_out,
                       "Also write photon beams to this file (formats/beams.md): every segment of a light "
                       "path inside a scattering medium, for gmm-render's beam x beam estimator");
        app.add_option("--max-depth", max_depth, "Interactions per path before it is cut")
            ->check(CLI::Range(1, 65535));
        cli.add_threads();
        cli.add_seed(1);
        cli.add_force();
        cli.parse(argc, argv);
        vp::refuse_aliasing({scene_path}, {out, surface_out, beams_out});
        if (stream && out != "-") vp::fail("--stream writes to standard output: use -o - and a pipe");
        if (stream) vp::closed_pipe_ends_output();
        if (stream && !surface_out.empty()) vp::fail("--stream cannot be combined with --surface-photons");
        if (stream && !beams_out.empty()) vp::fail("--stream cannot be combined with --beams");

        vp::Scene scene = vp::load_scene(scene_path, frame);
        if (!stream && p_opt->count() == 0 && photons > 0 && !scene.has_scattering_medium())
            vp::fail("%s: no medium scatters light (sigma_s = 0 everywhere): no photon would ever be stored",
                     scene_path.c_str());
        vp::Accel accel(scene);
        vp::TraceOptions topt;
        topt.seed = cli.common.seed;
        topt.max_depth = max_depth;
        topt.surface_photons = !surface_out.empty();
        vp::PhotonTracer tracer(scene, accel, topt);

        vp::ShootOptions sopt;
        if (stream)
            sopt.stop = vp::ShootStop::Stream;
        else if (p_opt->count() > 0)
            sopt.stop = vp::ShootStop::Paths, sopt.count = paths;
        else
            sopt.count = photons;
        sopt.progress = !vp::quiet();

        // scene, scene_crc32, frame: the keys gmm-fit and gmm-render check inputs by.
        vp::Metadata meta = vp::scene_origin(scene_path, frame);
        meta.set("seed", std::to_string(cli.common.seed));
        meta.set("units", scene.units);
        meta.set("max_depth", std::to_string(max_depth));
        meta.set("chunk_paths", std::to_string(sopt.chunk_paths));
        vp::Rgb power(0.0);
        for (const auto &l : scene.lights) power += l.power;
        meta.set("light_power", vp::strprintf("%.9g %.9g %.9g", power.x, power.y, power.z));
        vp::Metadata surface_meta = meta, beam_meta = meta;
        meta.set("photons", "medium");
        surface_meta.set("photons", "surface");
        meta.add_provenance();
        surface_meta.add_provenance();
        beam_meta.add_provenance();

        vp::OutputFile file(out, cli.common.force);
        vp::PhotonWriter writer(file, meta);
        std::unique_ptr<vp::OutputFile> sfile;
        std::unique_ptr<vp::PhotonWriter> swriter;
        if (!surface_out.empty()) {
            sfile = std::make_unique<vp::OutputFile>(surface_out, cli.common.force);
            swriter = std::make_unique<vp::PhotonWriter>(*sfile, surface_meta);
        }
        std::unique_ptr<vp::OutputFile> bfile;
        std::unique_ptr<vp::BeamWriter> bwriter;
        vp::BeamSink beam_sink;
        if (!beams_out.empty()) {
            bfile = std::make_unique<vp::OutputFile>(beams_out, cli.common.force);
            bwriter = std::make_unique<vp::BeamWriter>(*bfile, beam_meta);
            beam_sink = [&](const std::vector<vp::Beam> &b, uint64_t np) { bwriter->write_batch(b, np); };
        }
        vp::ShootStats st = vp::shoot_photons(
            tracer, sopt,
            [&](const std::vector<vp::Photon> &m, const std::vector<vp::Photon> &s, uint64_t np) {
                writer.write_batch(m, np);
                if (swriter) swriter->write_batch(s, np);
                if (file.is_stdout()) file.flush();  // a streaming reader sees each batch at once
            },
            beam_sink);
        file.commit();
        if (sfile) sfile->commit();
        if (bfile) bfile->commit();
        if (st.seconds > 0)
            vp::info("%llu photons (%llu surface) from %llu paths in %.2f s: %.3g photons/s",
                     (unsigned long long)st.photons, (unsigned long long)st.surface_photons,
                     (unsigned long long)st.paths, st.seconds, double(st.photons) / st.seconds);
        return 0;
    });
}

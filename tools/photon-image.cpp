// photon-image: photons sampled from an image's luminance on the plane z = 0 (the 2D demo).
#include "cli/tool.h"
#include "io/stream.h"
#include "photons/image_photons.h"

int main(int argc, char **argv) {
    return vp::run_tool("photon-image", argc, argv, [&]() {
        vp::Cli cli("photon-image",
                    "Sample photons from an image taken as a density, on the plane z = 0, image width\n"
                    "spanning --extent scene units centred on the origin (x right, y up). Total flux 1 W.");
        std::string image, out = "-";
        size_t n = 1000000;
        double extent = 2.0;
        auto &app = cli.app();
        app.add_option("image", image, "Input image (PNG, JPEG, ...)")->required();
        app.add_option("-n,--photons", n, "Photons to sample")->check(CLI::PositiveNumber);
        app.add_option("--extent", extent, "Width of the image in scene units")->check(CLI::PositiveNumber);
        app.add_option("-o,--output", out, "Output photon file ('-': stdout)");
        // photon-shoot's --beams, hidden: asked of the 2D demo it gets a reason, not a parse error.
        std::string beams;
        app.add_option("--beams", beams)->group("");
        cli.add_seed();
        cli.add_force();
        cli.parse(argc, argv);
        if (!beams.empty())
            vp::fail(
                "--beams: an image's photons come from no light path, so there are no beams to draw "
                "(render the photons with the BRE, or fit Gaussians)");
        vp::refuse_aliasing({image}, {out});
        vp::ImageDensity img = vp::load_image_density(image);
        auto photons = vp::sample_image_photons(img, n, extent, cli.common.seed);
        vp::Metadata meta;
        meta.set("source_image", image);
        meta.set("seed", std::to_string(cli.common.seed));
        meta.set("units", "m");
        meta.add_provenance();
        vp::OutputFile o(out, cli.common.force);
        vp::PhotonWriter w(o, meta);
        for (size_t first = 0; first < photons.size(); first += vp::kDefaultBatchPhotons) {
            size_t cnt = std::min(vp::kDefaultBatchPhotons, photons.size() - first);
            w.write_batch(photons.data() + first, cnt, cnt);
        }
        o.commit();
        vp::info("%zu photons from %dx%d image %s", photons.size(), img.width, img.height, image.c_str());
        return 0;
    });
}

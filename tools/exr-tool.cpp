// exr-tool: compare and combine renders (relative MSE, sums and means of crops or seeds,
// side-by-side previews, animation flicker, header attributes and single pixels).
#include <cmath>
#include <cstdio>

#include "cli/tool.h"
#include "io/stream.h"
#include "util/error.h"
#include "io/image_ops.h"

using namespace vp;

namespace {
std::vector<Image> read_all(const std::vector<std::string> &paths) {
    std::vector<Image> v;
    for (const auto &p : paths) v.push_back(read_exr(p));
    return v;
}

PixelRect rect_of(const std::string &s, const Image &img) {
    if (s.empty()) return PixelRect::whole(img);
    auto v = parse_number_list(s, 4, "--region");
    return {int(v[0]), int(v[1]), int(v[2]), int(v[3])};
}
}  // namespace

int main(int argc, char **argv) {
    return run_tool("exr-tool", argc, argv, [&]() {
        Cli cli("exr-tool", "Compare and combine linear EXR renders.");
        auto &app = cli.app();
        app.require_subcommand(1);
        std::vector<std::string> in;
        std::string out, region, key;
        double exposure = 0;
        int gap = 4, px = 0, py = 0;

        auto *relmse = app.add_subcommand("relmse", "Print sum (A - REF)^2 / sum REF^2 over the region");
        relmse->add_option("a", in, "Image, then the reference")->required()->expected(2);
        relmse->add_option("--region", region, "x0,y0,x1,y1 (default: the whole image)");

        auto *add = app.add_subcommand("add", "Sum of images (crops rendered separately add up)");
        auto *mean = app.add_subcommand("mean", "Mean of images (e.g. renders with different seeds)");
        for (auto *s : {add, mean}) {
            s->add_option("output", out, "Output EXR")->required();
            s->add_option("inputs", in, "Input EXRs")->required();
        }

        auto *mont =
            app.add_subcommand("montage", "The images side by side as a PNG (or EXR), one exposure for all");
        mont->add_option("output", out, "Output PNG or EXR")->required();
        mont->add_option("inputs", in, "Input EXRs, left to right")->required();
        mont->add_option("--exposure", exposure, "Stops on top of the auto exposure of the first image");
        mont->add_option("--gap", gap, "Pixels between images")->check(CLI::NonNegativeNumber);

        auto *flick = app.add_subcommand(
            "flicker", "Mean frame-to-frame relative change of luminance over a static region");
        flick->add_option("frames", in, "Frames in order")->required();
        flick->add_option("--region", region, "x0,y0,x1,y1 (default: the whole image)");

        auto *meta = app.add_subcommand("meta", "Print one string attribute of the EXR header");
        meta->add_option("file", out, "EXR")->required();
        meta->add_option("key", key, "Attribute name")->required();

        auto *pixel = app.add_subcommand("pixel", "Print the R G B of one pixel");
        pixel->add_option("file", out, "EXR")->required();
        pixel->add_option("x", px, "Column")->required();
        pixel->add_option("y", py, "Row")->required();

        auto *sum = app.add_subcommand("sum", "Print the channel sums");
        sum->add_option("file", out, "EXR")->required();

        cli.add_force();
        cli.parse(argc, argv);
        if (add->parsed() || mean->parsed() || mont->parsed()) refuse_aliasing(in, {out});
        if (relmse->parsed()) {
            Image a = read_exr(in[0]), r = read_exr(in[1]);
            std::printf("%.6g\n", relative_mse(a, r, rect_of(region, a)));
        } else if (add->parsed() || mean->parsed()) {
            write_exr(out, add_images(read_all(in), mean->parsed()));
        } else if (mont->parsed()) {
            auto imgs = read_all(in);
            double e = exposure + std::log2(auto_exposure(imgs[0]));
            Image m = montage(imgs, gap);
            if (out.size() > 4 && out.substr(out.size() - 4) == ".exr")
                write_exr(out, m);
            else
                write_png(out, m, e);
        } else if (flick->parsed()) {
            auto frames = read_all(in);
            std::printf("%.6g\n", flicker(frames, rect_of(region, frames[0])));
        } else if (meta->parsed()) {
            Metadata md;
            read_exr(out, &md);
            auto v = md.get(key);
            if (!v) fail("%s: no attribute %s", out.c_str(), key.c_str());
            std::printf("%s\n", v->c_str());
        } else if (pixel->parsed()) {
            Image a = read_exr(out);
            if (px < 0 || py < 0 || px >= a.width || py >= a.height)
                fail("%s: pixel %d,%d outside the image", out.c_str(), px, py);
            const float *p = a.at(px, py);
            std::printf("%.9g %.9g %.9g\n", p[0], p[1], p[2]);
        } else if (sum->parsed()) {
            Image a = read_exr(out);
            double s[3] = {0, 0, 0};
            for (size_t i = 0; i < a.rgb.size(); ++i) s[i % 3] += a.rgb[i];
            std::printf("%.9g %.9g %.9g\n", s[0], s[1], s[2]);
        }
        return 0;
    });
}

// Compares two EXR images for the CLI tests:
//   image-compare GOT.exr WANT.exr [--max-rel R] [--rel-l1 R] [--sum R] [--scale S]
// prints "max_rel=... rel_l1=... sum_ratio=..." (max_rel: the largest absolute difference over
// the reference's peak; rel_l1: sum |got - want| / sum |want|; sum_ratio: sum got / sum want)
// and exits 1 if a given bound is exceeded, 2 on a size mismatch. --scale multiplies GOT first.
#include <cmath>
#include <cstdio>

#include "cli/tool.h"
#include "io/image.h"
#include "splat/test_util.h"

int main(int argc, char **argv) {
    return vp::run_tool("image-compare", argc, argv, [&]() {
        vp::Cli cli("image-compare", "Compare two EXR images; exit 1 when a bound is exceeded.");
        std::string got_path, want_path;
        double max_rel = -1, rel_l1 = -1, sum = -1, scale = 1;
        auto &app = cli.app();
        app.add_option("got", got_path, "Image under test")->required();
        app.add_option("want", want_path, "Reference image")->required();
        app.add_option("--max-rel", max_rel, "Bound on max |got - want| / max |want| [none]");
        app.add_option("--rel-l1", rel_l1, "Bound on sum |got - want| / sum |want| [none]");
        app.add_option("--sum", sum, "Bound on |sum got / sum want - 1| [none]");
        app.add_option("--scale", scale, "Multiply GOT by this first");
        cli.parse(argc, argv);
        vp::Image got = vp::read_exr(got_path), want = vp::read_exr(want_path);
        if (got.width != want.width || got.height != want.height) {
            std::printf("size mismatch: %dx%d vs %dx%d\n", got.width, got.height, want.width, want.height);
            return 2;
        }
        for (float &v : got.rgb) v = float(v * scale);
        auto e = vp::test::image_error(got, want);
        std::printf("max_rel=%.6g rel_l1=%.6g sum_ratio=%.6g\n", e.max_rel_peak, e.rel_l1, e.sum_ratio);
        bool bad = (max_rel >= 0 && !(e.max_rel_peak <= max_rel)) || (rel_l1 >= 0 && !(e.rel_l1 <= rel_l1)) ||
                   (sum >= 0 && !(std::fabs(e.sum_ratio - 1) <= sum));
        return bad ? 1 : 0;
    });
}

// Small EXR utility for the CLI tests and benchmarks of gmm-render:
//   exr-tool relmse A.exr REF.exr [--mask-below FRAC]  relative MSE sum((a-r)^2) / sum(r^2)
//   exr-tool add OUT.exr A.exr B.exr...                  pixel sum (merging crops)
//   exr-tool mean OUT.exr A.exr B.exr...                 pixel mean (averaging seeds)
//   exr-tool meta FILE.exr KEY                           one header attribute
//   exr-tool pixel FILE.exr X Y                          one pixel's R G B
//   exr-tool sum FILE.exr                                channel sums
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "cli.h"
#include "error.h"
#include "image.h"

using namespace vp;

int main(int argc, char **argv) {
    return run_tool("exr-tool", argc, argv, [&]() {
        if (argc < 3) fail("usage: exr-tool relmse|add|mean|meta|pixel|sum ...");
        std::string cmd = argv[1];
        if (cmd == "relmse") {
            if (argc < 4) fail("usage: exr-tool relmse A.exr REF.exr [--mask-below FRAC]");
            Image a = read_exr(argv[2]), r = read_exr(argv[3]);
            if (a.width != r.width || a.height != r.height) fail("image sizes differ");
            double se = 0, ref = 0;
            for (size_t i = 0; i < a.rgb.size(); ++i) {
                double d = double(a.rgb[i]) - double(r.rgb[i]);
                se += d * d;
                ref += double(r.rgb[i]) * double(r.rgb[i]);
            }
            std::printf("%.6g\n", ref > 0 ? se / ref : (se > 0 ? INFINITY : 0.0));
            return 0;
        }
        if (cmd == "add" || cmd == "mean") {
            if (argc < 4) fail("usage: exr-tool %s OUT.exr A.exr...", cmd.c_str());
            Image acc = read_exr(argv[3]);
            ImageMetadata meta;
            for (int i = 4; i < argc; ++i) {
                Image b = read_exr(argv[i], &meta);
                if (b.width != acc.width || b.height != acc.height) fail("%s: image size differs", argv[i]);
                for (size_t j = 0; j < acc.rgb.size(); ++j) acc.rgb[j] += b.rgb[j];
            }
            if (cmd == "mean")
                for (auto &v : acc.rgb) v /= float(argc - 3);
            write_exr(argv[2], acc, {});
            return 0;
        }
        if (cmd == "meta") {
            if (argc != 4) fail("usage: exr-tool meta FILE.exr KEY");
            ImageMetadata meta;
            read_exr(argv[2], &meta);
            auto it = meta.find(argv[3]);
            if (it == meta.end()) fail("%s: no attribute %s", argv[2], argv[3]);
            std::printf("%s\n", it->second.c_str());
            return 0;
        }
        if (cmd == "pixel") {
            if (argc != 5) fail("usage: exr-tool pixel FILE.exr X Y");
            Image a = read_exr(argv[2]);
            int x = std::atoi(argv[3]), y = std::atoi(argv[4]);
            if (x < 0 || y < 0 || x >= a.width || y >= a.height) fail("pixel outside the image");
            const float *p = a.at(x, y);
            std::printf("%.9g %.9g %.9g\n", p[0], p[1], p[2]);
            return 0;
        }
        if (cmd == "sum") {
            Image a = read_exr(argv[2]);
            double s[3] = {0, 0, 0};
            for (size_t i = 0; i < a.rgb.size(); ++i) s[i % 3] += a.rgb[i];
            std::printf("%.9g %.9g %.9g\n", s[0], s[1], s[2]);
            return 0;
        }
        fail("unknown command %s", cmd.c_str());
    });
}

// Scratch: error decomposition of images against a reference.
// ana REF A [A2 ...]: relmse; relmse of the difference blurred by sigma 1,2,4,8 px (low-frequency share);
// per 80x60 tile: sum A / sum R (bias sign) and tile relmse share.
#include <cmath>
#include <cstdio>
#include <vector>
#include "io/image.h"
using namespace vp;
static std::vector<double> blur(const std::vector<double> &v, int W, int H, double s) {
    int r = int(std::ceil(3 * s));
    std::vector<double> k(2 * r + 1);
    double ks = 0;
    for (int i = -r; i <= r; ++i) ks += k[i + r] = std::exp(-0.5 * i * i / (s * s));
    for (auto &x : k) x /= ks;
    std::vector<double> t(v.size(), 0.0), o(v.size(), 0.0);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            double a = 0, wsum = 0;
            for (int i = -r; i <= r; ++i) {
                int xx = x + i;
                if (xx < 0 || xx >= W) continue;
                a += k[i + r] * v[y * W + xx];
                wsum += k[i + r];
            }
            t[y * W + x] = a / wsum;
        }
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            double a = 0, wsum = 0;
            for (int i = -r; i <= r; ++i) {
                int yy = y + i;
                if (yy < 0 || yy >= H) continue;
                a += k[i + r] * t[yy * W + x];
                wsum += k[i + r];
            }
            o[y * W + x] = a / wsum;
        }
    return o;
}
int main(int argc, char **argv) {
    Image r = read_image(argv[1]);
    int W = r.width, H = r.height;
    for (int ai = 2; ai < argc; ++ai) {
        Image a = read_image(argv[ai]);
        double den = 0, num = 0, sa = 0, sr = 0;
        std::vector<double> d[3];
        for (int c = 0; c < 3; ++c) d[c].resize(size_t(W) * H);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x)
                for (int c = 0; c < 3; ++c) {
                    double A = a.at(x, y)[c], R = r.at(x, y)[c];
                    d[c][y * W + x] = A - R;
                    den += R * R;
                    num += (A - R) * (A - R);
                    sa += A;
                    sr += R;
                }
        printf("%s\n  relmse %.5f  sum A/R %.4f  blurred-diff relmse:", argv[ai], num / den, sa / sr);
        for (double s : {1.0, 2.0, 4.0, 8.0}) {
            double n2 = 0;
            for (int c = 0; c < 3; ++c) {
                auto b = blur(d[c], W, H, s);
                for (double v : b) n2 += v * v;
            }
            printf(" s%.0f %.5f", s, n2 / den);
        }
        printf("\n  tiles 80x60: A/R (share of error)\n");
        for (int ty = 0; ty < H / 60; ++ty) {
            printf("   ");
            for (int tx = 0; tx < W / 80; ++tx) {
                double e = 0, ta = 0, tr = 0;
                for (int y = ty * 60; y < ty * 60 + 60; ++y)
                    for (int x = tx * 80; x < tx * 80 + 80; ++x)
                        for (int c = 0; c < 3; ++c) {
                            double A = a.at(x, y)[c], R = r.at(x, y)[c];
                            e += (A - R) * (A - R);
                            ta += A;
                            tr += R;
                        }
                printf(" %.3f(%.5f)", ta / tr, e / den);
            }
            printf("\n");
        }
    }
}

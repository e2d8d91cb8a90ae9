// Throwaway: where relMSE sits. Tiles of T pixels, each tile's share of sum (A-R)^2 and sum A/sum R there.
#include <algorithm>
#include <cstdio>
#include <vector>
#include "io/image.h"
using namespace vp;
int main(int argc, char **argv) {
    Image a = read_image(argv[1]), r = read_image(argv[2]);
    int T = argc > 3 ? atoi(argv[3]) : 10, top = argc > 4 ? atoi(argv[4]) : 8;
    int tw = (a.width + T - 1) / T, th = (a.height + T - 1) / T;
    std::vector<double> e(size_t(tw) * th), sa(e.size()), sr(e.size());
    double den = 0, num = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            for (int c = 0; c < 3; ++c) {
                double A = a.at(x, y)[c], R = r.at(x, y)[c];
                size_t t = size_t(y / T) * tw + x / T;
                e[t] += (A - R) * (A - R);
                sa[t] += A;
                sr[t] += R;
                den += R * R;
                num += (A - R) * (A - R);
            }
    std::vector<size_t> idx(e.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](size_t p, size_t q) { return e[p] > e[q]; });
    printf("relmse %.5f\n", num / den);
    double cum = 0;
    for (int i = 0; i < top && i < int(idx.size()); ++i) {
        size_t t = idx[i];
        cum += e[t] / den;
        printf("tile x %3zu-%3zu y %3zu-%3zu: %.5f (cum %.5f) A/R %.3f\n", t % tw * T, t % tw * T + T,
               t / tw * T, t / tw * T + T, e[t] / den, cum, sa[t] / sr[t]);
    }
}

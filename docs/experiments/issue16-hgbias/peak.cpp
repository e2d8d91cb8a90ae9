#include <cstdio>
#include "io/image.h"
using namespace vp;
int main(int argc, char **argv) {
    const int px[4][2] = {{187, 126}, {188, 126}, {187, 127}, {188, 127}};
    for (int i = 1; i < argc; ++i) {
        Image a = read_image(argv[i]);
        printf("%-40s", argv[i]);
        double s = 0, s9 = 0;
        for (auto &p : px) {
            const float *v = a.at(p[0] - a.x0, p[1] - a.y0);
            double m = (v[0] + v[1] + v[2]) / 3 * 1000;
            s += m;
            printf(" %7.0f", m);
        }
        for (int y = 123; y < 131; ++y)
            for (int x = 183; x < 193; ++x) {
                const float *v = a.at(x - a.x0, y - a.y0);
                s9 += (v[0] + v[1] + v[2]) / 3 * 1000;
            }
        printf("  sum4 %7.0f  sum10x8 %8.0f\n", s, s9);
    }
}

#include <cstdio>
#include "io/image.h"
using namespace vp;
int main(int argc, char **argv) {
    int x0 = atoi(argv[1]), y0 = atoi(argv[2]), x1 = atoi(argv[3]), y1 = atoi(argv[4]);
    for (int i = 5; i < argc; ++i) {
        Image a = read_image(argv[i]);
        printf("== %s (luminance-ish mean of rgb)\n", argv[i]);
        for (int y = y0; y < y1; ++y) {
            for (int x = x0; x < x1; ++x) {
                const float *p = a.at(x, y);
                printf("%7.0f", (p[0] + p[1] + p[2]) / 3 * 1000);
            }
            printf("\n");
        }
    }
}

// patch FULL CROP OUT: FULL with the crop's data window written over it.
#include "io/image.h"
using namespace vp;
int main(int, char **argv) {
    Image f = read_image(argv[1]), c = read_image(argv[2]);
    for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.width; ++x)
            for (int k = 0; k < 3; ++k) f.at(x + c.x0, y + c.y0)[k] = c.at(x, y)[k];
    write_exr(argv[3], f);
}

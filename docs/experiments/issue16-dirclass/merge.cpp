// Throwaway: concatenate GMM files (absolute powers), weights by power.
#include <cstdio>
#include "io/gmm_file.h"
using namespace vp;
int main(int argc, char **argv) {
    Gmm out;
    for (int i = 2; i < argc; ++i) {
        Gmm g = read_gmm(std::string(argv[i]));
        if (i == 2) out.meta = g.meta;
        for (auto &c : g.components) out.components.push_back(c);
    }
    double tot = 0;
    for (auto &c : out.components) tot += (c.power.x + c.power.y + c.power.z);
    for (auto &c : out.components) c.weight = (c.power.x + c.power.y + c.power.z) / tot;
    write_gmm(argv[1], out, true);
    printf("%zu components\n", out.components.size());
}

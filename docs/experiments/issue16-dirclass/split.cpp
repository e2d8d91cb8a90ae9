// Throwaway (issue 16 experiment): split a photon file by direction bin.
// split IN OUTPREFIX MODE  (MODE: cube6 | cube6direct)
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>
#include "io/photon_file.h"
#include "io/stream.h"
using namespace vp;
static std::vector<glm::vec3> fib;
static int fib_bin(const glm::vec3 &d) { int best=0; float bd=-2; for (size_t i=0;i<fib.size();++i){float c=glm::dot(d,fib[i]); if(c>bd){bd=c;best=int(i);}} return best; }
static int bin_of(const Photon &p, const std::string &mode) {
    if (mode.rfind("fib",0)==0 || mode.rfind("km",0)==0) return fib_bin(p.dir);
    glm::vec3 d = p.dir, a = glm::abs(d);
    int ax = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
    int b = 2 * ax + (d[ax] < 0);
    if (mode == "cube6") return b;
    if (mode == "cube6caustic") return (p.flags & kPhotonCaustic) || p.depth == 0 ? b : 6;  // unscattered-ish by dir, rest in 6
    return b;
}
int main(int argc, char **argv) {
    std::string mode = argv[3];
    int M = mode == "cube6" ? 6 : 7;
    if (mode.rfind("km",0)==0) {
        M = std::stoi(mode.substr(2));
        PhotonSet all = read_photons(std::string(argv[1]));
        for (int i=0;i<M;++i){ double z=1-(2*i+1.0)/M, r=std::sqrt(1-z*z), ph=i*2.399963229728653; fib.push_back(glm::vec3(r*std::cos(ph), r*std::sin(ph), z)); }
        for (int it=0; it<30; ++it) {
            std::vector<glm::dvec3> s(M, glm::dvec3(0));
            for (size_t j=0;j<all.photons.size();j+=7) s[fib_bin(all.photons[j].dir)] += glm::dvec3(all.photons[j].dir);
            for (int i=0;i<M;++i) if (glm::length(s[i])>0) fib[i]=glm::vec3(glm::normalize(s[i]));
        }
        for (auto &f: fib) fprintf(stderr, "(%.2f %.2f %.2f) ", f.x, f.y, f.z);
        fprintf(stderr, "\n");
    } else
    if (mode.rfind("fib",0)==0) { M = std::stoi(mode.substr(3)); for (int i=0;i<M;++i){ double z=1-(2*i+1.0)/M, r=std::sqrt(1-z*z), ph=i*2.399963229728653; fib.push_back(glm::vec3(r*std::cos(ph), r*std::sin(ph), z)); } }
    InputStream in(argv[1]);
    PhotonReader r(in);
    std::vector<std::unique_ptr<OutputFile>> outs;
    std::vector<std::unique_ptr<PhotonWriter>> ws;
    PhotonBatch b;
    std::vector<size_t> counts(M, 0);
    bool first = true;
    while (r.next(b)) {
        if (first) {
            for (int i = 0; i < M; ++i) {
                outs.emplace_back(new OutputFile(std::string(argv[2]) + std::to_string(i) + ".vph"));
                ws.emplace_back(new PhotonWriter(*outs.back(), b.meta));
            }
            first = false;
        }
        std::vector<std::vector<Photon>> parts(M);
        for (const Photon &p : b.photons) parts[bin_of(p, mode)].push_back(p);
        for (int i = 0; i < M; ++i) { ws[i]->write_batch(parts[i], b.paths); counts[i] += parts[i].size(); }
    }
    for (auto &o : outs) o->commit();
    for (int i = 0; i < M; ++i) printf("%zu\n", counts[i]);
}

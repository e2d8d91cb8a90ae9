// Writes small, deterministic files of every format for the CLI tests and the independent
// Python reader: make-fixtures DIR.
#include <cmath>
#include <cstdio>
#include <random>

#include "cli/tool.h"
#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"
#include "io/photon_file.h"
#include "util/test_draws.h"

using namespace vp;

namespace {
Gaussian random_gaussian(std::mt19937_64 &rng) {
    std::uniform_real_distribution<double> u(-1, 1), pos(0.01, 1);
    Gaussian g;
    g.mean = {u(rng), u(rng), u(rng)};
    dmat3 a = draw_dmat3([&] { return u(rng); });
    g.cov = Sym3::from_mat(a * glm::transpose(a)) + Sym3::identity(0.05);
    g.power = {pos(rng), pos(rng), pos(rng)};
    g.weight = pos(rng);
    g.lobe = {glm::normalize(draw_vec3([&] { return u(rng); })), 20 * pos(rng), pos(rng)};
    g.direct_lobe = {glm::normalize(draw_vec3([&] { return u(rng); })), 1000 * pos(rng), 1};
    g.direct = pos(rng);
    return g;
}

Gaussian merge(const Gaussian &a, const Gaussian &b) {
    Gaussian m;
    m.weight = a.weight + b.weight;
    m.power = a.power + b.power;
    m.mean = (a.mean * a.weight + b.mean * b.weight) / m.weight;
    glm::dvec3 d = a.mean - b.mean;
    m.cov = (a.cov * a.weight + b.cov * b.weight) * (1 / m.weight) +
            Sym3::outer(d) * (a.weight * b.weight / (m.weight * m.weight));
    return m;
}
// The one-record files whose hex dumps are the worked examples in formats/*.md.
void write_tiny(const std::string &dir) {
    Metadata meta;
    meta.set("units", "m");
    {
        OutputFile out(dir + "/tiny.photons");
        PhotonWriter w(out, meta);
        Photon p;
        p.pos = {1.0f, 2.0f, -0.5f};
        p.power = {0.25f, 0.5f, 1.0f};
        p.dir = {0.f, -1.f, 0.f};
        p.depth = 2;
        p.flags = kPhotonCaustic;
        w.write_batch(&p, 1, 3);
        out.commit();
    }
    Gaussian g;
    g.power = {0.5, 0.25, 0.125};
    g.mean = {1, 2, 3};
    g.cov = {0.25, 0, 0, 1, 0.5, 1};
    g.weight = 1;
    g.lobe = {glm::dvec3(1, 0, 0), 4, 0.75};
    g.direct_lobe = {glm::dvec3(0, 0, -1), 1024, 1};
    g.direct = 0.25;
    Gmm gmm;
    gmm.meta = meta;
    gmm.components.push_back(g);
    write_gmm(dir + "/tiny.gmm", gmm);
    GmmTree t;
    t.meta = meta;
    t.leaf_count = 1;
    TreeNode n;
    n.g = g;
    n.box_min = {-1, -2, -1};
    n.box_max = {3, 6, 7};
    t.nodes.push_back(n);
    write_gmm_tree(dir + "/tiny.gtree", t);
}
}  // namespace

int main(int argc, char **argv) {
    return run_tool("make-fixtures", argc, argv, [&]() {
        if (argc != 2 && !(argc == 3 && std::string(argv[2]) == "--tiny"))
            fail("usage: make-fixtures DIR [--tiny]");
        std::string dir = argv[1];
        if (argc == 3) {
            write_tiny(dir);
            return 0;
        }
        std::mt19937_64 rng(42);
        std::uniform_real_distribution<double> u(-1, 1), pos(0, 2);
        Metadata meta;
        meta.set("scene", "fixture.json");
        meta.set("seed", "42");
        meta.set("units", "m");
        meta.add_provenance();
        // Two batches, the second one empty of photons but with paths: both are legal.
        for (int f = 0; f < 2; ++f) {
            OutputFile out(dir + (f ? "/photons-b.photons" : "/photons-a.photons"));
            PhotonWriter w(out, meta);
            for (int b = 0; b < 3; ++b) {
                std::vector<Photon> ph(size_t(b == 1 ? 0 : 50 + 10 * b + f));
                for (auto &p : ph) {
                    p.pos = {float(u(rng)), float(u(rng)), float(u(rng))};
                    p.power = {float(pos(rng)), float(pos(rng)), float(pos(rng))};
                    glm::dvec3 d = draw_vec3([&] { return u(rng); });
                    p.dir = glm::vec3(glm::normalize(d + glm::dvec3(0, 0, 1e-3)));
                    p.depth = uint16_t(rng() % 5);
                    p.flags = uint16_t(rng() % 4);
                }
                w.write_batch(ph, 100 + uint64_t(b) + 7 * uint64_t(f));
            }
            out.commit();
        }
        Gmm gmm;
        gmm.meta = meta;
        gmm.meta.set("photons_fitted", "1234");
        for (int i = 0; i < 37; ++i) gmm.components.push_back(random_gaussian(rng));
        write_gmm(dir + "/model.gmm", gmm);
        // A tree over the first 5 components: ((0,1),(2,(3,4))).
        GmmTree t;
        t.meta = meta;
        t.leaf_count = 5;
        for (int i = 0; i < 5; ++i) {
            TreeNode n;
            n.g = gmm.components[size_t(i)];
            glm::dvec3 r = glm::sqrt(glm::dvec3(n.g.cov.xx, n.g.cov.yy, n.g.cov.zz)) * 3.0;
            n.box_min = glm::vec3(n.g.mean - r);
            n.box_max = glm::vec3(n.g.mean + r);
            t.nodes.push_back(n);
        }
        auto join = [&](uint32_t a, uint32_t b) {
            TreeNode n;
            n.g = merge(t.nodes[a].g, t.nodes[b].g);
            n.left = a;
            n.right = b;
            n.box_min = glm::min(t.nodes[a].box_min, t.nodes[b].box_min);
            n.box_max = glm::max(t.nodes[a].box_max, t.nodes[b].box_max);
            t.nodes[a].parent = t.nodes[b].parent = uint32_t(t.nodes.size());
            t.nodes.push_back(n);
            return uint32_t(t.nodes.size() - 1);
        };
        uint32_t a = join(0, 1), b = join(3, 4), c = join(2, b);
        join(a, c);
        write_gmm_tree(dir + "/tree.gtree", t);
        return 0;
    });
}

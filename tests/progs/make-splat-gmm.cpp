// Synthetic GMMs for gmm-splat's tests and benchmark, shaped like a fitted volume caustic:
// a fog cloud of components that tile a 2x2x2 box (standard deviations ~ (volume/k)^(1/3),
// anisotropic up to 3:1) and a focused beam of smaller, elongated ones along -y.
//
//   make-splat-gmm OUT.gmm -k N [--seed S] [--shift X,Y,Z] [--tree OUT.gtree] [--lobes]
//
// --tree also writes a GMM tree over the same components (median kd splits, moment-matched
// merges), so depth cuts can be tested before gmm-tree exists. --lobes gives the beam's
// components a lobe along the beam and the fog's weak random lobes (for HG media), from a
// generator of their own, so the positions stay those of the same seed without lobes.
#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>

#include "cli/tool.h"
#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"

using namespace vp;

namespace {

dmat3 random_rotation(std::mt19937_64 &rng) {
    std::normal_distribution<double> n(0, 1);
    glm::dvec4 q(n(rng), n(rng), n(rng), n(rng));
    q = glm::normalize(q);
    double w = q.x, x = q.y, y = q.z, z = q.w;
    return dmat3(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y), 2 * (x * y - w * z),
                 1 - 2 * (x * x + z * z), 2 * (y * z + w * x), 2 * (x * z + w * y), 2 * (y * z - w * x),
                 1 - 2 * (x * x + y * y));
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

void box_of(const Gaussian &g, glm::vec3 &lo, glm::vec3 &hi) {
    glm::dvec3 r = 4.0 * glm::sqrt(glm::dvec3(g.cov.xx, g.cov.yy, g.cov.zz));
    lo = glm::vec3(g.mean - r);
    hi = glm::vec3(g.mean + r);
}

GmmTree build_tree(const Gmm &gmm) {
    GmmTree t;
    t.meta = gmm.meta;
    t.leaf_count = uint32_t(gmm.components.size());
    for (const Gaussian &g : gmm.components) {
        TreeNode n;
        n.g = g;
        box_of(g, n.box_min, n.box_max);
        t.nodes.push_back(n);
    }
    std::function<uint32_t(std::vector<uint32_t>)> build = [&](std::vector<uint32_t> idx) -> uint32_t {
        if (idx.size() == 1) return idx[0];
        glm::dvec3 lo(1e300), hi(-1e300);
        for (uint32_t i : idx) {
            lo = glm::min(lo, t.nodes[i].g.mean);
            hi = glm::max(hi, t.nodes[i].g.mean);
        }
        glm::dvec3 ext = hi - lo;
        int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
        size_t half = idx.size() / 2;
        std::nth_element(idx.begin(), idx.begin() + long(half), idx.end(), [&](uint32_t a, uint32_t b) {
            return t.nodes[a].g.mean[axis] < t.nodes[b].g.mean[axis];
        });
        uint32_t l = build(std::vector<uint32_t>(idx.begin(), idx.begin() + long(half)));
        uint32_t r = build(std::vector<uint32_t>(idx.begin() + long(half), idx.end()));
        TreeNode n;
        n.g = merge(t.nodes[l].g, t.nodes[r].g);
        n.left = l;
        n.right = r;
        box_of(n.g, n.box_min, n.box_max);
        n.box_min = glm::min(n.box_min, glm::min(t.nodes[l].box_min, t.nodes[r].box_min));
        n.box_max = glm::max(n.box_max, glm::max(t.nodes[l].box_max, t.nodes[r].box_max));
        t.nodes[l].parent = t.nodes[r].parent = uint32_t(t.nodes.size());
        t.nodes.push_back(n);
        return uint32_t(t.nodes.size() - 1);
    };
    std::vector<uint32_t> all(t.leaf_count);
    std::iota(all.begin(), all.end(), 0u);
    build(all);
    return t;
}

}  // namespace

int main(int argc, char **argv) {
    return run_tool("make-splat-gmm", argc, argv, [&]() {
        Cli cli("make-splat-gmm", "Write a synthetic caustic-like GMM (and optionally a GMM tree over it).");
        std::string out, tree, shift = "0,0,0";
        bool lobes = false;
        size_t k = 4096;
        cli.add_seed(1);
        auto &app = cli.app();
        app.add_option("output", out, "GMM file to write")->required();
        app.add_option("-k", k, "Number of components")->check(CLI::Range(size_t(1), size_t(1) << 26));
        app.add_option("--shift", shift, "Offset added to every mean (animation frames)");
        app.add_option("--tree", tree, "Also write a GMM tree over the components");
        app.add_flag("--lobes", lobes, "Give the components direction lobes");
        cli.parse(argc, argv);
        auto sh = parse_number_list(shift, 3, "--shift");
        std::mt19937_64 rng(cli.common.seed), lobe_rng(cli.common.seed + 1);
        std::uniform_real_distribution<double> lu(-1, 1);
        std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
        Gmm gmm;
        gmm.meta.set("units", "m");
        gmm.meta.set("generator", "make-splat-gmm");
        gmm.meta.add_provenance();
        size_t beam = k * 3 / 10;
        double fog_sd = 0.5 * std::cbrt(8.0 / double(k - beam));
        for (size_t i = 0; i < k; ++i) {
            Gaussian g;
            glm::dvec3 sd;
            if (i < beam) {  // a focused caustic: a narrowing beam along -y
                double t = u01(rng);
                double r = 0.25 * (1 - 0.8 * t) * std::sqrt(u01(rng));
                double phi = 2 * M_PI * u01(rng);
                g.mean = {r * std::cos(phi), 1 - 2 * t, r * std::sin(phi)};
                double s = 0.4 * fog_sd;
                sd = {s, 3 * s, s};
                g.power = glm::dvec3(4.0, 3.5, 2.0) / double(beam);
            } else {
                g.mean = {u(rng), u(rng), u(rng)};
                sd = fog_sd * glm::dvec3(0.6 + 0.8 * u01(rng), 0.6 + 0.8 * u01(rng), 0.6 + 0.8 * u01(rng));
                sd.x *= 1.0 + 2.0 * u01(rng);
                g.power = glm::dvec3(0.8, 0.9, 1.0) * (2.0 * u01(rng)) / double(k - beam);
            }
            g.mean += glm::dvec3(sh[0], sh[1], sh[2]);
            dmat3 rot = i < beam ? dmat3(1.0) : random_rotation(rng);
            dmat3 d(0.0);
            for (int a = 0; a < 3; ++a) d[a][a] = sd[a] * sd[a];
            g.cov = Sym3::from_mat(rot * d * glm::transpose(rot));
            g.weight = 1.0 / double(k);
            if (lobes) {
                const glm::dvec3 r(lu(lobe_rng), lu(lobe_rng), lu(lobe_rng));
                g.lobe = i < beam ? Lobe{{0, -1, 0}, 30, 0.8} : Lobe{glm::normalize(r + 1e-9), 3, 0.6};
                if (i < beam) {  // half the beam's light arrives unscattered, from above
                    g.direct = 0.5;
                    g.direct_lobe = {{0.05, -1, 0.1}, 1e4, 1};
                }
            }
            gmm.components.push_back(g);
        }
        write_gmm(out, gmm);
        if (!tree.empty()) write_gmm_tree(tree, build_tree(gmm));
        return 0;
    });
}

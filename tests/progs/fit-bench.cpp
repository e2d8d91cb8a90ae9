// fit-bench: helpers for the gmm-fit benchmark (tests/bench/bench_fit.sh).
//
//   fit-bench loglik MODEL PHOTONS            weighted mean log-likelihood per photon [nats],
//                                             exact (every component, no culling)
//   fit-bench plain-em PHOTONS --init INIT -o OUT [--time S] [--max-iterations N] [--eps E]
//                      [--cull-sigma 4.5] [--cull-nats 18]
//                                             plain EM: one cell per photon, the whole data set
//                                             every iteration, no refinement, near-exact culling
//   fit-bench npy PHOTONS OUT.npy             positions as an N x 3 float64 .npy (for Python)
//   fit-bench gmm-npy MODEL PREFIX            PREFIX.weights/means/covs.npy
//   fit-bench from-npy MODEL.gmm PREFIX K     a GMM file from PREFIX.weights/means/covs.npy
//
// Every command prints key=value lines on stdout.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include <tbb/parallel_reduce.h>
#include <tbb/blocked_range.h>

#include "cli/tool.h"
#include "util/error.h"
#include "fit/fit.h"
#include "util/progress.h"

using namespace vp;

namespace {
double mean_loglik(const Gmm &g, const PhotonSet &ph) {
    Mixture mix = Mixture::from_gaussians(g.components);
    mix.prepare(EmOptions());
    using R = std::pair<double, double>;
    R r = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, ph.photons.size(), 1024), R(0.0, 0.0),
        [&](const tbb::blocked_range<size_t> &b, R acc) {
            for (size_t i = b.begin(); i != b.end(); ++i) {
                double w = photon_weight(ph.photons[i]);
                if (!(w > 0)) continue;
                acc.first += w * mix.log_density(glm::dvec3(ph.photons[i].pos));
                acc.second += w;
            }
            return acc;
        },
        [](R a, R b) { return R(a.first + b.first, a.second + b.second); });
    return r.first / r.second;
}

void write_npy(const std::string &path, const std::vector<double> &v, size_t rows, size_t cols,
               size_t depth = 0) {
    std::string shape = depth ? strprintf("(%zu, %zu, %zu)", rows, cols, depth)
                              : (cols ? strprintf("(%zu, %zu)", rows, cols) : strprintf("(%zu,)", rows));
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': " + shape + ", }";
    size_t total = 10 + header.size() + 1;
    header += std::string((64 - total % 64) % 64, ' ') + "\n";
    std::ofstream f(path, std::ios::binary);
    f.write("\x93NUMPY\x01\x00", 8);
    uint16_t hl = uint16_t(header.size());
    f.write(reinterpret_cast<const char *>(&hl), 2);
    f.write(header.data(), std::streamsize(header.size()));
    f.write(reinterpret_cast<const char *>(v.data()), std::streamsize(v.size() * sizeof(double)));
    if (!f) fail("%s: cannot write", path.c_str());
}

std::vector<double> read_npy(const std::string &path, size_t expect) {
    std::ifstream f(path, std::ios::binary);
    char magic[10];
    if (!f.read(magic, 10) || std::memcmp(magic, "\x93NUMPY", 6) != 0)
        fail("%s: not a .npy file", path.c_str());
    uint16_t hl;
    std::memcpy(&hl, magic + 8, 2);
    std::string header(hl, ' ');
    f.read(&header[0], hl);
    if (header.find("'<f8'") == std::string::npos || header.find("True") != std::string::npos)
        fail("%s: expected little-endian float64 in C order", path.c_str());
    std::vector<double> v(expect);
    if (!f.read(reinterpret_cast<char *>(v.data()), std::streamsize(expect * sizeof(double))))
        fail("%s: too short", path.c_str());
    return v;
}
}  // namespace

int main(int argc, char **argv) {
    return run_tool("fit-bench", argc, argv, [&]() -> int {
        if (argc < 2) fail("usage: fit-bench loglik|plain-em|npy|gmm-npy|from-npy ...");
        std::string cmd = argv[1];
        if (cmd == "loglik" && argc == 4) {
            Gmm g = read_gmm(argv[2]);
            PhotonSet ph = read_photons(argv[3]);
            std::printf("loglik=%.6f\nphotons=%zu\n", mean_loglik(g, ph), ph.photons.size());
            return 0;
        }
        if (cmd == "npy" && argc == 4) {
            PhotonSet ph = read_photons(argv[2]);
            std::vector<double> v;
            for (const auto &p : ph.photons) v.insert(v.end(), {p.pos.x, p.pos.y, p.pos.z});
            write_npy(argv[3], v, ph.photons.size(), 3);
            return 0;
        }
        if (cmd == "gmm-npy" && argc == 4) {
            Gmm g = read_gmm(argv[2]);
            std::string pre = argv[3];
            std::vector<double> w, m, c;
            for (const auto &x : g.components) {
                w.push_back(x.weight);
                m.insert(m.end(), {x.mean.x, x.mean.y, x.mean.z});
                const Sym3 &s = x.cov;
                c.insert(c.end(), {s.xx, s.xy, s.xz, s.xy, s.yy, s.yz, s.xz, s.yz, s.zz});
            }
            size_t k = g.components.size();
            write_npy(pre + ".weights.npy", w, k, 0);
            write_npy(pre + ".means.npy", m, k, 3);
            write_npy(pre + ".covs.npy", c, k, 3, 3);
            return 0;
        }
        if (cmd == "from-npy" && argc == 5) {
            std::string pre = argv[3];
            size_t k = std::strtoull(argv[4], nullptr, 10);
            std::vector<double> w = read_npy(pre + ".weights.npy", k),
                                m = read_npy(pre + ".means.npy", 3 * k),
                                c = read_npy(pre + ".covs.npy", 9 * k);
            Gmm g;
            g.meta.set("source", "from-npy");
            for (size_t i = 0; i < k; ++i) {
                Gaussian x;
                x.weight = w[i];
                x.mean = {m[3 * i], m[3 * i + 1], m[3 * i + 2]};
                const double *q = &c[9 * i];
                x.cov = writable_covariance(Sym3{q[0], q[1], q[2], q[4], q[5], q[8]});
                g.components.push_back(x);
            }
            write_gmm(argv[2], g);
            return 0;
        }
        if (cmd == "plain-em") {
            Cli cli("fit-bench plain-em", "Plain EM: one photon per cell");
            std::string input, init, output;
            double time_limit = 0, eps = 1e-4;
            // Near-exact culling by default (responsibilities below e^-18 of a cell's best);
            // gmm-fit's defaults (3, 8) can be asked for to compare like with like.
            double cull_sigma = 4.5, cull_nats = 18;
            int max_it = 1000;
            auto &app = cli.app();
            app.add_option("photons", input)->required();
            app.add_option("--init", init)->required();
            app.add_option("-o", output)->required();
            app.add_option("--time", time_limit);
            app.add_option("--max-iterations", max_it);
            app.add_option("--eps", eps);
            app.add_option("--cull-sigma", cull_sigma);
            app.add_option("--cull-nats", cull_nats);
            cli.add_threads();
            cli.parse(argc - 1, argv + 1);
            double t0 = now_seconds();
            Gmm g = read_gmm(init);
            PhotonFeed feed(std::make_unique<PhotonFileSource>(input));
            CellTree tree = build_cells(feed, 0, CellTreeOptions{1});
            double t_build = now_seconds() - t0;
            // The cut of every leaf: one photon per cell (identical photons share one).
            std::vector<int32_t> cut;
            for (int32_t i = 0; i < int32_t(tree.nodes().size()); ++i)
                if (tree.node(i).leaf()) cut.push_back(i);
            EmOptions em;
            em.cov_floor = default_cov_floor(feed.lo(), feed.hi());
            em.cull_sigma = cull_sigma;
            em.cull_nats = cull_nats;
            Mixture mix = Mixture::from_gaussians(g.components);
            mix.origin = 0.5 * (glm::dvec3(tree.root().lo) + glm::dvec3(tree.root().hi));
            mix.prepare(em);
            double W = tree.root().s.W, F_old = -1e300, F = 0;
            int it = 0;
            double t_em0 = now_seconds();
            for (; it < max_it; ++it) {
                if (time_limit > 0 && now_seconds() - t0 >= time_limit) break;
                IterationStats st = em_iteration(tree, cut, mix, feed.inv_paths(), em);
                F = st.F / W;
                if (!quiet())
                    std::fprintf(stderr, "plain-em: iter %d bound %.6f %.2f s\n", it + 1, F,
                                 now_seconds() - t0);
                if (F - F_old < eps && it > 0) {
                    ++it;
                    break;
                }
                F_old = F;
            }
            double t_em = now_seconds() - t_em0;
            Gmm out;
            out.meta.set("iterations", std::to_string(it));
            out.components = mix.to_gaussians();
            write_gmm(output, out);
            std::printf(
                "iterations=%d\nbound=%.6f\nbuild_s=%.3f\nem_s=%.3f\ntotal_s=%.3f\nper_iteration_s=%.5f\n",
                it, F, t_build, t_em, now_seconds() - t0, it ? t_em / it : 0.0);
            return 0;
        }
        fail("usage: fit-bench loglik|plain-em|npy|gmm-npy|from-npy ... (bad arguments for '%s')",
             cmd.c_str());
    });
}

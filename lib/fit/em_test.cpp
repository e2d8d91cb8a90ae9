#include "fit/em.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "fit/fit.h"
#include "fit/test_mixture.h"
#include "util/sampling.h"

namespace vp {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;

using Truth = test::Mixture3;

Truth three_clusters() {
    Truth t;
    t.mean = {{0, 0, 0}, {2, 0.5, 0}, {-1, 2, 1}};
    t.cov = {Sym3{0.30, 0.10, 0.00, 0.20, 0.05, 0.10}, Sym3{0.05, 0.00, 0.01, 0.40, 0.00, 0.05},
             Sym3{0.20, -0.08, 0.00, 0.10, 0.00, 0.30}};
    t.weight = {0.5, 0.3, 0.2};
    return t;
}

// Samples with RGB power drawn per photon, so EM weights vary.
std::vector<WeightedPoint> sample(const Truth &t, size_t n, uint64_t seed) {
    test::MixtureSampler rng(seed);
    std::vector<WeightedPoint> p(n);
    for (auto &x : p) {
        size_t s;
        x.pos = glm::vec3(rng.draw(t, s));
        const float r = float(0.5 + rng.uniform()), g = float(0.5 + rng.uniform());
        x.phi = glm::vec3(r, g, float(s == 0 ? 2.0 : 0.1));
        x.w = (x.phi.x + x.phi.y + x.phi.z) / 3.f;
    }
    return p;
}

double log_gauss(const glm::dvec3 &x, const glm::dvec3 &mu, const Sym3 &cov) {
    Cholesky c(cov);
    return -0.5 * (3 * kLog2Pi + c.log_det() + c.mahalanobis2(x - mu));
}

// Σ_p w_p log Σ_s π_s N(x_p), written out independently of Mixture.
double exact_loglik(const std::vector<WeightedPoint> &p, const std::vector<EmComponent> &c) {
    double L = 0;
    for (const auto &x : p) {
        double best = -INFINITY;
        std::vector<double> l;
        for (const auto &g : c) {
            if (!g.alive) continue;
            l.push_back(std::log(g.weight) + log_gauss(glm::dvec3(x.pos), g.mean, g.cov));
            best = std::max(best, l.back());
        }
        double s = 0;
        for (double v : l) s += std::exp(v - best);
        L += x.w * (best + std::log(s));
    }
    return L;
}

Mixture start_mixture(const Truth &t, double jitter) {
    Mixture m;
    for (size_t s = 0; s < t.mean.size(); ++s) {
        EmComponent g;
        g.mean = t.mean[s] + glm::dvec3(jitter, -jitter, 0.5 * jitter);
        g.cov = Sym3::identity(0.5);
        g.weight = 1.0 / double(t.mean.size());
        m.c.push_back(g);
    }
    return m;
}

EmOptions exact_options() {
    EmOptions o;
    o.cull = false;
    o.reseed = false;
    o.cov_floor = 1e-12;
    return o;
}

TEST(Em, CellLogTermEqualsPhotonAverage) {
    auto p = sample(three_clusters(), 500, 1);
    CellStats s = direct_stats(p.data(), p.size());
    EmComponent g;
    g.mean = {0.3, -0.2, 0.1};
    g.cov = Sym3{0.5, 0.1, 0.0, 0.3, 0.05, 0.8};
    g.weight = 0.25;
    Mixture m;
    m.c = {g};
    m.origin = {5.0, -3.0, 1.0};  // any origin gives the same value
    m.prepare(EmOptions());
    double avg = 0;
    for (const auto &x : p) avg += x.w * (std::log(0.25) + log_gauss(glm::dvec3(x.pos), g.mean, g.cov));
    avg /= s.W;
    EXPECT_NEAR(cell_log_term(m.eval[0], cell_term(s, m.origin)), avg, 1e-10 * std::fabs(avg));
}

// Plain weighted EM over photons, the reference.
void plain_em_step(const std::vector<WeightedPoint> &p, std::vector<EmComponent> &c) {
    size_t K = c.size();
    std::vector<double> R(K, 0.0);
    std::vector<glm::dvec3> S1(K, glm::dvec3(0.0));
    std::vector<std::vector<double>> q(p.size(), std::vector<double>(K));
    double W = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        double best = -INFINITY;
        for (size_t s = 0; s < K; ++s) {
            q[i][s] = std::log(c[s].weight) + log_gauss(glm::dvec3(p[i].pos), c[s].mean, c[s].cov);
            best = std::max(best, q[i][s]);
        }
        double sum = 0;
        for (size_t s = 0; s < K; ++s) sum += (q[i][s] = std::exp(q[i][s] - best));
        for (size_t s = 0; s < K; ++s) {
            q[i][s] /= sum;
            R[s] += p[i].w * q[i][s];
            S1[s] += glm::dvec3(p[i].pos) * (p[i].w * q[i][s]);
        }
        W += p[i].w;
    }
    for (size_t s = 0; s < K; ++s) {
        glm::dvec3 mu = S1[s] / R[s];
        Sym3 S;
        for (size_t i = 0; i < p.size(); ++i)
            S += Sym3::outer(glm::dvec3(p[i].pos) - mu) * (p[i].w * q[i][s]);
        c[s].mean = mu;
        c[s].cov = S * (1.0 / R[s]);
        c[s].weight = R[s] / W;
    }
}

TEST(Em, OnePhotonPerCellEqualsPlainEm) {
    Truth t = three_clusters();
    auto p = sample(t, 400, 2);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{1});
    auto cut = tree.leaf_ids();
    ASSERT_EQ(cut.size(), p.size());  // continuous positions: one photon per leaf
    Mixture mix = start_mixture(t, 0.3);
    std::vector<EmComponent> ref = mix.c;
    EmOptions opt = exact_options();
    mix.prepare(opt);
    for (int it = 0; it < 15; ++it) {
        double exact = exact_loglik(p, ref);
        IterationStats st = em_iteration(tree, cut, mix, 1.0, opt);
        // With one photon per cell the bound at optimal q is the log-likelihood itself.
        EXPECT_NEAR(st.F, exact, 1e-9 * std::fabs(exact)) << "iteration " << it;
        plain_em_step(p, ref);
    }
    for (size_t s = 0; s < ref.size(); ++s) {
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(mix.c[s].mean[i], ref[s].mean[i], 1e-9);
        for (int i = 0; i < 6; ++i) EXPECT_NEAR(mix.c[s].cov.data()[i], ref[s].cov.data()[i], 1e-9);
        EXPECT_NEAR(mix.c[s].weight, ref[s].weight, 1e-11);
    }
}

// A direction from a vMF lobe: the polar cosine by inverting its CDF, the azimuth uniform.
glm::dvec3 sample_vmf(const Lobe &l, test::MixtureSampler &rng) {
    const double u = rng.uniform(), phi = 2 * M_PI * rng.uniform();
    const double t = 1 + std::log1p((1 - u) * std::expm1(-2 * l.kappa)) / l.kappa;
    const double st = std::sqrt(std::max(0.0, 1 - t * t));
    return Frame(l.mu).to_world({st * std::cos(phi), st * std::sin(phi), t});
}

TEST(Em, LobesRecoverTheVmfOfEachComponentsPhotons) {
    // Three well separated clusters, each with its own lobe of incident directions.
    Truth t = three_clusters();
    for (auto &m : t.mean) m *= 6.0;
    const Lobe truth[3] = {{glm::normalize(glm::dvec3(1, 0, 0)), 2.0},
                           {glm::normalize(glm::dvec3(0, -1, 1)), 12.0},
                           {glm::normalize(glm::dvec3(-1, 2, -2)), 60.0}};
    test::MixtureSampler rng(17);
    std::vector<WeightedPoint> p(60000);
    for (auto &x : p) {
        size_t s;
        x.pos = glm::vec3(rng.draw(t, s));
        x.w = float(0.5 + rng.uniform());
        x.phi = glm::vec3(x.w);
        x.dir = glm::vec3(sample_vmf(truth[s], rng));
        // 40% of the first cluster's photons arrive straight from a collimated light.
        if (s == 0 && rng.uniform() < 0.4) {
            x.dir = {0.f, 0.f, 1.f};
            x.direct = true;
        }
    }
    CellTree tree;
    tree.build(std::move(p));
    Mixture mix = start_mixture(t, 0.3);
    EmOptions opt = exact_options();
    mix.prepare(opt);
    for (int it = 0; it < 20; ++it) em_iteration(tree, tree.leaf_ids(), mix, 1.0, opt);
    for (size_t s = 0; s < 3; ++s) {
        // About 20000 photons a lobe: kappa within a few percent, mu within a degree.
        EXPECT_NEAR(mix.c[s].lobe.kappa, truth[s].kappa, 0.05 * truth[s].kappa) << s;
        EXPECT_GT(glm::dot(mix.c[s].lobe.mu, truth[s].mu), std::cos(M_PI / 180)) << s;
        EXPECT_GT(mix.c[s].lobe.alpha, 0.95) << s;
        EXPECT_NEAR(mix.c[s].direct, s == 0 ? 0.4 : 0.0, 0.02) << s;
    }
    // The direct photons' lobe is the light's direction, a delta.
    EXPECT_GT(mix.c[0].direct_lobe.kappa, 1e5);
    EXPECT_GT(mix.c[0].direct_lobe.mu.z, 1 - 1e-9);
    // The files keep them.
    std::vector<Gaussian> g = mix.to_gaussians();
    EXPECT_EQ(g[2].lobe, mix.c[2].lobe);
    EXPECT_EQ(g[0].direct_lobe, mix.c[0].direct_lobe);
    EXPECT_EQ(g[0].direct, mix.c[0].direct);
    EXPECT_EQ(Mixture::from_gaussians(g).c[1].lobe, mix.c[1].lobe);
}

// 40000 unit-weight photons of one Gaussian at the origin, photon i travelling along dir(i, rng).
template <class Dir>
std::vector<WeightedPoint> one_blob(const Sym3 &cov, uint64_t seed, Dir &&dir) {
    Truth t;
    t.mean = {{0, 0, 0}};
    t.cov = {cov};
    t.weight = {1.0};
    test::MixtureSampler rng(seed);
    std::vector<WeightedPoint> p(40000);
    for (size_t i = 0; i < p.size(); ++i) {
        size_t s;
        p[i].pos = glm::vec3(rng.draw(t, s));
        p[i].w = 1.f;
        p[i].phi = glm::vec3(1.f);
        p[i].dir = glm::vec3(dir(i, rng));
    }
    return p;
}

// Two beams crossing in one place: the same spatial Gaussian, half the photons travelling along
// x and half along y. By position alone two components cannot tell them apart, and each ends
// with a blend of both directions; with the joint directions each takes one beam. The direction
// term sees a cell's mean direction, so it separates beams that share every spatial cell only
// if the cells are one photon each or split on direction (CellTreeOptions::
// direction_split_photons); by position alone cells of four photons mix them.
TEST(Em, JointDirectionsSeparateBeamsThatOnlyTheirDirectionsTellApart) {
    const Lobe beam[2] = {{glm::dvec3(1, 0, 0), 50.0}, {glm::dvec3(0, 1, 0), 50.0}};
    std::vector<WeightedPoint> p =
        one_blob(Sym3{0.2, 0.02, 0.0, 0.1, 0.0, 0.15}, 23,
                 [&](size_t i, test::MixtureSampler &rng) { return sample_vmf(beam[i % 2], rng); });
    CellTreeOptions split{4};
    split.direction_split_photons = 64;
    CellTree tree, mixed, by_direction;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{1});
    mixed.build(std::vector<WeightedPoint>(p), CellTreeOptions{4});
    by_direction.build(std::move(p), split);
    Mixture start;
    for (int s = 0; s < 2; ++s) {
        EmComponent g;
        g.mean = glm::dvec3(0.05 * (s ? 1 : -1), 0, 0);
        g.cov = Sym3::identity(0.3);
        g.weight = 0.5;
        g.lobe = {glm::normalize(s ? glm::dvec3(0.5, 1, 0) : glm::dvec3(1, 0.5, 0)), 1.0};
        start.c.push_back(g);
    }
    struct Case {
        const CellTree *tree;
        bool joint, separates;
    };
    for (const Case &k : {Case{&tree, true, true}, Case{&tree, false, false}, Case{&mixed, true, false},
                          Case{&by_direction, true, true}}) {
        EmOptions opt = exact_options();
        opt.joint_directions = k.joint;
        Mixture mix = start;
        mix.prepare(opt);
        for (int it = 0; it < 30; ++it) em_iteration(*k.tree, k.tree->leaf_ids(), mix, 1.0, opt);
        for (int s = 0; s < 2; ++s) {
            const Lobe &l = mix.c[size_t(s)].lobe;
            const double along = glm::dot(l.mu, beam[s].mu), across = glm::dot(l.mu, beam[1 - s].mu);
            if (k.separates) {
                EXPECT_GT(along, std::cos(3 * M_PI / 180)) << s;
                EXPECT_GT(l.kappa, 0.7 * beam[s].kappa) << s;
                EXPECT_NEAR(mix.c[size_t(s)].weight, 0.5, 0.05) << s;
            } else {
                EXPECT_GT(along, 0.5) << s;  // a blend of the two beams
                EXPECT_GT(across, 0.5) << s;
            }
        }
    }
}

// The joint term is the log of the vMF over the uniform density: photons straight along x go to
// the Gaussian whose lobe is x (its density there is 2κ times the uniform one), photons of
// random direction to the isotropic one but for the few inside the narrow lobe (those within
// cos θ > 1 − ln(2κ)/κ, 4.6% at κ = 50). Without the normaliser the lobe would win every photon
// in its half of the sphere (weight 0.75); with the sign turned, none of its own (about 0).
TEST(Em, JointDirectionsWeighACellByTheLobeOverTheUniformDensity) {
    std::vector<WeightedPoint> p = one_blob(Sym3::identity(0.1), 29, [](size_t i, test::MixtureSampler &rng) {
        const double u1 = rng.uniform(), u2 = rng.uniform();  // in this order
        return i % 2 ? glm::dvec3(1, 0, 0) : sample_sphere(u1, u2);
    });
    CellTree tree;
    tree.build(std::move(p), CellTreeOptions{1});
    Mixture mix;
    for (int s = 0; s < 2; ++s) {
        EmComponent g;
        g.cov = Sym3::identity(0.1);
        g.weight = 0.5;
        if (s == 0) g.lobe = {glm::dvec3(1, 0, 0), 50.0};
        mix.c.push_back(g);
    }
    EmOptions opt = exact_options();
    mix.prepare(opt);
    em_iteration(tree, tree.leaf_ids(), mix, 1.0, opt);
    EXPECT_NEAR(mix.c[0].weight, 0.523, 0.02) << "lobe weight";
    EXPECT_GT(mix.c[0].lobe.mu.x, 0.99);
}

// Without lobes (photons from isotropic media) the fit is the same bit for bit, the lobes
// isotropic: the direction sums never feed the positions.
TEST(Em, LobesOffFitsTheSameGaussiansWithIsotropicLobes) {
    Truth t = three_clusters();
    test::MixtureSampler rng(5);
    std::vector<WeightedPoint> p(20000);
    for (auto &x : p) {
        size_t s;
        x.pos = glm::vec3(rng.draw(t, s));
        x.w = float(0.5 + rng.uniform());
        x.phi = glm::vec3(x.w);
        const double u1 = rng.uniform(), u2 = rng.uniform();  // in this order
        x.dir = glm::vec3(sample_sphere(u1, u2));
        x.direct = s == 0;
    }
    CellTree tree;
    tree.build(std::move(p), CellTreeOptions{4});
    std::vector<int32_t> cut = weight_cut(tree, 512);
    EmOptions on, off;
    on.joint_directions = false;  // the directions then feed the lobes only
    off.lobes = false;
    Mixture a = start_mixture(t, 0.3);
    for (auto &c : a.c) c.lobe = c.direct_lobe = Lobe{glm::dvec3(0, 1, 0), 5.0, 1.0};  // gmm-init's
    Mixture b = a;
    a.prepare(on);
    b.prepare(off);
    for (int it = 0; it < 10; ++it) {
        IterationStats sa = em_iteration(tree, cut, a, 1.0, on), sb = em_iteration(tree, cut, b, 1.0, off);
        ASSERT_EQ(sa.F, sb.F) << it;
        ASSERT_EQ(sa.pairs, sb.pairs) << it;
    }
    for (size_t s = 0; s < a.c.size(); ++s) {
        EXPECT_EQ(a.c[s].mean, b.c[s].mean) << s;
        EXPECT_EQ(a.c[s].weight, b.c[s].weight) << s;
        EXPECT_EQ(a.c[s].power, b.c[s].power) << s;
        for (int i = 0; i < 6; ++i) EXPECT_EQ(a.c[s].cov.data()[i], b.c[s].cov.data()[i]) << s;
        EXPECT_EQ(b.c[s].lobe, Lobe()) << s;
        EXPECT_EQ(b.c[s].direct_lobe, Lobe()) << s;
        EXPECT_EQ(b.c[s].direct, 0.0) << s;
    }
    EXPECT_GT(a.c[0].direct, 0.9);  // with lobes on, the sums were there to fit
}

TEST(Em, BoundNeverDecreasesOnAFixedCutAndStaysBelowTheLogLikelihood) {
    Truth t = three_clusters();
    auto p = sample(t, 3000, 3);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{8});
    auto cut = weight_cut(tree, 40);
    Mixture mix = start_mixture(t, 0.4);
    EmOptions opt = exact_options();
    mix.prepare(opt);
    double F_old = -INFINITY;
    for (int it = 0; it < 30; ++it) {
        double exact = exact_loglik(p, mix.c);
        double F0 = cut_bound(tree, cut, mix, opt);
        IterationStats st = em_iteration(tree, cut, mix, 1.0, opt);
        EXPECT_NEAR(st.F, F0, 1e-9 * std::fabs(F0));
        EXPECT_GE(st.F, F_old - 1e-9 * std::fabs(F_old)) << "iteration " << it;
        EXPECT_LE(st.F, exact + 1e-9 * std::fabs(exact)) << "iteration " << it;
        EXPECT_LT(st.F, exact - 1.0);  // 40 cells are a real constraint here
        F_old = st.F;
    }
    // Refining cannot lower the optimal bound, and the gain of each cell is exactly the
    // difference of the bounds with and without its split.
    double F = cut_bound(tree, cut, mix, opt);
    auto gains = refinement_gains(tree, cut, mix, opt);
    size_t checked = 0;
    for (size_t i = 0; i < cut.size() && checked < 5; ++i) {
        if (gains[i] < 0) continue;
        std::vector<int32_t> finer;
        for (size_t j = 0; j < cut.size(); ++j) {
            if (j != i) {
                finer.push_back(cut[j]);
                continue;
            }
            finer.push_back(cut[j] + 1);
            finer.push_back(tree.node(cut[j]).right);
        }
        double F2 = cut_bound(tree, finer, mix, opt);
        EXPECT_GE(gains[i], 0.0);
        EXPECT_NEAR(F2 - F, gains[i], 1e-7 * std::fabs(F));
        ++checked;
    }
    EXPECT_EQ(checked, 5u);
}

TEST(Em, CullingKeepsAValidBoundCloseToTheExactOne) {
    Truth t = three_clusters();
    auto p = sample(t, 4000, 4);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{4});
    auto cut = weight_cut(tree, 300);
    Mixture a = start_mixture(t, 0.2), b = a;
    EmOptions exact = exact_options(), culled = exact;
    culled.cull = true;
    a.prepare(exact);
    b.prepare(culled);
    for (int it = 0; it < 20; ++it) {
        double ll = exact_loglik(p, b.c);
        double Fb = em_iteration(tree, cut, b, 1.0, culled).F;
        em_iteration(tree, cut, a, 1.0, exact);
        EXPECT_LE(Fb, ll);
    }
    double Fa = cut_bound(tree, cut, a, exact), Fb = cut_bound(tree, cut, b, exact);
    EXPECT_NEAR(Fa / tree.root().s.W, Fb / tree.root().s.W, 1e-3);
    for (size_t s = 0; s < 3; ++s) EXPECT_LT(glm::length(a.c[s].mean - b.c[s].mean), 1e-2);
}

// The E-step's candidates of a cut cell are exactly the Gaussians whose influence boxes
// overlap the cell's bounds (every live one where none does), however the walker shares
// lists between the cells of a chunk: their count, summed, is what an iteration evaluates.
TEST(Em, CandidatesOfEachCellAreTheBoxesOverlappingIt) {
    Truth t = three_clusters();
    auto p = sample(t, 20000, 9);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{4});
    for (size_t target : {37, 700, 3000}) {
        auto cut = weight_cut(tree, target);
        Mixture mix;
        Rng rng(5, target);
        for (int s = 0; s < 80; ++s) {  // none near the cluster at (-1, 2, 1): isolated cells
            EmComponent g;
            g.mean = glm::dvec3(rng.uniform() * 4 - 0.5, rng.uniform() * 4 - 2, rng.uniform() * 2 - 1);
            g.cov = Sym3::identity(0.02 + 0.1 * rng.uniform());
            g.weight = 1.0 / 80;
            mix.c.push_back(g);
        }
        EmOptions opt = exact_options();
        opt.cull = true;
        opt.cull_nats = 1e9;  // every candidate kept: only the boxes cull
        mix.prepare(opt);
        size_t expected = 0, isolated = 0;
        for (int32_t c : cut) {
            const CellNode &n = tree.node(c);
            if (!(n.s.W > 0)) continue;
            size_t overlap = 0;
            for (uint32_t s : mix.live_ids) {
                const PaddedBox &b = mix.padded[s];
                bool ok = true;
                for (int a = 0; a < 3; ++a) ok = ok && b.lo[a] <= n.hi[a] && n.lo[a] <= b.hi[a];
                overlap += ok;
            }
            isolated += overlap == 0;
            expected += overlap ? overlap : mix.live_ids.size();
        }
        IterationStats st = em_iteration(tree, cut, mix, 1.0, opt);
        EXPECT_EQ(st.evaluated, expected) << "cut of " << cut.size();
        EXPECT_EQ(st.isolated, isolated) << "cut of " << cut.size();
        EXPECT_GT(isolated, 0u);
        EXPECT_LT(st.evaluated, cut.size() * mix.live_ids.size() / 2);  // the boxes do cull
    }
}

TEST(Em, PowerIsConservedPerChannelThroughReseeding) {
    Truth t = three_clusters();
    auto p = sample(t, 5000, 5);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{8});
    auto cut = weight_cut(tree, 400);
    Mixture mix = start_mixture(t, 0.1);
    EmComponent far;  // nothing near it: it dies and is re-seeded
    far.mean = {50, 50, 50};
    far.cov = Sym3::identity(0.01);
    far.weight = 0.1;
    mix.c.push_back(far);
    EmOptions opt;
    opt.cov_floor = 1e-8;
    mix.prepare(opt);
    const double inv_paths = 1.0 / 7000.0;
    glm::dvec3 total(0.0);
    for (const auto &x : p) total += glm::dvec3(x.phi);
    total *= inv_paths;
    size_t reseeded = 0;
    for (int it = 0; it < 10; ++it) {
        IterationStats st = em_iteration(tree, cut, mix, inv_paths, opt);
        reseeded += st.reseeded;
        glm::dvec3 sum(0.0);
        for (const auto &g : mix.c) sum += g.power;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c], total[c], 1e-12 * total[c]) << "iteration " << it;
    }
    EXPECT_GE(reseeded, 1u);
    EXPECT_EQ(mix.live(), 4u);
    for (const auto &g : mix.c) {
        EXPECT_TRUE(is_positive_definite(g.cov));
        EXPECT_TRUE(std::isfinite(g.weight) && g.weight > 0);
        EXPECT_LT(glm::length(g.mean), 10.0);
    }
    // Colour follows the photons: component 0's photons are blue-heavy (phi.z = 2).
    size_t s0 = 0;
    for (size_t s = 1; s < mix.c.size(); ++s)
        if (glm::length(mix.c[s].mean) < glm::length(mix.c[s0].mean)) s0 = s;
    EXPECT_GT(mix.c[s0].power.z, mix.c[s0].power.x);
}

TEST(Em, RegularisedCovariancesAreBoundedAndWritable) {
    Sym3 flat{1.0, 0.0, 0.0, 1.0, 0.0, 0.0};  // singular
    Sym3 r = regularise_covariance(flat, 1e-6, 1e6);
    Eigen3 e(r);
    EXPECT_NEAR(e.values[0], 1e-6, 1e-12);
    EXPECT_NEAR(e.values[2], 1.0, 1e-12);
    Sym3 fine{2.0, 0.3, 0.1, 1.0, 0.2, 3.0};
    Sym3 f2 = regularise_covariance(fine, 1e-6, 1e6);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(f2.data()[i], fine.data()[i]);  // untouched
    Sym3 thin = regularise_covariance(Sym3::outer(glm::normalize(glm::dvec3(1, 2, 3))) * 1e4, 0.0, 1e6);
    EXPECT_LE(Eigen3(thin).values[2] / Eigen3(thin).values[0], 1e6 * (1 + 1e-9));
    // Nearly singular in double, not positive definite once rounded to float: fixed up.
    glm::dvec3 a = glm::normalize(glm::dvec3(1, 1, 1));
    Sym3 nearly = Sym3::outer(a) * 1000.0 + Sym3::identity(1e-7);
    Sym3 w = writable_covariance(nearly);
    Sym3 f{float(w.xx), float(w.xy), float(w.xz), float(w.yy), float(w.yz), float(w.zz)};
    EXPECT_TRUE(is_positive_definite(f));
    EXPECT_NEAR(w.xx, nearly.xx, 1e-3 * nearly.xx);
}

// One component sees every photon with responsibility 1, so one MAP iteration lands exactly on
// the photons' and the pseudo-cell's moments blended by their weights (W and λW).
TEST(Em, TemporalPriorBlendsAOneComponentFitWithThePreviousFrame) {
    Truth t = three_clusters();
    auto p = sample(t, 2000, 11);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{8});
    auto cut = tree.leaf_ids();
    CellStats d = direct_stats(p.data(), p.size());
    const double inv_paths = 1.0 / 3000.0;
    TemporalPrior prior;
    prior.strength = 3;
    EmComponent prev;
    prev.mean = {1.0, -2.0, 0.5};
    prev.cov = Sym3{0.4, 0.1, 0.0, 0.3, -0.05, 0.2};
    prev.weight = 1;
    prev.power = {0.7, 0.2, 0.1};
    prior.c = {prev};
    EmOptions opt = exact_options();
    opt.prior = &prior;
    Mixture mix;
    mix.c = {prev};
    mix.prepare(opt);
    em_iteration(tree, cut, mix, inv_paths, opt);
    const double lam = prior.strength;
    glm::dvec3 mean = (d.m + lam * prev.mean) / (1 + lam);
    Sym3 cov = (d.cov() + Sym3::outer(d.m - mean) + (prev.cov + Sym3::outer(prev.mean - mean)) * lam) *
               (1.0 / (1 + lam));
    glm::dvec3 flux = (d.phi * inv_paths + lam * prev.power) / (1 + lam);
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(mix.c[0].mean[i], mean[i], 1e-9);
        EXPECT_NEAR(mix.c[0].power[i], flux[i], 1e-12);
    }
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(mix.c[0].cov.data()[i], cov.data()[i], 1e-9);
    EXPECT_NEAR(mix.c[0].weight, 1.0, 1e-12);
}

TEST(Em, TemporalPriorObjectiveNeverDecreasesAndAStrongPriorHoldsThePreviousFit) {
    Truth t = three_clusters();
    auto p = sample(t, 3000, 12);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{8});
    auto cut = weight_cut(tree, 60);
    EmOptions opt = exact_options();
    Mixture prev = start_mixture(t, 0.3);
    prev.prepare(opt);
    TemporalPrior prior;
    prior.c = prev.c;
    for (double lam : {0.0, 2.0, 1e6}) {
        prior.strength = lam;
        EmOptions o = opt;
        o.prior = &prior;
        Mixture with = prev, without = prev, faint = prev;
        TemporalPrior faint_prior = prior;
        faint_prior.strength = 1e-9;
        EmOptions of = opt;
        of.prior = &faint_prior;
        double F_old = -INFINITY;
        for (int it = 0; it < 25; ++it) {
            IterationStats st = em_iteration(tree, cut, with, 1.0, o);
            EXPECT_GE(st.F, F_old - 1e-9 * std::fabs(F_old)) << "strength " << lam << " iteration " << it;
            F_old = st.F;
            em_iteration(tree, cut, without, 1.0, opt);
            if (lam == 0) em_iteration(tree, cut, faint, 1.0, of);
        }
        for (size_t s = 0; s < prev.c.size(); ++s) {
            double moved = glm::length(with.c[s].mean - prev.c[s].mean);
            double free_moved = glm::length(without.c[s].mean - prev.c[s].mean);
            if (lam == 0) {
                EXPECT_EQ(moved, free_moved);  // no prior: the same arithmetic
                // ... and the MAP update is continuous at strength 0: a vanishing prior, which
                // does go through the pseudo-cells, lands where no prior does.
                for (int i = 0; i < 3; ++i)
                    EXPECT_NEAR(faint.c[s].mean[i], without.c[s].mean[i], 1e-6) << "component " << s;
                EXPECT_NEAR(faint.c[s].weight, without.c[s].weight, 1e-6) << "component " << s;
            } else if (lam == 2) {
                EXPECT_LT(moved, 0.8 * free_moved);
            } else {
                EXPECT_LT(moved, 1e-5);
            }
        }
    }
}

// The E-step's log-sum-exp must shift by the largest term: photons thousands of nats from every
// component (log N ~ -5000) still give responsibilities that sum to 1, a finite bound, and a
// component that moves onto them instead of dying. (Issue 19, bug 2.)
TEST(Em, PhotonsFarFromEveryComponentMoveItInsteadOfKillingIt) {
    std::mt19937_64 rng(21);
    std::normal_distribution<double> g(0.0, 0.01);
    std::vector<WeightedPoint> p(2000);
    for (auto &x : p) {
        x.pos = glm::vec3(float(10 + g(rng)), float(g(rng)), float(g(rng)));
        x.w = 1;
        x.phi = glm::vec3(1.f);
    }
    CellStats d = direct_stats(p.data(), p.size());
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{8});
    auto cut = tree.leaf_ids();
    for (bool cull : {false, true}) {
        SCOPED_TRACE(cull ? "culled" : "exact");
        EmOptions opt = exact_options();
        opt.cull = cull;
        Mixture mix;
        EmComponent c;
        c.cov = Sym3::identity(0.01);
        c.weight = 1;
        mix.c = {c};
        mix.prepare(opt);
        IterationStats st = em_iteration(tree, cut, mix, 1.0, opt);
        EXPECT_TRUE(std::isfinite(st.F)) << st.F;
        ASSERT_TRUE(mix.c[0].alive);
        EXPECT_EQ(st.dead, 0u);
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(mix.c[0].mean[i], d.m[i], 1e-6);
        EXPECT_NEAR(mix.c[0].mean.x, 10.0, 1e-3);
        EXPECT_NEAR(mix.c[0].weight, 1.0, 1e-12);
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(mix.c[0].power[i], 2000.0, 1e-6);
    }
}

// π is a distribution whatever the prior: the M-step divides the responsibilities by the
// total weight the E-step shared out, photons and pseudo-cells together. (A second check of
// the M-step's normalisation, besides TemporalPriorBlends.)
TEST(Em, WeightsSumToOneWithAndWithoutATemporalPrior) {
    Truth t = three_clusters();
    auto p = sample(t, 3000, 13);
    CellTree tree;
    tree.build(std::vector<WeightedPoint>(p), CellTreeOptions{8});
    auto cut = weight_cut(tree, 60);
    EmOptions opt = exact_options();
    Mixture prev = start_mixture(t, 0.3);
    prev.c[0].weight = 0.6, prev.c[1].weight = 0.3, prev.c[2].weight = 0.1;
    prev.prepare(opt);
    for (double lam : {0.0, 0.5, 2.0, 50.0}) {
        TemporalPrior prior;
        prior.strength = lam;
        prior.c = prev.c;
        EmOptions o = opt;
        o.prior = &prior;
        Mixture m = prev;
        for (int it = 0; it < 4; ++it) {
            em_iteration(tree, cut, m, 1.0, o);
            double sum = 0, sum_g = 0;
            for (const auto &c : m.c) sum += c.alive ? c.weight : 0.0;
            for (const auto &g : m.to_gaussians()) sum_g += g.weight;
            EXPECT_NEAR(sum, 1.0, 1e-12) << "strength " << lam << " iteration " << it;
            EXPECT_NEAR(sum_g, 1.0, 1e-12) << "strength " << lam << " iteration " << it;
        }
    }
}

}  // namespace
}  // namespace vp

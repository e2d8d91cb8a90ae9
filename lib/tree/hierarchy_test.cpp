#include "tree/hierarchy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <tbb/global_control.h>

#include "tree/integrals.h"
#include "io/stream.h"
#include "util/test_draws.h"

using namespace vp;

namespace {
Gaussian random_gaussian(std::mt19937_64 &rng, double spread = 1.0) {
    std::uniform_real_distribution<double> u(-1, 1), pos(0.05, 1);
    Gaussian g;
    g.mean = draw_vec3([&] { return u(rng); }) * spread;
    dmat3 a = draw_dmat3([&] { return u(rng); });
    g.cov = Sym3::from_mat(a * glm::transpose(a)) * 0.01 + Sym3::identity(1e-4);
    g.power = {pos(rng), pos(rng), pos(rng)};
    g.weight = pos(rng);
    return g;
}

Gmm random_gmm(size_t k, uint64_t seed) {
    std::mt19937_64 rng(seed);
    Gmm m;
    for (size_t i = 0; i < k; ++i) m.components.push_back(random_gaussian(rng, 3.0));
    return m;
}

void expect_sym_near(const Sym3 &a, const Sym3 &b, double tol) {
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(a.data()[i], b.data()[i], tol) << "entry " << i;
}
}  // namespace

TEST(Hierarchy, SymmetricKlIsTheSumOfBothDirectionsAndZeroOnItself) {
    std::mt19937_64 rng(5);
    for (int i = 0; i < 50; ++i) {
        Gaussian a = random_gaussian(rng), b = random_gaussian(rng);
        EXPECT_NEAR(symmetric_kl(a, b), kl_divergence(a, b) + kl_divergence(b, a),
                    1e-9 * (1 + symmetric_kl(a, b)));
        EXPECT_NEAR(symmetric_kl(a, a), 0.0, 1e-9);
        EXPECT_GT(kl_divergence(a, b), 0.0);
        EXPECT_NEAR(symmetric_kl(a, b), symmetric_kl(b, a), 1e-9 * symmetric_kl(a, b));
    }
    // One-sided KL of two 1D-like isotropic Gaussians: 1.5 (s0/s1 - 1 - ln(s0/s1)) + |d|^2/(2 s1).
    Gaussian a, b;
    a.cov = Sym3::identity(2.0);
    b.cov = Sym3::identity(0.5);
    b.mean = glm::dvec3(1, 0, 0);
    EXPECT_NEAR(kl_divergence(a, b), 1.5 * (4 - 1 - std::log(4.0)) + 1.0, 1e-12);
}

TEST(Hierarchy, MergePreservesPowerAndTwoMoments) {
    std::mt19937_64 rng(6);
    Gaussian a = random_gaussian(rng), b = random_gaussian(rng);
    Gaussian m = merge_gaussians(a, b);
    double wa = a.weight, wb = b.weight;
    EXPECT_NEAR(m.power.x, a.power.x + b.power.x, 1e-15);
    EXPECT_NEAR(m.weight, a.weight + b.weight, 1e-15);
    glm::dvec3 mean = (wa * a.mean + wb * b.mean) / (wa + wb);
    EXPECT_NEAR(glm::length(m.mean - mean), 0.0, 1e-14);
    // E[x xᵀ] of the mixture.
    Sym3 second = ((a.cov + Sym3::outer(a.mean)) * wa + (b.cov + Sym3::outer(b.mean)) * wb) * (1 / (wa + wb));
    expect_sym_near(m.cov + Sym3::outer(m.mean), second, 1e-13);
}

TEST(Hierarchy, EveryNodePreservesPowerAndMomentsOfItsLeaves) {
    Gmm gmm = random_gmm(700, 7);
    HierarchyStats st;
    GmmTree t = build_hierarchy(gmm, HierarchyOptions(), &st);
    ASSERT_EQ(t.leaf_count, 700u);
    ASSERT_EQ(t.nodes.size(), 1399u);
    check_tree_structure(t, "tree");
    for (size_t i = 0; i < 700; ++i) EXPECT_EQ(t.nodes[i].g.mean, gmm.components[i].mean);
    // Accumulate the leaves' power, weight, first and second moments bottom-up directly.
    struct Acc {
        glm::dvec3 power{0.0};
        double w = 0, em = 0;
        glm::dvec3 m1{0.0};
        Sym3 m2;
    };
    std::vector<Acc> acc(t.nodes.size());
    for (size_t i = 0; i < t.nodes.size(); ++i) {
        const TreeNode &n = t.nodes[i];
        if (n.is_leaf()) {
            const Gaussian &g = n.g;
            double w = g.weight;
            acc[i] = {g.power, w, g.weight, w * g.mean, (g.cov + Sym3::outer(g.mean)) * w};
        } else {
            const Acc &l = acc[n.left], &r = acc[n.right];
            acc[i] = {l.power + r.power, l.w + r.w, l.em + r.em, l.m1 + r.m1, l.m2 + r.m2};
        }
        const Acc &a = acc[i];
        const Gaussian &g = n.g;
        EXPECT_NEAR(glm::length(g.power - a.power), 0.0, 1e-10 * glm::length(a.power)) << i;
        EXPECT_NEAR(g.weight, a.em, 1e-10 * a.em) << i;
        EXPECT_NEAR(glm::length(g.mean - a.m1 / a.w), 0.0, 1e-10) << i;
        expect_sym_near(g.cov + Sym3::outer(g.mean), a.m2 * (1 / a.w), 1e-9);
    }
    // Power of the root is the total power.
    glm::dvec3 total(0.0);
    for (const auto &g : gmm.components) total += g.power;
    EXPECT_NEAR(glm::length(t.nodes.back().g.power - total), 0.0, 1e-9 * glm::length(total));
    // Rounds roughly halve the level: depth stays logarithmic.
    EXPECT_LE(st.depth, 3 * 10u);
    EXPECT_LE(st.rounds + 1, st.depth + 1);
}

TEST(Hierarchy, LobesMergeByTheirMeanResultantVectors) {
    Gmm gmm = random_gmm(300, 8);
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> u(-1, 1);
    for (auto &g : gmm.components) {
        g.lobe = {glm::normalize(draw_vec3([&] { return u(rng); }) + glm::dvec3(0, 0, 1.5)),
                  40 * (u(rng) + 1), 0.5 * (u(rng) + 1)};
        const double dy = u(rng), dx = u(rng);  // g++'s order as arguments (util/test_draws.h)
        g.direct_lobe = {glm::normalize(glm::dvec3(dx, dy, 3)), 1e4, 1};
        g.direct = 0.5 * (u(rng) + 1);
    }
    GmmTree t = build_hierarchy(gmm, HierarchyOptions());
    // Each node's resultant alpha A(kappa) mu is the EM-weighted mean of its leaves' (exactly:
    // the lobe keeps the first moment), and its second moment along mu that of its children's
    // lobes (where it is not clamped to a plain vMF; axial symmetry drops the rest of it).
    // The direct photons' lobe and fraction likewise, weighted by the direct weight, and the
    // scattered lobe by the rest.
    std::vector<glm::dvec3> sum(t.nodes.size()), sum0(t.nodes.size());
    std::vector<double> w(t.nodes.size()), w0(t.nodes.size());
    for (size_t i = 0; i < t.nodes.size(); ++i) {
        const TreeNode &n = t.nodes[i];
        if (n.is_leaf()) {
            w[i] = n.g.weight;
            w0[i] = w[i] * n.g.direct;
            sum[i] = lobe_resultant(n.g.lobe) * (w[i] - w0[i]);
            sum0[i] = lobe_resultant(n.g.direct_lobe) * w0[i];
        } else {
            w[i] = w[n.left] + w[n.right];
            w0[i] = w0[n.left] + w0[n.right];
            sum[i] = sum[n.left] + sum[n.right];
            sum0[i] = sum0[n.left] + sum0[n.right];
            const Sym3 m2 = (lobe_second_moment(t.nodes[n.left].g.lobe) * (w[n.left] - w0[n.left]) +
                             lobe_second_moment(t.nodes[n.right].g.lobe) * (w[n.right] - w0[n.right])) *
                            (1 / (w[i] - w0[i]));
            if (n.g.lobe.alpha < 1) {
                EXPECT_NEAR(lobe_second_moment(n.g.lobe).quad(n.g.lobe.mu), m2.quad(n.g.lobe.mu), 1e-9) << i;
            }
        }
        EXPECT_NEAR(glm::length(lobe_resultant(n.g.lobe) - sum[i] / (w[i] - w0[i])), 0.0, 1e-9) << i;
        EXPECT_NEAR(n.g.direct, w0[i] / w[i], 1e-12) << i;
        EXPECT_NEAR(glm::length(lobe_resultant(n.g.direct_lobe) - sum0[i] / w0[i]), 0.0, 1e-9) << i;
    }
    // Mixed directions spread the lobe: the root is wider than the average leaf.
    EXPECT_LT(t.nodes.back().g.lobe.kappa, 10.0);
    // Two opposite lobes of equal weight leave no preferred direction.
    Gaussian a = gmm.components[0], b = a;
    b.lobe.mu = -a.lobe.mu;
    EXPECT_NEAR(merge_gaussians(a, b).lobe.kappa, 0.0, 1e-9);
    EXPECT_NEAR(merge_gaussians(a, a).lobe.kappa, a.lobe.kappa, 1e-6 * a.lobe.kappa);
    EXPECT_NEAR(merge_gaussians(a, a).lobe.alpha, a.lobe.alpha, 1e-6);
}

TEST(Hierarchy, PairsNearbySimilarGaussiansFirst) {
    // Two tight clusters far apart: the first merges stay inside a cluster.
    Gmm gmm;
    std::mt19937_64 rng(8);
    std::normal_distribution<double> n(0, 0.01);
    for (int c = 0; c < 2; ++c)
        for (int i = 0; i < 8; ++i) {
            Gaussian g;
            g.mean = glm::dvec3(c * 10, 0, 0) + draw_vec3([&] { return n(rng); });
            g.cov = Sym3::identity(1e-4);
            g.power = glm::dvec3(1.0);
            g.weight = 1;
            gmm.components.push_back(g);
        }
    GmmTree t = build_hierarchy(gmm, HierarchyOptions());
    const TreeNode &root = t.nodes.back();
    // Each child of the root holds one whole cluster.
    for (uint32_t c : {root.left, root.right}) EXPECT_NEAR(t.nodes[c].g.power.x, 8.0, 1e-12);
}

TEST(Hierarchy, BoxesAreConservativeForTheRadianceThreshold) {
    Gmm gmm = random_gmm(200, 9);
    HierarchyOptions opt;
    opt.eps_radiance = 1e-3;
    opt.max_sigmas = 1e9;  // no clamp: the guarantee must hold exactly
    GmmTree t = build_hierarchy(gmm, opt);
    std::mt19937_64 rng(10);
    std::uniform_real_distribution<double> u(-1, 1);
    int missed = 0;
    for (int r = 0; r < 4000; ++r) {
        glm::dvec3 o = draw_vec3([&] { return u(rng); }) * 6.0;
        glm::dvec3 d = glm::normalize(draw_vec3([&] { return u(rng); }));
        for (size_t i = 0; i < t.nodes.size(); i += 7) {
            const TreeNode &n = t.nodes[i];
            // A full line that misses the box (both directions).
            bool hit = true;
            double tn = -1e30, tf = 1e30;
            for (int a = 0; a < 3; ++a) {
                double ta = (n.box_min[a] - o[a]) / d[a], tb = (n.box_max[a] - o[a]) / d[a];
                tn = std::max(tn, std::min(ta, tb));
                tf = std::min(tf, std::max(ta, tb));
            }
            hit = tn <= tf;
            if (hit) continue;
            ++missed;
            RayGaussian g;
            ASSERT_TRUE(g.prepare(n.g.mean, n.g.cov));
            RayQuadratic q = ray_quadratic(g, o - 1e3 * d, d);
            double line = segment_integral(g, q, 0.0, 0.0, 2e3);
            double pmax = std::max(n.g.power.x, std::max(n.g.power.y, n.g.power.z));
            EXPECT_LT(pmax * line / (4 * M_PI), 1e-3) << "node " << i;
        }
    }
    EXPECT_GT(missed, 1000);
    // Every leaf box holds at least the 2-sigma ellipsoid's box.
    for (size_t i = 0; i < t.leaf_count; ++i) {
        const TreeNode &n = t.nodes[i];
        EXPECT_LE(n.box_min.x, n.g.mean.x - 2 * std::sqrt(n.g.cov.xx));
        EXPECT_GE(n.box_max.z, n.g.mean.z + 2 * std::sqrt(n.g.cov.zz));
    }
}

TEST(Hierarchy, DeterministicAcrossThreadCountsAndFileRoundTrip) {
    Gmm gmm = random_gmm(3000, 11);
    GmmTree a, b;
    {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        a = build_hierarchy(gmm, HierarchyOptions());
    }
    b = build_hierarchy(gmm, HierarchyOptions());
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (size_t i = 0; i < a.nodes.size(); ++i) {
        EXPECT_EQ(a.nodes[i].left, b.nodes[i].left);
        EXPECT_EQ(a.nodes[i].g.mean, b.nodes[i].g.mean);
        EXPECT_EQ(a.nodes[i].box_max, b.nodes[i].box_max);
    }
    std::string path = testing::TempDir() + "/hier.gmmt";
    write_gmm_tree(path, a, true);
    GmmTree r = read_gmm_tree(path);
    std::remove(path.c_str());
    // Every field of every node comes back: links exactly, boxes exactly (float in memory
    // too), the Gaussians to the precision of the file's numbers.
    ASSERT_EQ(r.nodes.size(), a.nodes.size());
    EXPECT_EQ(r.leaf_count, a.leaf_count);
    auto near = [](double x, double y) {
        return std::fabs(x - y) <= 1e-6 * std::max(std::fabs(y), 1e-30) + 1e-30;
    };
    for (size_t i = 0; i < a.nodes.size(); ++i) {
        SCOPED_TRACE(i);
        const TreeNode &x = r.nodes[i], &y = a.nodes[i];
        EXPECT_EQ(x.left, y.left);
        EXPECT_EQ(x.right, y.right);
        EXPECT_EQ(x.parent, y.parent);
        EXPECT_EQ(x.box_min, y.box_min);
        EXPECT_EQ(x.box_max, y.box_max);
        for (int c = 0; c < 3; ++c) {
            EXPECT_PRED2(near, x.g.mean[c], y.g.mean[c]);
            EXPECT_PRED2(near, x.g.power[c], y.g.power[c]);
        }
        for (int c = 0; c < 6; ++c) EXPECT_PRED2(near, x.g.cov.data()[c], y.g.cov.data()[c]);
        EXPECT_PRED2(near, x.g.weight, y.g.weight);
    }
}

TEST(Hierarchy, ZeroEmWeightsFallBackToPower) {
    std::mt19937_64 rng(14);
    Gaussian a = random_gaussian(rng), b = random_gaussian(rng);
    a.weight = b.weight = 0;
    Gaussian m = merge_gaussians(a, b);
    double wa = (a.power.x + a.power.y + a.power.z) / 3, wb = (b.power.x + b.power.y + b.power.z) / 3;
    EXPECT_NEAR(glm::length(m.mean - (wa * a.mean + wb * b.mean) / (wa + wb)), 0.0, 1e-14);
    EXPECT_EQ(m.weight, 0.0);
}

TEST(Hierarchy, SingleComponentAndErrors) {
    Gmm one = random_gmm(1, 12);
    GmmTree t = build_hierarchy(one, HierarchyOptions());
    EXPECT_EQ(t.nodes.size(), 1u);
    check_tree_structure(t, "one");
    EXPECT_TRUE(build_hierarchy(Gmm(), HierarchyOptions()).nodes.empty());
    Gmm bad = random_gmm(3, 13);
    bad.components[1].cov = Sym3{1, 2, 0, 1, 0, 1};
    EXPECT_THROW(build_hierarchy(bad, HierarchyOptions()), Error);
}

// Issue 13, item 3: the kd-tree's float squared distances overflow for a mean at 3e19, no pair
// was found and the loop never ended ("6/7 merges" forever). The callback stops a stuck build.
TEST(Hierarchy, FarAwayMeansStillMergeIntoOneRoot) {
    Gmm m = random_gmm(6, 11);
    Gaussian far = m.components[0];
    far.mean = glm::dvec3(3e19, 0, 0);
    m.components.push_back(far);
    uint64_t last = 0, stuck = 0;
    auto progress = [&](uint64_t done, uint64_t) {
        stuck = done == last ? stuck + 1 : 0;
        last = done;
        if (stuck > 100) throw std::runtime_error("no merge in 100 rounds");
    };
    GmmTree t = build_hierarchy(m, HierarchyOptions(), nullptr, progress);
    ASSERT_EQ(t.nodes.size(), 13u);
    glm::dvec3 total(0.0);
    for (const auto &g : m.components) total += g.power;
    EXPECT_NEAR(t.nodes.back().g.power.x, total.x, 1e-12);
    EXPECT_EQ(t.nodes.back().parent, kNoNode);
}

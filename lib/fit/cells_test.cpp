#include "fit/cells.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

namespace vp {
namespace {

std::vector<WeightedPoint> random_points(size_t n, uint64_t seed, double offset = 0) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.1, 2.0);
    std::mt19937_64 dir_rng(seed + 7);  // directions apart: the positions stay those of the seed
    std::vector<WeightedPoint> p(n);
    for (auto &x : p) {
        x.pos = glm::vec3(float(offset + g(rng)), float(offset + 0.5 * g(rng)), float(offset + 2 * g(rng)));
        x.phi = glm::vec3(float(u(rng)), float(u(rng)), float(u(rng)));
        x.w = (x.phi.x + x.phi.y + x.phi.z) / 3.f;
        x.dir = glm::normalize(glm::vec3(float(g(dir_rng)), float(g(dir_rng)), float(g(dir_rng) + 1)));
        x.direct = dir_rng() % 3 == 0;
    }
    return p;
}

// Relative comparison with a floor so values near zero are compared absolutely.
void expect_close(double a, double b, double rel, double scale, const char *what) {
    EXPECT_NEAR(a, b, rel * std::max(std::fabs(b), scale)) << what;
}

void expect_stats_equal(const CellStats &a, const CellStats &b, double rel, double len2) {
    expect_close(a.W, b.W, rel, b.W, "W");
    expect_close(a.Q, b.Q, rel, b.Q, "Q");
    EXPECT_EQ(a.n, b.n);
    for (int i = 0; i < 3; ++i) {
        expect_close(a.m[i], b.m[i], rel, std::sqrt(len2), "m");
        expect_close(a.phi[i], b.phi[i], rel, b.W, "phi");
    }
    for (int i = 0; i < 6; ++i) expect_close(a.M2.data()[i], b.M2.data()[i], rel, len2 * b.W, "M2");
}

// The direction sums, over all photons and over the direct ones.
void expect_directions_equal(const DirectionSums &a, const DirectionSums &b, double rel, double W) {
    expect_close(a.W0, b.W0, rel, W, "W0");
    for (int i = 0; i < 3; ++i) {
        expect_close(a.D[i], b.D[i], rel, W, "D");
        expect_close(a.D0[i], b.D0[i], rel, W, "D0");
    }
    for (int i = 0; i < 6; ++i) {
        expect_close(a.DD.data()[i], b.DD.data()[i], rel, W, "DD");
        expect_close(a.DD0.data()[i], b.DD0.data()[i], rel, W, "DD0");
    }
}

TEST(CellStats, WelfordAndChanEqualTwoPassSums) {
    auto p = random_points(1000, 1, 1000.0);  // far from the origin: centred sums matter
    CellStats direct = direct_stats(p.data(), p.size());
    CellStats welford;
    DirectionSums one_by_one;
    for (const auto &x : p) {
        welford.add(glm::dvec3(x.pos), x.w, glm::dvec3(x.phi));
        one_by_one.add(glm::dvec3(x.dir), x.w, x.direct);
    }
    CellStats a = direct_stats(p.data(), 300), b = direct_stats(p.data() + 300, 700);
    CellStats chan = CellStats::merged(a, b);
    expect_stats_equal(welford, direct, 1e-10, 1.0);
    expect_stats_equal(chan, direct, 1e-10, 1.0);
    DirectionSums halves = direction_sums(p.data(), 300);
    halves += direction_sums(p.data() + 300, 700);
    expect_directions_equal(one_by_one, direction_sums(p.data(), p.size()), 1e-10, direct.W);
    expect_directions_equal(halves, direction_sums(p.data(), p.size()), 1e-10, direct.W);
    // Independent check of the direct sums themselves (long double, raw formula).
    long double W = 0, sx = 0, Q = 0;
    for (const auto &x : p) {
        W += x.w;
        Q += (long double)x.w * x.w;
        sx += (long double)x.w * x.pos.x;
    }
    EXPECT_NEAR(direct.m.x, double(sx / W), 1e-9);
    // n_eff from the raw sums Σw and Σw², for the three ways of accumulating them.
    for (const CellStats *s : {&direct, &welford, &chan}) {
        EXPECT_NEAR(s->W, double(W), 1e-12 * double(W));
        EXPECT_NEAR(s->Q, double(Q), 1e-12 * double(Q));
        EXPECT_NEAR(s->n_eff(), double(W * W / Q), 1e-10 * double(W * W / Q));
    }
    // Equal weights: n_eff is the count; one heavy point among light ones pulls it towards 1.
    std::vector<WeightedPoint> eq(10), heavy(10);
    for (size_t i = 0; i < 10; ++i) {
        eq[i] = heavy[i] = {glm::vec3(float(i), 0.f, 0.f), 2.f, glm::vec3(1.f)};
        heavy[i].w = i == 0 ? 1000.f : 1e-3f;
    }
    EXPECT_NEAR(direct_stats(eq.data(), eq.size()).n_eff(), 10.0, 1e-12);
    EXPECT_NEAR(direct_stats(heavy.data(), heavy.size()).n_eff(), 1.0, 1e-4);
    EXPECT_EQ(CellStats().n_eff(), 0.0);
}

// Direct statistics of the points whose descent passes through each node, computed from the
// split planes alone.
std::vector<CellStats> stats_by_descent(const CellTree &t, const std::vector<WeightedPoint> &pts,
                                        std::vector<glm::vec3> &lo, std::vector<glm::vec3> &hi,
                                        std::vector<DirectionSums> *dirs = nullptr) {
    size_t n = t.nodes().size();
    std::vector<std::vector<WeightedPoint>> members(n);
    for (const auto &p : pts) {
        if (!(p.w > 0)) continue;
        int32_t i = 0;
        while (true) {
            members[size_t(i)].push_back(p);
            const CellNode &c = t.node(i);
            if (c.leaf()) break;
            i = p.pos[c.axis] < c.split ? i + 1 : c.right;
        }
    }
    std::vector<CellStats> s(n);
    lo.assign(n, glm::vec3(INFINITY));
    hi.assign(n, glm::vec3(-INFINITY));
    if (dirs) dirs->resize(n);
    for (size_t i = 0; i < n; ++i) {
        s[i] = direct_stats(members[i].data(), members[i].size());
        if (dirs) (*dirs)[i] = direction_sums(members[i].data(), members[i].size());
        for (const auto &p : members[i]) {
            lo[i] = glm::min(lo[i], p.pos);
            hi[i] = glm::max(hi[i], p.pos);
        }
    }
    return s;
}

TEST(CellTree, StatisticsEqualDirectSumsAfterInserts) {
    auto first = random_points(2000, 2), later1 = random_points(1500, 3), later2 = random_points(1700, 4);
    later2[5].w = 0;  // skipped like at build time
    later2[5].phi = glm::vec3(0.f);
    CellTree t;
    t.build(std::vector<WeightedPoint>(first), CellTreeOptions{8});
    t.insert(later1);
    t.insert(later2.data(), later2.size(), false);
    t.refresh();
    std::vector<WeightedPoint> all = first;
    all.insert(all.end(), later1.begin(), later1.end());
    all.insert(all.end(), later2.begin(), later2.end());
    std::vector<glm::vec3> lo, hi;
    std::vector<DirectionSums> dirs;
    auto want = stats_by_descent(t, all, lo, hi, &dirs);
    ASSERT_EQ(want.size(), t.nodes().size());
    ASSERT_TRUE(t.has_directions());
    EXPECT_EQ(t.root().s.n, all.size() - 1);
    for (size_t i = 0; i < want.size(); ++i) {
        SCOPED_TRACE(i);
        expect_stats_equal(t.node(int32_t(i)).s, want[i], 1e-9, 1.0);
        // The build's leaves take their direction sums from the points in leaf order.
        expect_directions_equal(t.directions(int32_t(i)), dirs[i], 1e-9, want[i].W);
        EXPECT_EQ(t.node(int32_t(i)).lo, lo[i]);
        EXPECT_EQ(t.node(int32_t(i)).hi, hi[i]);
    }
}

TEST(CellTree, LeavesHoldAtMostLeafPhotonsAndPartitionThePoints) {
    auto p = random_points(5000, 5);
    CellTree t;
    t.build(std::vector<WeightedPoint>(p), CellTreeOptions{6});
    uint64_t n = 0;
    size_t leaves = 0;
    for (const auto &c : t.nodes()) {
        if (!c.leaf()) continue;
        EXPECT_LE(c.s.n, 6u);
        EXPECT_GE(c.s.n, 1u);
        n += c.s.n;
        ++leaves;
    }
    EXPECT_EQ(n, 5000u);
    EXPECT_EQ(leaves, t.leaves());
    // Preorder: each inner node's left child follows it and its right child comes later.
    for (int32_t i = 0; i < int32_t(t.nodes().size()); ++i)
        if (!t.node(i).leaf()) {
            EXPECT_EQ(t.node(i + 1).parent, i);
            EXPECT_EQ(t.node(t.node(i).right).parent, i);
            EXPECT_GT(t.node(i).right, i + 1);
        }
}

// The leaf rule is "at most leaf_photons": a node with exactly leaf_photons photons is a leaf, so
// every inner node holds more. 2^k photons with median splits meet the boundary exactly.
// (Issue 19, bug 3: `n < leaf_photons` splits those nodes and the upper bound alone passes.)
TEST(CellTree, InnerNodesHoldMoreThanLeafPhotons) {
    for (uint32_t leaf : {1u, 4u, 6u, 8u})
        for (size_t n : {size_t(64), size_t(1000), size_t(4096)}) {
            SCOPED_TRACE(testing::Message() << "leaf " << leaf << " n " << n);
            auto p = random_points(n, 7);
            CellTree t;
            t.build(std::vector<WeightedPoint>(p), CellTreeOptions{leaf});
            size_t exact = 0;
            for (const auto &c : t.nodes()) {
                if (c.leaf()) {
                    EXPECT_LE(c.s.n, leaf);
                    exact += c.s.n == leaf;
                } else {
                    EXPECT_GT(c.s.n, leaf);
                }
            }
            // Powers of two halve down to exactly the leaf size when it is a power of two.
            if ((n & (n - 1)) == 0 && (leaf & (leaf - 1)) == 0) {
                EXPECT_EQ(exact, t.leaves());
                EXPECT_EQ(t.leaves(), n / leaf);
            }
        }
}

TEST(CellTree, ParallelBuildEqualsSerialBuild) {
    auto p = random_points(300000, 8);  // above the size where subtrees go to parallel tasks
    CellTree a, b;
    {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        a.build(std::vector<WeightedPoint>(p), CellTreeOptions{4});
    }
    {
        tbb::global_control many(tbb::global_control::max_allowed_parallelism, 4);
        b.build(std::vector<WeightedPoint>(p), CellTreeOptions{4});
    }
    ASSERT_EQ(a.nodes().size(), b.nodes().size());
    EXPECT_EQ(a.leaves(), b.leaves());
    for (size_t i = 0; i < a.nodes().size(); ++i) {
        const CellNode &x = a.nodes()[i], &y = b.nodes()[i];
        ASSERT_EQ(x.right, y.right) << i;
        ASSERT_EQ(x.parent, y.parent) << i;
        ASSERT_EQ(x.split, y.split) << i;
        ASSERT_EQ(x.s.W, y.s.W) << i;
        ASSERT_EQ(x.s.M2.xy, y.s.M2.xy) << i;
        ASSERT_EQ(a.directions(int32_t(i)).DD0.xz, b.directions(int32_t(i)).DD0.xz) << i;
    }
    // Without directions the positions' tree is the same, and smaller.
    CellTree c;
    c.build(std::vector<WeightedPoint>(p), CellTreeOptions{4, false});
    EXPECT_FALSE(c.has_directions());
    ASSERT_EQ(c.nodes().size(), a.nodes().size());
    for (size_t i = 0; i < a.nodes().size(); ++i) ASSERT_EQ(c.nodes()[i].s.M2.xy, a.nodes()[i].s.M2.xy) << i;
    EXPECT_LT(c.bytes(), a.bytes() / 2 + a.bytes() / 8);
    // And the structure is right: parents and children agree, leaves hold every point.
    uint64_t n = 0;
    for (int32_t i = 0; i < int32_t(b.nodes().size()); ++i) {
        const CellNode &c = b.node(i);
        if (c.leaf()) {
            n += c.s.n;
            continue;
        }
        ASSERT_EQ(b.node(i + 1).parent, i);
        ASSERT_EQ(b.node(c.right).parent, i);
        ASSERT_EQ(c.s.n, b.node(i + 1).s.n + b.node(c.right).s.n);
    }
    EXPECT_EQ(n, 300000u);
}

// Two beams through one blob: by position alone a leaf holds both; with direction splits below
// 64 photons every leaf holds one beam, a photon binned later finds its beam's leaf, and
// without lobes (no directions kept) the option changes nothing.
TEST(CellTree, DirectionSplitsSeparateDirectionsBelowTheirSize) {
    std::mt19937 rng(4);
    std::normal_distribution<float> n(0.f, 0.3f);
    std::vector<WeightedPoint> pts(4096);
    for (size_t i = 0; i < pts.size(); ++i) {
        const float x = n(rng), y = n(rng), z = n(rng);
        pts[i].pos = {x, y, z};
        pts[i].w = 1.f;
        pts[i].dir = i % 2 ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    }
    auto mixed_leaves = [&](const CellTree &t) {
        size_t mixed = 0;
        for (size_t k = 0; k < t.nodes().size(); ++k) {
            const CellNode &c = t.node(int32_t(k));
            if (!c.leaf()) continue;
            const glm::dvec3 D = t.directions(int32_t(k)).D;
            mixed += std::fabs(D.x) > 0 && std::fabs(D.y) > 0;
        }
        return mixed;
    };
    CellTreeOptions plain{4}, split{4};
    split.direction_split_photons = 64;
    CellTree a, b;
    a.build(std::vector<WeightedPoint>(pts), plain);
    b.build(std::vector<WeightedPoint>(pts), split);
    EXPECT_GT(mixed_leaves(a), a.leaves() / 2);
    EXPECT_EQ(mixed_leaves(b), 0u);
    WeightedPoint q = pts[1];  // travelling along x
    const int32_t leaf = b.leaf_of(q);
    EXPECT_GT(b.directions(leaf).D.x, 0);
    EXPECT_EQ(b.directions(leaf).D.y, 0);
    CellTreeOptions off = split;
    off.directions = false;
    CellTree c, d;
    plain.directions = false;
    c.build(std::vector<WeightedPoint>(pts), plain);
    d.build(std::vector<WeightedPoint>(pts), off);
    ASSERT_EQ(c.nodes().size(), d.nodes().size());
    for (size_t k = 0; k < c.nodes().size(); ++k) EXPECT_LT(d.node(int32_t(k)).axis, 3) << k;
}

TEST(CellTree, DegenerateInputs) {
    // Identical photons: one leaf, zero scatter.
    std::vector<WeightedPoint> same(100, WeightedPoint{glm::vec3(1, 2, 3), 1.f, glm::vec3(1.f)});
    CellTree a;
    a.build(std::move(same));
    EXPECT_EQ(a.nodes().size(), 1u);
    EXPECT_EQ(a.root().s.n, 100u);
    EXPECT_EQ(a.root().s.M2.trace(), 0.0);
    // Coplanar photons: splits only in x and y, z scatter stays exactly 0.
    auto p = random_points(1000, 6);
    for (auto &x : p) x.pos.z = 0.5f;
    CellTree b;
    b.build(std::move(p), CellTreeOptions{4});
    for (const auto &c : b.nodes()) {
        EXPECT_EQ(c.s.M2.zz, 0.0);
        if (!c.leaf()) {
            EXPECT_NE(c.axis, 2);
        }
    }
    // Many ties on the split axis still give non-empty children.
    std::vector<WeightedPoint> ties;
    for (int i = 0; i < 200; ++i)
        ties.push_back({glm::vec3(i < 150 ? 0.f : float(i), 0.f, 0.f), 1.f, glm::vec3(1.f)});
    CellTree c;
    c.build(std::move(ties), CellTreeOptions{4});
    for (const auto &n : c.nodes()) EXPECT_GE(n.s.n, 1u);
    EXPECT_EQ(c.root().s.n, 200u);
    // Zero-weight photons are skipped; none at all leaves an empty tree.
    CellTree d;
    d.build(std::vector<WeightedPoint>(3, WeightedPoint{glm::vec3(0.f), 0.f, glm::vec3(0.f)}));
    EXPECT_TRUE(d.empty());
    d.insert(random_points(10, 7));  // inserting into an empty tree is a no-op, not a crash
    EXPECT_TRUE(d.empty());
}

}  // namespace
}  // namespace vp

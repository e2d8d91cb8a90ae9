#include "fit/fit.h"

#include "fit/test_mixture.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

namespace vp {
namespace {

// A known mixture: three anisotropic Gaussians, one of them thin like a caustic sheet.
struct Truth : test::Mixture3 {
    Truth() {
        mean = {{0, 0, 0}, {1.5, 0.5, 0}, {-1, 1.5, 1}};
        cov = {Sym3{0.09, 0.03, 0.0, 0.04, 0.01, 0.02}, Sym3{0.01, 0.0, 0.0, 0.16, 0.0, 0.0004},
               Sym3{0.04, -0.02, 0.0, 0.03, 0.0, 0.09}};
        weight = {0.5, 0.3, 0.2};
    }
};

std::vector<Photon> sample_photons(const Truth &t, size_t n, uint64_t seed) {
    test::MixtureSampler rng(seed);
    std::vector<Photon> p(n);
    for (auto &x : p) {
        size_t s;
        x.pos = glm::vec3(rng.draw(t, s));
        x.power = s == 1 ? glm::vec3(0.2f, 0.4f, 1.2f) : glm::vec3(1.f);
    }
    return p;
}

std::vector<PhotonBatch> batches(const std::vector<Photon> &p, size_t per) {
    std::vector<PhotonBatch> b;
    for (size_t i = 0; i < p.size(); i += per) {
        PhotonBatch x;
        x.photons.assign(p.begin() + long(i), p.begin() + long(std::min(p.size(), i + per)));
        x.paths = 2 * x.photons.size();
        x.meta.set("scene", "test");
        b.push_back(std::move(x));
    }
    return b;
}

struct Fitted {
    FitResult r;
    glm::dvec3 power_in{0.0};
    uint64_t paths = 0;
};

Fitted fit(const std::vector<Photon> &p, size_t k, FitOptions fo, size_t per_batch = 4096,
           uint64_t initial = 0, uint64_t max_photons = 0) {
    PhotonFeed feed(std::make_unique<PhotonMemorySource>(batches(p, per_batch)), max_photons);
    CellTree tree = build_cells(feed, initial, CellTreeOptions{4});
    fo.em.cov_floor = default_cov_floor(feed.lo(), feed.hi());
    PhotonFeed init_feed(std::make_unique<PhotonMemorySource>(batches(p, per_batch)));
    CellTree init_tree = build_cells(init_feed, 0, CellTreeOptions{8});
    auto init = initial_guess(init_tree, k, fo.em.cov_floor, init_feed.inv_paths());
    Fitted f;
    f.r = fit_progressive(tree, &feed, 0.0, Mixture::from_gaussians(init), fo);
    // The flux the model must carry, from the photons themselves: Σ power over the photons
    // read (whole batches up to the limit) / the paths that emitted them (batches() writes
    // two per photon). Not feed.inv_paths(): that is the normalisation under test.
    size_t read = max_photons ? std::min<size_t>(p.size(), max_photons) : p.size();
    for (size_t i = 0; i < read; ++i) f.power_in += glm::dvec3(p[i].power);
    f.power_in /= 2.0 * double(read);
    f.paths = feed.paths();
    EXPECT_EQ(feed.inv_paths(), 1.0 / (2.0 * double(read)));
    return f;
}

TEST(Fit, RecoversAKnownMixture) {
    Truth t;
    auto p = sample_photons(t, 60000, 1);
    Fitted f = fit(p, 3, FitOptions());
    ASSERT_EQ(f.r.mix.c.size(), 3u);
    EXPECT_EQ(f.r.stop, FitStop::Converged);
    for (size_t s = 0; s < 3; ++s) {
        SCOPED_TRACE(s);
        size_t best = 0;
        for (size_t j = 1; j < 3; ++j)
            if (glm::length(f.r.mix.c[j].mean - t.mean[s]) < glm::length(f.r.mix.c[best].mean - t.mean[s]))
                best = j;
        const EmComponent &g = f.r.mix.c[best];
        // Sampling error of a mean is about σ/sqrt(n) ≈ 0.3/100; allow 0.02.
        EXPECT_LT(glm::length(g.mean - t.mean[s]), 0.02);
        double diff = 0, norm = 0;
        for (int i = 0; i < 6; ++i) {
            double w = i == 0 || i == 3 || i == 5 ? 1.0 : 2.0;
            diff += w * std::pow(g.cov.data()[i] - t.cov[s].data()[i], 2);
            norm += w * std::pow(t.cov[s].data()[i], 2);
        }
        EXPECT_LT(std::sqrt(diff / norm), 0.05);  // Frobenius, relative
        // π is a share of the EM weight (mean RGB power): component 1's photons weigh 0.6.
        double pw[3] = {1.0, 0.6, 1.0}, norm_w = 0;
        for (int j = 0; j < 3; ++j) norm_w += t.weight[size_t(j)] * pw[j];
        EXPECT_NEAR(g.weight, t.weight[s] * pw[s] / norm_w, 0.01);
    }
}

TEST(Fit, PowerIsConservedPerChannel) {
    Truth t;
    auto p = sample_photons(t, 20000, 2);
    Fitted f = fit(p, 40, FitOptions());
    glm::dvec3 sum(0.0);
    for (const auto &g : f.r.mix.to_gaussians()) sum += g.power;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c], f.power_in[c], 1e-9 * f.power_in[c]);
    EXPECT_EQ(f.paths, 40000u);
}

TEST(Fit, DeterministicWhateverTheThreadCount) {
    Truth t;
    auto p = sample_photons(t, 30000, 3);
    FitOptions fo;
    fo.max_iterations = 25;
    std::vector<Gaussian> a, b;
    {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        a = fit(p, 64, fo).r.mix.to_gaussians();
    }
    {
        tbb::global_control two(tbb::global_control::max_allowed_parallelism, 4);
        b = fit(p, 64, fo).r.mix.to_gaussians();
    }
    ASSERT_EQ(a.size(), b.size());
    for (size_t s = 0; s < a.size(); ++s) {
        EXPECT_EQ(a[s].mean, b[s].mean);
        for (int i = 0; i < 6; ++i) EXPECT_EQ(a[s].cov.data()[i], b[s].cov.data()[i]);
        EXPECT_EQ(a[s].weight, b[s].weight);
        EXPECT_EQ(a[s].power, b[s].power);
    }
}

TEST(Fit, ReadsMorePhotonsWhenRefinementLacksThem) {
    Truth t;
    auto p = sample_photons(t, 64000, 4);
    FitOptions fo;
    fo.min_cell_photons = 24;  // leaves of 4 at build time: refinement wants more photons
    Fitted f = fit(p, 16, fo, 4000, 8000);
    EXPECT_GE(f.r.photon_rounds, 1u);
    EXPECT_GT(f.r.photons, 8000u);
    // Read with eps_photons = 0 and a limit: every whole batch up to the limit is used.
    fo.eps_photons = 0;
    Fitted g = fit(p, 16, fo, 4000, 8000, 40000);
    EXPECT_EQ(g.r.photons, 40000u);
    EXPECT_EQ(g.paths, 80000u);
    glm::dvec3 sum(0.0);
    for (const auto &x : g.r.mix.to_gaussians()) sum += x.power;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c], g.power_in[c], 1e-9 * g.power_in[c]);
}

TEST(Fit, PreviousFrameAsInitialGuessConvergesFaster) {
    Truth t;
    auto p1 = sample_photons(t, 30000, 5);
    t.mean[1] += glm::dvec3(0.02, 0, 0);  // the next frame: a slightly moved component
    auto p2 = sample_photons(t, 30000, 6);
    Fitted cold = fit(p2, 32, FitOptions());
    Fitted first = fit(p1, 32, FitOptions());
    PhotonFeed feed(std::make_unique<PhotonMemorySource>(batches(p2, 4096)));
    CellTree tree = build_cells(feed, 0, CellTreeOptions{4});
    FitOptions fo;
    fo.em.cov_floor = default_cov_floor(feed.lo(), feed.hi());
    fo.start_cut = first.r.cut_cells;
    FitResult warm =
        fit_progressive(tree, &feed, 0.0, Mixture::from_gaussians(first.r.mix.to_gaussians()), fo);
    EXPECT_LT(warm.iterations, cold.r.iterations);
    EXPECT_GT(warm.bound_per_weight, cold.r.bound_per_weight - 2e-3);
}

void expect_valid(const std::vector<Gaussian> &g) {
    for (const auto &x : g) {
        EXPECT_TRUE(std::isfinite(x.mean.x + x.mean.y + x.mean.z));
        EXPECT_TRUE(std::isfinite(x.weight) && x.weight >= 0);
        EXPECT_TRUE(std::isfinite(x.power.x + x.power.y + x.power.z));
        Sym3 f{float(x.cov.xx), float(x.cov.xy), float(x.cov.xz),
               float(x.cov.yy), float(x.cov.yz), float(x.cov.zz)};
        EXPECT_TRUE(is_positive_definite(f));
    }
}

TEST(Fit, DegenerateInputsGiveAValidModelOrAClearError) {
    // Coplanar photons.
    Truth t;
    auto flat = sample_photons(t, 5000, 7);
    for (auto &x : flat) x.pos.z = 0.25f;
    expect_valid(fit(flat, 8, FitOptions()).r.mix.to_gaussians());
    // Identical photons: one Gaussian is fine, two cannot be seeded.
    std::vector<Photon> same(100);
    for (auto &x : same) {
        x.pos = glm::vec3(1, 2, 3);
        x.power = glm::vec3(1.f);
    }
    Fitted one = fit(same, 1, FitOptions());
    expect_valid(one.r.mix.to_gaussians());
    EXPECT_NEAR(one.r.mix.c[0].mean.y, 2.0, 1e-6);
    EXPECT_THROW(fit(same, 2, FitOptions()), Error);
    // A single photon.
    std::vector<Photon> single(1, same[0]);
    expect_valid(fit(single, 1, FitOptions()).r.mix.to_gaussians());
    // More Gaussians than photons: gmm-init refuses...
    auto few = sample_photons(t, 10, 8);
    EXPECT_THROW(fit(few, 64, FitOptions()), Error);
    // ...and gmm-fit given such a model still returns a valid one (dead components weigh 0).
    PhotonFeed feed(std::make_unique<PhotonMemorySource>(batches(few, 4096)));
    CellTree tree = build_cells(feed, 0, CellTreeOptions{4});
    std::vector<Gaussian> many(64);
    for (size_t i = 0; i < many.size(); ++i) {
        many[i].mean = glm::dvec3(few[i % 10].pos) + glm::dvec3(0.01 * double(i), 0, 0);
        many[i].cov = Sym3::identity(0.01);
        many[i].weight = 1.0 / 64;
    }
    FitOptions fo;
    fo.em.cov_floor = default_cov_floor(feed.lo(), feed.hi());
    FitResult r = fit_progressive(tree, &feed, 0.0, Mixture::from_gaussians(many), fo);
    expect_valid(r.mix.to_gaussians());
    EXPECT_TRUE(std::isfinite(r.bound_per_weight));
    // Zero photons, and photons without power: errors.
    std::vector<Photon> dark(10);
    EXPECT_THROW(fit(dark, 1, FitOptions()), Error);
    EXPECT_THROW(fit({}, 1, FitOptions()), Error);
}

TEST(Fit, WeightCutSplitsTheHeaviestCellsFirst) {
    Truth t;
    auto p = sample_photons(t, 4000, 9);
    PhotonFeed feed(std::make_unique<PhotonMemorySource>(batches(p, 4096)));
    CellTree tree = build_cells(feed, 0, CellTreeOptions{8});
    auto cut = weight_cut(tree, 100);
    ASSERT_EQ(cut.size(), 100u);
    double W = 0, maxw = 0, minw = INFINITY;
    for (int32_t i : cut) {
        W += tree.node(i).s.W;
        maxw = std::max(maxw, tree.node(i).s.W);
        minw = std::min(minw, tree.node(i).s.W);
    }
    EXPECT_NEAR(W, tree.root().s.W, 1e-9 * W);  // a partition of the photons
    // Every cut cell's parent was heavier than every cell left unsplit.
    for (int32_t i : cut) EXPECT_GE(tree.node(tree.node(i).parent).s.W, maxw * (1 - 1e-12));
    EXPECT_GT(minw, 0.0);
    auto g = initial_guess(tree, 100, 1e-8, feed.inv_paths());
    ASSERT_EQ(g.size(), 100u);
    double ws = 0;
    for (const auto &x : g) ws += x.weight;
    EXPECT_NEAR(ws, 1.0, 1e-12);
}

// Eight separated blobs at the corners of a cube: the 8-cell cut is the truth, so the
// photons the cut never saw score best there.
TEST(Fit, AutoKChoosesTheTrueComponentCountByHeldOutPhotons) {
    test::Mixture3 t;
    for (int c = 0; c < 8; ++c) {
        t.mean.push_back(glm::dvec3(c & 1, (c >> 1) & 1, (c >> 2) & 1) * 2.0);
        t.cov.push_back(Sym3{0.01, 0, 0, 0.01, 0, 0.01});
        t.weight.push_back(1.0 / 8);
    }
    auto draw = [&](size_t n, uint64_t seed) {
        test::MixtureSampler rng(seed);
        std::vector<WeightedPoint> p(n);
        for (auto &x : p) {
            size_t s;
            x.pos = glm::vec3(rng.draw(t, s));
            x.w = 1.f;
            x.phi = glm::vec3(1.f);
        }
        return p;
    };
    CellTree tree, heldout;
    tree.build(draw(40000, 1), CellTreeOptions{8});
    heldout.build(draw(8000, 2), CellTreeOptions{1});
    AutoKOptions ko;
    ko.k_min = 2;
    std::vector<KScore> ladder;
    EXPECT_EQ(choose_k(tree, heldout, 1e-8, ko, ladder), 8u);
    // Octaves to one past the best, then the half octaves around it.
    ASSERT_EQ(ladder.size(), 6u);
    const size_t want[] = {2, 4, 8, 16, 6, 11};
    for (size_t i = 0; i < 6; ++i) EXPECT_EQ(ladder[i].k, want[i]);
    for (size_t i : {0, 1, 3, 4, 5}) EXPECT_LT(ladder[i].heldout, ladder[2].heldout) << ladder[i].k;
}

// Photons set aside are held out of the fit's normalisation, not of the photon budget, until
// given back.
TEST(Fit, SetAsidePhotonsCountTowardsTheLimitButNotTheFlux) {
    Truth t;
    auto p = sample_photons(t, 20000, 3);
    PhotonFeed feed(std::make_unique<PhotonMemorySource>(batches(p, 1000)), 12000);
    std::vector<WeightedPoint> held;
    EXPECT_EQ(feed.set_aside(3000, held), 3000u);
    EXPECT_EQ(held.size(), 3000u);
    EXPECT_EQ(feed.photons(), 0u);
    EXPECT_EQ(feed.paths(), 0u);
    CellTree tree = build_cells(feed, 0, CellTreeOptions{8});
    EXPECT_EQ(feed.volume_photons(), 9000u);
    EXPECT_EQ(feed.inv_paths(), 1.0 / 18000.0);
    EXPECT_TRUE(feed.exhausted());
    glm::dvec3 power(0.0);
    for (size_t i = 3000; i < 12000; ++i) power += glm::dvec3(p[i].power);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(feed.power()[c], power[c], 1e-6 * power[c]);
    // Given back, they count as if read with the rest: all 12000 photons from 24000 paths.
    const double W = tree.root().s.W;
    feed.give_back(held, tree);
    EXPECT_EQ(feed.volume_photons(), 12000u);
    EXPECT_EQ(feed.inv_paths(), 1.0 / 24000.0);
    EXPECT_EQ(tree.root().s.n, 12000u);
    EXPECT_GT(tree.root().s.W, W);
    for (size_t i = 0; i < 3000; ++i) power += glm::dvec3(p[i].power);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(feed.power()[c], power[c], 1e-6 * power[c]);
    EXPECT_TRUE(feed.exhausted());
}

// A set-aside that ends inside a batch holds out exactly the first n photons; the rest of that
// batch is the fit's (its paths join the fit's with the held-out photons, when given back).
TEST(Fit, SetAsideEndingInsideABatchHoldsOutExactlyTheFirstPhotons) {
    Truth t;
    auto p = sample_photons(t, 10000, 4);
    PhotonFeed feed(std::make_unique<PhotonMemorySource>(batches(p, 4000)));
    std::vector<WeightedPoint> held;
    EXPECT_EQ(feed.set_aside(2500, held), 2500u);
    ASSERT_EQ(held.size(), 2500u);
    for (size_t i : {size_t(0), size_t(2499)}) EXPECT_EQ(held[i].pos, p[i].pos);
    EXPECT_EQ(feed.photons(), 1500u);  // the rest of the first batch, read for the fit
    EXPECT_EQ(feed.volume_photons(), 1500u);
    EXPECT_EQ(feed.paths(), 0u);  // the batch's paths wait with the held-out photons
    CellTree tree = build_cells(feed, 0, CellTreeOptions{8});
    EXPECT_EQ(tree.root().s.n, 7500u);
    EXPECT_EQ(feed.photons(), 7500u);
    EXPECT_EQ(feed.paths(), 12000u);
    glm::dvec3 power(0.0);
    for (size_t i = 2500; i < 10000; ++i) power += glm::dvec3(p[i].power);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(feed.power()[c], power[c], 1e-6 * power[c]);
    feed.give_back(held, tree);
    EXPECT_EQ(tree.root().s.n, 10000u);
    EXPECT_EQ(feed.photons(), 10000u);
    EXPECT_EQ(feed.inv_paths(), 1.0 / 20000.0);
}

}  // namespace
}  // namespace vp

// For the EM and fit tests: a known Gaussian mixture and a seeded sampler of it, so that
// both suites draw their photons the same way.
#pragma once
#include <random>
#include <vector>

#include "util/linalg.h"

namespace vp::test {

struct Mixture3 {
    std::vector<glm::dvec3> mean;
    std::vector<Sym3> cov;
    std::vector<double> weight;
};

class MixtureSampler {
public:
    explicit MixtureSampler(uint64_t seed) : rng_(seed) {}
    // A component chosen by weight and a point of its Gaussian.
    glm::dvec3 draw(const Mixture3 &t, size_t &component) {
        double r = uniform();
        size_t s = 0;
        while (s + 1 < t.weight.size() && r > t.weight[s]) r -= t.weight[s++];
        Cholesky L(t.cov[s]);
        glm::dvec3 z;
        z.x = normal_(rng_);
        z.y = normal_(rng_);
        z.z = normal_(rng_);
        component = s;
        return t.mean[s] +
               glm::dvec3(L.l00 * z.x, L.l10 * z.x + L.l11 * z.y, L.l20 * z.x + L.l21 * z.y + L.l22 * z.z);
    }
    double uniform() { return uniform_(rng_); }

private:
    std::mt19937_64 rng_;
    std::normal_distribution<double> normal_{0.0, 1.0};
    std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

}  // namespace vp::test

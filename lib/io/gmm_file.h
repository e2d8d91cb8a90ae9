// The GMM format (formats/gmm.md): k Gaussians, each with RGB power [W], mean, symmetric
// covariance and scalar EM weight; 52 bytes a component, so 4096 fit in 213 KB.
#pragma once
#include <string>
#include <vector>

#include "io/format_common.h"
#include "util/linalg.h"

namespace vp {

struct Gaussian {
    glm::dvec3 power{0.0};  // RGB flux [W] carried by this component
    glm::dvec3 mean{0.0};
    Sym3 cov;
    double weight = 0;  // EM mixing weight pi_s (sums to 1 over a fitted model)
};

struct Gmm {
    Metadata meta;
    std::vector<Gaussian> components;
};

constexpr uint32_t kGaussianRecordBytes = 52;

// Encodes in float32. Throws Error if the rounded covariance is not positive definite or a
// value is not finite: a writer must never produce a file its own reader rejects.
void encode_gaussian(const Gaussian &g, unsigned char *out, size_t index);
Gaussian decode_gaussian(const unsigned char *in, uint64_t index, const std::string &what,
                         const char *noun = "component");

Gmm read_gmm(const std::string &path);
Gmm read_gmm(InputStream &in, UnitHeader *header = nullptr);
void write_gmm(const std::string &path, const Gmm &gmm, bool force = false);

}  // namespace vp

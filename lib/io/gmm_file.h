// The GMM format (formats/gmm.md): k Gaussians, each with RGB power [W], mean, symmetric
// covariance, scalar EM weight and (version 1.1) two lobes of its photons' incident
// directions; 74 bytes a component, so 4096 fit in 296 KiB.
#pragma once
#include <string>
#include <vector>

#include "io/format_common.h"
#include "util/linalg.h"
#include "util/vmf.h"

namespace vp {

struct Gaussian {
    glm::dvec3 power{0.0};  // RGB flux [W] carried by this component
    glm::dvec3 mean{0.0};
    Sym3 cov;
    double weight = 0;  // EM mixing weight pi_s (sums to 1 over a fitted model)
    // Incident directions of its photons (docs/method.md §2.4): a fraction `direct` of the
    // weight arrived straight from a light (depth 0) with direct_lobe, the rest with lobe.
    // kappa 0 with direct 0: unknown, isotropic.
    Lobe lobe;
    Lobe direct_lobe;
    double direct = 0;
};

struct Gmm {
    Metadata meta;
    std::vector<Gaussian> components;
};

// Version 1.0 records end at the weight (52 bytes); 1.1 appends the lobes (formats/gmm.md):
// the direct fraction (u16) and two lobes of 10 bytes.
constexpr uint32_t kGaussianBytes = 52;
constexpr uint32_t kLobeBytes = 10;
constexpr uint32_t kLobesBytes = 2 + 2 * kLobeBytes;
constexpr uint32_t kGaussianRecordBytes = kGaussianBytes + kLobesBytes;
constexpr uint16_t kGmmMinor = 1;

// The 52 bytes up to the weight, in float32. Throws Error if the rounded covariance is not
// positive definite or a value is not finite: a writer must never produce a file its own
// reader rejects.
void encode_gaussian(const Gaussian &g, unsigned char *out, size_t index);
Gaussian decode_gaussian(const unsigned char *in, uint64_t index, const std::string &what,
                         const char *noun = "component");
// The 10 lobe bytes: concentration (f32), mean direction (octahedral u16 pair, about 5e-5
// rad apart) and the vMF part's weight (u16 / 65535). Throws Error on a negative or
// non-finite concentration or a weight outside [0, 1].
void encode_lobe(const Lobe &l, unsigned char *out, size_t index);
Lobe decode_lobe(const unsigned char *in, uint64_t index, const std::string &what,
                 const char *noun = "component");
// The kLobesBytes of a Gaussian: direct (u16 / 65535), direct_lobe, lobe.
void encode_lobes(const Gaussian &g, unsigned char *out, size_t index);
void decode_lobes(const unsigned char *in, Gaussian &g, uint64_t index, const std::string &what,
                  const char *noun = "component");

Gmm read_gmm(const std::string &path);
Gmm read_gmm(InputStream &in, UnitHeader *header = nullptr);
void write_gmm(const std::string &path, const Gmm &gmm, bool force = false);

}  // namespace vp

// synth-photons: synthetic photon files for the fit's tests and benchmarks, until (and beside)
// photon-shoot. A volumetric caustic: light focused by a lens into a sharp cone with its
// apex inside a fog box, plus the diffuse fog itself (uniform in [-1,1]^3).
//
//   synth-photons OUT -n N [--seed S] [--caustic F] [--unit-power] [--batch B] [--skip N]
//
// --caustic F: fraction of caustic photons (default 0.5). --unit-power: every photon has power
// (1,1,1), so weighted and unweighted fits agree (scikit-learn has no sample weights).
// Otherwise fog photons are white and caustic ones bluish, with powers jittered by ±20 %.
// --skip N draws and drops the first N photons (disjoint held-out sets from one seed).
#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "cli/tool.h"
#include "util/error.h"
#include "io/photon_file.h"
#include "io/stream.h"

using namespace vp;

namespace {
struct Synth {
    std::mt19937_64 rng;
    std::uniform_real_distribution<double> u{0.0, 1.0};
    double caustic = 0.5;
    bool unit = false;
    explicit Synth(uint64_t seed) : rng(seed) {}

    Photon next() {
        Photon p;
        bool c = u(rng) < caustic;
        if (c) {
            // Cone from a lens disc of radius 0.5 at z = 0.8 to its apex at (0.1, 0, -0.2),
            // continuing to z = -0.9; the cross-section shrinks to a 2 mm blur at the apex.
            double z0 = 0.8, zf = -0.2, z1 = -0.9;
            double z = z0 + (z1 - z0) * u(rng);
            double r = 0.5 * std::fabs(z - zf) / (z0 - zf) + 0.002;
            double a = 2 * M_PI * u(rng), rr = r * std::sqrt(u(rng));
            double cx = 0.1 * (z0 - z) / (z0 - zf);
            p.pos = glm::vec3(float(cx + rr * std::cos(a)), float(rr * std::sin(a)), float(z));
            p.power = glm::vec3(0.6f, 0.8f, 1.0f);
            p.flags = kPhotonCaustic;
            p.depth = 1;
        } else {
            p.pos = glm::vec3(float(2 * u(rng) - 1), float(2 * u(rng) - 1), float(2 * u(rng) - 1));
            p.power = glm::vec3(1.f);
            p.depth = uint16_t(rng() % 4);
        }
        if (unit)
            p.power = glm::vec3(1.f);
        else
            p.power *= float(0.8 + 0.4 * u(rng));
        double ct = 2 * u(rng) - 1, st = std::sqrt(std::max(0.0, 1 - ct * ct)), ph = 2 * M_PI * u(rng);
        p.dir = glm::vec3(float(st * std::cos(ph)), float(st * std::sin(ph)), float(ct));
        return p;
    }
};
}  // namespace

int main(int argc, char **argv) {
    return run_tool("synth-photons", argc, argv, [&]() {
        Cli cli("synth-photons", "Synthetic caustic-cone-plus-fog photons for tests and benchmarks");
        std::string out;
        uint64_t n = 100000, batch = kDefaultBatchPhotons, skip = 0;
        double caustic = 0.5;
        bool unit = false;
        auto &app = cli.app();
        app.add_option("output", out, "Output photon file ('-': stdout)")->required();
        app.add_option("-n,--photons", n, "Photons to write");
        app.add_option("--caustic", caustic, "Fraction of caustic photons")->check(CLI::Range(0.0, 1.0));
        app.add_flag("--unit-power", unit, "Every photon has power (1,1,1)");
        app.add_option("--batch", batch, "Photons per batch")
            ->check(CLI::Range(uint64_t(1), uint64_t(1) << 24));
        app.add_option("--skip", skip, "Draw and drop this many photons first");
        cli.add_seed(1);
        cli.add_force();
        cli.parse(argc, argv);
        Synth s(cli.common.seed);
        s.caustic = caustic;
        s.unit = unit;
        for (uint64_t i = 0; i < skip; ++i) s.next();
        Metadata meta;
        meta.set("scene", "synthetic-caustic-cone");
        meta.set("units", "m");
        meta.set("seed", std::to_string(cli.common.seed));
        meta.add_provenance();
        OutputFile f(out, cli.common.force);
        PhotonWriter w(f, meta);
        std::vector<Photon> buf;
        for (uint64_t done = 0; done < n;) {
            uint64_t m = std::min(batch, n - done);
            buf.resize(m);
            for (auto &p : buf) p = s.next();
            w.write_batch(buf, m + m / 2);  // a third of the paths left no photon
            done += m;
        }
        if (n == 0) w.write_batch(buf, 0);
        f.commit();
        return 0;
    });
}

#include "photons/tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/error.h"
#include "util/linalg.h"
#include "util/sampling.h"

namespace vp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Russian roulette on the new throughput against the old one. Returns false when the path
// ends; otherwise beta_new has been divided by the survival probability.
bool roulette(const Rgb &beta_old, Rgb &beta_new, Rng &rng, TraceTally *tally) {
    double ref = max_channel(beta_old), now = max_channel(beta_new);
    if (!(now > 0) || !(ref > 0)) {
        if (tally) tally->roulette_killed += beta_new;
        return false;
    }
    double q = std::min(1.0, now / ref);
    if (q < 1.0) {
        if (rng.uniform() >= q) {
            if (tally) tally->roulette_killed += beta_new;
            return false;
        }
        const Rgb before = beta_new;
        beta_new /= q;
        if (tally) tally->roulette_gain += beta_new - before;
    }
    return true;
}

// Free flight through a homogeneous medium. sample_distance draws a distance from the
// throughput-weighted mixture of the per-channel exponentials (one channel in grey media).
struct FreeFlight {
    const Medium &m;
    Rgb sigma_t;
    bool grey;

    explicit FreeFlight(const Medium &med) : m(med), sigma_t(med.sigma_t()), grey(med.grey()) {}

    double sample_distance(const Rgb &beta, Rng &rng) const {
        int c = 0;
        if (!grey) {
            double sum = beta.x + beta.y + beta.z, u = rng.uniform() * sum;
            c = u < beta.x ? 0 : (u < beta.x + beta.y ? 1 : 2);
        }
        double st = sigma_t[c];
        double u = rng.uniform_open0();
        return st > 0 ? -std::log(u) / st : kInf;
    }
    // The throughput factor of a collision at distance t for the coefficient sigma (sigma T /
    // pdf): sigma_s for the scattered share, sigma_a for the absorbed one (the tally's).
    Rgb collision_share(const Rgb &sigma, const Rgb &beta, double t) const {
        if (grey) return sigma / sigma_t;
        Rgb tr = m.transmittance(t);
        double sum = beta.x + beta.y + beta.z, pdf = 0;
        for (int c = 0; c < 3; ++c) pdf += beta[c] / sum * sigma_t[c] * tr[c];
        return sigma * tr / pdf;
    }
    // Throughput factor for passing distance s without a collision (T / P(no collision)).
    Rgb pass_weight(const Rgb &beta, double s) const {
        if (grey) return Rgb(1.0);
        Rgb tr = m.transmittance(s);
        double sum = beta.x + beta.y + beta.z, p = 0;
        for (int c = 0; c < 3; ++c) p += beta[c] / sum * tr[c];
        return p > 0 ? tr / p : Rgb(0.0);
    }
};

Photon make_photon(const glm::dvec3 &x, const Rgb &power, const glm::dvec3 &d, int depth, uint16_t flags) {
    Photon p;
    p.pos = glm::vec3(x);
    p.power = glm::vec3(power);
    p.dir = glm::vec3(d);
    p.depth = uint16_t(depth);
    p.flags = flags;
    return p;
}

}  // namespace

TraceTally &TraceTally::operator+=(const TraceTally &o) {
    paths += o.paths;
    emitted += o.emitted;
    absorbed_surface += o.absorbed_surface;
    absorbed_medium += o.absorbed_medium;
    escaped += o.escaped;
    roulette_killed += o.roulette_killed;
    roulette_gain += o.roulette_gain;
    reweight += o.reweight;
    cut += o.cut;
    return *this;
}

PhotonTracer::PhotonTracer(const Scene &scene, const Accel &accel, const TraceOptions &opt)
    : scene_(scene), accel_(accel), opt_(opt), lights_(scene.lights) {
    if (lights_.empty()) fail("%s: every light has zero power", scene.path.c_str());
    if (opt_.max_depth < 1 || opt_.max_depth > 65535) fail("max depth must lie in [1, 65535]");
    if (!(opt_.global_fraction > 0 && opt_.global_fraction <= 1))
        fail("the global photon fraction must lie in (0, 1]");
    for (const Light &l : scene.lights) light_medium_.push_back(accel.medium_at(l.position));
    touched_.resize(scene.media.size());
    for (size_t i = 0; i < scene.media.size(); ++i) {
        const DensityGrid *g = scene.media[i].grid.get();
        if (!g) continue;
        std::vector<uint8_t> &t = touched_[i];
        t.assign(g->block_count(), 0);
        // The pad covers spawn offsets (SurfaceHit::spawn) and Embree's float rays.
        const auto mark = [&](const glm::dvec3 &lo, const glm::dvec3 &hi) {
            const double m = std::max({glm::length(lo), glm::length(hi), 1.0});
            g->mark_blocks(lo, hi, 1e-4 * m, t);
        };
        for (const Shape &s : scene.shapes) {
            if (s.is_sphere()) {
                mark(s.center - glm::dvec3(s.radius), s.center + glm::dvec3(s.radius));
                continue;
            }
            for (const glm::uvec3 &tri : s.mesh.triangles) {
                const glm::dvec3 a(s.mesh.positions[tri[0]]), b(s.mesh.positions[tri[1]]),
                    c(s.mesh.positions[tri[2]]);
                mark(glm::min(a, glm::min(b, c)), glm::max(a, glm::max(b, c)));
            }
        }
    }
}

bool PhotonTracer::keep_global(uint64_t path, int depth) const {
    if (opt_.global_fraction >= 1) return true;
    const uint64_t h = mix64(opt_.seed ^ mix64(path * 0x9e3779b97f4a7c15ull + uint64_t(depth)));
    return double(h >> 11) * 0x1p-53 < opt_.global_fraction;
}

void PhotonTracer::trace_path(uint64_t path, std::vector<Photon> &out, std::vector<Beam> *beams,
                              TraceTally *tally) const {
    Rng rng(opt_.seed, path);
    Emission e = lights_.sample(rng);
    glm::dvec3 o = e.origin, d = e.dir;
    Rgb beta = e.power;
    // Books the live throughput to an account where the path ends.
    const auto end = [&](Rgb TraceTally::*account) {
        if (tally) tally->*account += beta;
    };
    if (tally) {
        ++tally->paths;
        tally->emitted += beta;
    }
    int medium = light_medium_[size_t(e.light)];
    int depth = 0;
    bool caustic = false;
    bool diffuse_before = false;  // a medium scattering or a diffuse bounce happened

    // Each iteration ends at one event: a medium collision or a surface.
    for (int guard = 0; guard < 4 * 65536; ++guard) {
        const Medium *med = medium >= 0 ? &scene_.media[size_t(medium)] : nullptr;
        bool scattering = med && !med->empty();
        SurfaceHit h;
        bool hit;
        double t_coll = kInf;
        const bool grid = scattering && med->grid;
        // A beam carries the throughput before its flight's weights (null collisions' included).
        const Rgb beta_in = beta;
        if (grid) {
            // Delta tracking to the surface (scene/medium.h): a real collision before it wins.
            // The ray query only where a surface may come first: most collisions need none.
            bool asked = false;
            hit = false;
            const auto surface = [&] {
                asked = true;
                hit = accel_.intersect({o, d}, h);
                return hit ? h.t : kInf;
            };
            t_coll = delta_track_lazy(*med, o, d, &touched_[size_t(medium)], surface, beta, rng);
            if (tally) tally->reweight += beta - beta_in;  // null-collision weights (chromatic media)
            if (t_coll < kInf)
                hit = false;
            else if (!asked)
                surface();
        } else {
            if (scattering) t_coll = FreeFlight(*med).sample_distance(beta, rng);
            hit = accel_.intersect({o, d}, h, t_coll);
        }
        if (beams && scattering && max_channel(med->sigma_s) > 0 && (hit || t_coll < kInf)) {
            Beam b;
            b.start = glm::vec3(o);
            b.dir = glm::vec3(d);
            b.length = float(hit ? h.t : t_coll);
            b.power = glm::vec3(beta_in);
            b.sigma_s = glm::vec3(med->sigma_s);
            b.sigma_t = glm::vec3(med->sigma_t());
            b.depth = uint16_t(depth);
            b.flags = uint16_t((caustic ? kBeamCaustic : 0) | (grid ? kBeamGrid : 0));
            b.medium = uint32_t(medium);
            beams->push_back(b);
        }
        if (!hit) {
            if (t_coll == kInf) return end(&TraceTally::escaped);
            // A collision in the medium.
            FreeFlight ff(*med);
            glm::dvec3 x = o + t_coll * d;
            Rgb beta_new =
                beta * (grid ? med->grid_collision_weight() : ff.collision_share(med->sigma_s, beta, t_coll));
            if (tally) {
                const Rgb absorbed = beta * (grid ? med->grid_absorption_weight()
                                                  : ff.collision_share(med->sigma_a, beta, t_coll));
                tally->absorbed_medium += absorbed;
                tally->reweight += beta_new + absorbed - beta;
            }
            if (!roulette(beta, beta_new, rng, tally)) return;
            out.push_back(make_photon(x, beta_new, d, depth, caustic ? kPhotonCaustic : 0));
            beta = beta_new;
            diffuse_before = true;
            if (++depth >= opt_.max_depth) return end(&TraceTally::cut);
            o = x;
            d = med->sample_phase(d, rng);  // phase / pdf = 1: the throughput is unchanged
            continue;
        }
        if (scattering && !grid) {
            const Rgb passed = beta * FreeFlight(*med).pass_weight(beta, h.t);
            if (tally) tally->reweight += passed - beta;
            beta = passed;
        }
        const Material &mat = scene_.materials[size_t(h.material)];
        glm::dvec3 ng = h.ng_facing(), ns = h.ns_facing();
        switch (mat.type) {
        case MaterialType::Interface:
            medium = h.medium_after(medium);
            o = h.spawn(d);
            continue;
        case MaterialType::Absorber:
        case MaterialType::Emitter:  // a light's surface is black
            return end(&TraceTally::absorbed_surface);
        case MaterialType::Diffuse: {
            // Direct light (depth 0, no specular bounce) is left to next-event estimation in
            // the renderers; every later arrival is a caustic or a global surface photon.
            if (opt_.surface_photons && (caustic || (depth > 0 && keep_global(path, depth))))
                out.push_back(make_photon(h.p, caustic ? beta : beta / opt_.global_fraction, d, depth,
                                          kPhotonSurface | (caustic ? kPhotonCaustic : 0) |
                                              (caustic && !diffuse_before ? kPhotonPureCaustic : 0)));
            diffuse_before = true;
            Rgb beta_new = beta * mat.albedo;
            if (tally) tally->absorbed_surface += beta - beta_new;
            if (!roulette(beta, beta_new, rng, tally)) return;
            beta = beta_new;
            d = Frame(ns).to_world(sample_cosine_hemisphere(rng));
            if (glm::dot(d, ng) <= 0)
                return end(&TraceTally::cut);  // below the true surface (shading normal)
            break;
        }
        case MaterialType::Mirror: {
            Rgb beta_new = beta * mat.tint;
            if (tally) tally->absorbed_surface += beta - beta_new;
            if (!roulette(beta, beta_new, rng, tally)) return;
            beta = beta_new;
            d = reflect(d, ns);
            if (glm::dot(d, ng) <= 0) return end(&TraceTally::cut);
            caustic = true;
            break;
        }
        case MaterialType::Dielectric: {
            Rgb beta_new = beta * mat.tint;
            if (tally) tally->absorbed_surface += beta - beta_new;
            if (!roulette(beta, beta_new, rng, tally)) return;
            beta = beta_new;
            double eta = h.front ? mat.exterior_ior / mat.ior : mat.ior / mat.exterior_ior;
            double cos_i = -glm::dot(d, ns);
            double f = fresnel_dielectric(cos_i, eta);
            glm::dvec3 t;
            if (rng.uniform() < f || !refract(d, ns, eta, t)) {
                d = reflect(d, ns);
                if (glm::dot(d, ng) <= 0) return end(&TraceTally::cut);
            } else {
                d = t;
                if (glm::dot(d, ng) >= 0) return end(&TraceTally::cut);
                medium = h.medium_after(medium);
            }
            caustic = true;
            break;
        }
        }
        o = h.spawn(d);
        if (++depth >= opt_.max_depth) return end(&TraceTally::cut);
    }
    end(&TraceTally::cut);
}

}  // namespace vp

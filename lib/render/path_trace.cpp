// The reference estimator: unbiased volumetric path tracing of the same scene, materials and
// media interfaces as photon-shoot (lib/photons/tracer.cpp), for checking the photon-based
// estimators on every light path it can sample. It cannot converge on paths whose only
// connection to a light is a specular chain from a delta light (a point or spot light seen
// through glass or a mirror: the caustics of such lights), which no unidirectional path
// tracer samples; area-light caustics it does converge on, slowly.
#include <cmath>
#include <limits>

#include "render/render.h"
#include "scene/materials.h"
#include "util/sampling.h"

namespace vp {

namespace {
// Solid-angle density of sampling the point q (unit direction wi from p, at distance dist)
// of an area light by sample_incidence, which draws points uniformly over the area.
double light_pdf(const Light &l, const glm::dvec3 &q, const glm::dvec3 &wi, double dist) {
    glm::dvec3 n = l.type == LightType::Rectangle ? glm::normalize(glm::cross(l.edge_u, l.edge_v))
                                                  : glm::normalize(q - l.position);
    double cos_l = std::fabs(glm::dot(wi, n));
    return cos_l > 0 ? dist * dist / (l.area() * cos_l) : 0.0;
}

double power_heuristic(double a, double b) { return a * a / (a * a + b * b); }

// Free-flight distance from the throughput-weighted mixture of the channels' exponentials
// (one channel in grey media), the same choice as the photon tracer.
double sample_flight(const Medium &m, const glm::dvec3 &beta, Rng &rng) {
    const glm::dvec3 st = m.sigma_t();
    int c = 0;
    if (!m.grey()) {
        double sum = beta.x + beta.y + beta.z, u = rng.uniform() * sum;
        c = u < beta.x ? 0 : (u < beta.x + beta.y ? 1 : 2);
    }
    double u = rng.uniform_open0();
    return st[c] > 0 ? -std::log(u) / st[c] : std::numeric_limits<double>::infinity();
}
// The mixture's density of a collision at t (collision) or of passing t (!collision).
double flight_pdf(const Medium &m, const glm::dvec3 &beta, double t, bool collision) {
    const glm::dvec3 st = m.sigma_t(), tr = m.transmittance(t);
    if (m.grey()) return collision ? st.x * tr.x : tr.x;
    double sum = beta.x + beta.y + beta.z, pdf = 0;
    for (int c = 0; c < 3; ++c) pdf += beta[c] / sum * (collision ? st[c] : 1.0) * tr[c];
    return pdf;
}
}  // namespace

glm::dvec3 Renderer::next_event(const glm::dvec3 &p, const SurfaceHit *hit, const glm::dvec3 &n, int medium,
                                const glm::dvec3 &d_in, Rng &rng) const {
    glm::dvec3 sum(0.0);
    for (const Light &l : scene_.lights) {
        const LightIncidence li = sample_incidence(l, p, rng);
        if (max_channel(li.irradiance) <= 0) continue;
        double f, pdf_dir;  // BSDF * cos (or phase) and the density of sampling wi by it
        if (hit) {
            const double c = glm::dot(n, li.wi);
            if (c <= 0) continue;
            f = c / kPi;  // times the albedo, applied by the caller
            pdf_dir = c / kPi;
        } else {
            // Light travels from the light along -wi, then on along -d_in to the eye.
            f = pdf_dir = scene_.media[size_t(medium)].phase(-li.wi, -d_in);
        }
        const glm::dvec3 tr =
            transmittance_to(hit ? hit->spawn(li.wi) : p, p + li.dist * li.wi, l.is_area(), medium);
        if (max_channel(tr) <= 0) continue;
        double w = 1;
        if (l.is_area()) w = power_heuristic(light_pdf(l, p + li.dist * li.wi, li.wi, li.dist), pdf_dir);
        sum += li.irradiance * f * tr * w;
    }
    return sum;
}

glm::dvec3 Renderer::path_radiance(const Ray &ray_in, Rng &rng) const {
    Ray ray = ray_in;
    int medium = camera_medium_;
    glm::dvec3 L(0.0), beta(1.0), prev_p = ray.o;
    bool specular = true;  // the last direction was not sampled by a density (eye ray, mirror, glass)
    double pdf_dir = 0;
    int depth = 0, crossings = 0;
    while (depth < opt_.path_max_depth && crossings < 4096) {
        SurfaceHit hit;
        const bool found = accel_.intersect(ray, hit);
        const double tmax = found ? hit.t : std::numeric_limits<double>::infinity();
        const Medium *med = medium != kVacuum ? &scene_.media[size_t(medium)] : nullptr;
        if (med && !med->empty()) {
            // Grid media: delta tracking (scene/medium.h), its weight at a real collision.
            const double t =
                med->grid ? delta_track(*med, ray.o, ray.d, tmax, beta, rng) : sample_flight(*med, beta, rng);
            if (t < tmax) {
                const glm::dvec3 p = ray.o + t * ray.d;
                if (med->grid)
                    beta *= med->grid_collision_weight();
                else
                    beta *= med->sigma_s * med->transmittance(t) / flight_pdf(*med, beta, t, true);
                L += beta * next_event(p, nullptr, glm::dvec3(0.0), medium, ray.d, rng);
                // Light arriving along -d leaves along -ray.d: cos(-d, -ray.d) = cos(d, ray.d),
                // so the phase function sampled around ray.d draws d by its exact density.
                const glm::dvec3 d = med->sample_phase(ray.d, rng);
                pdf_dir = med->phase(ray.d, d);
                specular = false;
                prev_p = p;
                ray = {p, d};
                goto next_interaction;
            }
            if (!found) return L;
            if (!med->grid) beta *= med->transmittance(tmax) / flight_pdf(*med, beta, tmax, false);
        }
        if (!found) return L;
        {
            const Material &mat = scene_.materials[size_t(hit.material)];
            switch (mat.type) {
            case MaterialType::Absorber: return L;
            case MaterialType::Emitter: {
                if (!hit.front || hit.light < 0) return L;
                const Light &l = scene_.lights[size_t(hit.light)];
                double w = 1;
                if (!specular) {
                    double dist = glm::length(hit.p - prev_p);
                    w = power_heuristic(pdf_dir, light_pdf(l, hit.p, ray.d, dist));
                }
                return L + beta * l.radiance() * w;
            }
            case MaterialType::Interface:
                medium = hit.medium_after(medium);
                ray = {hit.spawn(ray.d), ray.d};
                ++crossings;
                continue;
            case MaterialType::Diffuse: {
                const glm::dvec3 n = hit.ns_facing();
                L += beta * mat.albedo * next_event(hit.p, &hit, n, medium, ray.d, rng);
                const glm::dvec3 d = Frame(n).to_world(sample_cosine_hemisphere(rng));
                if (glm::dot(d, hit.ng_facing()) <= 0) return L;  // below the true surface
                beta *= mat.albedo;
                pdf_dir = glm::dot(d, n) / kPi;
                specular = false;
                prev_p = hit.p;
                ray = {hit.spawn(d), d};
                break;
            }
            case MaterialType::Mirror: {
                const glm::dvec3 d = reflect(ray.d, hit.ns_facing());
                if (glm::dot(d, hit.ng_facing()) <= 0) return L;
                beta *= mat.tint;
                specular = true;
                ray = {hit.spawn(d), d};
                break;
            }
            case MaterialType::Dielectric: {
                const glm::dvec3 n = hit.ns_facing();
                const double eta = hit.front ? mat.exterior_ior / mat.ior : mat.ior / mat.exterior_ior;
                const double f = fresnel_dielectric(std::min(1.0, std::fabs(glm::dot(ray.d, n))), eta);
                glm::dvec3 t;
                beta *= mat.tint;
                specular = true;
                if (rng.uniform() < f || !refract(ray.d, n, eta, t)) {
                    const glm::dvec3 d = reflect(ray.d, n);
                    if (glm::dot(d, hit.ng_facing()) <= 0) return L;
                    ray = {hit.spawn(d), d};
                } else {
                    if (glm::dot(t, hit.ng_facing()) >= 0) return L;
                    medium = hit.medium_after(medium);
                    ray = {hit.spawn(t), t};
                }
                break;
            }
            }
        }
    next_interaction:
        ++depth;
        if (depth >= opt_.path_rr_depth) {
            const double q = std::min(0.95, max_channel(beta));
            if (!(q > 0) || rng.uniform() >= q) return L;
            beta /= q;
        }
    }
    return L;
}

}  // namespace vp

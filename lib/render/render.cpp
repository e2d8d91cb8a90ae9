#include "render/render.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include <tbb/parallel_for.h>

#include "util/error.h"
#include "scene/materials.h"
#include "util/progress.h"
#include "util/sampling.h"

namespace vp {

namespace {
constexpr int kMaxInterfaceCrossings = 64;
}  // namespace

Renderer::Renderer(const Scene &scene, const Accel &accel, const VolumeEstimator *estimator,
                   const SurfacePhotonMap *surface, const RenderOptions &opt)
    : scene_(scene),
      accel_(accel),
      estimator_(estimator),
      surface_(surface),
      opt_(opt),
      camera_(scene.require_camera()) {
    if (opt_.spp < 1) fail("samples per pixel must be at least 1 (got %d)", opt_.spp);
    if (opt_.x1 < 0) {
        opt_.x0 = opt_.y0 = 0;
        opt_.x1 = camera_.width;
        opt_.y1 = camera_.height;
    }
    if (opt_.x0 < 0 || opt_.y0 < 0 || opt_.x1 > camera_.width || opt_.y1 > camera_.height ||
        opt_.x0 >= opt_.x1 || opt_.y0 >= opt_.y1)
        fail("crop %d,%d,%d,%d does not lie inside the %dx%d image or is empty", opt_.x0, opt_.y0, opt_.x1,
             opt_.y1, camera_.width, camera_.height);
    camera_medium_ = accel_.medium_at(camera_.position);
}

glm::dvec3 Renderer::transmittance(glm::dvec3 o, const glm::dvec3 &d, double dist, int medium) const {
    glm::dvec3 tr(1.0);
    for (int i = 0; i < kMaxInterfaceCrossings; ++i) {
        SurfaceHit h;
        bool hit = accel_.intersect({o, d}, h, dist);
        double seg = hit ? h.t : dist;
        if (medium != kVacuum) tr *= scene_.media[size_t(medium)].transmittance(o, d, seg);
        if (!hit) return tr;
        if (scene_.materials[size_t(h.material)].type != MaterialType::Interface) return glm::dvec3(0.0);
        medium = h.medium_after(medium);
        glm::dvec3 next = h.spawn(d);
        dist -= glm::dot(next - o, d);
        o = next;
        if (!(dist > 0)) return tr;
    }
    return glm::dvec3(0.0);
}

glm::dvec3 Renderer::transmittance_to(const glm::dvec3 &o, const glm::dvec3 &q, bool area, int medium) const {
    const glm::dvec3 v = q - o;
    double dist = glm::length(v);
    if (!(dist > 0)) return glm::dvec3(1.0);
    // The ray from o along the direction sampled from the surface point would pass the
    // light's surface a spawn offset away from q: at grazing angles it met the light early.
    if (area) dist -= 2e-5 * (1.0 + std::max({std::fabs(q.x), std::fabs(q.y), std::fabs(q.z)})) + 1e-6 * dist;
    if (!(dist > 0)) return glm::dvec3(1.0);
    return transmittance(o, v / glm::length(v), dist, medium);
}

glm::dvec3 Renderer::direct_irradiance(const SurfaceHit &hit, const glm::dvec3 &n, int medium,
                                       Rng &rng) const {
    glm::dvec3 e(0.0);
    for (const Light &l : scene_.lights) {
        const bool area = l.is_area();
        const int ns = area ? std::max(1, opt_.light_samples) : 1;
        glm::dvec3 sum(0.0);
        for (int s = 0; s < ns; ++s) {
            const LightIncidence li = sample_incidence(l, hit.p, rng);
            const double cos_s = glm::dot(n, li.wi);
            if (cos_s <= 0 || max_channel(li.irradiance) <= 0) continue;
            sum += li.irradiance * cos_s *
                   transmittance_to(hit.spawn(li.wi), hit.p + li.dist * li.wi, area, medium);
        }
        e += sum / double(ns);
    }
    return e;
}

void Renderer::trace(const Ray &ray_in, int medium, glm::dvec3 throughput, double distance, int depth,
                     Rng &rng, EstimatorStats &stats, uint64_t &segments, glm::dvec3 &out,
                     bool gather) const {
    Ray ray = ray_in;
    for (int crossings = 0; crossings < kMaxInterfaceCrossings; ++crossings) {
        SurfaceHit hit;
        bool found = accel_.intersect(ray, hit);
        double tmax = found ? hit.t : std::numeric_limits<double>::infinity();
        if (medium != kVacuum) {
            const Medium &m = scene_.media[size_t(medium)];
            // The estimate of one piece of constant extinction starting t0 along the ray.
            const auto piece = [&](double t0, double length, const glm::dvec3 &sigma_t) {
                if (!estimator_) return;
                MediumSegment s;
                s.o = t0 == 0 ? ray.o : ray.o + t0 * ray.d;
                s.d = ray.d;
                s.length = length;
                s.sigma_t = sigma_t;
                s.g = m.g;
                s.distance = distance + t0;
                s.throughput = max_channel(throughput);
                out += throughput * estimator_->radiance(s, stats);
                ++segments;
            };
            if (m.grid && !m.empty()) {
                // One query per piece of constant density (grid_medium.h), each seen through
                // the transmittance of the pieces before it (VolumeEstimator::add_pieces).
                const glm::dvec3 k = m.sigma_t();
                // One buffer a thread, filled and used here before trace() recurses: no heap
                // allocation per eye ray.
                thread_local std::vector<MediumPiece> pieces;
                pieces.clear();
                m.grid->pieces(ray.o, ray.d, 0.0, tmax, [&](double t0, double t1, double rho) {
                    pieces.push_back({t0, t1, k * rho, glm::exp(-k * (rho * (t1 - t0)))});
                });
                if (estimator_) {
                    MediumSegment s;
                    s.o = ray.o;
                    s.d = ray.d;
                    s.g = m.g;
                    s.distance = distance;
                    segments += estimator_->add_pieces(s, pieces, throughput, out, stats);
                } else {
                    for (const MediumPiece &p : pieces) throughput *= p.transmittance;
                }
            } else if (!m.empty()) {
                piece(0.0, tmax, m.sigma_t());
                throughput *= m.transmittance(tmax);
            }
        }
        if (!found || max_channel(throughput) < opt_.min_throughput) return;
        distance += hit.t;
        const Material &mat = scene_.materials[size_t(hit.material)];
        switch (mat.type) {
        case MaterialType::Absorber: return;
        case MaterialType::Emitter:
            // Seen from its emitting side (a sphere from outside, a rectangle along u x v) an
            // area light shows its radiance; its surface reflects nothing.
            if (hit.front && hit.light >= 0 && !gather)
                out += throughput * scene_.lights[size_t(hit.light)].radiance();
            return;
        case MaterialType::Interface:
            medium = hit.medium_after(medium);
            ray = {hit.spawn(ray.d), ray.d};
            continue;
        case MaterialType::Diffuse: {
            glm::dvec3 n = hit.ns_facing();
            glm::dvec3 e = direct_irradiance(hit, n, medium, rng);
            if (opt_.final_gather > 0 && !gather) {
                if (surface_) e += surface_->caustic_irradiance(hit.p, n);
                out += throughput * mat.albedo / kPi * e;
                // Cosine-distributed gather rays: the reflected radiance is albedo times
                // their mean incident radiance.
                glm::dvec3 g(0.0);
                const Frame frame(n);
                for (int i = 0; i < opt_.final_gather; ++i) {
                    const glm::dvec3 d = frame.to_world(sample_cosine_hemisphere(rng));
                    if (glm::dot(d, hit.ng_facing()) <= 0) continue;
                    trace({hit.spawn(d), d}, medium, throughput * mat.albedo, distance, depth, rng, stats,
                          segments, g, true);
                }
                out += g / double(opt_.final_gather);
                return;
            }
            if (surface_) e += surface_->irradiance(hit.p, n);
            out += throughput * mat.albedo / kPi * e;
            return;
        }
        case MaterialType::Mirror: {
            if (depth >= opt_.max_depth) return;
            glm::dvec3 d = reflect(ray.d, hit.ns_facing());
            trace({hit.spawn(d), d}, medium, throughput * mat.tint, kUnknownFootprint, depth + 1, rng, stats,
                  segments, out, gather);
            return;
        }
        case MaterialType::Dielectric: {
            if (depth >= opt_.max_depth) return;
            glm::dvec3 n = hit.ns_facing();
            double eta = hit.front ? mat.exterior_ior / mat.ior : mat.ior / mat.exterior_ior;
            double cos_i = std::min(1.0, std::fabs(glm::dot(ray.d, n)));
            double f = fresnel_dielectric(cos_i, eta);
            glm::dvec3 t;
            bool can_refract = refract(ray.d, n, eta, t);
            if (!can_refract) f = 1;
            glm::dvec3 tr = throughput * mat.tint;
            if (f * max_channel(tr) >= opt_.min_throughput) {
                glm::dvec3 d = reflect(ray.d, n);
                trace({hit.spawn(d), d}, medium, tr * f, kUnknownFootprint, depth + 1, rng, stats, segments,
                      out, gather);
            }
            if (can_refract && (1 - f) * max_channel(tr) >= opt_.min_throughput)
                trace({hit.spawn(t), t}, hit.medium_after(medium), tr * (1 - f), kUnknownFootprint, depth + 1,
                      rng, stats, segments, out, gather);
            return;
        }
        }
        return;
    }
}

glm::dvec3 Renderer::radiance(const Ray &ray, Rng &rng, EstimatorStats &stats, uint64_t &segments) const {
    if (opt_.path_trace) return path_radiance(ray, rng);
    glm::dvec3 out(0.0);
    trace(ray, camera_medium_, glm::dvec3(1.0), 0.0, 0, rng, stats, segments, out);
    return out;
}

RenderResult Renderer::render(const std::function<void(uint64_t, uint64_t)> &progress) const {
    double t0 = now_seconds(), c0 = process_cpu_seconds();
    RenderResult res;
    res.image = Image(camera_.width, camera_.height);
    if (opt_.time_map) res.time_map = Image(camera_.width, camera_.height);
    const int tile = std::max(1, opt_.tile);
    const int tx = (opt_.x1 - opt_.x0 + tile - 1) / tile, ty = (opt_.y1 - opt_.y0 + tile - 1) / tile;
    const uint64_t total = uint64_t(opt_.x1 - opt_.x0) * uint64_t(opt_.y1 - opt_.y0);
    const int strata = int(std::lround(std::sqrt(double(opt_.spp))));
    const bool stratified = strata * strata == opt_.spp && opt_.spp > 1;
    std::atomic<uint64_t> done{0};
    std::mutex mu;
    tbb::parallel_for(tbb::blocked_range<int>(0, tx * ty, 1), [&](const tbb::blocked_range<int> &r) {
        EstimatorStats stats;
        uint64_t segments = 0, samples = 0;
        for (int ti = r.begin(); ti != r.end(); ++ti) {
            int xa = opt_.x0 + (ti % tx) * tile, ya = opt_.y0 + (ti / tx) * tile;
            int xb = std::min(xa + tile, opt_.x1), yb = std::min(ya + tile, opt_.y1);
            for (int y = ya; y < yb; ++y)
                for (int x = xa; x < xb; ++x) {
                    auto start = std::chrono::steady_clock::now();
                    Rng rng(opt_.seed, uint64_t(y) * uint64_t(camera_.width) + uint64_t(x));
                    glm::dvec3 sum(0.0);
                    for (int s = 0; s < opt_.spp; ++s) {
                        double jx = 0.5, jy = 0.5;
                        if (stratified) {
                            jx = (s % strata + rng.uniform()) / strata;
                            jy = (s / strata + rng.uniform()) / strata;
                        } else if (opt_.spp > 1) {
                            jx = rng.uniform();
                            jy = rng.uniform();
                        }
                        sum += radiance(camera_.ray(x + jx, y + jy), rng, stats, segments);
                    }
                    samples += uint64_t(opt_.spp);
                    glm::dvec3 v = sum / double(opt_.spp);
                    float *px = res.image.at(x, y);
                    px[0] = float(v.x);
                    px[1] = float(v.y);
                    px[2] = float(v.z);
                    if (opt_.time_map) {
                        float secs = float(
                            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
                        float *tp = res.time_map.at(x, y);
                        tp[0] = tp[1] = tp[2] = secs;
                    }
                }
            uint64_t d =
                done.fetch_add(uint64_t(xb - xa) * uint64_t(yb - ya)) + uint64_t(xb - xa) * uint64_t(yb - ya);
            if (progress) progress(d, total);
        }
        std::lock_guard<std::mutex> lock(mu);
        res.stats += stats;
        res.segments += segments;
        res.samples += samples;
    });
    res.seconds = now_seconds() - t0;
    res.cpu_seconds = process_cpu_seconds() - c0;
    return res;
}

}  // namespace vp

// bench-rays SCENE N [THREADS]: the baseline for bench_photon_shoot.sh. Casts N closest-hit rays from
// uniform points in the scene's bounds in uniform directions, in parallel chunks like
// photon-shoot, and prints "rays_per_second R" on stdout.
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <tbb/parallel_for.h>
#include <tbb/combinable.h>
#include <tbb/global_control.h>
#include <memory>

#include "scene/accel.h"
#include "util/rng.h"
#include "util/sampling.h"
#include "scene/scene.h"
#include "util/test_draws.h"

int main(int argc, char **argv) {
    if (argc != 3 && argc != 4) {
        std::fprintf(stderr, "usage: bench-rays SCENE N [THREADS]\n");
        return 2;
    }
    int threads = argc == 4 ? std::atoi(argv[3]) : 0;
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      size_t(threads));
    try {
        vp::Scene scene = vp::load_scene(argv[1]);
        vp::Accel accel(scene);
        glm::dvec3 lo, hi;
        if (!scene.bounds(lo, hi)) lo = glm::dvec3(-1), hi = glm::dvec3(1);
        uint64_t n = std::strtoull(argv[2], nullptr, 10), chunk = 1024;
        tbb::combinable<uint64_t> hits([] { return uint64_t(0); });
        auto t0 = std::chrono::steady_clock::now();
        tbb::parallel_for(uint64_t(0), (n + chunk - 1) / chunk, [&](uint64_t c) {
            vp::set_flush_denormals();
            vp::Rng rng(1, c);
            uint64_t &h = hits.local();
            for (uint64_t i = c * chunk; i < std::min(n, (c + 1) * chunk); ++i) {
                glm::dvec3 o = lo + (hi - lo) * vp::draw_vec3([&] { return rng.uniform(); });
                vp::SurfaceHit hit;
                h += accel.intersect({o, vp::sample_sphere(rng)}, hit);
            }
        });
        double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("rays_per_second %.6g\nhit_fraction %.4f\n", double(n) / s,
                    double(hits.combine(std::plus<uint64_t>())) / double(n));
    } catch (const std::exception &e) {
        std::fprintf(stderr, "bench-rays: %s\n", e.what());
        return 1;
    }
    return 0;
}

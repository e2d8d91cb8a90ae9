// Scratch (issue 16 bias hunt): brute-force GMM render with the per-Gaussian phase term
// replaced by one experiment at a time.
//   xrender SCENE GMM MODE OUT [PHOTONS] [x0,y0,x1,y1]
// MODE hg: as gmm-render (HG reading); vmf: the stored lobes read literally as vMF + uniform, by
// the exact Funk-Hecke series; oracle: the phase averaged over the directions of the photons
// soft-assigned to the Gaussian (pi N(x) v(w), joint term as the E-step, kappa cap 100);
// oracle-pos: the same soft assignment by position only; hgm: the HG reading from the oracle's
// exact per-Gaussian moments (m1, m2 of direct and scattered) instead of the stored lobes.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "io/gmm_file.h"
#include "io/image.h"
#include "io/photon_file.h"
#include "render/lod.h"
#include "render/render.h"
#include "render/test_phase_lobe_series.h"
#include "scene/accel.h"
#include "scene/medium.h"
#include "scene/scene.h"
#include "util/vmf.h"

using namespace vp;
struct OP {
    float w, o[3];
};
static int mode = 0;  // 0 hg, 1 vmf, 2 oracle, 3 hgm, 4 direct vmf + scattered hg
struct VmfCoef {
    std::vector<double> a;  // (2l+1)/(4pi) g^l a_l
};
struct X : VolumeEstimator {
    std::vector<PreparedGaussian> g;
    std::vector<Gaussian> raw;
    std::vector<std::vector<OP>> lists;
    std::vector<double> listw;
    std::vector<std::array<VmfCoef, 2>> coef;
    double gg = 0.8;
    std::string name() const override { return "x"; }
    static double series(const VmfCoef &c, double x) {
        double p0 = 1, p1 = x, s = c.a[0] + (c.a.size() > 1 ? c.a[1] * x : 0);
        for (size_t l = 2; l < c.a.size(); ++l) {
            double p2 = ((2 * l - 1) * x * p1 - (l - 1) * p0) / l;
            s += c.a[l] * p2;
            p0 = p1;
            p1 = p2;
        }
        return s;
    }
    double phase(size_t i, const MediumSegment &s) const {
        const glm::dvec3 v = -s.d;
        if (mode == 0 || mode == 3) return lobes_phase(s.g, g[i].direct, g[i].direct_lobe, g[i].lobe, v);
        if (mode == 1 || mode == 4) {
            const Gaussian &G = raw[i];
            auto one = [&](const Lobe &l, const VmfCoef &c) {
                return l.alpha * series(c, glm::dot(l.mu, v)) + (1 - l.alpha) * kIsotropicPhase;
            };
            const double sc = mode == 4 ? hg_lobe_phase(s.g, g[i].lobe, v) : one(G.lobe, coef[i][1]);
            return G.direct > 0 ? G.direct * one(G.direct_lobe, coef[i][0]) + (1 - G.direct) * sc : sc;
        }
        if (listw[i] <= 0) return lobes_phase(s.g, g[i].direct, g[i].direct_lobe, g[i].lobe, v);
        double acc = 0;
        for (const OP &p : lists[i]) acc += p.w * hg_phase(s.g, p.o[0] * v.x + p.o[1] * v.y + p.o[2] * v.z);
        return acc / listw[i];
    }
    glm::dvec3 radiance(const MediumSegment &s, EstimatorStats &st) const override {
        glm::dvec3 l(0.0);
        for (size_t i = 0; i < g.size(); ++i) {
            RayQuadratic q = ray_quadratic(g[i].rg, s.o, s.d);
            if (q.m2 > 40) continue;
            glm::dvec3 I = segment_integral_rgb(g[i].rg, q, s.sigma_t, 0.0, s.length);
            if (!(max_channel(I) > 0)) continue;
            const double f = s.g == 0 ? kIsotropicPhase : phase(i, s);
            l += f * g[i].power * I;
        }
        st.integrals += g.size();
        return l;
    }
};

static VmfCoef make_coef(double g, double kappa) {
    VmfCoef c;
    int L = test::phase_lobe_series_terms(g);
    std::vector<double> a = test::vmf_legendre_coefficients(kappa, L);
    double gl = 1;
    for (int l = 0; l < L && l < int(a.size()); ++l) {
        c.a.push_back((2 * l + 1) * kIsotropicPhase * gl * a[l]);
        gl *= g;
    }
    return c;
}

int main(int argc, char **argv) {
    if (argc < 5) return 2;
    std::string m = argv[3];
    int joint = 1;
    if (m == "hg") mode = 0;
    else if (m == "vmf") mode = 1;
    else if (m == "oracle") mode = 2;
    else if (m == "oracle-pos") mode = 2, joint = 0;
    else if (m == "hgm") mode = 3;
    else if (m == "mix") mode = 4;
    else return 2;
    Scene scene = load_scene(argv[1]);
    Camera cam = scene.require_camera();
    scene.camera = Camera(cam.position, cam.position + cam.forward, cam.up, cam.vfov_degrees, 320, 240);
    Accel accel(scene);
    Gmm gmm = read_gmm(argv[2]);
    X x;
    x.raw = gmm.components;
    const size_t K = x.raw.size();
    for (size_t i = 0; i < K; ++i) x.g.push_back(prepare_gaussian(x.raw[i], i));
    if (mode == 1 || mode == 4)
        for (size_t i = 0; i < K; ++i)
            x.coef.push_back({make_coef(0.8, x.raw[i].direct_lobe.kappa), make_coef(0.8, x.raw[i].lobe.kappa)});
    if (mode == 2 || mode == 3) {
        PhotonSet ps = read_photons(argv[5]);
        std::vector<Sym3> prec(K);
        std::vector<double> lognorm(K), dc(K, 0.0);
        std::vector<glm::dvec3> db(K, glm::dvec3(0.0));
        glm::dvec3 lo(1e30), hi(-1e30);
        const double cut = 3.5;
        for (size_t s = 0; s < K; ++s) {
            const auto &G = x.raw[s];
            Cholesky c(G.cov);
            prec[s] = c.inverse();
            lognorm[s] = std::log(std::max(G.weight, 1e-300)) - 0.5 * c.log_det();
            lo = glm::min(lo, G.mean);
            hi = glm::max(hi, G.mean);
            const glm::dvec3 Ew = G.direct * lobe_resultant(G.direct_lobe) + (1 - G.direct) * lobe_resultant(G.lobe);
            const double r = glm::length(Ew), k = std::min(vmf_kappa(r), 100.0);
            if (joint && r > 0) {
                db[s] = k / r * Ew;
                dc[s] = k < 1e-6 ? 0.0 : std::log(2 * k) - k - std::log1p(-std::exp(-2 * k));
            }
        }
        lo -= 1.0;
        hi += 1.0;
        const int R = 64;
        glm::dvec3 cs = (hi - lo) / double(R);
        std::vector<std::vector<uint32_t>> grid(size_t(R) * R * R);
        auto cell = [&](const glm::dvec3 &p, int a) { return std::clamp(int((p[a] - lo[a]) / cs[a]), 0, R - 1); };
        for (size_t s = 0; s < K; ++s) {
            const auto &G = x.raw[s];
            glm::dvec3 hw(cut * std::sqrt(G.cov.xx), cut * std::sqrt(G.cov.yy), cut * std::sqrt(G.cov.zz));
            int i0[3], i1[3];
            for (int a = 0; a < 3; ++a) i0[a] = cell(G.mean - hw, a), i1[a] = cell(G.mean + hw, a);
            for (int i = i0[0]; i <= i1[0]; ++i)
                for (int j = i0[1]; j <= i1[1]; ++j)
                    for (int k = i0[2]; k <= i1[2]; ++k) grid[(size_t(i) * R + j) * R + k].push_back(uint32_t(s));
        }
        x.lists.resize(K);
        x.listw.assign(K, 0.0);
        // exact moments per Gaussian and class, for hgm
        std::vector<std::array<double, 2>> W(K, {0, 0}), M2(K, {0, 0});
        std::vector<std::array<glm::dvec3, 2>> D(K, {glm::dvec3(0.0), glm::dvec3(0.0)});
        std::vector<std::array<Sym3, 2>> DD(K);
        std::vector<double> rho;
        size_t orphans = 0;
        for (const Photon &p : ps.photons) {
            if (p.flags & kPhotonSurface) continue;
            glm::dvec3 xp(p.pos), w(p.dir);
            double pw = (p.power.x + p.power.y + p.power.z) / 3.0;
            const auto &cand = grid[(size_t(cell(xp, 0)) * R + cell(xp, 1)) * R + cell(xp, 2)];
            rho.assign(cand.size(), 0.0);
            double best = -1e300;
            for (size_t c = 0; c < cand.size(); ++c) {
                const size_t s = cand[c];
                double m2 = prec[s].quad(xp - x.raw[s].mean);
                rho[c] = m2 > cut * cut ? -1e300 : lognorm[s] - 0.5 * m2 + dc[s] + glm::dot(db[s], w);
                best = std::max(best, rho[c]);
            }
            if (best < -1e299) {
                ++orphans;
                continue;
            }
            double sum = 0;
            for (auto &r : rho) sum += (r = r < -1e299 ? 0 : std::exp(r - best));
            const int cls = p.depth == 0 ? 0 : 1;
            for (size_t c = 0; c < cand.size(); ++c) {
                const double q = rho[c] / sum;
                if (q < 1e-3) continue;
                const size_t s = cand[c];
                x.lists[s].push_back({float(q * pw), {float(w.x), float(w.y), float(w.z)}});
                x.listw[s] += q * pw;
                W[s][cls] += q * pw;
                D[s][cls] += q * pw * w;
                DD[s][cls] += Sym3::outer(w) * (q * pw);
            }
        }
        fprintf(stderr, "orphans %zu of %zu\n", orphans, ps.photons.size());
        if (mode == 3) {
            double dsum = 0, n = 0;
            for (size_t s = 0; s < K; ++s) {
                const double Wt = W[s][0] + W[s][1];
                if (!(Wt > 0)) continue;
                Lobe l, dl;
                double dir;
                lobes_from_sums(Wt, D[s][0] + D[s][1], DD[s][0] + DD[s][1], W[s][0], D[s][0], DD[s][0], l, dl, dir);
                dsum += std::fabs(dir - x.raw[s].direct);
                n += 1;
                x.g[s].lobe = prepare_hg_lobe(l);
                x.g[s].direct_lobe = prepare_hg_lobe(dl);
                x.g[s].direct = dir;
            }
            fprintf(stderr, "mean |direct - stored| %.4f\n", dsum / n);
        }
    }
    RenderOptions ro;
    if (argc > 6) {
        int c[4];
        if (sscanf(argv[6], "%d,%d,%d,%d", &c[0], &c[1], &c[2], &c[3]) != 4) return 2;
        ro.x0 = c[0], ro.y0 = c[1], ro.x1 = c[2], ro.y1 = c[3];
    }
    Renderer r(scene, accel, &x, nullptr, ro);
    RenderResult res = r.render();
    Image img = res.image;
    if (argc > 6) img = data_window(res.image, ro.x0, ro.y0, ro.x1, ro.y1);
    write_exr(argv[4], img);
    fprintf(stderr, "%.1f s\n", res.seconds);
}

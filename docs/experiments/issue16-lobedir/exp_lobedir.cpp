// Throwaway feasibility check (issue 16 / method.md §2.4): per-Gaussian linear regression of
// the photons' directions on position, from photons soft-assigned to a fitted GMM.
// Output: per Gaussian, per lobe (0 direct, 1 scattered): W, Eω(3), x0(3), B(9 row-major ω×x),
// B = C Σ⁻¹ with C = E[(ω − Eω)(x − Ex)ᵀ] and Σ the Gaussian's covariance (class_cov 0) or the
// class's own position covariance (1). Soft assignment by π_s N(x; μ_s, Σ_s) within Mahalanobis
// `cut`; an optional sixth argument writes the per-Gaussian photon lists (r > 0.02) for the
// oracle renders of lod-hack.patch.
// Build: see README.md here.
#include <cmath>
#include <cstdio>
#include <vector>
#include <array>
#include "io/gmm_file.h"
#include "io/photon_file.h"
#include "util/linalg.h"

using namespace vp;
struct Acc {
    double W = 0;
    glm::dvec3 So{0.0}, Sx{0.0};
    double Sxo[3][3] = {};  // Σ (ω_i)(x_j)
    double Sxx[3][3] = {};
};
int main(int argc, char **argv) {
    if (argc < 4) {
        fprintf(stderr, "usage: exp PHOTONS GMM OUT [class_cov 0|1] [cut]\n");
        return 2;
    }
    int class_cov = argc > 4 ? atoi(argv[4]) : 0;
    double cut = argc > 5 ? atof(argv[5]) : 3.5;
    PhotonSet ps = read_photons(argv[1]);
    Gmm gmm = read_gmm(argv[2]);
    const size_t K = gmm.components.size();
    std::vector<Sym3> prec(K);
    std::vector<double> lognorm(K);
    glm::dvec3 lo(1e30), hi(-1e30);
    for (size_t s = 0; s < K; ++s) {
        const auto &g = gmm.components[s];
        Cholesky c(g.cov);
        prec[s] = c.inverse();
        lognorm[s] = std::log(std::max(g.weight, 1e-300)) - 0.5 * c.log_det();
        lo = glm::min(lo, g.mean);
        hi = glm::max(hi, g.mean);
    }
    lo -= 1.0;
    hi += 1.0;
    const int R = 64;
    glm::dvec3 cs = (hi - lo) / double(R);
    std::vector<std::vector<uint32_t>> grid(size_t(R) * R * R);
    auto cell = [&](const glm::dvec3 &x, int a) { return std::clamp(int((x[a] - lo[a]) / cs[a]), 0, R - 1); };
    for (size_t s = 0; s < K; ++s) {
        const auto &g = gmm.components[s];
        glm::dvec3 hw(cut * std::sqrt(g.cov.xx), cut * std::sqrt(g.cov.yy), cut * std::sqrt(g.cov.zz));
        int i0[3], i1[3];
        for (int a = 0; a < 3; ++a) {
            i0[a] = cell(g.mean - hw, a);
            i1[a] = cell(g.mean + hw, a);
        }
        for (int i = i0[0]; i <= i1[0]; ++i)
            for (int j = i0[1]; j <= i1[1]; ++j)
                for (int k = i0[2]; k <= i1[2]; ++k) grid[(size_t(i) * R + j) * R + k].push_back(uint32_t(s));
    }
    std::vector<std::array<Acc, 2>> acc(K);
    std::vector<double> rho;
    struct OP {
        float w, o[3], x[3];
    };
    std::vector<std::vector<OP>> lists(K);
    size_t orphans = 0;
    for (const Photon &p : ps.photons) {
        if (p.flags & kPhotonSurface) continue;
        glm::dvec3 x(p.pos), w(p.dir);
        double pw = (p.power.x + p.power.y + p.power.z) / 3.0;
        const auto &cand = grid[(size_t(cell(x, 0)) * R + cell(x, 1)) * R + cell(x, 2)];
        rho.assign(cand.size(), 0.0);
        double best = -1e300;
        for (size_t c = 0; c < cand.size(); ++c) {
            glm::dvec3 d = x - gmm.components[cand[c]].mean;
            double m2 = prec[cand[c]].quad(d);
            rho[c] = m2 > cut * cut ? -1e300 : lognorm[cand[c]] - 0.5 * m2;
            best = std::max(best, rho[c]);
        }
        if (best < -1e299) {
            ++orphans;
            continue;
        }
        double sum = 0;
        for (auto &r : rho) {
            r = r < -1e299 ? 0 : std::exp(r - best);
            sum += r;
        }
        int cls = p.depth == 0 ? 0 : 1;
        for (size_t c = 0; c < cand.size(); ++c) {
            if (rho[c] == 0) continue;
            double r = rho[c] / sum * pw;
            Acc &A = acc[cand[c]][cls];
            glm::dvec3 d = x - gmm.components[cand[c]].mean;
            A.W += r;
            A.So += r * w;
            A.Sx += r * d;
            if (rho[c] / sum > 0.02)
                lists[cand[c]].push_back(
                    {float(r), {float(w.x), float(w.y), float(w.z)}, {float(x.x), float(x.y), float(x.z)}});
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j) {
                    A.Sxo[i][j] += r * w[i] * d[j];
                    A.Sxx[i][j] += r * d[i] * d[j];
                }
        }
    }
    FILE *f = fopen(argv[3], "wb");
    double explained = 0, total = 0, Wall = 0;
    for (size_t s = 0; s < K; ++s) {
        const auto &g = gmm.components[s];
        for (int cls = 0; cls < 2; ++cls) {
            const Acc &A = acc[s][cls];
            double out[16] = {};
            out[0] = A.W;
            if (A.W > 0) {
                glm::dvec3 Eo = A.So / A.W, Ex = A.Sx / A.W;
                dmat3 C(0.0), S(0.0);  // glm column-major: C[col][row]
                for (int i = 0; i < 3; ++i)
                    for (int j = 0; j < 3; ++j) {
                        C[j][i] = A.Sxo[i][j] / A.W - Eo[i] * Ex[j];
                        S[j][i] = A.Sxx[i][j] / A.W - Ex[i] * Ex[j];
                    }
                dmat3 Sig = class_cov ? S : g.cov.mat();
                glm::dvec3 x0 = class_cov ? Ex : glm::dvec3(0.0);
                dmat3 B = C * glm::inverse(Sig);
                if (!std::isfinite(B[0][0]) || glm::determinant(Sig) <= 0) B = dmat3(0.0);
                out[1] = Eo.x;
                out[2] = Eo.y;
                out[3] = Eo.z;
                glm::dvec3 X0 = g.mean + x0;
                out[4] = X0.x;
                out[5] = X0.y;
                out[6] = X0.z;
                for (int i = 0; i < 3; ++i)
                    for (int j = 0; j < 3; ++j) out[7 + 3 * i + j] = B[j][i];
                // tr(B Σ Bᵀ) against 1 - |Eω|²
                dmat3 BSB = B * Sig * glm::transpose(B);
                explained += A.W * (BSB[0][0] + BSB[1][1] + BSB[2][2]);
                total += A.W * (1 - glm::dot(Eo, Eo));
                Wall += A.W;
            }
            fwrite(out, sizeof(double), 16, f);
        }
    }
    fclose(f);
    if (argc > 6) {
        FILE *o = fopen(argv[6], "wb");
        for (size_t s2 = 0; s2 < K; ++s2) {
            uint32_t n = uint32_t(lists[s2].size());
            fwrite(&n, 4, 1, o);
        }
        for (size_t s2 = 0; s2 < K; ++s2) fwrite(lists[s2].data(), sizeof(OP), lists[s2].size(), o);
        fclose(o);
    }
    fprintf(stderr, "K %zu, photons %zu, orphans %zu; weighted tr(BΣBᵀ) %.4f of 1-|Eω|² %.4f (W %.4g)\n", K,
            ps.photons.size(), orphans, explained / Wall, total / Wall, Wall);
}

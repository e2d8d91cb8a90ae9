#include "fit/em.h"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <cmath>
#include <limits>
#include <queue>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "util/fast_exp.h"
#include "util/vmf.h"

namespace vp {

namespace {
constexpr double kLog2Pi = 1.8378770664093453;
// Cells per work chunk. Fixed (not derived from the thread count), and chunk results are
// combined in chunk order, so every sum is the same whatever the number of threads.
constexpr size_t kChunkCells = 256;

// A component's sums over its cells. The direction sums (a DirectionSums of responsibility-weighted
// cell sums, W0 the direct weight) are apart, so that a fit without lobes touches 104 bytes a
// pair, not 256 (the dense per-thread arrays stay in cache).
struct Acc {
    double R = 0;
    glm::dvec3 S1{0.0};
    Sym3 S2;
    glm::dvec3 phi{0.0};
};

struct ChunkOut {
    std::vector<std::pair<uint32_t, Acc>> acc;
    std::vector<DirectionSums> dir;  // beside acc, with lobes
    double F = 0;
    size_t pairs = 0, isolated = 0, evaluated = 0;
};

// Candidate lists for the cut cells of one chunk, visited in node order. The chunk's cells all
// lie under their lowest common ancestor: one BVH query gives the Gaussians whose influence
// boxes overlap that ancestor's photon bounds, and each node on the way down keeps the part of
// its parent's list that overlaps its own bounds (bounds nest), so a list along a path is
// shared by every cell below it. A cell's list is exactly what a BVH query with its own bounds
// would return; cells that no box reaches ("isolated") see every live Gaussian.
class CandidateWalker {
public:
    void begin(const CellTree &tree, const Mixture &mix, const EmOptions &opt, int32_t first, int32_t last) {
        tree_ = &tree;
        mix_ = &mix;
        cull_ = opt.cull;
        top_ = 0;
        if (!cull_) return;
        int32_t a = first, b = last;
        while (a != b) {
            if (tree.node(a).depth >= tree.node(b).depth)
                a = tree.node(a).parent;
            else
                b = tree.node(b).parent;
        }
        Level &l = level(0);
        l.node = a;
        l.end = subtree_end(a);
        l.list.clear();
        const CellNode &n = tree.node(a);
        mix.bvh.query(Box{n.lo, n.hi}, [&](uint32_t s) { l.list.push_back(s); });
        top_ = 1;
    }

    // The candidates of cut cell c; *isolated tells whether no influence box reached it.
    const std::vector<uint32_t> &get(int32_t c, bool *isolated) {
        *isolated = false;
        if (!cull_) return mix_->live_ids;
        const CellTree &t = *tree_;
        // Pop to the deepest stacked node on c's path (the chunk ancestor always is): in
        // preorder a subtree is an index range, so no parent chain is walked for the test.
        while (top_ > 1 && !(stack_[top_ - 1].node <= c && c < stack_[top_ - 1].end)) --top_;
        path_.clear();
        for (int32_t x = c; x != stack_[top_ - 1].node; x = t.node(x).parent) path_.push_back(x);
        if (stack_.size() < top_ + path_.size() + 1) stack_.resize(top_ + path_.size() + 1);
        // Every other node on the way down keeps a list (c, its grandparent, ...): a node's
        // list is what its nearest listed ancestor's list overlaps (bounds nest), whichever
        // ancestors are listed. Near the cut the lists shrink little per level, so filtering
        // the grandparent's list for each of two children costs less than filtering it for
        // their parent and then the parent's for each child. Same lists, less work.
        int32_t end = stack_[top_ - 1].end;
        for (size_t k = path_.size(); k-- > 0;) {
            const int32_t x = path_[k];
            const CellNode &n = t.node(x);
            const int32_t p = n.parent;
            // A left child (the node after its parent) ends where its sibling begins; a
            // right child ends where its parent does.
            end = x == p + 1 ? t.node(p).right : end;
            if (k % 2) continue;
            const Level &up = stack_[top_ - 1];
            Level &l = level(top_);
            l.node = x;
            l.end = end;
            l.list.clear();
            filter(up.list, Box{n.lo, n.hi}, l.list);
            ++top_;
        }
        const std::vector<uint32_t> &mine = stack_[top_ - 1].list;
        if (!mine.empty()) return mine;
        *isolated = true;
        return mix_->live_ids;
    }

private:
    // Branch-free (the overlap test is a coin flip for the branch predictor), four lanes.
    void filter(const std::vector<uint32_t> &in, const Box &b, std::vector<uint32_t> &out) const {
        out.resize(in.size());
        const PaddedBox *boxes = mix_->padded.data();
        size_t n = 0;
#if defined(__SSE2__)
        __m128 qlo = _mm_setr_ps(b.lo.x, b.lo.y, b.lo.z, 0.f), qhi = _mm_setr_ps(b.hi.x, b.hi.y, b.hi.z, 0.f);
        for (uint32_t s : in) {
            const PaddedBox &g = boxes[s];
            __m128 ok =
                _mm_and_ps(_mm_cmple_ps(_mm_load_ps(g.lo), qhi), _mm_cmple_ps(qlo, _mm_load_ps(g.hi)));
            out[n] = s;
            n += _mm_movemask_ps(ok) == 0xF;
        }
#else
        for (uint32_t s : in) {
            const PaddedBox &g = boxes[s];
            out[n] = s;
            n += (g.lo[0] <= b.hi.x) & (b.lo.x <= g.hi[0]) & (g.lo[1] <= b.hi.y) & (b.lo.y <= g.hi[1]) &
                 (g.lo[2] <= b.hi.z) & (b.lo.z <= g.hi[2]);
        }
#endif
        out.resize(n);
    }
    struct Level {
        int32_t node = -1, end = -1;  // the subtree of node is the preorder range [node, end)
        std::vector<uint32_t> list;
    };
    // One past the last node of a's subtree: where the right sibling of the first ancestor
    // (or a itself) that is a left child begins.
    int32_t subtree_end(int32_t a) const {
        const CellTree &t = *tree_;
        for (int32_t x = a, p = t.node(a).parent; p >= 0; x = p, p = t.node(p).parent)
            if (x == p + 1) return t.node(p).right;
        return int32_t(t.nodes().size());
    }
    Level &level(size_t i) {
        if (stack_.size() <= i) stack_.resize(i + 1);
        return stack_[i];
    }
    const CellTree *tree_ = nullptr;
    const Mixture *mix_ = nullptr;
    bool cull_ = true;
    std::vector<Level> stack_;
    size_t top_ = 0;
    std::vector<int32_t> path_;
};

struct Scratch {
    std::vector<Acc> dense;
    std::vector<DirectionSums> dense_dir;  // with lobes
    std::vector<uint8_t> mark;
    std::vector<uint32_t> touched;
    std::vector<double> ell;
    std::vector<uint32_t> kept;  // cell_responsibilities' kept pairs
    CandidateWalker walker;
    void reset(size_t k, bool lobes) {
        if (dense.size() != k) {
            dense.assign(k, Acc());
            mark.assign(k, 0);
        }
        if (lobes && dense_dir.size() != k) dense_dir.assign(k, DirectionSums());
        touched.clear();
    }
};

// ℓ_As for the candidates, then log-sum-exp. On return kept[0, n) (n the count returned in
// *n_kept) are the positions j of the candidates within the culling window, ascending, ell[j]
// exp(ℓ_As − max) for those (other entries of ell are left stale), *inv_sum the factor that
// turns them into responsibilities, and the result is LSE_s ℓ_As. Only the kept pairs get an
// exp: with lobes three quarters of the candidates fall below the window.
double cell_responsibilities(const CellStats &st, const Mixture &mix, const std::vector<uint32_t> &cand,
                             double window, std::vector<double> &ell, std::vector<uint32_t> &kept,
                             size_t *n_kept = nullptr, double *inv_sum = nullptr,
                             const glm::dvec3 *dbar = nullptr) {
    CellTerm t = cell_term(st, mix.origin);
    ell.resize(cand.size());
    double best = -std::numeric_limits<double>::infinity();
    double *l = ell.data();
    const EvalTerm *ev = mix.eval.data();
    // The pair's term, spatial and direction parts at once, as the dot product of its 14
    // numbers (EvalTerm's c, b, h, dc, db) with the cell's (1, m', S', 1, d̄), two lanes at a
    // time, in place of the spatial sum and then the direction term one after the other (with
    // lobes the whole fit takes about 5% less CPU; without them the same).
    static_assert(offsetof(EvalTerm, c) == 0 && offsetof(EvalTerm, b) == 8 && offsetof(EvalTerm, h) == 32 &&
                      offsetof(EvalTerm, dc) == 80 && offsetof(EvalTerm, db) == 88,
                  "EvalTerm's first 14 doubles are the pair loop's");
    typedef double v2d __attribute__((vector_size(16)));
    // clang-format off
    const double T[14] = {1, t.m.x, t.m.y, t.m.z, t.s[0], t.s[1], t.s[2], t.s[3], t.s[4], t.s[5],
                          dbar ? 1.0 : 0.0, dbar ? dbar->x : 0.0, dbar ? dbar->y : 0.0, dbar ? dbar->z : 0.0};
    // clang-format on
    v2d tv[7];
    std::memcpy(tv, T, sizeof tv);
    for (size_t j = 0; j < cand.size(); ++j) {
        v2d e[7];
        std::memcpy(e, &ev[cand[j]], sizeof e);
        const v2d sum = ((e[0] * tv[0] + e[1] * tv[1]) + (e[2] * tv[2] + e[3] * tv[3])) +
                        ((e[4] * tv[4] + e[5] * tv[5]) + e[6] * tv[6]);
        const double v = sum[0] + sum[1];
        l[j] = v;
        best = std::max(best, v);
    }
    if (!std::isfinite(best)) return best;
    // The window's test branch-free (with lobes a coin flip for a branch), then the exps of the
    // kept pairs alone, summed in candidate order: the culled pairs' zeros added nothing.
    kept.resize(cand.size());
    uint32_t *k = kept.data();
    size_t n = 0;
    for (size_t j = 0; j < cand.size(); ++j) {
        k[n] = uint32_t(j);
        n += l[j] - best >= -window;
    }
    double sum = 0;
    for (size_t i = 0; i < n; ++i) {
        const double v = exp_nonpositive(l[k[i]] - best);
        l[k[i]] = v;
        sum += v;
    }
    if (n_kept) *n_kept = n;
    if (inv_sum) *inv_sum = 1.0 / sum;
    return best + std::log(sum);
}

constexpr double kNoWindow = std::numeric_limits<double>::infinity();

// A cell's mean direction of travel for the joint term, in `out`; null when not joint.
const glm::dvec3 *mean_dir(const CellTree &tree, const Mixture &mix, int32_t node, const CellStats &st,
                           glm::dvec3 &out) {
    if (!mix.joint || !tree.has_directions() || !(st.W > 0)) return nullptr;
    out = tree.directions(node).D / st.W;
    return &out;
}

size_t chunk_count(size_t cells) { return (cells + kChunkCells - 1) / kChunkCells; }

void reseed(Mixture &mix, double W_tot, std::vector<uint32_t> dead, IterationStats &st,
            const EmOptions &opt) {
    // Max-heap of live components by R·tr(Σ): heavy and spread out first.
    using Item = std::pair<double, uint32_t>;
    auto score = [&](uint32_t s) { return mix.c[s].weight * W_tot * mix.c[s].cov.trace(); };
    std::priority_queue<Item> heap;
    for (uint32_t s = 0; s < mix.c.size(); ++s)
        if (mix.c[s].alive) heap.push({score(s), s});
    for (uint32_t d : dead) {
        if (heap.empty()) break;
        uint32_t s = heap.top().second;
        heap.pop();
        EmComponent &a = mix.c[s], &b = mix.c[d];
        Eigen3 e(a.cov);
        double l1 = e.values[2];
        glm::dvec3 axis = e.vectors[2];
        glm::dvec3 off = axis * (0.5 * std::sqrt(std::max(l1, 0.0)));
        // The two halves keep the parent's first two moments: each loses ¼λ₁ along the axis.
        Sym3 cov =
            regularise_covariance(a.cov - Sym3::outer(axis) * (0.25 * l1), opt.cov_floor, opt.max_condition);
        glm::dvec3 power = (a.power + b.power) * 0.5;
        b = a;
        a.mean += off;
        b.mean -= off;
        a.cov = b.cov = cov;
        a.weight = b.weight = a.weight * 0.5;
        a.power = b.power = power;
        b.alive = true;
        heap.push({score(s), s});
        heap.push({score(d), d});
        ++st.reseeded;
    }
}

// The prior's pseudo-cells (TemporalPrior) into the accumulators, about the old means like the
// cells, and their term into the bound F at the incoming parameters. blended[s]: component s
// got a pseudo-cell. Returns the pseudo-cells' weight.
double add_prior(const Mixture &mix, const TemporalPrior &p, double W_tot, std::vector<Acc> &acc,
                 std::vector<DirectionSums> &dir, double &F, std::vector<uint8_t> &blended) {
    double added = 0;
    blended.assign(acc.size(), 0);
    for (size_t s = 0; s < std::min(acc.size(), p.c.size()); ++s) {
        const EmComponent &q = p.c[s];
        // A component the prior supports never dies, so one dead here had no support there.
        if (!q.alive || !(q.weight > 0) || !mix.c[s].alive) continue;
        blended[s] = 1;
        const double r0 = p.strength * q.weight * W_tot;
        CellStats pseudo;  // one unit of weight; r0 scales its term and its statistics
        pseudo.W = 1;
        pseudo.m = q.mean;
        pseudo.M2 = q.cov;
        F += r0 * cell_log_term(mix.eval[s], cell_term(pseudo, mix.origin));
        const glm::dvec3 d = q.mean - mix.eval[s].mean;
        Acc &a = acc[s];
        a.R += r0;
        a.S1 += d * r0;
        a.S2 += (q.cov + Sym3::outer(d)) * r0;
        added += r0;
        if (dir.empty()) continue;
        DirectionSums &b = dir[s];
        const double r_dir = r0 * q.direct, r_sca = r0 - r_dir;
        b.W0 += r_dir;
        b.D0 += lobe_resultant(q.direct_lobe) * r_dir;
        b.DD0 += lobe_second_moment(q.direct_lobe) * r_dir;
        b.D += lobe_resultant(q.direct_lobe) * r_dir + lobe_resultant(q.lobe) * r_sca;
        b.DD += lobe_second_moment(q.direct_lobe) * r_dir + lobe_second_moment(q.lobe) * r_sca;
    }
    return added;
}
}  // namespace

Mixture Mixture::from_gaussians(const std::vector<Gaussian> &g) {
    Mixture m;
    m.c.resize(g.size());
    double total = 0;
    for (const auto &x : g) total += x.weight;
    for (size_t i = 0; i < g.size(); ++i) {
        m.c[i].mean = g[i].mean;
        m.c[i].cov = g[i].cov;
        m.c[i].weight = total > 0 ? g[i].weight / total : 1.0 / double(g.size());
        m.c[i].power = g[i].power;
        m.c[i].lobe = g[i].lobe;
        m.c[i].direct_lobe = g[i].direct_lobe;
        m.c[i].direct = g[i].direct;
    }
    return m;
}

std::vector<Gaussian> Mixture::to_gaussians() const {
    std::vector<Gaussian> out(c.size());
    for (size_t i = 0; i < c.size(); ++i) {
        out[i].mean = c[i].mean;
        out[i].cov = writable_covariance(c[i].cov);
        out[i].weight = c[i].alive ? c[i].weight : 0.0;
        out[i].power = glm::max(c[i].power, glm::dvec3(0.0));
        out[i].lobe = c[i].lobe;
        out[i].direct_lobe = c[i].direct_lobe;
        out[i].direct = c[i].direct;
    }
    return out;
}

namespace {
// The vMF of a component's mean direction of travel (both lobes), for the joint E-step. Its
// concentration is capped: a Gaussian of photons straight from a small light has κ ~ 1e4–1e6,
// under which a cell whose mean direction is 1° off would lose ~150 nats and responsibilities
// would turn hard on direction alone. On examples/forward-fog (1M photons, K = 4096) caps of
// 30 / 100 / 1000 gave relMSE 0.0064 / 0.0060 / 0.0068: a flat optimum.
constexpr double kJointKappaCap = 100;

void joint_direction_term(const EmComponent &g, EvalTerm &e) {
    const glm::dvec3 Ew = g.direct * lobe_resultant(g.direct_lobe) + (1 - g.direct) * lobe_resultant(g.lobe);
    const double r = glm::length(Ew);
    const double k = std::min(vmf_kappa(r), kJointKappaCap);
    e.db = r > 0 ? k / r * Ew : glm::dvec3(0.0);
    // The log of the vMF density over the uniform one, log(κ / sinh κ), without overflow: 0 for
    // an isotropic component, so photons of unknown direction (0) leave the fit unchanged.
    e.dc = k < 1e-6 ? 0.0 : std::log(2 * k) - k - std::log1p(-std::exp(-2 * k));
}
}  // namespace

void Mixture::prepare(const EmOptions &opt) {
    joint = opt.joint();
    std::vector<Box> boxes(c.size());
    for (size_t s = 0; s < c.size(); ++s) {
        EmComponent &g = c[s];
        Cholesky ch(g.cov);
        if (!ch.ok || !(g.weight > 0) || !std::isfinite(g.weight)) g.alive = false;
        Box &b = boxes[s];
        if (!g.alive) {
            b.lo = glm::vec3(1.f);
            b.hi = glm::vec3(-1.f);  // empty: not in the BVH
            g.log_norm = -std::numeric_limits<double>::infinity();
            continue;
        }
        g.prec = ch.inverse();
        g.log_norm = std::log(g.weight) - 0.5 * (3 * kLog2Pi + ch.log_det());
        glm::dvec3 r = glm::sqrt(glm::dvec3(g.cov.xx, g.cov.yy, g.cov.zz)) * opt.cull_sigma;
        b.lo = glm::vec3(g.mean - r);
        b.hi = glm::vec3(g.mean + r);
    }
    bvh.build(boxes);
    padded.resize(boxes.size());
    for (size_t s = 0; s < boxes.size(); ++s) {
        padded[s] = PaddedBox{{boxes[s].lo.x, boxes[s].lo.y, boxes[s].lo.z, 0.f},
                              {boxes[s].hi.x, boxes[s].hi.y, boxes[s].hi.z, 0.f}};
    }
    live_ids.clear();
    for (uint32_t s = 0; s < c.size(); ++s)
        if (c[s].alive) live_ids.push_back(s);
    eval.resize(c.size());
    for (size_t s = 0; s < c.size(); ++s) {
        const EmComponent &g = c[s];
        EvalTerm &e = eval[s];
        if (!g.alive) {
            e = EvalTerm();
            e.c = -std::numeric_limits<double>::infinity();
            continue;
        }
        glm::dvec3 mu = g.mean - origin;
        e.b = g.prec.mul(mu);
        e.c = g.log_norm - 0.5 * glm::dot(mu, e.b);
        const Sym3 &P = g.prec;
        double h[6] = {-0.5 * P.xx, -P.xy, -P.xz, -0.5 * P.yy, -P.yz, -0.5 * P.zz};
        std::copy(h, h + 6, e.h);
        e.mean = g.mean;
        if (joint) joint_direction_term(g, e);
    }
}

size_t Mixture::live() const {
    size_t n = 0;
    for (const auto &g : c) n += g.alive;
    return n;
}

double Mixture::log_density(const glm::dvec3 &x) const {
    double best = -std::numeric_limits<double>::infinity();
    std::vector<double> l(c.size(), best);
    for (size_t s = 0; s < c.size(); ++s) {
        if (!c[s].alive) continue;
        l[s] = c[s].log_norm - 0.5 * c[s].prec.quad(x - c[s].mean);
        best = std::max(best, l[s]);
    }
    if (!std::isfinite(best)) return best;
    double sum = 0;
    for (double v : l) sum += std::exp(v - best);
    return best + std::log(sum);
}

Mixture extrapolate(const Mixture &from, const Mixture &to, double eta, const EmOptions &opt) {
    Mixture out;
    out.c = to.c;
    out.origin = to.origin;
    double total = 0;
    for (size_t s = 0; s < out.c.size(); ++s) {
        const EmComponent &a = from.c[s], &b = to.c[s];
        EmComponent &g = out.c[s];
        if (a.alive && b.alive) {
            Sym3 cov = a.cov + (b.cov - a.cov) * eta;
            double w = a.weight + eta * (b.weight - a.weight);
            if (Cholesky(cov).ok && w > 0.1 * b.weight) {
                g.mean = a.mean + (b.mean - a.mean) * eta;
                g.cov = regularise_covariance(cov, opt.cov_floor, opt.max_condition);
                g.weight = w;
            }
        }
        if (g.alive) total += g.weight;
    }
    for (auto &g : out.c)
        if (g.alive) g.weight /= total;
    out.prepare(opt);
    return out;
}

Sym3 regularise_covariance(const Sym3 &cov, double floor, double max_condition) {
    double tr = cov.trace();
    double need = std::max(floor, tr / max_condition);
    // Cheap test first: Σ − need·I positive definite means every eigenvalue is above need
    // (and tr ≥ λ_max, so the condition bound holds too).
    if (std::isfinite(tr) && Cholesky(cov - Sym3::identity(need)).ok) return cov;
    Eigen3 e(cov);
    double lmax = std::isfinite(e.values[2]) ? std::max(e.values[2], 0.0) : 0.0;
    double lo = std::max(floor, lmax / max_condition);
    if (!(lo > 0)) lo = std::numeric_limits<double>::min() * 1e10;
    dmat3 V = e.vectors;
    Sym3 r;
    for (int i = 0; i < 3; ++i) {
        double l = std::isfinite(e.values[i]) ? std::max(e.values[i], lo) : lo;
        r += Sym3::outer(V[i]) * l;
    }
    return r;
}

Sym3 writable_covariance(const Sym3 &cov) {
    Sym3 c = cov;
    for (int tries = 0; tries < 60; ++tries) {
        Sym3 f{float(c.xx), float(c.xy), float(c.xz), float(c.yy), float(c.yz), float(c.zz)};
        if (is_positive_definite(f) && std::isfinite(f.xx + f.yy + f.zz)) return f;
        double bump = std::max(1e-6 * c.trace(), 1e-30) * double(1ull << std::min(tries, 40));
        c = cov + Sym3::identity(bump);
    }
    return Sym3::identity(1e-12);
}

namespace {

// Runs body(chunk, begin, end, scratch) over the cut's chunks in parallel, the chunk's
// candidate walker started on its cells; each chunk writes only its own results, so sums
// combined in chunk order do not depend on the thread count.
template <class Body>
void for_each_chunk(const CellTree &tree, const std::vector<int32_t> &cut, const Mixture &mix,
                    const EmOptions &opt, const Body &body) {
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, chunk_count(cut.size()), 1), [&](const tbb::blocked_range<size_t> &r) {
            Scratch &sc = scratch.local();
            for (size_t ch = r.begin(); ch != r.end(); ++ch) {
                const size_t begin = ch * kChunkCells, end = std::min(cut.size(), begin + kChunkCells);
                sc.walker.begin(tree, mix, opt, cut[begin], cut[end - 1]);
                body(ch, begin, end, sc);
            }
        });
}

// E-step of one chunk: each cut cell's responsibilities, accumulated per component into
// the chunk's sparse sums (about the old means, docs/method.md §5.3); the direction sums only
// with kLobes (a template argument, so the loop without them carries no test).
template <bool kLobes>
void e_step_chunk(const CellTree &tree, const std::vector<int32_t> &cut, const Mixture &mix, double window,
                  size_t begin, size_t end, Scratch &sc, ChunkOut &o) {
    sc.reset(mix.c.size(), kLobes);
    size_t pairs = 0;
    for (size_t i = begin; i < end; ++i) {
        // Cut cells are scattered over the node array: fetch ahead.
        if (i + 4 < end) {
            const char *ahead = reinterpret_cast<const char *>(&tree.node(cut[i + 4]));
            // Every line of the node: statistics, and bounds and links for the walker.
            for (size_t b = 0; b < sizeof(CellNode); b += 64) __builtin_prefetch(ahead + b);
            __builtin_prefetch(ahead + sizeof(CellNode) - 1);
            if (kLobes) {  // and its direction sums, read for the joint term and the lobes
                const char *dir = reinterpret_cast<const char *>(&tree.directions(cut[i + 4]));
                for (size_t b = 0; b < sizeof(DirectionSums); b += 64) __builtin_prefetch(dir + b);
                __builtin_prefetch(dir + sizeof(DirectionSums) - 1);
            }
        }
        const CellStats &st = tree.node(cut[i]).s;
        if (!(st.W > 0)) continue;
        bool isolated;
        const std::vector<uint32_t> &cand = sc.walker.get(cut[i], &isolated);
        o.isolated += isolated;
        if (cand.empty()) continue;
        o.evaluated += cand.size();
        double inv = 0;
        glm::dvec3 dbar;
        const glm::dvec3 *dp = mean_dir(tree, mix, cut[i], st, dbar);
        size_t nk = 0;
        double lse = cell_responsibilities(st, mix, cand, window, sc.ell, sc.kept, &nk, &inv, dp);
        o.F += st.W * lse;
        // Locals: the stores into the accumulators must not make the compiler reload these.
        const uint32_t *cs = cand.data(), *kp = sc.kept.data();
        const double *e = sc.ell.data();
        const double W = st.W;
        const glm::dvec3 m = st.m, phi = st.phi;
        const DirectionSums *dirs = kLobes ? &tree.directions(cut[i]) : nullptr;
        const Sym3 M = st.M2;
        const EvalTerm *ev = mix.eval.data();
        Acc *dense = sc.dense.data();
        uint8_t *mark = sc.mark.data();
        for (size_t i = 0; i < nk; ++i) {
            const size_t j = kp[i];
            if (!(e[j] > 0)) continue;  // below exp's range: only without a window
            double q = e[j] * inv;
            uint32_t g = cs[j];
            if (!mark[g]) {
                mark[g] = 1;
                sc.touched.push_back(g);
            }
            Acc &a = dense[g];
            double rw = W * q;
            glm::dvec3 d = m - ev[g].mean;  // about the old mean (docs/method.md §5.3)
            glm::dvec3 u = d * rw;
            a.R += rw;
            a.S1 += u;
            a.S2.xx += q * M.xx + u.x * d.x;
            a.S2.xy += q * M.xy + u.x * d.y;
            a.S2.xz += q * M.xz + u.x * d.z;
            a.S2.yy += q * M.yy + u.y * d.y;
            a.S2.yz += q * M.yz + u.y * d.z;
            a.S2.zz += q * M.zz + u.z * d.z;
            a.phi += phi * q;
            if (kLobes) sc.dense_dir[g].add_scaled(*dirs, q);
            ++pairs;
        }
    }
    o.pairs = pairs;
    std::sort(sc.touched.begin(), sc.touched.end());
    o.acc.reserve(sc.touched.size());
    if (kLobes) o.dir.reserve(sc.touched.size());
    for (uint32_t s : sc.touched) {
        o.acc.push_back({s, sc.dense[s]});
        sc.dense[s] = Acc();
        sc.mark[s] = 0;
        if (!kLobes) continue;
        o.dir.push_back(sc.dense_dir[s]);
        sc.dense_dir[s] = DirectionSums();
    }
}

// Chunk results in chunk order: the iteration's statistics and the dense per-component sums.
IterationStats reduce_chunks(const std::vector<ChunkOut> &out, std::vector<Acc> &acc,
                             std::vector<DirectionSums> &dir) {
    IterationStats st;
    for (const ChunkOut &o : out) {
        st.F += o.F;
        st.pairs += o.pairs;
        st.isolated += o.isolated;
        st.evaluated += o.evaluated;
        for (size_t i = 0; i < o.acc.size(); ++i) {
            const auto &e = o.acc[i];
            Acc &a = acc[e.first];
            a.R += e.second.R;
            a.S1 += e.second.S1;
            a.S2 += e.second.S2;
            a.phi += e.second.phi;
            if (!o.dir.empty()) dir[e.first] += o.dir[i];
        }
    }
    return st;
}

// M-step: new parameters from the sums (the temporal prior's pseudo-cells added to them first); components without support die (and may be
// re-seeded).
void m_step(const CellTree &tree, const std::vector<int32_t> &cut, Mixture &mix, std::vector<Acc> &acc,
            std::vector<DirectionSums> &dir, double inv_paths, const EmOptions &opt, IterationStats &st) {
    const size_t K = mix.c.size();
    double W_tot = 0;
    for (int32_t i : cut) W_tot += std::max(tree.node(i).s.W, 0.0);
    const TemporalPrior *prior = opt.prior && opt.prior->strength > 0 ? opt.prior : nullptr;
    std::vector<uint8_t> blended;
    const double W_norm =
        W_tot + (prior ? add_prior(mix, *prior, W_tot, acc, dir, st.prior_term, blended) : 0.0);
    st.F += st.prior_term;
    // Flux: each component's photons' and pseudo-cell's, averaged over its 1 + λ frames, so the
    // frame's total flux is smoothed too (its noise alone is a visible part of the flicker).
    std::vector<glm::dvec3> flux(K);
    for (uint32_t s = 0; s < K; ++s) {
        flux[s] = acc[s].phi * inv_paths;
        if (prior && blended[s])
            flux[s] = (flux[s] + prior->strength * prior->c[s].power) / (1 + prior->strength);
    }
    std::vector<uint32_t> dead;
    for (uint32_t s = 0; s < K; ++s) {
        EmComponent &g = mix.c[s];
        const Acc &a = acc[s];
        if (!(a.R > opt.dead_fraction * W_norm)) {
            // No support: keep the parameters, drop the weight; its power (if any) is kept
            // for whoever it is merged into by re-seeding.
            g.alive = false;
            g.weight = 0;
            g.power = flux[s];
            dead.push_back(s);
            continue;
        }
        glm::dvec3 delta = a.S1 / a.R;
        g.mean += delta;
        g.cov =
            regularise_covariance(a.S2 * (1.0 / a.R) - Sym3::outer(delta), opt.cov_floor, opt.max_condition);
        g.weight = a.R / W_norm;
        g.power = flux[s];
        if (!dir.empty())
            lobes_from_sums(a.R, dir[s].D, dir[s].DD, dir[s].W0, dir[s].D0, dir[s].DD0, g.lobe, g.direct_lobe,
                            g.direct);
        else
            g.lobe = g.direct_lobe = Lobe(), g.direct = 0;  // isotropic: what the file says
        g.alive = true;
    }
    st.dead = dead.size();
    if (opt.reseed && !dead.empty()) reseed(mix, W_tot, dead, st, opt);
    mix.prepare(opt);
}

}  // namespace

IterationStats em_iteration(const CellTree &tree, const std::vector<int32_t> &cut, Mixture &mix,
                            double inv_paths, const EmOptions &opt) {
    std::vector<ChunkOut> out(chunk_count(cut.size()));
    const double window = opt.cull ? opt.cull_nats : std::numeric_limits<double>::infinity();
    const bool lobes = opt.lobes && tree.has_directions();
    for_each_chunk(tree, cut, mix, opt, [&](size_t ch, size_t begin, size_t end, Scratch &sc) {
        if (lobes)
            e_step_chunk<true>(tree, cut, mix, window, begin, end, sc, out[ch]);
        else
            e_step_chunk<false>(tree, cut, mix, window, begin, end, sc, out[ch]);
    });
    std::vector<Acc> acc(mix.c.size());
    std::vector<DirectionSums> dir(lobes ? mix.c.size() : 0);
    IterationStats st = reduce_chunks(out, acc, dir);
    m_step(tree, cut, mix, acc, dir, inv_paths, opt, st);
    return st;
}

double cut_bound(const CellTree &tree, const std::vector<int32_t> &cut, const Mixture &mix,
                 const EmOptions &opt) {
    std::vector<double> F(chunk_count(cut.size()), 0.0);
    const double window = opt.cull ? opt.cull_nats : std::numeric_limits<double>::infinity();
    for_each_chunk(tree, cut, mix, opt, [&](size_t ch, size_t begin, size_t end, Scratch &sc) {
        for (size_t i = begin; i < end; ++i) {
            const CellNode &cell = tree.node(cut[i]);
            if (!(cell.s.W > 0)) continue;
            bool isolated;
            const std::vector<uint32_t> &cand = sc.walker.get(cut[i], &isolated);
            if (cand.empty()) continue;
            glm::dvec3 dbar;
            const glm::dvec3 *dp = mean_dir(tree, mix, cut[i], cell.s, dbar);
            F[ch] += cell.s.W *
                     cell_responsibilities(cell.s, mix, cand, window, sc.ell, sc.kept, nullptr, nullptr, dp);
        }
    });
    double total = 0;
    for (double f : F) total += f;
    return total;
}

std::vector<double> refinement_gains(const CellTree &tree, const std::vector<int32_t> &cut,
                                     const Mixture &mix, const EmOptions &opt) {
    std::vector<double> gain(cut.size(), -1.0);
    for_each_chunk(tree, cut, mix, opt, [&](size_t, size_t begin, size_t end, Scratch &sc) {
        for (size_t i = begin; i < end; ++i) {
            int32_t a = cut[i];
            const CellNode &cell = tree.node(a);
            if (cell.leaf() || !(cell.s.W > 0)) continue;
            bool isolated;
            const std::vector<uint32_t> &cand = sc.walker.get(a, &isolated);
            if (cand.empty()) continue;
            // The children's bounds lie inside the parent's: its list covers theirs.
            const CellStats &l = tree.node(cell.left(a)).s, &rr = tree.node(cell.right).s;
            // No culling window: the optimal bound of each side over every candidate.
            auto lse = [&](const CellStats &c, int32_t node) {
                glm::dvec3 dbar;
                const glm::dvec3 *dp = mean_dir(tree, mix, node, c, dbar);
                return cell_responsibilities(c, mix, cand, kNoWindow, sc.ell, sc.kept, nullptr, nullptr, dp);
            };
            double fa = cell.s.W * lse(cell.s, a);
            double fl = l.W > 0 ? l.W * lse(l, cell.left(a)) : 0.0;
            double fr = rr.W > 0 ? rr.W * lse(rr, cell.right) : 0.0;
            gain[i] = std::isfinite(fa + fl + fr) ? std::max(0.0, fl + fr - fa) : 0.0;
        }
    });
    return gain;
}

}  // namespace vp

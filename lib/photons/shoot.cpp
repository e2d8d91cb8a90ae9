#include "photons/shoot.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>

#include <tbb/parallel_pipeline.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "util/error.h"
#include "util/progress.h"

namespace vp {

namespace {

struct Chunk {
    uint64_t first = 0;
    uint32_t count = 0;
    std::vector<Photon> photons;  // in path order, medium and surface interleaved
    std::vector<uint32_t> ends;   // photons.size() after each path
    std::vector<Beam> beams;      // in path order, when beams are wanted
    std::vector<uint32_t> beam_ends;
};

// Owns every chunk, so that chunks in flight when a stage throws are freed; released chunks
// are reused (their vectors keep their capacity).
class ChunkPool {
public:
    Chunk *acquire() {
        std::lock_guard<std::mutex> lock(mu_);
        if (free_.empty()) {
            all_.push_back(std::make_unique<Chunk>());
            return all_.back().get();
        }
        Chunk *c = free_.back();
        free_.pop_back();
        return c;
    }
    void release(Chunk *c) {
        c->photons.clear();
        c->ends.clear();
        c->beams.clear();
        c->beam_ends.clear();
        std::lock_guard<std::mutex> lock(mu_);
        free_.push_back(c);
    }

private:
    std::mutex mu_;
    std::vector<std::unique_ptr<Chunk>> all_;
    std::vector<Chunk *> free_;
};

// Consumes chunks in path order, cuts batches and applies the stop rule.
class Collector {
public:
    Collector(const ShootOptions &opt, const BatchSink &sink, const BeamSink &beam_sink, Progress *progress)
        : opt_(opt), sink_(sink), beam_sink_(beam_sink), progress_(progress) {}

    // Returns true when the stop rule is met (nothing more is wanted).
    bool consume(const Chunk &c) {
        size_t take = c.photons.size();
        uint64_t paths = c.count;
        bool finished = false;
        if (opt_.stop == ShootStop::Photons) {
            uint64_t want = opt_.count - stats_.photons, seen = 0;
            for (size_t i = 0; i < c.photons.size(); ++i) {
                if (c.photons[i].flags & kPhotonSurface) continue;
                if (++seen == want) {
                    take = i + 1;
                    // The path holding photon i: the first whose end lies beyond i.
                    paths = uint64_t(std::upper_bound(c.ends.begin(), c.ends.end(), uint32_t(i)) -
                                     c.ends.begin()) +
                            1;
                    finished = true;
                    break;
                }
            }
            if (want == 0) {  // -n 0: nothing at all
                take = 0;
                paths = 0;
                finished = true;
            }
        }
        uint64_t added = 0;
        for (size_t i = 0; i < take; ++i) {
            if (c.photons[i].flags & kPhotonSurface) {
                surface_.push_back(c.photons[i]);
            } else {
                medium_.push_back(c.photons[i]);
                ++added;
            }
        }
        if (beam_sink_ && paths > 0)
            beams_.insert(beams_.end(), c.beams.begin(), c.beams.begin() + c.beam_ends[size_t(paths) - 1]);
        pending_paths_ += paths;
        stats_.paths += paths;
        stats_.photons += added;
        if (opt_.stop == ShootStop::Paths && stats_.paths >= opt_.count) finished = true;
        if (progress_) progress_->add(opt_.stop == ShootStop::Paths ? paths : added);
        if (finished || medium_.size() >= opt_.batch_photons || pending_paths_ >= opt_.batch_max_paths)
            flush();
        if (!finished && stats_.photons == 0 && stats_.paths >= 10000000 && opt_.stop != ShootStop::Paths)
            fail("no photon stored after %llu light paths: does light reach a scattering medium?",
                 (unsigned long long)stats_.paths);
        return finished;
    }
    void flush() {
        if (pending_paths_ == 0 && medium_.empty() && surface_.empty()) return;
        if (beam_sink_) beam_sink_(beams_, pending_paths_);
        stats_.beams += beams_.size();
        beams_.clear();
        sink_(medium_, surface_, pending_paths_);
        stats_.surface_photons += surface_.size();
        ++stats_.batches;
        medium_.clear();
        surface_.clear();
        pending_paths_ = 0;
    }
    ShootStats &stats() { return stats_; }

private:
    const ShootOptions &opt_;
    const BatchSink &sink_;
    const BeamSink &beam_sink_;
    Progress *progress_;
    ShootStats stats_;
    std::vector<Photon> medium_, surface_;
    std::vector<Beam> beams_;
    uint64_t pending_paths_ = 0;
};

}  // namespace

ShootStats shoot_photons(const PhotonTracer &tracer, const ShootOptions &opt, const BatchSink &sink,
                         const BeamSink &beam_sink) {
    if (opt.chunk_paths == 0) fail("chunk size must be positive");
    uint64_t total = opt.stop == ShootStop::Stream ? 0 : opt.count;
    std::unique_ptr<Progress> progress;
    if (opt.progress)
        progress =
            std::make_unique<Progress>("tracing", total, opt.stop == ShootStop::Paths ? "paths" : "photons");
    Collector collector(opt, sink, beam_sink, progress.get());
    std::atomic<bool> done{false};
    ChunkPool pool;
    uint64_t next_path = 0;
    bool finished_early = opt.stop == ShootStop::Photons && opt.count == 0;

    if (finished_early) {
        if (beam_sink) beam_sink({}, 0);
        sink({}, {}, 0);
        collector.stats().batches = 1;
    } else {
        size_t tokens = size_t(std::max(2, 3 * tbb::this_task_arena::max_concurrency()));
        tbb::parallel_pipeline(
            tokens,
            tbb::make_filter<void, Chunk *>(tbb::filter_mode::serial_in_order,
                                            [&](tbb::flow_control &fc) -> Chunk * {
                                                if (done.load()) {
                                                    fc.stop();
                                                    return nullptr;
                                                }
                                                if (opt.before_chunk) opt.before_chunk();
                                                uint64_t n = opt.chunk_paths;
                                                if (opt.stop == ShootStop::Paths) {
                                                    if (next_path >= opt.count) {
                                                        fc.stop();
                                                        return nullptr;
                                                    }
                                                    n = std::min<uint64_t>(n, opt.count - next_path);
                                                }
                                                Chunk *c = pool.acquire();
                                                c->first = next_path;
                                                c->count = uint32_t(n);
                                                next_path += n;
                                                return c;
                                            }) &
                tbb::make_filter<Chunk *, Chunk *>(tbb::filter_mode::parallel,
                                                   [&](Chunk *c) -> Chunk * {
                                                       if (done.load()) return c;  // will be dropped
                                                       set_flush_denormals();
                                                       c->ends.reserve(c->count);
                                                       for (uint32_t i = 0; i < c->count; ++i) {
                                                           tracer.trace_path(c->first + i, c->photons,
                                                                             beam_sink ? &c->beams : nullptr);
                                                           c->ends.push_back(uint32_t(c->photons.size()));
                                                           c->beam_ends.push_back(uint32_t(c->beams.size()));
                                                       }
                                                       return c;
                                                   }) &
                tbb::make_filter<Chunk *, void>(tbb::filter_mode::serial_in_order, [&](Chunk *c) {
                    if (done.load()) {
                        pool.release(c);
                        return;
                    }
                    try {
                        if (collector.consume(*c)) done = true;
                    } catch (...) {
                        done = true;
                        throw;  // the pool frees this chunk and those still in flight
                    }
                    pool.release(c);
                }));
        collector.flush();
    }
    ShootStats st = collector.stats();
    if (progress) {
        st.seconds = progress->elapsed();
        progress->done(strprintf("%llu photons from %llu paths", (unsigned long long)st.photons,
                                 (unsigned long long)st.paths));
    }
    return st;
}

}  // namespace vp

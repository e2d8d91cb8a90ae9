#include "util/progress.h"

#include <cstdio>
#include <time.h>
#include <unistd.h>

#include "util/log.h"
#include "util/error.h"

#include <algorithm>

namespace vp {

double now_seconds() {
    static const auto t0 = std::chrono::steady_clock::now();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

Progress::Progress(std::string label, uint64_t total, const std::string &unit)
    : label_(std::move(label)), unit_(unit), total_(total) {
    start_ = last_ = std::chrono::steady_clock::now();
    tty_ = isatty(fileno(stderr));
    active_ = !quiet();
}

Progress::~Progress() {
    if (!finished_ && active_ && tty_) std::fputc('\n', stderr);
}

double Progress::elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::add(uint64_t n, const std::string &status) {
    uint64_t d = done_.fetch_add(n) + n;
    if (!active_) return;
    auto now = std::chrono::steady_clock::now();
    double interval = tty_ ? 0.1 : 5.0;
    if (std::chrono::duration<double>(now - last_).count() < interval) return;
    std::unique_lock<std::mutex> lock(mu_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    if (std::chrono::duration<double>(now - last_).count() < interval) return;
    last_ = now;
    draw(d, status, false);
}

void Progress::set(uint64_t d, const std::string &status) {
    uint64_t old = done_.load();
    if (d >= old)
        add(d - old, status);
    else {
        done_.store(d);
        add(0, status);
    }
}

void Progress::done(const std::string &status) {
    if (finished_) return;
    finished_ = true;
    if (!active_) return;
    std::lock_guard<std::mutex> lock(mu_);
    draw(done_.load(), status, true);
}

void Progress::draw(uint64_t d, const std::string &status, bool final) {
    double t = elapsed();
    char head[256];
    if (total_ > 0) {
        double f = std::min(1.0, double(d) / double(total_));
        if (tty_) {
            const int W = 28;
            int fill = int(f * W + 0.5);
            std::string bar(size_t(fill), '#');
            bar.resize(W, '.');
            std::snprintf(head, sizeof head, "%s [%s] %5.1f%% %llu/%llu%s%s", label_.c_str(), bar.c_str(),
                          100 * f, (unsigned long long)d, (unsigned long long)total_,
                          unit_.empty() ? "" : " ", unit_.c_str());
        } else {
            std::snprintf(head, sizeof head, "%s %5.1f%% %llu/%llu%s%s", label_.c_str(), 100 * f,
                          (unsigned long long)d, (unsigned long long)total_, unit_.empty() ? "" : " ",
                          unit_.c_str());
        }
    } else {
        std::snprintf(head, sizeof head, "%s %llu%s%s", label_.c_str(), (unsigned long long)d,
                      unit_.empty() ? "" : " ", unit_.c_str());
    }
    std::string line =
        tool_name() + ": " + head + strprintf("  %.1f s", t) + (status.empty() ? "" : "  " + status);
    if (tty_)
        std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final ? "\n" : "");
    else
        std::fprintf(stderr, "%s\n", line.c_str());
}

}  // namespace vp

// Progress on stderr: a redrawn bar when stderr is a terminal, otherwise one line every few
// seconds (logs and CI stay readable). Silent under --quiet. Thread-safe update().
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace vp {

class Progress {
public:
    // total 0: unknown (a counter instead of a bar).
    Progress(std::string label, uint64_t total, const std::string &unit = "");
    ~Progress();
    void add(uint64_t n, const std::string &status = "");  // thread-safe
    void set(uint64_t done, const std::string &status = "");
    void done(const std::string &status = "");  // final line with the elapsed time
    double elapsed() const;

private:
    void draw(uint64_t done, const std::string &status, bool final);
    std::string label_, unit_;
    uint64_t total_;
    std::atomic<uint64_t> done_{0};
    std::chrono::steady_clock::time_point start_, last_;
    std::mutex mu_;
    bool tty_, active_, finished_ = false;
};

// Seconds since the process started using this clock; for stage timings.
double now_seconds();
// CPU time the process has used so far, all threads together.
double process_cpu_seconds();

}  // namespace vp

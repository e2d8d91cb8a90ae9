#include "util/signals.h"

#include <atomic>
#include <csignal>
#include <cstring>
#include <unistd.h>

namespace vp {

namespace {
constexpr int kMaxTemps = 64;
constexpr int kPathMax = 4096;
char g_temps[kMaxTemps][kPathMax];
std::atomic<bool> g_used[kMaxTemps];
std::atomic<bool> g_flag_mode{false};
std::atomic<int> g_signal{0};

void remove_temps() {
    for (int i = 0; i < kMaxTemps; ++i)
        if (g_used[i].load()) unlink(g_temps[i]);
}

void handler(int sig) {
    if (g_flag_mode.load() && g_signal.load() == 0) {
        g_signal.store(sig);
        return;
    }
    remove_temps();
    signal(sig, SIG_DFL);
    raise(sig);
}
}  // namespace

void install_signal_handlers() {
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGHUP, &sa, nullptr);
    // Writers see EPIPE instead of dying silently; streaming producers end cleanly on it.
    signal(SIGPIPE, SIG_IGN);
}

void request_interrupt_flag() { g_flag_mode.store(true); }
bool interrupted() { return g_signal.load() != 0; }
int interrupt_signal() { return g_signal.load(); }

void register_temp_file(const char *path) {
    if (std::strlen(path) >= size_t(kPathMax)) return;
    for (int i = 0; i < kMaxTemps; ++i) {
        if (!g_used[i].load()) {
            std::strcpy(g_temps[i], path);
            g_used[i].store(true);
            return;
        }
    }
}

void unregister_temp_file(const char *path) {
    for (int i = 0; i < kMaxTemps; ++i)
        if (g_used[i].load() && std::strcmp(g_temps[i], path) == 0) {
            g_used[i].store(false);
            return;
        }
}

}  // namespace vp

#include "cli/tool.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "util/error.h"
#include "io/format_common.h"
#include "io/metadata.h"
#include "util/log.h"
#include "util/signals.h"

namespace vp {

namespace {
// A usage error, from CLI11 or from a value checked after parsing: the message and the hint.
void print_usage_error(const char *message) {
    std::fprintf(stderr, "%s: %s\nTry '%s --help' for more information.\n", tool_name().c_str(), message,
                 tool_name().c_str());
}

// Help in the samtools style: usage, description, options with [defaults].
class Formatter : public CLI::Formatter {
public:
    Formatter() { column_width(34); }
};
}  // namespace

Cli::Cli(const std::string &tool, const std::string &description) : app_(description, tool) {
    set_tool_name(tool);
    app_.formatter(std::make_shared<Formatter>());
    app_.option_defaults()->always_capture_default();
    app_.set_version_flag("--version", std::string(tool) + " " + kVersion + " (formats: photons " +
                                           std::to_string(kMajor) + "." + std::to_string(kMinor) +
                                           ", gmm " + std::to_string(kMajor) + "." +
                                           std::to_string(kMinor) + ", gmm-tree " +
                                           std::to_string(kMajor) + "." + std::to_string(kMinor) + ")");
    app_.add_flag("-q,--quiet", common.quiet, "No progress or informational messages on stderr");
}

Cli::~Cli() = default;

void Cli::add_threads() {
    app_.add_option("-t,--threads", common.threads, "Worker threads (0: all cores)")
        ->check(CLI::Range(0, 4096));
}

void Cli::add_seed(uint64_t default_seed) {
    common.seed = default_seed;
    app_.add_option("--seed", common.seed, "Random seed");
}

void Cli::add_force() {
    app_.add_flag("-f,--force", common.force, "Write binary output even to a terminal");
}

void Cli::parse(int argc, char **argv) {
    try {
        app_.parse(argc, argv);
    } catch (const CLI::CallForHelp &e) {
        std::fputs(app_.help().c_str(), stdout);
        std::exit(0);
    } catch (const CLI::CallForVersion &e) {
        std::printf("%s\n", e.what());
        std::exit(0);
    } catch (const CLI::ParseError &e) {
        print_usage_error(e.what());
        std::exit(2);
    }
    set_quiet(common.quiet);
    if (common.threads > 0)
        limit_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                       size_t(common.threads));
}

int run_tool(const char *tool, int argc, char **argv, const std::function<int()> &body) {
    set_tool_name(tool);
    set_run_command(tool, argc, argv);
    install_signal_handlers();
    // Line-buffer stdout so text output survives an abnormal exit (LSan exits via _exit).
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    int rc;
    try {
        rc = body();
    } catch (const PipeClosed &) {
        return 0;  // the reader stopped listening: that ends a stream, it is not a failure
    } catch (const UsageError &e) {
        std::fflush(stdout);
        print_usage_error(e.what());
        return 2;
    } catch (const Error &e) {
        std::fflush(stdout);
        std::fprintf(stderr, "%s: %s\n", tool, e.what());
        return 1;
    } catch (const std::bad_alloc &) {
        std::fprintf(stderr, "%s: out of memory\n", tool);
        return 1;
    }
    if (std::fflush(stdout) != 0 && errno != EPIPE) {
        std::fprintf(stderr, "%s: writing standard output failed\n", tool);
        return 1;
    }
    return rc;
}

std::vector<double> parse_number_list(const std::string &s, size_t expected, const char *what) {
    std::vector<double> v;
    size_t pos = 0;
    while (pos <= s.size()) {
        size_t comma = s.find(',', pos);
        std::string w = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
        char *end = nullptr;
        double d = std::strtod(w.c_str(), &end);
        if (w.empty() || *end != '\0' || !std::isfinite(d))
            throw UsageError(strprintf("%s: '%s' is not a list of %zu numbers", what, s.c_str(), expected));
        v.push_back(d);
        if (comma == std::string::npos) break;
        pos = comma + 1;
    }
    if (v.size() != expected)
        throw UsageError(strprintf("%s: expected %zu comma-separated numbers, got %zu", what, expected, v.size()));
    return v;
}

}  // namespace vp

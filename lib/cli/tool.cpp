#include "cli/tool.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "util/error.h"
#include "util/freed_memory.h"
#include "io/format_common.h"
#include "io/gmm_file.h"
#include "io/metadata.h"
#include "io/stream.h"
#include "util/log.h"
#include "util/signals.h"

namespace vp {

namespace {
// A usage error, from CLI11 or from a value checked after parsing: the message and the hint.
void print_usage_error(const char *message) {
    std::fprintf(stderr, "%s: %s\nTry '%s --help' for more information.\n", tool_name().c_str(), message,
                 tool_name().c_str());
}

// CLI11 converts "nan" and "1e999" to a double, and CLI::Range lets NaN through (every
// comparison with it is false); for an unsigned option it wraps "-1" and saturates
// "18446744073709551616" to 2^64-1. Every number option of every tool gets these checks, as a
// usage error; text that is no number at all is left to CLI11's own message. An infinity
// spelt out ("inf") is meant (gmm-splat --exact-within inf): options it makes no sense for
// refuse it by their range.
std::string check_number(std::string &s) {
    char *end = nullptr;
    errno = 0;
    double d = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') return "";
    if (std::isnan(d)) return "'" + s + "' is not a number";
    if (std::isinf(d) && errno == ERANGE) return "'" + s + "' is out of range of a double";
    return "";
}

std::string check_unsigned(std::string &s) {
    size_t i = s.find_first_not_of(" \t");
    if (i != std::string::npos && s[i] == '-') return "'" + s + "' is negative";
    errno = 0;
    char *end = nullptr;
    std::strtoull(s.c_str(), &end, 0);
    if (end != s.c_str() && errno == ERANGE)
        return "'" + s + "' is out of range (at most 18446744073709551615)";
    return "";
}

std::string check_non_negative(std::string &s) {
    char *end = nullptr;
    double d = std::strtod(s.c_str(), &end);
    if (end != s.c_str() && *end == '\0' && d < 0) return "'" + s + "' is negative";
    return "";
}

void add_number_checks(CLI::App &app) {
    for (CLI::Option *o : app.get_options()) {
        // The type name carries the descriptions of the checks after a ':'.
        std::string t = o->get_type_name();
        t = t.substr(0, t.find(':'));
        if (t == "FLOAT")
            o->check(CLI::Validator(check_number, "", "number"));
        else if (t == "UINT")
            o->check(CLI::Validator(check_unsigned, "", "unsigned"));
    }
    for (CLI::App *sub : app.get_subcommands({})) add_number_checks(*sub);
}

bool g_closed_pipe_ends_output = false;

// Help in the samtools style: usage, description, options with [defaults].
class Formatter : public CLI::Formatter {
public:
    Formatter() { column_width(34); }
};
}  // namespace

CLI::Validator non_negative() { return CLI::Validator(check_non_negative, "", "non-negative"); }

Cli::Cli(const std::string &tool, const std::string &description) : app_(description, tool) {
    set_tool_name(tool);
    app_.formatter(std::make_shared<Formatter>());
    app_.option_defaults()->always_capture_default();
    app_.set_version_flag("--version", std::string(tool) + " " + kVersion + " (formats: photons " +
                                           std::to_string(kMajor) + "." + std::to_string(kMinor) + ", gmm " +
                                           std::to_string(kMajor) + "." + std::to_string(kGmmMinor) +
                                           ", gmm-tree " + std::to_string(kMajor) + "." +
                                           std::to_string(kGmmMinor) + ")");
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

void Cli::add_force() { app_.add_flag("-f,--force", common.force, "Write binary output even to a terminal"); }

void Cli::parse(int argc, char **argv) {
    add_number_checks(app_);
    try {
        app_.parse(argc, argv);
    } catch (const CLI::CallForHelp &e) {
        std::fputs(app_.help().c_str(), stdout);
        std::exit(close_stdout(tool_name().c_str()) ? 0 : 1);
    } catch (const CLI::CallForVersion &e) {
        std::printf("%s\n", e.what());
        std::exit(close_stdout(tool_name().c_str()) ? 0 : 1);
    } catch (const CLI::ParseError &e) {
        print_usage_error(e.what());
        std::exit(2);
    }
    set_quiet(common.quiet);
    set_force_binary(common.force);
    if (common.threads > 0)
        limit_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                       size_t(common.threads));
}

bool close_stdout(const char *tool) {
    // As GNU's close_stdout: an error on any earlier write sticks in ferror, and fclose
    // reports what the last flush could not write (a full disk under '> file').
    bool failed = std::ferror(stdout) != 0;
    int err = failed ? errno : 0;
    if (std::fclose(stdout) != 0 && !failed) {
        failed = true;
        err = errno;
    }
    // A reader that stopped listening (gmm-info ... | head) is not a failure of ours.
    if (!failed || err == EPIPE) return true;
    std::fprintf(stderr, "%s: write error on standard output: %s\n", tool, std::strerror(err ? err : EIO));
    return false;
}

void closed_pipe_ends_output() { g_closed_pipe_ends_output = true; }

int run_tool(const char *tool, int argc, char **argv, const std::function<int()> &body) {
    set_tool_name(tool);
    set_run_command(tool, argc, argv);
    install_signal_handlers();
    keep_freed_memory();  // big buffers freed and allocated again in loops (util/freed_memory.h)
    // Line-buffer stdout so text output survives an abnormal exit (LSan exits via _exit).
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    int rc;
    try {
        // Outputs of the run appear together, once the body has written all of them; an
        // error in between leaves every existing file as it was.
        CommitGroup outputs;
        rc = body();
        outputs.commit();
    } catch (const PipeClosed &) {
        // The reader stopped listening: that ends a stream (photon-shoot --stream), but any
        // other output is incomplete.
        if (g_closed_pipe_ends_output) return 0;
        std::fprintf(stderr,
                     "%s: (stdout): output pipe closed by the reader before the output was complete\n", tool);
        return 1;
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
    if (!close_stdout(tool)) return 1;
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
        throw UsageError(
            strprintf("%s: expected %zu comma-separated numbers, got %zu", what, expected, v.size()));
    return v;
}

}  // namespace vp

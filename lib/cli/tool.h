// Shared command-line conventions (formats/README.md and README.md "Conventions"):
// CLI11 parsing with every default in --help, --threads/--seed/--quiet/--force, errors as
// "tool: message", exit 0 ok, 1 runtime or data error, 2 usage error.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include "util/log.h"  // tools print through info()/warn()

namespace vp {

struct CommonOptions {
    int threads = 0;  // 0: all cores
    uint64_t seed = 1;
    bool quiet = false;
    bool force = false;  // allow binary output to a terminal
};

// Every number option is checked by Cli::parse: a FLOAT must not be NaN nor overflow (1e999),
// a UINT neither negative nor above 2^64-1 (usage errors). non_negative() adds ">= 0" without changing the
// type shown in --help.
CLI::Validator non_negative();

class Cli {
public:
    Cli(const std::string &tool, const std::string &description);
    ~Cli();
    CLI::App &app() { return app_; }
    void add_threads();
    void add_seed(uint64_t default_seed = 1);
    void add_force();
    // Parses, then applies --threads. --help and --version print to stdout and exit 0; a
    // usage error prints "tool: message" and a hint to stderr and exits 2.
    void parse(int argc, char **argv);
    CommonOptions common;

private:
    CLI::App app_;
    std::unique_ptr<tbb::global_control> limit_;
};

// Runs a tool body: installs signal handlers, sets the tool name for messages, catches
// vp::Error (exit 1) and prints "tool: message". Returns the exit status.
int run_tool(const char *tool, int argc, char **argv, const std::function<int()> &body);

// A tool whose output is an endless stream (photon-shoot --stream) calls this: a reader that
// closes the pipe then ends it with exit 0. Otherwise a closed pipe is exit 1: the output was
// cut short.
void closed_pipe_ends_output();

// Checks and closes stdout at exit; false (after printing why) if any write to it failed.
bool close_stdout(const char *tool);

// Parse "a,b,c" numbers (for --crop and similar).
std::vector<double> parse_number_list(const std::string &s, size_t expected, const char *what);

}  // namespace vp

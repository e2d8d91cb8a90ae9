// Errors. Library code throws; tool mains catch and print "tool: message".
#pragma once
#include <cstdarg>
#include <stdexcept>
#include <string>

namespace vp {

// printf-style formatting into a std::string.
std::string strprintf(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
std::string vstrprintf(const char *fmt, va_list ap);

// A user-facing failure: bad input, unreadable file, impossible request.
struct Error : std::runtime_error {
    explicit Error(const std::string &msg) : std::runtime_error(msg) {}
};

[[noreturn]] void fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

// A malformed option value found after parsing (exit status 2, like CLI11's own checks).
struct UsageError : Error {
    explicit UsageError(const std::string &msg) : Error(msg) {}
};

// Thrown by writers when the reader of our stdout went away (EPIPE). Streaming producers
// treat it as a normal end; everyone else reports it.
struct PipeClosed : Error {
    PipeClosed() : Error("output pipe closed by the reader") {}
};

}  // namespace vp

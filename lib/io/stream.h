// Byte streams for every tool: a path or "-" (stdin/stdout).
//
// InputStream knows the remaining length when the input is a regular file, so readers can
// check counts against the file size before they allocate; on a pipe it reads to the end.
//
// OutputFile writes to a temporary file beside the target and renames it on commit(), so a
// crash, an error or Ctrl-C never leaves a partial output. The temporary files in flight are
// registered so the signal handler (signals.h) can remove them.
#pragma once
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace vp {

class InputStream {
public:
    // Throws Error("PATH: No such file or directory") and the like.
    explicit InputStream(const std::string &path);
    // Reads a memory buffer (fuzzers, tests); known_size: whether remaining() tells the length,
    // as for a regular file, or not, as for a pipe.
    InputStream(const void *data, size_t n, const std::string &name, bool known_size);
    ~InputStream();
    InputStream(const InputStream &) = delete;
    InputStream &operator=(const InputStream &) = delete;

    const std::string &name() const { return name_; }  // "-" is shown as "(stdin)"
    // Read up to n bytes; returns how many were read (< n only at end of input).
    size_t read(void *buf, size_t n);
    // Look at the next n bytes without consuming them (works on pipes).
    size_t peek(void *buf, size_t n);
    // Skip n bytes; returns how many were skipped.
    size_t skip(size_t n);
    bool at_eof();
    // Bytes left before the end, when known (regular files).
    std::optional<uint64_t> remaining() const;
    uint64_t offset() const { return offset_; }

private:
    size_t fill(size_t want);
    std::string name_;
    FILE *f_ = nullptr;
    bool owned_ = false;
    std::optional<uint64_t> size_;
    uint64_t offset_ = 0;
    std::vector<unsigned char> pushback_;  // bytes peeked but not consumed
};

class OutputFile {
public:
    // force: allow binary output to a terminal.
    OutputFile(const std::string &path, bool force = false);
    ~OutputFile();  // without commit(): removes the temporary file
    OutputFile(const OutputFile &) = delete;
    OutputFile &operator=(const OutputFile &) = delete;

    const std::string &name() const { return name_; }
    bool is_stdout() const { return is_stdout_; }
    void write(const void *data, size_t n);
    void flush();
    // Close and rename into place. Throws Error on any I/O failure seen so far.
    void commit();

private:
    std::string name_, tmp_;
    FILE *f_ = nullptr;
    bool is_stdout_ = false;
    bool committed_ = false;
};

// Whole-file helpers for small text files (scenes, meshes are read by their own loaders).
std::string read_text_file(const std::string &path);

}  // namespace vp

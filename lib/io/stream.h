// Byte streams for every tool: a path or "-" (stdin/stdout).
//
// InputStream knows the remaining length when the input is a regular file, so readers can
// check counts against the file size before they allocate; on a pipe it reads to the end.
//
// OutputFile writes to a temporary file beside the target and renames it on commit(), so a
// crash, an error or Ctrl-C never leaves a partial output. The temporary files in flight are
// registered so the signal handler (signals.h) can remove them. Only a regular file or a new
// path is replaced that way: renaming over a character device, a FIFO or a socket would turn
// it into a regular file (and /dev/full would report success), so those are written straight
// through; a symlink is followed and its target replaced, the link kept (as coreutils and
// samtools do).
//
// CommitGroup makes the outputs of one run all-or-nothing: while one is alive, commit() only
// closes the temporary file, and the group renames every one into place when it is committed
// itself (run_tool does that when the tool's body returns).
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
    // The reader wants nothing more: a pipe's (or socket's) read end is closed now, so that its
    // writer (photon-shoot --stream) sees that at once (OutputFile::reader_closed) instead of
    // working on until this process exits. Reads after it find the end of input.
    void release();

private:
    size_t fill(size_t want);
    std::string name_;
    FILE *f_ = nullptr;
    bool owned_ = false;
    std::optional<uint64_t> size_;
    bool pipe_ = false;      // a FIFO or socket
    bool released_ = false;  // release(): every read finds the end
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
    // Whether this writes into a pipe (or socket) that no process reads any more: the next
    // write would fail with EPIPE. A producer asks between pieces of work to stop early.
    bool reader_closed() const;
    void write(const void *data, size_t n);
    void flush();
    // Close and rename into place (or hand the temporary file to the active CommitGroup).
    // Throws Error on any I/O failure seen so far.
    void commit();

private:
    std::string name_, tmp_, target_;
    FILE *f_ = nullptr;
    bool is_stdout_ = false;
    bool direct_ = false;  // a device, FIFO or socket: written in place, nothing to rename
    bool committed_ = false;
};

class CommitGroup {
public:
    CommitGroup();   // the innermost live group receives the commits
    ~CommitGroup();  // without commit(): removes every temporary file handed to it
    CommitGroup(const CommitGroup &) = delete;
    CommitGroup &operator=(const CommitGroup &) = delete;
    // Renames every file handed to it into place, in the order they were committed.
    void commit();
    static CommitGroup *active();
    void add(const std::string &tmp, const std::string &target, const std::string &name);

private:
    struct Pending {
        std::string tmp, target, name;
    };
    std::vector<Pending> pending_;
    CommitGroup *outer_;
};

// Follows a chain of symlinks to the path it ends at (which need not exist: a dangling link
// names the file to create). Throws Error on a loop.
std::string resolve_symlinks(const std::string &path);

// Refuses (Error, exit 1) when an output names the same file as an input or another output
// (same device and inode; for a path not yet there, the same real path), so that
// `gmm-fit P --init I -o P` cannot replace its own input. "-" and empty paths are skipped, and
// so are devices and FIFOs (writing /dev/null twice is harmless).
void refuse_aliasing(const std::vector<std::string> &inputs, const std::vector<std::string> &outputs);

// Whether binary output may go to a terminal (--force), for writers deep in a call chain
// (images) that are given no force argument; Cli::parse sets it.
void set_force_binary(bool force);
bool force_binary();

// The largest scene file (its JSON text) that the scene reader and the tools that hash a
// scene's text accept.
constexpr size_t kMaxSceneFileBytes = size_t(64) << 20;

// A whole file (scene, mesh), at most max_bytes of it: a larger file, or a device that never
// ends (a link to /dev/zero), is refused with "PATH: larger than N MiB, the limit for WHAT"
// before it fills the memory.
std::string read_text_file(const std::string &path, size_t max_bytes, const char *what);

}  // namespace vp

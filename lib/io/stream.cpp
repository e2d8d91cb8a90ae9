#include "io/stream.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util/error.h"
#include "util/signals.h"

namespace vp {

InputStream::InputStream(const std::string &path) {
    if (path == "-") {
        name_ = "(stdin)";
        f_ = stdin;
    } else {
        name_ = path;
        struct stat st;
        if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) fail("%s: is a directory", path.c_str());
        f_ = std::fopen(path.c_str(), "rb");
        if (!f_) fail("%s: %s", path.c_str(), std::strerror(errno));
        owned_ = true;
    }
    struct stat st;
    if (fstat(fileno(f_), &st) != 0) return;
    if (S_ISREG(st.st_mode)) {
        off_t pos = ftello(f_);
        size_ = uint64_t(st.st_size) - uint64_t(pos > 0 ? pos : 0);
    }
    pipe_ = S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode);
}

void InputStream::release() {
    if (released_) return;
    released_ = true;
    pushback_.clear();
    if (!pipe_) return;
    // /dev/null in the descriptor's place closes the pipe's end and leaves a valid one behind.
    const int null = open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (null < 0) return;  // the pipe stays open: the writer stops when this process exits
    dup2(null, fileno(f_));
    close(null);
}

InputStream::InputStream(const void *data, size_t n, const std::string &name, bool known_size) : name_(name) {
    // fmemopen rejects a zero-length buffer; a one-byte buffer read with limit 0 is the same.
    static const char empty = 0;
    f_ = fmemopen(const_cast<void *>(n ? data : &empty), n ? n : 1, "rb");
    if (!f_) fail("%s: cannot open memory buffer", name.c_str());
    if (n == 0) std::fgetc(f_);
    owned_ = true;
    if (known_size) size_ = n;
}

InputStream::~InputStream() {
    if (owned_ && f_) std::fclose(f_);
}

size_t InputStream::fill(size_t want) {
    if (released_) return 0;
    while (pushback_.size() < want) {
        unsigned char tmp[4096];
        size_t need = std::min(sizeof tmp, want - pushback_.size());
        size_t got = std::fread(tmp, 1, need, f_);
        if (got == 0) {
            if (std::ferror(f_)) fail("%s: read error: %s", name_.c_str(), std::strerror(errno));
            break;
        }
        pushback_.insert(pushback_.end(), tmp, tmp + got);
    }
    return std::min(want, pushback_.size());
}

size_t InputStream::peek(void *buf, size_t n) {
    size_t got = fill(n);
    if (got) std::memcpy(buf, pushback_.data(), got);
    return got;
}

size_t InputStream::read(void *buf, size_t n) {
    if (released_) return 0;
    unsigned char *out = static_cast<unsigned char *>(buf);
    size_t done = 0;
    if (!pushback_.empty()) {
        done = std::min(n, pushback_.size());
        std::memcpy(out, pushback_.data(), done);
        pushback_.erase(pushback_.begin(), pushback_.begin() + long(done));
    }
    while (done < n) {
        size_t got = std::fread(out + done, 1, n - done, f_);
        if (got == 0) {
            if (std::ferror(f_)) fail("%s: read error: %s", name_.c_str(), std::strerror(errno));
            break;
        }
        done += got;
    }
    offset_ += done;
    return done;
}

size_t InputStream::skip(size_t n) {
    unsigned char tmp[65536];
    size_t done = 0;
    while (done < n) {
        size_t got = read(tmp, std::min(sizeof tmp, n - done));
        if (got == 0) break;
        done += got;
    }
    return done;
}

bool InputStream::at_eof() {
    unsigned char c;
    return peek(&c, 1) == 0;
}

std::optional<uint64_t> InputStream::remaining() const {
    if (!size_) return std::nullopt;
    return *size_ > offset_ ? *size_ - offset_ : 0;
}

// ---------------------------------------------------------------------------------------

namespace {
std::string dir_of(const std::string &path) {
    size_t slash = path.rfind('/');
    if (slash == std::string::npos) return ".";
    return slash == 0 ? "/" : path.substr(0, slash);
}
std::string base_of(const std::string &path) {
    size_t slash = path.rfind('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}
CommitGroup *g_active_group = nullptr;
bool g_force_binary = false;
}  // namespace

void set_force_binary(bool force) { g_force_binary = force; }
bool force_binary() { return g_force_binary; }

std::string resolve_symlinks(const std::string &path) {
    std::string p = path;
    for (int hops = 0; hops < 40; ++hops) {
        struct stat st;
        if (lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
        std::vector<char> buf(size_t(st.st_size > 0 ? st.st_size : 255) + 1);
        ssize_t n = readlink(p.c_str(), buf.data(), buf.size());
        if (n < 0) fail("%s: %s", path.c_str(), std::strerror(errno));
        std::string link(buf.data(), size_t(n));
        p = (link.empty() || link[0] == '/') ? link : dir_of(p) + "/" + link;
    }
    fail("%s: %s", path.c_str(), std::strerror(ELOOP));
}

OutputFile::OutputFile(const std::string &path, bool force) {
    if (path == "-") {
        name_ = "(stdout)";
        is_stdout_ = true;
        if (!force && isatty(fileno(stdout)))
            fail("refusing to write binary data to a terminal; use -o FILE, a pipe, or --force");
        f_ = stdout;
        return;
    }
    name_ = path;
    struct stat st;
    // Through the path itself, links followed: /dev/stdout and /dev/fd/N name a pipe by a
    // link ("pipe:[...]") that only open() can follow.
    if (stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
        if (S_ISDIR(st.st_mode)) fail("%s: is a directory", path.c_str());
        // A FIFO's open blocks until a reader comes, as the shell's '>' does.
        int fd = open(path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
        if (fd < 0) fail("%s: %s", path.c_str(), std::strerror(errno));
        if (!force && isatty(fd)) {
            close(fd);
            fail("%s: refusing to write binary data to a terminal; use --force", path.c_str());
        }
        f_ = fdopen(fd, "wb");
        if (!f_) {
            close(fd);
            fail("%s: %s", path.c_str(), std::strerror(errno));
        }
        direct_ = true;
        return;
    }
    target_ = resolve_symlinks(path);
    std::string dir = dir_of(target_), base = base_of(target_);
    if (base.empty()) fail("%s: output path names a directory", path.c_str());
    std::string tmpl = dir + "/." + base + ".tmp.XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    int fd = mkstemp(buf.data());
    if (fd < 0) fail("%s: cannot create a file in '%s': %s", path.c_str(), dir.c_str(), std::strerror(errno));
    tmp_ = buf.data();
    register_temp_file(tmp_.c_str());
    // mkstemp makes 0600; outputs are ordinary files, so honour the umask like open() would.
    mode_t um = umask(0);
    umask(um);
    fchmod(fd, 0666 & ~um);
    f_ = fdopen(fd, "wb");
    if (!f_) {
        close(fd);
        unlink(tmp_.c_str());
        unregister_temp_file(tmp_.c_str());
        fail("%s: %s", path.c_str(), std::strerror(errno));
    }
}

OutputFile::~OutputFile() {
    if (committed_) return;
    if (is_stdout_) {
        std::fflush(stdout);
        return;
    }
    if (f_) std::fclose(f_);
    if (direct_) return;
    unlink(tmp_.c_str());
    unregister_temp_file(tmp_.c_str());
}

bool OutputFile::reader_closed() const {
    if (!f_ || !(direct_ || is_stdout_)) return false;
    // Linux reports POLLERR on a pipe's write end once no reader is left.
    pollfd p{fileno(f_), POLLOUT, 0};
    return poll(&p, 1, 0) > 0 && (p.revents & POLLERR);
}

void OutputFile::write(const void *data, size_t n) {
    if (n == 0) return;
    if (std::fwrite(data, 1, n, f_) != n) {
        if (errno == EPIPE) throw PipeClosed();
        fail("%s: write error: %s", name_.c_str(), std::strerror(errno));
    }
}

void OutputFile::flush() {
    if (std::fflush(f_) != 0) {
        if (errno == EPIPE) throw PipeClosed();
        fail("%s: write error: %s", name_.c_str(), std::strerror(errno));
    }
}

void OutputFile::commit() {
    if (committed_) return;
    flush();
    if (is_stdout_) {
        committed_ = true;
        return;
    }
    int rc = std::fclose(f_);
    f_ = nullptr;
    if (rc != 0) {
        if (direct_ && errno == EPIPE) throw PipeClosed();
        fail("%s: write error: %s", name_.c_str(), std::strerror(errno));
    }
    committed_ = true;
    if (direct_) return;
    if (CommitGroup *g = CommitGroup::active()) {
        g->add(tmp_, target_, name_);  // the group renames it, or removes it
        return;
    }
    if (std::rename(tmp_.c_str(), target_.c_str()) != 0) {
        int e = errno;
        unlink(tmp_.c_str());
        unregister_temp_file(tmp_.c_str());
        fail("%s: cannot rename the temporary file into place: %s", name_.c_str(), std::strerror(e));
    }
    unregister_temp_file(tmp_.c_str());
}

// ---------------------------------------------------------------------------------------

CommitGroup::CommitGroup() : outer_(g_active_group) { g_active_group = this; }

CommitGroup::~CommitGroup() {
    for (const Pending &p : pending_) {
        unlink(p.tmp.c_str());
        unregister_temp_file(p.tmp.c_str());
    }
    g_active_group = outer_;
}

CommitGroup *CommitGroup::active() { return g_active_group; }

void CommitGroup::add(const std::string &tmp, const std::string &target, const std::string &name) {
    pending_.push_back({tmp, target, name});
}

void CommitGroup::commit() {
    // Every file is complete and closed by now; only renames remain, which fail only for
    // reasons (a vanished folder, a read-only remount) that no ordering could prevent.
    while (!pending_.empty()) {
        Pending p = pending_.front();
        pending_.erase(pending_.begin());
        if (std::rename(p.tmp.c_str(), p.target.c_str()) != 0) {
            int e = errno;
            unlink(p.tmp.c_str());
            unregister_temp_file(p.tmp.c_str());
            fail("%s: cannot rename the temporary file into place: %s", p.name.c_str(), std::strerror(e));
        }
        unregister_temp_file(p.tmp.c_str());
    }
}

// ---------------------------------------------------------------------------------------

namespace {
struct FileId {
    bool valid = false;
    dev_t dev = 0;
    ino_t ino = 0;
    std::string real;  // for a path not yet there
};

FileId file_id(const std::string &path) {
    FileId id;
    if (path.empty() || path == "-") return id;
    struct stat st;
    if (stat(path.c_str(), &st) == 0) {
        if (!S_ISREG(st.st_mode)) return id;
        id.valid = true;
        id.dev = st.st_dev;
        id.ino = st.st_ino;
        return id;
    }
    std::string target = resolve_symlinks(path);
    char *dir = realpath(dir_of(target).c_str(), nullptr);
    if (!dir) return id;  // opening it will fail with a clear message
    id.real = std::string(dir) + "/" + base_of(target);
    std::free(dir);
    id.valid = true;
    return id;
}

bool same_file(const FileId &a, const FileId &b) {
    if (!a.valid || !b.valid) return false;
    if (!a.real.empty() || !b.real.empty()) return a.real == b.real;
    return a.dev == b.dev && a.ino == b.ino;
}
}  // namespace

void refuse_aliasing(const std::vector<std::string> &inputs, const std::vector<std::string> &outputs) {
    std::vector<FileId> in, out;
    for (const auto &p : inputs) in.push_back(file_id(p));
    for (const auto &p : outputs) out.push_back(file_id(p));
    for (size_t o = 0; o < outputs.size(); ++o) {
        for (size_t i = 0; i < inputs.size(); ++i)
            if (same_file(out[o], in[i]))
                fail("%s: the output is also the input '%s'; refusing to overwrite it", outputs[o].c_str(),
                     inputs[i].c_str());
        for (size_t p = 0; p < o; ++p)
            if (same_file(out[o], out[p]))
                fail("%s: names the same file as the output '%s'", outputs[o].c_str(), outputs[p].c_str());
    }
}

std::string read_text_file(const std::string &path, size_t max_bytes, const char *what) {
    InputStream in(path);
    std::string s;
    char buf[65536];
    size_t got;
    while ((got = in.read(buf, sizeof buf)) > 0) {
        if (got > max_bytes - s.size()) {
            std::string limit = max_bytes % (1u << 20) == 0 ? strprintf("%zu MiB", max_bytes >> 20)
                                                            : strprintf("%zu bytes", max_bytes);
            fail("%s: larger than %s, the limit for %s", path.c_str(), limit.c_str(), what);
        }
        s.append(buf, got);
    }
    return s;
}

}  // namespace vp

// OutputFile's rules for what is replaced and what is written through, CommitGroup, and the
// aliasing check every tool runs on its inputs and outputs.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include "io/stream.h"
#include "util/error.h"

using namespace vp;

namespace {

std::string temp_dir() {
    char tmpl[] = "/tmp/vpgmm-stream-test.XXXXXX";
    return std::string(mkdtemp(tmpl));
}

std::string slurp(const std::string &p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

void spit(const std::string &p, const std::string &s) { std::ofstream(p, std::ios::binary) << s; }

bool is_symlink(const std::string &p) {
    struct stat st;
    return lstat(p.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

size_t temp_files_in(const std::string &dir) {
    std::string cmd = "ls -a " + dir + " | grep -c tmp";
    FILE *f = popen(cmd.c_str(), "r");
    int n = -1;
    if (fscanf(f, "%d", &n) != 1) n = -1;
    pclose(f);
    return size_t(n);
}

void write_file(const std::string &p, const std::string &data) {
    OutputFile out(p);
    out.write(data.data(), data.size());
    out.commit();
}

}  // namespace

TEST(Stream, SymlinkTargetIsReplacedAndTheLinkKept) {
    std::string d = temp_dir();
    spit(d + "/target", "old");
    ASSERT_EQ(symlink("target", (d + "/link").c_str()), 0);
    write_file(d + "/link", "new");
    EXPECT_TRUE(is_symlink(d + "/link"));
    EXPECT_EQ(slurp(d + "/target"), "new");
    // A dangling link names the file to create.
    ASSERT_EQ(symlink("sub/created", (d + "/dangling").c_str()), 0);
    ASSERT_EQ(mkdir((d + "/sub").c_str(), 0777), 0);
    write_file(d + "/dangling", "made");
    EXPECT_TRUE(is_symlink(d + "/dangling"));
    EXPECT_EQ(slurp(d + "/sub/created"), "made");
    ASSERT_EQ(symlink("loop", (d + "/loop").c_str()), 0);
    EXPECT_THROW(OutputFile(d + "/loop"), Error);
}

TEST(Stream, FifoIsWrittenThroughNotReplaced) {
    std::string d = temp_dir(), fifo = d + "/fifo";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    std::string cmd = "cat " + fifo;
    FILE *reader = popen(cmd.c_str(), "r");  // opens the FIFO for reading
    write_file(fifo, "through the fifo");
    char buf[64] = {0};
    size_t n = fread(buf, 1, sizeof buf - 1, reader);
    pclose(reader);
    EXPECT_EQ(std::string(buf, n), "through the fifo");
    struct stat st;
    ASSERT_EQ(lstat(fifo.c_str(), &st), 0);
    EXPECT_TRUE(S_ISFIFO(st.st_mode));
    EXPECT_EQ(temp_files_in(d), 0u);
}

// A reader that has all it wants releases a pipe, and its writer sees that before it writes
// again (photon-shoot --stream stops shooting when gmm-fit reaches --max-photons).
TEST(Stream, ReleasedPipeTellsTheWriterItsReaderHasGone) {
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const auto old = signal(SIGPIPE, SIG_IGN);  // the tools' setting (util/signals.h): EPIPE, not death
    {
        InputStream in("/dev/fd/" + std::to_string(fds[0]));
        OutputFile out("/dev/fd/" + std::to_string(fds[1]));
        close(fds[0]);  // the stream's own descriptor is now the only read end
        close(fds[1]);
        out.write("abcd", 4);
        out.flush();
        char buf[4];
        EXPECT_EQ(in.read(buf, 2), 2u);
        EXPECT_FALSE(out.reader_closed());
        in.release();
        EXPECT_TRUE(out.reader_closed());
        EXPECT_EQ(in.read(buf, 2), 0u);  // released: the end of input, though "cd" was sent
        EXPECT_THROW(
            {
                out.write("efgh", 4);
                out.flush();
            },
            PipeClosed);
    }
    signal(SIGPIPE, old);
}

// Device nodes of our own (null and full, as in /dev), so that a regression replaces a node
// in a scratch folder and never the system's /dev/null. mknod needs root: skipped otherwise.
TEST(Stream, CharacterDevicesAreWrittenThrough) {
    std::string d = temp_dir(), null_dev = d + "/null", full_dev = d + "/full";
    if (mknod(null_dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0 ||
        mknod(full_dev.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0)
        GTEST_SKIP() << "mknod needs root";
    write_file(null_dev, "nothing");
    struct stat st;
    ASSERT_EQ(stat(null_dev.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode));
    // A full disk must be reported, not renamed over.
    std::string big(1 << 16, 'x');
    EXPECT_THROW(write_file(full_dev, big), Error);
    EXPECT_THROW(write_file(full_dev, "x"), Error);  // seen only at the final flush
    ASSERT_EQ(stat(full_dev.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode));
    EXPECT_EQ(temp_files_in(d), 0u);
}

TEST(Stream, DirectoryIsRefused) {
    std::string d = temp_dir();
    EXPECT_THROW(OutputFile out(d), Error);
    EXPECT_THROW(OutputFile out(d + "/"), Error);
}

TEST(Stream, CommitGroupIsAllOrNothing) {
    std::string d = temp_dir();
    spit(d + "/a", "old a");
    {
        CommitGroup g;
        write_file(d + "/a", "new a");
        write_file(d + "/b", "new b");
        EXPECT_EQ(slurp(d + "/a"), "old a");  // nothing in place before the group commits
        EXPECT_NE(access((d + "/b").c_str(), F_OK), 0);
        // destroyed without commit, as when a later output fails
    }
    EXPECT_EQ(slurp(d + "/a"), "old a");
    EXPECT_NE(access((d + "/b").c_str(), F_OK), 0);
    EXPECT_EQ(temp_files_in(d), 0u);
    {
        CommitGroup g;
        write_file(d + "/a", "new a");
        write_file(d + "/b", "new b");
        {
            CommitGroup inner;  // a nested group commits on its own (a screenshot in a window)
            write_file(d + "/c", "now");
            inner.commit();
        }
        EXPECT_EQ(slurp(d + "/c"), "now");
        EXPECT_EQ(slurp(d + "/a"), "old a");
        g.commit();
    }
    EXPECT_EQ(slurp(d + "/a"), "new a");
    EXPECT_EQ(slurp(d + "/b"), "new b");
    EXPECT_EQ(temp_files_in(d), 0u);
    EXPECT_EQ(CommitGroup::active(), nullptr);
}

TEST(Stream, AliasingOfInputsAndOutputsIsRefused) {
    std::string d = temp_dir();
    spit(d + "/in", "x");
    ASSERT_EQ(mkdir((d + "/sub").c_str(), 0777), 0);
    ASSERT_EQ(symlink("in", (d + "/link").c_str()), 0);
    ASSERT_EQ(link((d + "/in").c_str(), (d + "/hard").c_str()), 0);
    EXPECT_THROW(refuse_aliasing({d + "/in"}, {d + "/in"}), Error);
    EXPECT_THROW(refuse_aliasing({d + "/in"}, {d + "/sub/../in"}), Error);
    EXPECT_THROW(refuse_aliasing({d + "/in"}, {d + "/link"}), Error);
    EXPECT_THROW(refuse_aliasing({d + "/in"}, {d + "/hard"}), Error);
    // Two outputs not yet there, named differently.
    EXPECT_THROW(refuse_aliasing({d + "/in"}, {d + "/new", d + "/sub/../new"}), Error);
    EXPECT_NO_THROW(refuse_aliasing({d + "/in"}, {d + "/new", d + "/other", "-", ""}));
    EXPECT_NO_THROW(refuse_aliasing({"-"}, {"-"}));
    EXPECT_NO_THROW(refuse_aliasing({d + "/in"}, {"/dev/null", "/dev/null"}));
    EXPECT_NO_THROW(refuse_aliasing({d + "/in"}, {d + "/no-such-dir/x"}));
}

TEST(Stream, ReadTextFileStopsAtItsLimitAndNamesTheFile) {
    std::string dir = temp_dir(), p = dir + "/scene.json";
    std::ofstream(p) << std::string(100, 'x');
    EXPECT_EQ(read_text_file(p, 100, "a scene file").size(), 100u);
    try {
        read_text_file(p, 99, "a scene file");
        FAIL() << "a file over its limit was read";
    } catch (const Error &e) {
        EXPECT_EQ(std::string(e.what()), p + ": larger than 99 bytes, the limit for a scene file");
    }
    // A device that never ends is cut at the limit instead of filling the memory.
    EXPECT_THROW(read_text_file("/dev/zero", 1u << 20, "a mesh file"), Error);
    std::remove(p.c_str());
    rmdir(dir.c_str());
}

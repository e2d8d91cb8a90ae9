// What gmm-splat draws: a GMM file, or a GMM-tree file cut at a depth, and sequences of them
// (one file per animation frame, as a list or a printf-style pattern).
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"

namespace vp {

class SplatSource {
public:
    // Reads a GMM or a GMM tree, chosen by the file's magic bytes. Throws Error naming the file.
    static SplatSource load(const std::string &path);

    const std::string &path() const { return path_; }
    bool is_tree() const { return is_tree_; }
    const Metadata &meta() const { return is_tree_ ? tree_.meta : gmm_.meta; }
    // Deepest level of the tree (the root is level 0); 0 for a plain GMM.
    int max_level() const { return max_level_; }
    // The Gaussians of the depth cut at `level`: every node at that depth, plus the leaves
    // above it. A level < 0 or >= max_level() gives the leaves; a GMM gives its components.
    std::vector<Gaussian> gaussians(int level = -1) const;
    size_t count(int level = -1) const;
    // Total RGB power of what gaussians(level) returns (a depth cut keeps the leaves' power).
    glm::dvec3 total_power(int level = -1) const;

private:
    std::string path_;
    bool is_tree_ = false;
    Gmm gmm_;
    GmmTree tree_;
    std::vector<int> depth_;  // per tree node
    int max_level_ = 0;
};

// A printf-style frame pattern holds exactly one integer conversion: %d, %Nd or %0Nd ("%%" is
// a literal percent sign).
bool is_frame_pattern(const std::string &s);
// The pattern with its conversion replaced by n. Throws Error if s is not a frame pattern.
std::string format_frame(const std::string &pattern, long n);

struct FrameRange {
    long first = 0, last = 0;
};
// "A:B" (inclusive) or "N" (that one frame). Throws Error on anything else.
FrameRange parse_frame_range(const std::string &s);

struct FrameFile {
    long number;
    std::string path;
};
// The files of an input pattern: the given range, or (like ffmpeg's image2) the run of
// consecutive existing files starting at the first existing number in 0..4.
// Throws Error if none exists.
std::vector<FrameFile> expand_frames(const std::string &pattern, std::optional<FrameRange> range);

}  // namespace vp

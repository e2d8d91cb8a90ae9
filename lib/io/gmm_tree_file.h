// The GMM-tree format (formats/gmm-tree.md): a full binary tree whose leaves are the fitted
// Gaussians and whose inner nodes hold moment-matched merges, each with a conservative box.
// Node order: leaves 0..L-1 in the order of the fitted GMM, then inner nodes, each after
// both of its children; the root is the last node.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "io/gmm_file.h"

namespace vp {

constexpr uint32_t kNoNode = 0xFFFFFFFFu;
// Version 1.0 nodes end at the parent link (88 bytes); 1.1 appends the Gaussian's lobe.
constexpr uint32_t kTreeNodeBytes10 = 88;
constexpr uint32_t kTreeNodeRecordBytes = kTreeNodeBytes10 + kLobesBytes;

struct TreeNode {
    Gaussian g;
    glm::vec3 box_min{0.f}, box_max{0.f};  // any ray missing the box gets < eps_L from the subtree
    uint32_t left = kNoNode, right = kNoNode, parent = kNoNode;
    bool is_leaf() const { return left == kNoNode; }
};

struct GmmTree {
    Metadata meta;
    uint32_t leaf_count = 0;
    std::vector<TreeNode> nodes;
    uint32_t root() const { return uint32_t(nodes.size() - 1); }
};

// Structural checks shared by the reader and the writer: sizes, order, links, boxes.
// Throws FormatError(Fault::Record) naming the first bad node.
void check_tree_structure(const GmmTree &t, const std::string &what);
// The leaves' Gaussians, in the order of the fitted GMM.
std::vector<Gaussian> tree_leaves(const GmmTree &t);

GmmTree read_gmm_tree(const std::string &path);
GmmTree read_gmm_tree(InputStream &in, UnitHeader *header = nullptr);
void write_gmm_tree(const std::string &path, const GmmTree &tree, bool force = false);

}  // namespace vp

#include "io/gmm_tree_file.h"

#include "io/binio.h"

namespace vp {

namespace {
void encode_node(const TreeNode &n, unsigned char *o, size_t index) {
    encode_gaussian(n.g, o, index);
    for (int i = 0; i < 3; ++i) {
        le::put_f32(o + 52 + 4 * i, n.box_min[i]);
        le::put_f32(o + 64 + 4 * i, n.box_max[i]);
    }
    le::put_u32(o + 76, n.left);
    le::put_u32(o + 80, n.right);
    le::put_u32(o + 84, n.parent);
    encode_lobes(n.g, o + kTreeNodeBytes10, index);
}

TreeNode decode_node(const unsigned char *b, uint64_t index, const std::string &what, bool lobe) {
    TreeNode n;
    n.g = decode_gaussian(b, index, what, "node");
    if (lobe) decode_lobes(b + kTreeNodeBytes10, n.g, index, what, "node");
    float box[6];
    for (int i = 0; i < 6; ++i) box[i] = le::get_f32(b + 52 + 4 * i);
    if (!all_finite(box, 6))
        throw FormatError(Fault::Record,
                          what + strprintf(": node %llu: box is not finite", (unsigned long long)index));
    n.box_min = {box[0], box[1], box[2]};
    n.box_max = {box[3], box[4], box[5]};
    n.left = le::get_u32(b + 76);
    n.right = le::get_u32(b + 80);
    n.parent = le::get_u32(b + 84);
    return n;
}

bool box_contains(const TreeNode &outer, const TreeNode &inner) {
    for (int i = 0; i < 3; ++i)
        if (inner.box_min[i] < outer.box_min[i] || inner.box_max[i] > outer.box_max[i]) return false;
    return true;
}
}  // namespace

void check_tree_structure(const GmmTree &t, const std::string &what) {
    auto bad = [&](size_t i, const std::string &why) {
        throw FormatError(Fault::Record, what + strprintf(": node %zu: ", i) + why);
    };
    size_t n = t.nodes.size(), L = t.leaf_count;
    if (L == 0 && n == 0) return;
    if (L == 0 || n != 2 * L - 1)
        throw FormatError(Fault::Record,
                          what + strprintf(": %zu nodes cannot form a full binary tree over %zu leaves "
                                           "(expected %zu)",
                                           n, L, L ? 2 * L - 1 : 0));
    std::vector<uint32_t> parent_seen(n, kNoNode);
    for (size_t i = 0; i < n; ++i) {
        const TreeNode &nd = t.nodes[i];
        for (int a = 0; a < 3; ++a)
            if (!(nd.box_min[a] <= nd.box_max[a])) bad(i, "box minimum exceeds its maximum");
        if (i < L) {
            if (nd.left != kNoNode || nd.right != kNoNode) bad(i, "a leaf (index < leaf count) has children");
            continue;
        }
        if (nd.left >= i || nd.right >= i || nd.left == nd.right)
            bad(i, "children must be two distinct nodes stored before it");
        for (uint32_t c : {nd.left, nd.right}) {
            if (parent_seen[c] != kNoNode) bad(c, "has two parents");
            parent_seen[c] = uint32_t(i);
            if (t.nodes[c].parent != i)
                bad(c, strprintf("parent link %u disagrees with node %zu", t.nodes[c].parent, i));
            if (!box_contains(nd, t.nodes[c]))
                bad(i, strprintf("box does not contain the box of child %u", c));
        }
    }
    for (size_t i = 0; i + 1 < n; ++i)
        if (parent_seen[i] == kNoNode) bad(i, "is not the root but has no parent");
    if (t.nodes[n - 1].parent != kNoNode) bad(n - 1, "the root (last node) has a parent link");
}

GmmTree read_gmm_tree(InputStream &in, UnitHeader *header) {
    UnitHeader h = read_unit_header(in, FileKind::GmmTree, kTreeNodeBytes10, in.name());
    if (header) *header = h;
    if (h.aux > h.record_count || h.aux > 0xFFFFFFFFull)
        throw FormatError(
            Fault::Header,
            in.name() + strprintf(": leaf count %llu exceeds the node count %llu", (unsigned long long)h.aux,
                                  (unsigned long long)h.record_count));
    GmmTree t;
    t.meta = h.meta;
    t.leaf_count = uint32_t(h.aux);
    // A 1.0 file's nodes end before the lobe: their Gaussians keep the isotropic lobe.
    const bool lobes = h.record_bytes >= kTreeNodeRecordBytes;
    read_unit_records(in, h, in.name(), [&](uint64_t i, const unsigned char *rec) {
        t.nodes.push_back(decode_node(rec, i, in.name(), lobes));
    });
    if (!in.at_eof())
        throw FormatError(Fault::Header, in.name() + ": unexpected data after the end of the tree");
    check_tree_structure(t, in.name());
    return t;
}

GmmTree read_gmm_tree(const std::string &path) {
    InputStream in(path);
    return read_gmm_tree(in);
}

void write_gmm_tree(const std::string &path, const GmmTree &t, bool force) {
    check_tree_structure(t, path);
    UnitHeader h;
    h.kind = FileKind::GmmTree;
    h.minor = kGmmMinor;
    h.record_bytes = kTreeNodeRecordBytes;
    h.record_count = t.nodes.size();
    h.aux = t.leaf_count;
    h.meta = t.meta;
    std::vector<unsigned char> buf(t.nodes.size() * kTreeNodeRecordBytes);
    for (size_t i = 0; i < t.nodes.size(); ++i) encode_node(t.nodes[i], &buf[i * kTreeNodeRecordBytes], i);
    OutputFile out(path, force);
    write_unit(out, h, buf.data(), buf.size());
    out.commit();
}

std::vector<Gaussian> tree_leaves(const GmmTree &t) {
    std::vector<Gaussian> leaves;
    for (uint32_t i = 0; i < t.leaf_count; ++i) leaves.push_back(t.nodes[i].g);
    return leaves;
}

}  // namespace vp

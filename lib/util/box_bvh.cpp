#include "util/box_bvh.h"

#include <algorithm>
#include <limits>

namespace vp {

void BoxBvh::build(const std::vector<Box> &boxes, uint32_t leaf_items) {
    leaf_items_ = std::max<uint32_t>(1, leaf_items);
    nodes_.clear();
    items_.clear();
    boxes_.clear();
    std::vector<glm::vec3> centres;
    for (uint32_t i = 0; i < boxes.size(); ++i) {
        const Box &b = boxes[i];
        if (!(b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z)) continue;
        items_.push_back(i);
        boxes_.push_back(b);
        centres.push_back(0.5f * (b.lo + b.hi));
    }
    if (items_.empty()) return;
    nodes_.reserve(2 * items_.size() / leaf_items_ + 2);
    build_node(0, uint32_t(items_.size()), centres);
}

uint32_t BoxBvh::build_node(uint32_t begin, uint32_t end, std::vector<glm::vec3> &centres) {
    uint32_t self = uint32_t(nodes_.size());
    nodes_.emplace_back();
    Box box{glm::vec3(std::numeric_limits<float>::infinity()),
            glm::vec3(-std::numeric_limits<float>::infinity())};
    glm::vec3 clo = box.lo, chi = box.hi;
    for (uint32_t i = begin; i < end; ++i) {
        box.lo = glm::min(box.lo, boxes_[i].lo);
        box.hi = glm::max(box.hi, boxes_[i].hi);
        clo = glm::min(clo, centres[i]);
        chi = glm::max(chi, centres[i]);
    }
    nodes_[self].box = box;
    if (end - begin <= leaf_items_) {
        nodes_[self].first = begin;
        nodes_[self].count = end - begin;
        return self;
    }
    glm::vec3 ext = chi - clo;
    int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    uint32_t mid = begin + (end - begin) / 2;
    // Sort a permutation of the range, then apply it to the three parallel arrays.
    std::vector<uint32_t> perm(end - begin);
    for (uint32_t i = 0; i < perm.size(); ++i) perm[i] = begin + i;
    std::nth_element(perm.begin(), perm.begin() + (mid - begin), perm.end(), [&](uint32_t a, uint32_t b) {
        float ca = centres[a][axis], cb = centres[b][axis];
        return ca < cb || (ca == cb && a < b);
    });
    std::vector<uint32_t> it(perm.size());
    std::vector<Box> bx(perm.size());
    std::vector<glm::vec3> ce(perm.size());
    for (size_t i = 0; i < perm.size(); ++i) {
        it[i] = items_[perm[i]];
        bx[i] = boxes_[perm[i]];
        ce[i] = centres[perm[i]];
    }
    std::copy(it.begin(), it.end(), items_.begin() + begin);
    std::copy(bx.begin(), bx.end(), boxes_.begin() + begin);
    std::copy(ce.begin(), ce.end(), centres.begin() + begin);
    build_node(begin, mid, centres);
    uint32_t right = build_node(mid, end, centres);
    nodes_[self].first = right;
    nodes_[self].count = 0;
    return self;
}

}  // namespace vp

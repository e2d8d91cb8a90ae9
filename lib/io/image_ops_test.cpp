#include "io/image_ops.h"

#include <gtest/gtest.h>

#include "util/error.h"

using namespace vp;

namespace {
Image constant(int w, int h, float v) {
    Image img(w, h);
    for (auto &x : img.rgb) x = v;
    return img;
}
}  // namespace

TEST(ImageOps, RelativeMseOfAScaledImage) {
    Image ref = constant(4, 3, 2.f), a = constant(4, 3, 2.2f);
    EXPECT_NEAR(relative_mse(a, ref), 0.01, 1e-6);  // (0.1)^2
    EXPECT_EQ(relative_mse(ref, ref), 0.0);
    a.at(0, 0)[1] = 100;  // outside the region below
    EXPECT_NEAR(relative_mse(a, ref, {1, 0, 4, 3}), 0.01, 1e-6);
    EXPECT_THROW(relative_mse(constant(2, 2, 1), ref), Error);
}

TEST(ImageOps, FlickerOfAlternatingFrames) {
    // Frames 1, 1.1, 1, 1.1: changes 0.1/1 and 0.1/1.1 alternate.
    std::vector<Image> f = {constant(3, 3, 1), constant(3, 3, 1.1f), constant(3, 3, 1), constant(3, 3, 1.1f)};
    EXPECT_NEAR(flicker(f, PixelRect::whole(f[0])), (0.1 + 0.1 / 1.1 + 0.1) / 3, 1e-6);
    std::vector<Image> still(3, constant(3, 3, 0.5f));
    EXPECT_EQ(flicker(still, PixelRect::whole(still[0])), 0.0);
}

TEST(ImageOps, AddMeanAndMontage) {
    auto s = add_images({constant(2, 2, 1), constant(2, 2, 3)}, false);
    EXPECT_EQ(s.at(1, 1)[2], 4.f);
    auto m = add_images({constant(2, 2, 1), constant(2, 2, 3)}, true);
    EXPECT_EQ(m.at(0, 1)[0], 2.f);
    Image row = montage({constant(2, 3, 1), constant(4, 2, 2)}, 1);
    EXPECT_EQ(row.width, 7);
    EXPECT_EQ(row.height, 3);
    EXPECT_EQ(row.at(2, 0)[0], 0.f);  // the gap
    EXPECT_EQ(row.at(3, 1)[0], 2.f);
    EXPECT_EQ(row.at(3, 2)[0], 0.f);  // below the shorter image
}

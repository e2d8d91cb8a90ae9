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

TEST(ImageOps, TilesAddIntoTheUnionOfTheirWindows) {
    // Two tiles of a 4x3 image: rows 0-1 and row 2, the second shifted to its place.
    Image top = constant(4, 2, 1), bottom = constant(4, 1, 2);
    top.full_width = bottom.full_width = 4, top.full_height = bottom.full_height = 3;
    bottom.y0 = 2;
    Image whole = add_images({top, bottom}, false, {"top.exr", "bottom.exr"});
    EXPECT_EQ(whole.width, 4);
    EXPECT_EQ(whole.height, 3);
    EXPECT_FALSE(whole.is_window());
    EXPECT_EQ(whole.at(3, 1)[0], 1.f);
    EXPECT_EQ(whole.at(0, 2)[2], 2.f);
    Image other = constant(5, 3, 1);
    try {
        add_images({top, other}, false, {"top.exr", "other.exr"});
        FAIL() << "sizes differ";
    } catch (const Error &e) {
        EXPECT_NE(std::string(e.what()).find("top.exr and other.exr: image sizes differ"), std::string::npos);
    }
}

TEST(ImageOps, MergedHeadersKeepWhatTheTilesAgreeOnAndSumTheirTimes) {
    Metadata a, b;
    a.set("seed", "1"), b.set("seed", "1");
    a.set("crop", "0,0,4,2"), b.set("crop", "0,2,4,3");
    a.set("time_render_s", "1.5"), b.set("time_render_s", "2.25");
    Metadata sum = merged_metadata({a, b}, false);
    EXPECT_EQ(sum.joined("seed"), "1");
    EXPECT_FALSE(sum.get("crop"));
    EXPECT_EQ(sum.joined("time_render_s"), "3.750");
    EXPECT_EQ(sum.joined("sum_of"), "2");
    Metadata mean = merged_metadata({a, b}, true);
    EXPECT_FALSE(mean.get("time_render_s"));  // timings differ, and a mean of runs is not a run
    EXPECT_EQ(mean.joined("mean_of"), "2");
}

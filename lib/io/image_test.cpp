#include "io/image.h"

#include <gtest/gtest.h>
#include <ImfInputFile.h>

#include <cstdio>

namespace vp {

// A scan-line EXR's offset table is written last, by a seek back over the pixels: a writer
// that cannot seek leaves it zero, and OpenEXR then calls the file incomplete (and rebuilds
// the table by scanning), as it does a file whose writing was cut off.
TEST(Exr, WrittenFilesAreCompleteWithTheirOffsetTable) {
    Image img(7, 5);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y)[c] = float(x + 10 * y + 100 * c);
    const std::string path = testing::TempDir() + "/complete.exr";
    write_exr(path, img);
    {
        Imf::InputFile f(path.c_str());
        EXPECT_TRUE(f.isComplete());
    }
    Image back = read_exr(path);
    ASSERT_EQ(back.width, 7);
    ASSERT_EQ(back.height, 5);
    EXPECT_EQ(back.rgb, img.rgb);
    std::remove(path.c_str());
}

}  // namespace vp

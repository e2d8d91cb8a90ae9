#include "fuzz_common.h"
#include "io/gmm_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    return fuzz_reader(data, size, [](vp::InputStream &in) { vp::read_gmm(in); });
}

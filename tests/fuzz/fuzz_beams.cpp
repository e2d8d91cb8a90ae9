#include "fuzz_common.h"
#include "io/beam_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    return fuzz_reader(data, size, [](vp::InputStream &in) { vp::read_beams(in); });
}

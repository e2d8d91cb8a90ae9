// The GLSL of the splat renderer (splat/renderer.cpp), kept out of its C++: the programs are
// assembled there from these pieces (prelude + inputs + corner + stage), with #defines for the
// grey and EWA-cut variants. The formulas are the float mirror of splat/math.cpp
// (docs/method.md §20).
#pragma once

namespace vp {
namespace glsl {

extern const char *const kPrelude;
extern const char *const kGaussianInputs;
extern const char *const kCorner;
extern const char *const kEwaVaryings;
extern const char *const kEwaVertex;
extern const char *const kEwaFragment;
extern const char *const kEwaRecordVertex;
extern const char *const kExactRecordVertex;
extern const char *const kExactVertex;
extern const char *const kExactFragment;
extern const char *const kShowVertex;
extern const char *const kUpsampleFragment;
extern const char *const kShowFragment;

}  // namespace glsl
}  // namespace vp

// Vectors and matrices of random draws in a fixed order, for tests and fixture programs.
// glm::dvec3(u(rng), u(rng), u(rng)) leaves the order of the three draws to the compiler: g++
// draws the last argument first and clang++ the first, so each compiler tested other data
// (SplatMath.TwoSlabGridMatchesQuadrature held its bound for one of them only). These draw in
// g++'s order, the one the tests' data and the committed fixtures were made with.
#pragma once
#include <glm/glm.hpp>

namespace vp {

template <class T = double, class Draw>
glm::vec<3, T> draw_vec3(Draw &&draw) {
    const T z = T(draw()), y = T(draw()), x = T(draw());
    return {x, y, z};
}

// Column-major like glm::dmat3(a0, ..., a8): a8 is drawn first.
template <class Draw>
glm::dmat3 draw_dmat3(Draw &&draw) {
    double a[9];
    for (int i = 9; i-- > 0;) a[i] = draw();
    return glm::dmat3(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]);
}

}  // namespace vp

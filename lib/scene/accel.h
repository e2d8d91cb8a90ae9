// Ray queries against a Scene: the one thin wrapper around Embree (3 on Debian 12; the
// calls that differ in Embree 4 sit behind RTC_VERSION_MAJOR). Spheres are analytic
// (user geometry intersected in double precision); so are rectangles and boxes, as
// parallelograms tested after Embree's query, while their quads are few (a scene of a ball, a
// floor and a region then asks Embree nothing); everything else is triangles. At the same
// distance a surface wins over a medium boundary (a floor lying on the region's face).
//
// Thread-safe after construction: any number of threads may query one Accel. The Accel
// keeps a reference to the Scene, which must outlive it.
#pragma once
#include <limits>
#include <memory>

#include <glm/glm.hpp>

#include "scene/camera.h"
#include "scene/scene.h"

namespace vp {

struct SurfaceHit {
    double t = 0;        // distance along the (unit) ray direction
    glm::dvec3 p{0.0};   // position
    glm::dvec3 ng{0.0};  // unit geometric normal, pointing to the shape's outside
    glm::dvec3 ns{0.0};  // unit shading normal (interpolated / analytic), same side as ng
    bool front = true;   // the ray arrived from the outside: dot(d, ng) < 0
    int shape = -1, prim = -1;
    int material = -1;  // index into Scene::materials
    int light = -1;     // the area light whose surface this is (material Emitter), or -1
    // Medium interface of the shape (lib/medium.h): when transition, interior/exterior.
    bool transition = false;
    int interior = kVacuum, exterior = kVacuum;

    // Medium on the side the ray came from, given the ray's current medium.
    int medium_before(int current) const { return transition ? (front ? exterior : interior) : current; }
    // Medium on the far side, entered by a transmitted ray.
    int medium_after(int current) const { return transition ? (front ? interior : exterior) : current; }
    // Normals flipped to face the incoming ray (dot(d, n) < 0).
    glm::dvec3 ng_facing() const { return front ? ng : -ng; }
    glm::dvec3 ns_facing() const { return front ? ns : -ns; }
    // A ray origin for leaving the surface in direction `dir`, pushed off the surface on
    // dir's side so that the new ray does not hit the same surface again.
    glm::dvec3 spawn(const glm::dvec3 &dir) const;
};

// Flush denormals to zero in the calling thread (FTZ/DAZ), as Embree recommends for speed.
// Call it at the start of every task that traces, in every thread alike, so that results do
// not depend on which thread ran a task.
void set_flush_denormals();

class Accel {
public:
    explicit Accel(const Scene &scene);
    ~Accel();
    Accel(const Accel &) = delete;
    Accel &operator=(const Accel &) = delete;

    // Closest hit with t in (0, tmax); false if none.
    bool intersect(const Ray &ray, SurfaceHit &hit,
                   double tmax = std::numeric_limits<double>::infinity()) const;
    // The medium containing point p (kVacuum, a shape interior or the default medium), found
    // by casting a ray: the first medium-transition shape hit tells which side p is on.
    int medium_at(const glm::dvec3 &p) const;

    const Scene &scene() const { return scene_; }

private:
    int region_face_side(const glm::dvec3 &p, const glm::dvec3 &dir) const;
    struct Impl;
    const Scene &scene_;
    std::unique_ptr<Impl> impl_;
};

}  // namespace vp

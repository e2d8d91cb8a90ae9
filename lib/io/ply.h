// PLY export for viewers: photons as a coloured point cloud, a GMM as a 3D Gaussian
// Splatting PLY in the INRIA layout (docs/method.md §20.9), which SuperSplat-style viewers open.
#pragma once
#include <string>
#include <vector>

#include "io/gmm_file.h"
#include "io/photon_file.h"

namespace vp {

enum class PlyFrame {
    YDown,  // rotate 180° about z, (x,y,z) -> (-x,-y,z): viewers that assume the COLMAP
            // y-down frame (splat-transform/SuperSplat) then show our y-up world upright
    YUp,    // coordinates as they are
    Auto,   // export_ply's default: YDown for Gaussians (3DGS viewers), YUp for photon point
            // clouds (MeshLab, CloudCompare and Blender show the scene's own frame upright)
};

// Parameters of the 3DGS mapping, derived from the mixture and recorded in PLY comments.
struct SplatMapping {
    double intensity_ref = 0;  // peak projected radiance that maps to opacity 0.99
};

// The 3DGS vertex of one component: 62 floats in INRIA order (SH degree 3, f_rest = 0), then
// its absolute RGB power (power_r/g/b, which 3DGS viewers ignore), so the mixture round-trips.
constexpr int kGmmPlyFloats = 65;
void gaussian_to_3dgs(const Gaussian &g, const SplatMapping &m, PlyFrame frame, float out[kGmmPlyFloats]);
SplatMapping splat_mapping_for(const std::vector<Gaussian> &gs);
// Peak radiance [W m^-2 sr^-1] of the Gaussian's line integral seen along its major axis
// with an isotropic phase function: |c| / (4 pi) / (2 pi sqrt(l2 l3)).
double peak_projected_radiance(const Gaussian &g);

void write_gmm_ply(const std::string &path, const std::vector<Gaussian> &gs, PlyFrame frame);
void write_photon_ply(const std::string &path, const std::vector<Photon> &ph, double flux_scale,
                      PlyFrame frame);

}  // namespace vp

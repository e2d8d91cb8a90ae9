"""Read and write the vpgmm binary formats (formats/*.md) with numpy.

    import vpgmm
    ph = vpgmm.read("fog.photons")        # Photons: .photons (structured array), .paths, .batches
    g = vpgmm.read("fit.gmm")             # GMM: .gaussians, .density(points)
    t = vpgmm.read("fit.gtree")           # GMMTree: .nodes, .leaf_count, .leaves
    b = vpgmm.read("fog.beams")           # Beams: .beams (structured array), .paths, .flux()
    vpgmm.write_photons("mine.photons", records, paths=1000)   # for gmm-init / gmm-fit

Written from the specs alone, sharing no code with the C++ library: that it agrees with the
C++ writer is the test that the specs are complete.
"""
from .formats import (  # noqa: F401
    FormatError, GMM, GMMTree, Photons, Beams, Batch, BEAM_DTYPE, NONE, PHOTON_DTYPE, GMM_DTYPE, TREE_DTYPE,
    FLAG_SURFACE, FLAG_CAUSTIC, BEAM_FLAG_GRID, read, read_photons, read_beams, read_gmm, read_tree, write_photons,
    photons_array, covariance_matrices, density, parse_metadata,
)

__version__ = "0.1.0"

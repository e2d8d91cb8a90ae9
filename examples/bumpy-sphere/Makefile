# Bumpy sphere (after B. Walter's scene in the paper): a displaced glass sphere in fog, the spot
# light circling it once in 96 frames.
#   make              1M photons, 4096 Gaussians: out/side-by-side.png (GMM | BRE)
#   make animation    temporal coherence: flicker and fit time of BRE, per-frame and coherent fits
#   make frames       FRAMES (default 0..23) rendered from coherent fits: out/frames/gmmNNN.exr
include ../common.mk
include ../animation.mk

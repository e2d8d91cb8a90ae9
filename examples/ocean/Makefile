# Ocean: sunlight refracted by moving waves focuses into shafts in the water (frame F = F/24 s).
#   make              1M photons, 4096 Gaussians at frame 0
#   make animation    temporal coherence over the moving water
ANIM_STEP ?= 0.1
include ../common.mk
include ../animation.mk

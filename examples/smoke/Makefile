# Smoke: a plume (an OpenVDB density grid) rising from the floor, lit by a spot light through
# a glass ball that focuses a caustic cone into it.
#   make                       1M photons, 4096 Gaussians: out/side-by-side.png (GMM | BRE)
#   make N=300000 RES=240,180  smaller
# smoke.vdb is written by tests/progs/make-smoke (built on demand); to render your own grid,
# set "file" (and "grid", "transform") of the medium in scene.json.
include ../common.mk

MAKE_SMOKE ?= $(TOP)/build/release/progs/make-smoke
SMOKE_RES  ?= 96

smoke.vdb: $(MAKE_SMOKE)
	$(MAKE_SMOKE) $@ --res $(SMOKE_RES)
$(MAKE_SMOKE):
	$(MAKE) --no-print-directory -C $(TOP) $(patsubst $(TOP)/%,%,$(MAKE_SMOKE))

# Every stage that reads the scene reads the grid.
$(OUT)/photons.photons $(OUT)/gmm.exr $(OUT)/bre.exr: smoke.vdb

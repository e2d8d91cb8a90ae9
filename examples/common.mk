# The pipeline every example shares, one make target per intermediate file, so a change
# rebuilds only what depends on it and `make -j` is safe. An example's Makefile sets its
# parameters and includes this file:
#
#   make -C examples/NAME                 photons, initial guess, fit, tree, GMM and BRE renders,
#                                         side-by-side PNG (out/side-by-side.png: GMM | BRE)
#   make -C examples/NAME N=4000000 K=16384 RES=1280,960
#   make -C examples/NAME out/gmm.exr     any single stage
#   make -C examples/NAME clean
#
# Parameters (defaults below): N photons, K Gaussians, SEED, FRAME, RES (W,H; empty: the
# scene's), SPP, and extra flags per tool: SHOOT_FLAGS FIT_FLAGS TREE_FLAGS RENDER_FLAGS.

TOP     := $(abspath $(dir $(lastword $(MAKEFILE_LIST)))/..)
BIN     ?= $(TOP)/bin
SCENE   ?= scene.json
OUT     ?= out
N       ?= 1000000
K       ?= 4096
SEED    ?= 1
FRAME   ?= 0
RES     ?=
SPP     ?= 1
SURFACE ?= 0

RES_FLAG   = $(if $(RES),--resolution $(RES))
SURF_SHOOT = $(if $(filter 1,$(SURFACE)),--surface-photons $(OUT)/surface.photons)
SURF_FLAG  = $(if $(filter 1,$(SURFACE)),--surface-photons $(OUT)/surface.photons)
RENDER     = $(BIN)/gmm-render $(SCENE) --frame $(FRAME) $(RES_FLAG) --spp $(SPP) $(SURF_FLAG) $(RENDER_FLAGS)
# bash's time keyword: one line of stage timing per target, without a package for it.
SHELL      := /bin/bash
TIME       = TIMEFORMAT='$(notdir $@): %R s'; time

.PHONY: all clean times
all: $(OUT)/side-by-side.png

$(OUT):
	mkdir -p $@

# photon-shoot writes the medium photons and (SURFACE=1) the surface caustic photons in one
# run: a grouped target.
$(OUT)/photons.photons $(if $(filter 1,$(SURFACE)),$(OUT)/surface.photons) &: $(SCENE) $(BIN)/photon-shoot | $(OUT)
	$(TIME) $(BIN)/photon-shoot $(SCENE) -n $(N) --seed $(SEED) --frame $(FRAME) $(SURF_SHOOT) $(SHOOT_FLAGS) -o $(OUT)/photons.photons

$(OUT)/init.gmm: $(OUT)/photons.photons $(BIN)/gmm-init
	$(TIME) $(BIN)/gmm-init $< -k $(K) -o $@

$(OUT)/fit.gmm: $(OUT)/photons.photons $(OUT)/init.gmm $(BIN)/gmm-fit
	$(TIME) $(BIN)/gmm-fit $< --init $(OUT)/init.gmm $(FIT_FLAGS) -o $@

$(OUT)/fit.gtree: $(OUT)/fit.gmm $(BIN)/gmm-tree
	$(TIME) $(BIN)/gmm-tree $< $(TREE_FLAGS) -o $@

$(OUT)/gmm.exr: $(SCENE) $(OUT)/fit.gtree $(BIN)/gmm-render $(if $(filter 1,$(SURFACE)),$(OUT)/surface.photons)
	$(TIME) $(RENDER) $(OUT)/fit.gtree -o $@ --time-map $(OUT)/gmm-time.exr

$(OUT)/bre.exr: $(SCENE) $(OUT)/photons.photons $(BIN)/gmm-render $(if $(filter 1,$(SURFACE)),$(OUT)/surface.photons)
	$(TIME) $(RENDER) $(OUT)/photons.photons -o $@ --time-map $(OUT)/bre-time.exr

$(OUT)/side-by-side.png: $(OUT)/gmm.exr $(OUT)/bre.exr $(BIN)/exr-tool
	$(BIN)/exr-tool montage $@ $(OUT)/gmm.exr $(OUT)/bre.exr

clean:
	rm -rf $(OUT)

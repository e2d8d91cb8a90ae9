# The pipeline every example shares, one make target per intermediate file, so a change
# rebuilds only what depends on it and `make -j` is safe. An example's Makefile sets its
# parameters and includes this file:
#
#   make -C examples/NAME                 photons, initial guess, fit, tree, GMM and BRE renders,
#                                         side-by-side PNG (out/side-by-side.png: GMM | BRE)
#   make -C examples/NAME N=4000000 RES=1280,960    (K follows N: 16384 here)
#   make -C examples/NAME out/gmm.exr     any single stage
#   make -C examples/NAME clean
#
# Parameters: those of params.mk (N, K, SEED, RES, SHOOT_FLAGS INIT_FLAGS FIT_FLAGS TREE_FLAGS
# RENDER_FLAGS), and FRAME, SPP, SURFACE=1 (surface caustic photons too).

include $(dir $(lastword $(MAKEFILE_LIST)))params.mk
SCENE   ?= scene.json
OUT     ?= out
FRAME   ?= 0
SPP     ?= 1
SURFACE ?= 0

SURF_SHOOT = $(if $(filter 1,$(SURFACE)),--surface-photons $(OUT)/surface.photons)
SURF_FLAG  = $(if $(filter 1,$(SURFACE)),--surface-photons $(OUT)/surface.photons)
RENDER     = $(BIN)/gmm-render $(SCENE) --frame $(FRAME) $(RES_FLAG) --spp $(SPP) $(SURF_FLAG) $(RENDER_FLAGS)
# Each stage's wall time goes to $(OUT)/times.txt (and the terminal) through bash's time
# keyword; the tool's own stderr (progress) passes through untouched.
SHELL      := /bin/bash
TIMED      = TIMEFORMAT='$(notdir $@): %R s'; { time $(1) 2>&3; } 3>&2 2>>$(OUT)/times.txt && tail -n1 $(OUT)/times.txt

.PHONY: all clean times
all: $(OUT)/side-by-side.png

times:
	@cat $(OUT)/times.txt

$(OUT):
	mkdir -p $@

# photon-shoot writes the medium photons and (SURFACE=1) the surface caustic photons in one
# run: a grouped target.
$(OUT)/photons.photons $(if $(filter 1,$(SURFACE)),$(OUT)/surface.photons) &: $(SCENE) $(BIN)/photon-shoot | $(OUT)
	$(call TIMED,$(BIN)/photon-shoot $(SCENE) -n $(N) --seed $(SEED) --frame $(FRAME) $(SURF_SHOOT) $(SHOOT_FLAGS) -o $(OUT)/photons.photons)

$(OUT)/init.gmm: $(OUT)/photons.photons $(BIN)/gmm-init
	$(call TIMED,$(BIN)/gmm-init $< -k $(K) $(INIT_FLAGS) -o $@)

$(OUT)/fit.gmm: $(OUT)/photons.photons $(OUT)/init.gmm $(BIN)/gmm-fit
	$(call TIMED,$(BIN)/gmm-fit $< --init $(OUT)/init.gmm $(FIT_FLAGS) -o $@)

$(OUT)/fit.gtree: $(OUT)/fit.gmm $(BIN)/gmm-tree
	$(call TIMED,$(BIN)/gmm-tree $< $(TREE_FLAGS) -o $@)

$(OUT)/gmm.exr: $(SCENE) $(OUT)/fit.gtree $(BIN)/gmm-render $(if $(filter 1,$(SURFACE)),$(OUT)/surface.photons)
	$(call TIMED,$(RENDER) $(OUT)/fit.gtree -o $@ --time-map $(OUT)/gmm-time.exr)

$(OUT)/bre.exr: $(SCENE) $(OUT)/photons.photons $(BIN)/gmm-render $(if $(filter 1,$(SURFACE)),$(OUT)/surface.photons)
	$(call TIMED,$(RENDER) $(OUT)/photons.photons -o $@ --time-map $(OUT)/bre-time.exr)

$(OUT)/side-by-side.png: $(OUT)/gmm.exr $(OUT)/bre.exr $(BIN)/exr-tool
	$(BIN)/exr-tool montage $@ $(OUT)/gmm.exr $(OUT)/bre.exr

clean:
	rm -rf $(OUT)

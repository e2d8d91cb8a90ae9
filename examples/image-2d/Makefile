# The paper's 2D demo ("Lena"): photons sampled from an image's luminance on a plane, GMMs of
# several sizes fitted to them, each rendered (brute force) as its marginal density seen along
# z; out/side-by-side.png shows, left to right, the photons (beam radiance estimate), then the
# fits. The image is scikit-learn's sample flower.jpg (Debian python3-sklearn), or IMAGE=yours.png.
#
# Parameters as in every example (../params.mk): N, SEED, RES, SHOOT_FLAGS (for photon-image),
# INIT_FLAGS, FIT_FLAGS, RENDER_FLAGS; K is here a list of Gaussian counts, one fit each. Unless
# set, K follows N: N/4096, N/1024 and N/256, each the nearest power of two (1M: 256 1024 4096).
K_PER := 4096 1024 256
include ../params.mk
IMAGE ?= /usr/lib/python3/dist-packages/sklearn/datasets/images/flower.jpg
OUT   ?= out
SCENE := scene.json
RENDER = $(BIN)/gmm-render $(SCENE) $(RES_FLAG) $(RENDER_FLAGS)

.PHONY: all clean
all: $(OUT)/side-by-side.png

$(OUT):
	mkdir -p $@

$(OUT)/photons.photons: $(IMAGE) $(BIN)/photon-image | $(OUT)
	$(BIN)/photon-image $(IMAGE) -n $(N) --seed $(SEED) $(SHOOT_FLAGS) -o $@

$(OUT)/init%.gmm: $(OUT)/photons.photons $(BIN)/gmm-init
	$(BIN)/gmm-init $< -k $* $(INIT_FLAGS) -o $@

$(OUT)/fit%.gmm: $(OUT)/photons.photons $(OUT)/init%.gmm $(BIN)/gmm-fit
	$(BIN)/gmm-fit $< --init $(OUT)/init$*.gmm $(FIT_FLAGS) -o $@

$(OUT)/fit%.exr: $(OUT)/fit%.gmm $(SCENE) $(BIN)/gmm-render
	$(RENDER) $< -o $@

$(OUT)/photons.exr: $(OUT)/photons.photons $(SCENE) $(BIN)/gmm-render
	$(RENDER) $< -o $@

$(OUT)/side-by-side.png: $(OUT)/photons.exr $(foreach k,$(K),$(OUT)/fit$(k).exr) $(BIN)/exr-tool
	$(BIN)/exr-tool montage $@ $(filter %.exr,$^)

.SECONDARY:
clean:
	rm -rf $(OUT)

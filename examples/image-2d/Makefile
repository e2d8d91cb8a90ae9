# The paper's 2D demo ("Lena"): photons sampled from an image's luminance on a plane, GMMs of
# 256, 1024 and 4096 Gaussians fitted to them, each rendered (brute force) as its marginal
# density seen along z; out/side-by-side.png shows, left to right, the photons (beam radiance
# estimate), then the three fits. The image is scikit-learn's sample flower.jpg (Debian
# python3-sklearn), or IMAGE=yours.png.
TOP   := $(abspath ../..)
BIN   ?= $(TOP)/bin
IMAGE ?= /usr/lib/python3/dist-packages/sklearn/datasets/images/flower.jpg
N     ?= 1000000
KS    ?= 256 1024 4096
OUT   ?= out
SCENE := scene.json

.PHONY: all clean
all: $(OUT)/side-by-side.png

$(OUT):
	mkdir -p $@

$(OUT)/photons.photons: $(IMAGE) $(BIN)/photon-image | $(OUT)
	$(BIN)/photon-image $(IMAGE) -n $(N) -o $@

$(OUT)/init%.gmm: $(OUT)/photons.photons $(BIN)/gmm-init
	$(BIN)/gmm-init $< -k $* -o $@

$(OUT)/fit%.gmm: $(OUT)/photons.photons $(OUT)/init%.gmm $(BIN)/gmm-fit
	$(BIN)/gmm-fit $< --init $(OUT)/init$*.gmm -o $@

$(OUT)/fit%.exr: $(OUT)/fit%.gmm $(SCENE) $(BIN)/gmm-render
	$(BIN)/gmm-render $(SCENE) $< -o $@

$(OUT)/photons.exr: $(OUT)/photons.photons $(SCENE) $(BIN)/gmm-render
	$(BIN)/gmm-render $(SCENE) $< -o $@

$(OUT)/side-by-side.png: $(OUT)/photons.exr $(foreach k,$(KS),$(OUT)/fit$(k).exr) $(BIN)/exr-tool
	$(BIN)/exr-tool montage $@ $(filter %.exr,$^)

.SECONDARY:
clean:
	rm -rf $(OUT)

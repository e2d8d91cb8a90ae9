# Sphere caustic: a glass ball under a spot light in fog focuses a volume caustic.
#   make            1M photons, 4096 Gaussians: out/side-by-side.png (GMM | BRE)
#   make demo       the top-level `make demo`: a small version, ../../out/demo.{exr,png}
N ?= 1000000
K ?= 4096
include ../common.mk

# The demo: a size that runs in about two minutes on 2 cores.
DEMO_OUT := $(TOP)/out/demo-work
.PHONY: demo
demo:
	@rm -f $(DEMO_OUT)/times.txt
	$(MAKE) --no-print-directory OUT=$(DEMO_OUT) N=300000 K=1024 RES=320,240 $(DEMO_OUT)/side-by-side.png
	cp $(DEMO_OUT)/gmm.exr $(TOP)/out/demo.exr
	cp $(DEMO_OUT)/side-by-side.png $(TOP)/out/demo.png
	@echo "stage times:"; sed 's/^/  /' $(DEMO_OUT)/times.txt
	@echo "wrote $(TOP)/out/demo.exr (GMM render) and $(TOP)/out/demo.png (GMM | BRE)"

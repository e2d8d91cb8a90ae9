# Sphere caustic: a glass ball under a spot light in fog focuses a volume caustic.
#   make            1M photons, 4096 Gaussians: out/side-by-side.png (GMM | BRE)
#   make demo       the top-level `make demo`: 1M photons, 4096 Gaussians at 400x300, ../../out/demo.{exr,png}
include ../common.mk

# The demo: the paper-sized problem (1M photons, 4096 Gaussians), well inside two minutes on
# 2 cores.
DEMO_OUT := $(TOP)/out/demo-work
.PHONY: demo
demo:
	@rm -f $(DEMO_OUT)/times.txt
	$(MAKE) --no-print-directory OUT=$(DEMO_OUT) N=1000000 K=4096 RES=400,300 $(DEMO_OUT)/side-by-side.png
	cp $(DEMO_OUT)/gmm.exr $(TOP)/out/demo.exr
	cp $(DEMO_OUT)/side-by-side.png $(TOP)/out/demo.png
	@echo "stage times:"; sed 's/^/  /' $(DEMO_OUT)/times.txt
	@echo "wrote $(TOP)/out/demo.exr (GMM render) and $(TOP)/out/demo.png (GMM | BRE)"

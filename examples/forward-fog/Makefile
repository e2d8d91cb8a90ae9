# Forward fog (issue 16): HG fog with g = 0.8, a spot light through a glass ball, the camera
# looking back at the light. The Gaussians' direction lobes (docs/method.md §2.4) are what
# make the GMM render the forward-scattered glow; without them it renders isotropic fog.
#   make                 1M photons, 4096 Gaussians: out/side-by-side.png (GMM | BRE)
#   make compare         out/compare.png: BRE | GMM with lobes | GMM without lobes
#   make measure         relMSE and times against a reference for each N of MEASURE_N
#                        (out/measure.txt); RES, REF, REF_N, MEASURE_N override
include ../common.mk

MEASURE_N ?= 300000 1000000 4000000
# The reference: images/reference-WxH.exr where one is committed for RES (320,240: the mean of
# 6 BRE renders of 16M photons, 60 a kernel, images/reference-320x240.txt says how it was made
# and its own error), else a BRE of REF_N photons (seed 99) made here. The BRE's kernel blurs
# the spot seen through the ball, so a reference of the BRE's own defaults at 8M photons
# flatters the BRE there (docs/method.md §2.4).
REF_N     ?= 8000000
comma     := ,
REF       ?= $(or $(wildcard images/reference-$(subst $(comma),x,$(RES)).exr),$(OUT)/ref/bre.exr)

$(OUT)/nolobes.exr: $(SCENE) $(OUT)/fit.gtree $(BIN)/gmm-render
	$(call TIMED,$(RENDER) $(OUT)/fit.gtree --no-lobes -o $@)

$(OUT)/compare.png: $(OUT)/bre.exr $(OUT)/gmm.exr $(OUT)/nolobes.exr $(BIN)/exr-tool
	$(BIN)/exr-tool montage $@ $(OUT)/bre.exr $(OUT)/gmm.exr $(OUT)/nolobes.exr

.PHONY: compare measure
compare: $(OUT)/compare.png

# One sub-make per photon count (its own OUT), then relMSE of BRE, GMM and GMM without lobes
# against the reference, with each one's time (photon-shoot included in every column).
measure: $(REF)
	@for n in $(MEASURE_N); do \
	  $(MAKE) --no-print-directory OUT=$(OUT)/n$$n N=$$n $(OUT)/n$$n/bre.exr $(OUT)/n$$n/gmm.exr $(OUT)/n$$n/nolobes.exr || exit 1; \
	done
	@{ printf '%-9s %-10s %-12s %-12s %-12s %-10s %-10s\n' N K relmse_bre relmse_gmm relmse_nolobes bre_s gmm_s; \
	  for n in $(MEASURE_N); do d=$(OUT)/n$$n; \
	    t() { awk -F': ' -v f="$$1" '$$1 == f { s += $$2 } END { print s }' $$d/times.txt; }; \
	    shoot=$$(t photons.photons); \
	    printf '%-9s %-10s %-12s %-12s %-12s %-10s %-10s\n' $$n $$($(BIN)/gmm-info $$d/fit.gmm | sed -n 's/^components: //p') \
	      $$($(BIN)/exr-tool relmse $$d/bre.exr $(REF)) $$($(BIN)/exr-tool relmse $$d/gmm.exr $(REF)) \
	      $$($(BIN)/exr-tool relmse $$d/nolobes.exr $(REF)) \
	      $$(awk -v a=$$shoot -v b=$$(t bre.exr) 'BEGIN { print a + b }') \
	      $$(awk -v a=$$shoot -v b=$$(t init.gmm) -v c=$$(t fit.gmm) -v d=$$(t fit.gtree) -v e=$$(t gmm.exr) 'BEGIN { print a + b + c + d + e }'); \
	  done; } | tee $(OUT)/measure.txt

$(OUT)/ref/bre.exr:
	$(MAKE) --no-print-directory OUT=$(OUT)/ref N=$(REF_N) SEED=99 $(OUT)/ref/bre.exr

# Forward fog (issue 16): HG fog with g = 0.8, a spot light through a glass ball, the camera
# looking back at the light. The Gaussians' direction lobes (docs/method.md §2.4) are what
# make the GMM render the forward-scattered glow; without them it renders isotropic fog.
#   make                 1M photons, 4096 Gaussians: out/side-by-side.png (GMM | BRE)
#   make compare         out/compare.png: BRE | GMM with lobes | GMM without lobes
#   make measure         relMSE and times against a BRE reference (REF_N photons) for each N of
#                        MEASURE_N (out/measure.txt); RES, REF_N, MEASURE_N override
include ../common.mk

REF_N     ?= 8000000
MEASURE_N ?= 300000 1000000 4000000

$(OUT)/nolobes.exr: $(SCENE) $(OUT)/fit.gtree $(BIN)/gmm-render
	$(call TIMED,$(RENDER) $(OUT)/fit.gtree --no-lobes -o $@)

$(OUT)/compare.png: $(OUT)/bre.exr $(OUT)/gmm.exr $(OUT)/nolobes.exr $(BIN)/exr-tool
	$(BIN)/exr-tool montage $@ $(OUT)/bre.exr $(OUT)/gmm.exr $(OUT)/nolobes.exr

.PHONY: compare measure
compare: $(OUT)/compare.png

# One sub-make per photon count (its own OUT), then relMSE of BRE, GMM and GMM without lobes
# against the reference, with each one's time (photon-shoot included in every column).
measure: $(OUT)/ref/bre.exr
	@for n in $(MEASURE_N); do \
	  $(MAKE) --no-print-directory OUT=$(OUT)/n$$n N=$$n $(OUT)/n$$n/bre.exr $(OUT)/n$$n/gmm.exr $(OUT)/n$$n/nolobes.exr || exit 1; \
	done
	@{ printf '%-9s %-10s %-12s %-12s %-12s %-10s %-10s\n' N K relmse_bre relmse_gmm relmse_nolobes bre_s gmm_s; \
	  for n in $(MEASURE_N); do d=$(OUT)/n$$n; \
	    t() { awk -F': ' -v f="$$1" '$$1 == f { s += $$2 } END { print s }' $$d/times.txt; }; \
	    shoot=$$(t photons.photons); \
	    printf '%-9s %-10s %-12s %-12s %-12s %-10s %-10s\n' $$n $$($(BIN)/gmm-info $$d/fit.gmm | sed -n 's/^components: //p') \
	      $$($(BIN)/exr-tool relmse $$d/bre.exr $(OUT)/ref/bre.exr) $$($(BIN)/exr-tool relmse $$d/gmm.exr $(OUT)/ref/bre.exr) \
	      $$($(BIN)/exr-tool relmse $$d/nolobes.exr $(OUT)/ref/bre.exr) \
	      $$(awk -v a=$$shoot -v b=$$(t bre.exr) 'BEGIN { print a + b }') \
	      $$(awk -v a=$$shoot -v b=$$(t init.gmm) -v c=$$(t fit.gmm) -v d=$$(t fit.gtree) -v e=$$(t gmm.exr) 'BEGIN { print a + b + c + d + e }'); \
	  done; } | tee $(OUT)/measure.txt

$(OUT)/ref/bre.exr:
	$(MAKE) --no-print-directory OUT=$(OUT)/ref N=$(REF_N) SEED=99 $(OUT)/ref/bre.exr

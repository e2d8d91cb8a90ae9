# Temporal coherence (issue 7 §3; algorithm.md §14): the frames of an animation rendered
#   bre        by the beam radiance estimate of each frame's photons,
#   scratch    by a GMM fitted to each frame's photons from its own initial guess,
#   coherent   by a GMM fitted to each frame's photons starting from the previous frame's fit,
# with independent photons every frame (seed = frame index + 1) and equal photon counts.
# `make animation` prints, for the three, the flicker (exr-tool flicker: mean frame-to-frame
# relative change of luminance over ANIM_REGION, where the true image changes too little to
# matter: the frames step ANIM_STEP frames of the scene's animation apart) and the fit time
# per frame (frames 1.. only: frame 0 has no previous frame; scratch counts gmm-init too).
# Set ANIM_STEP=1 for the real-time motion (then the flicker also holds the
# motion itself).
ANIM_FRAMES ?= 8
ANIM_STEP   ?= 0.05
ANIM_N      ?= 300000
ANIM_K      ?= 1024
ANIM_RES    ?= 320,240
ANIM_REGION ?=
ANIM        := $(OUT)/anim
ANIM_IDS    := $(shell seq 0 $$(($(ANIM_FRAMES) - 1)))
anim_frame   = $(shell awk 'BEGIN{print $(1) * $(ANIM_STEP)}')
ANIM_RENDER  = $(BIN)/gmm-render $(SCENE) --resolution $(ANIM_RES) -q

$(ANIM):
	mkdir -p $@

# A fit's wall time in seconds, into its own file (FILE.time) so rebuilds do not accumulate.
TIMED_TO = TIMEFORMAT='%R'; { time $(2) 2>&3; } 3>&2 2>$(1)
.SECONDARY:

define anim_frame_rules
$(ANIM)/p$(1).photons: $(SCENE) $(BIN)/photon-shoot | $(ANIM)
	$(BIN)/photon-shoot $(SCENE) -q -n $(ANIM_N) --seed $(shell echo $$(($(1) + 1))) --frame $(call anim_frame,$(1)) -o $$@
$(ANIM)/bre$(1).exr: $(ANIM)/p$(1).photons
	$(ANIM_RENDER) --frame $(call anim_frame,$(1)) $$< -o $$@
$(ANIM)/init$(1).gmm: $(ANIM)/p$(1).photons $(BIN)/gmm-init
	$(call TIMED_TO,$$@.time,$(BIN)/gmm-init -q $$< -k $(ANIM_K) -o $$@)
$(ANIM)/scratch$(1).gmm: $(ANIM)/p$(1).photons $(ANIM)/init$(1).gmm $(BIN)/gmm-fit
	$(call TIMED_TO,$$@.time,$(BIN)/gmm-fit -q $$< --init $(ANIM)/init$(1).gmm $(FIT_FLAGS) -o $$@)
$(ANIM)/%$(1).exr: $(ANIM)/%$(1).gtree
	$(ANIM_RENDER) --frame $(call anim_frame,$(1)) $$< -o $$@
endef
$(foreach i,$(ANIM_IDS),$(eval $(call anim_frame_rules,$(i))))

# The coherent chain: frame 0 starts from its own initial guess, frame i from frame i-1's fit.
define anim_coherent_rule
$(ANIM)/coherent$(1).gmm: $(ANIM)/p$(1).photons $(if $(filter 0,$(1)),$(ANIM)/init0.gmm,$(ANIM)/coherent$(shell echo $$(($(1) - 1))).gmm) $(BIN)/gmm-fit
	$(call TIMED_TO,$$@.time,$(BIN)/gmm-fit -q $$< --init $$(word 2,$$^) $(FIT_FLAGS) -o $$@)
endef
$(foreach i,$(ANIM_IDS),$(eval $(call anim_coherent_rule,$(i))))

$(ANIM)/%.gtree: $(ANIM)/%.gmm $(BIN)/gmm-tree
	$(BIN)/gmm-tree -q $< -o $@

ANIM_SETS := bre scratch coherent
.PHONY: animation
animation: $(foreach s,$(ANIM_SETS),$(foreach i,$(ANIM_IDS),$(ANIM)/$(s)$(i).exr))
	@region=$(if $(ANIM_REGION),--region $(ANIM_REGION)); \
	echo "temporal coherence: $(ANIM_FRAMES) frames $(ANIM_STEP) apart, $(ANIM_N) photons and $(ANIM_K) Gaussians a frame"; \
	printf '%-10s %10s %16s\n' method flicker 'fit s/frame'; \
	for s in $(ANIM_SETS); do \
	  f=$$($(BIN)/exr-tool flicker $$region $(foreach i,$(ANIM_IDS),$(ANIM)/$${s}$(i).exr)); \
	  t=$$(for i in $(wordlist 2,$(ANIM_FRAMES),$(ANIM_IDS)); do \
	         case $$s in scratch) cat $(ANIM)/init$$i.gmm.time $(ANIM)/scratch$$i.gmm.time;; \
	                     coherent) cat $(ANIM)/coherent$$i.gmm.time;; esac; done | \
	       awk -v n=$$(($(ANIM_FRAMES) - 1)) '{s+=$$1} END{if (NR) printf "%.2f", s/n; else print "-"}'); \
	  printf '%-10s %10s %16s\n' $$s $$f $$t; eval "flick_$$s=$$f; time_$$s=$$t"; \
	done; \
	awk -v b=$$flick_bre -v c=$$flick_coherent -v s=$$flick_scratch -v ts=$$time_scratch -v tc=$$time_coherent 'BEGIN{ \
	  printf "flicker BRE / coherent: %.1fx (target >= 10x)\nflicker scratch / coherent: %.1fx\nfit time scratch / coherent: %.1fx (target >= 2x)\n", b/c, s/c, ts/tc }'

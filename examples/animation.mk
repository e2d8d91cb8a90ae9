# Temporal coherence (issue 7 §3; docs/method.md §14): the frames of an animation rendered
#   bre        by the beam radiance estimate of each frame's photons,
#   scratch    by a GMM fitted to each frame's photons from its own initial guess,
#   coherent   by a GMM fitted to each frame's photons starting from the previous frame's fit,
#   prior      as coherent, and with the previous fit as a temporal prior of strength ANIM_PRIOR
#              (gmm-fit --temporal-prior: an exponential moving average over about ANIM_PRIOR
#              frames, so less flicker and that much lag),
# with independent photons every frame (seed = frame index + 1) and equal photon counts.
# `make animation` prints, for the three, the flicker (exr-tool flicker: mean frame-to-frame
# relative change of luminance over ANIM_REGION, where the true image changes too little to
# matter: the frames step ANIM_STEP frames of the scene's animation apart) and the fit time
# per frame (frames 1.. only: frame 0 has no previous frame; scratch counts gmm-init too).
# Set ANIM_STEP=1 for the real-time motion (then the flicker also holds the
# motion itself). The last column, each method's last frame against a BRE reference of
# ANIM_REF_N photons, shows what a temporal prior costs in lag when things move.
ANIM_FRAMES ?= 8
ANIM_STEP   ?= 0.05
ANIM_N      ?= 300000
ANIM_K      ?= 1024
ANIM_RES    ?= 320,240
ANIM_REGION ?=
ANIM_PRIOR  ?= 9
ANIM_REF_N  ?= $(shell echo $$((8 * $(ANIM_N))))
# One folder per step, so slow and real-time motion runs sit side by side; the prior's chain
# is named by its strength (prior4-3.gmm: strength 4, frame 3).
ANIM        ?= $(OUT)/anim-step$(ANIM_STEP)
PRIOR_SET   := prior$(ANIM_PRIOR)-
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

# The coherent chains (NAME, extra gmm-fit flags): frame 0 starts from its own initial guess,
# frame i from frame i-1's fit (and, for `prior`, is pulled towards it). Frame 0 of `prior` is
# coherent0: it has no previous frame.
define anim_chain_rule
$(ANIM)/$(1)$(3).gmm: $(ANIM)/p$(3).photons $(if $(filter 0,$(3)),$(ANIM)/init0.gmm,$(ANIM)/$(1)$(shell echo $$(($(3) - 1))).gmm) $(BIN)/gmm-fit
	$(call TIMED_TO,$$@.time,$(BIN)/gmm-fit -q $$< --init $$(word 2,$$^) $(FIT_FLAGS) $(if $(filter 0,$(3)),,$(2)) -o $$@)
endef
$(foreach i,$(ANIM_IDS),$(eval $(call anim_chain_rule,coherent,,$(i))))
$(foreach i,$(ANIM_IDS),$(eval $(call anim_chain_rule,$(PRIOR_SET),--temporal-prior $(ANIM_PRIOR),$(i))))

$(ANIM)/%.gtree: $(ANIM)/%.gmm $(BIN)/gmm-tree
	$(BIN)/gmm-tree -q $< -o $@

ANIM_LAST := $(lastword $(ANIM_IDS))
$(ANIM)/ref.photons: $(SCENE) $(BIN)/photon-shoot | $(ANIM)
	$(BIN)/photon-shoot $(SCENE) -q -n $(ANIM_REF_N) --seed 1000 --frame $(call anim_frame,$(ANIM_LAST)) -o $@
$(ANIM)/ref.exr: $(ANIM)/ref.photons
	$(ANIM_RENDER) --frame $(call anim_frame,$(ANIM_LAST)) $< -o $@

ANIM_SETS := bre scratch coherent $(PRIOR_SET)
.PHONY: animation
animation: $(foreach s,$(ANIM_SETS),$(foreach i,$(ANIM_IDS),$(ANIM)/$(s)$(i).exr)) $(ANIM)/ref.exr
	@region=$(if $(ANIM_REGION),--region $(ANIM_REGION)); \
	echo "temporal coherence: $(ANIM_FRAMES) frames $(ANIM_STEP) apart, $(ANIM_N) photons and $(ANIM_K) Gaussians a frame"; \
	printf '%-10s %10s %12s %18s\n' method flicker 'fit s/frame' 'last frame relMSE'; \
	for s in $(ANIM_SETS); do \
	  f=$$($(BIN)/exr-tool flicker $$region $(foreach i,$(ANIM_IDS),$(ANIM)/$${s}$(i).exr)); \
	  t=$$(for i in $(wordlist 2,$(ANIM_FRAMES),$(ANIM_IDS)); do \
	         case $$s in bre) ;; scratch) cat $(ANIM)/init$$i.gmm.time $(ANIM)/scratch$$i.gmm.time;; \
	                     *) cat $(ANIM)/$$s$$i.gmm.time;; esac; done | \
	       awk -v n=$$(($(ANIM_FRAMES) - 1)) '{s+=$$1} END{if (NR) printf "%.2f", s/n; else print "-"}'); \
	  e=$$($(BIN)/exr-tool relmse $(ANIM)/$${s}$(ANIM_LAST).exr $(ANIM)/ref.exr); \
	  n=$${s%-}; printf '%-10s %10.4g %12s %18.3g\n' $$n $$f $$t $$e; n=$${n%%[0-9]*}; eval "flick_$$n=$$f; time_$$n=$$t"; \
	done; \
	awk -v b=$$flick_bre -v c=$$flick_coherent -v p=$$flick_prior -v s=$$flick_scratch -v ts=$$time_scratch -v tc=$$time_coherent -v tp=$$time_prior 'BEGIN{ \
	  printf "flicker BRE / coherent: %.1fx, BRE / prior %s: %.1fx (target >= 10x)\n", b/c, "$(ANIM_PRIOR)", b/p; \
	  printf "flicker scratch / coherent: %.1fx, scratch / prior: %.1fx\n", s/c, s/p; \
	  printf "fit time scratch / coherent: %.1fx, scratch / prior: %.1fx (target >= 2x)\n", ts/tc, ts/tp }'

# `make frames`: frames FRAMES_FIRST .. FRAMES_FIRST + FRAMES_COUNT - 1 of the animation at the
# example's N and K, each fitted from the previous frame's fit (the first from gmm-init) with
# gmm-fit --temporal-prior FRAMES_PRIOR (0: plain coherent fits), rendered to
# out/frames/gmmNNN.exr and .png (NNN: the frame).
FRAMES_FIRST ?= 0
FRAMES_COUNT ?= 24
FRAMES_PRIOR ?= 0
FR          := $(OUT)/frames
FRAME_IDS   := $(shell seq $(FRAMES_FIRST) $$(($(FRAMES_FIRST) + $(FRAMES_COUNT) - 1)))
frame_name   = $(FR)/gmm$(shell printf %03d $(1))

$(FR):
	mkdir -p $@

define frames_rule
$(call frame_name,$(1)).photons: $(SCENE) $(BIN)/photon-shoot | $(FR)
	$(BIN)/photon-shoot $(SCENE) -q -n $(N) --seed $(shell echo $$(($(1) + 1))) --frame $(1) -o $$@
$(call frame_name,$(1)).init: $(call frame_name,$(1)).photons $(BIN)/gmm-init
	$(BIN)/gmm-init -q $$< -k $(K) -o $$@
$(call frame_name,$(1)).gmm: $(call frame_name,$(1)).photons $(if $(filter $(FRAMES_FIRST),$(1)),$(call frame_name,$(1)).init,$(call frame_name,$(shell echo $$(($(1) - 1)))).gmm) $(BIN)/gmm-fit
	$(BIN)/gmm-fit -q $$< --init $$(word 2,$$^) $(FIT_FLAGS) $(if $(filter $(FRAMES_FIRST),$(1)),,--temporal-prior $(FRAMES_PRIOR)) -o $$@
$(call frame_name,$(1)).exr: $(call frame_name,$(1)).gtree
	$(BIN)/gmm-render $(SCENE) --frame $(1) $(RES_FLAG) --spp $(SPP) $(RENDER_FLAGS) -q $$< -o $$@ --png $$(@:.exr=.png)
endef
$(foreach i,$(FRAME_IDS),$(eval $(call frames_rule,$(i))))

$(FR)/%.gtree: $(FR)/%.gmm $(BIN)/gmm-tree
	$(BIN)/gmm-tree -q $< -o $@

.PHONY: frames
frames: $(foreach i,$(FRAME_IDS),$(call frame_name,$(i)).exr)

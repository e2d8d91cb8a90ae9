# Scale-out: the sphere-caustic pipeline split over machines (or cores) with nothing home-made.
#
#  1. Photons: SHARDS independent photon-shoot runs with different seeds (one per machine),
#     merged by plain `cat`: every batch records its emitted paths, so the merged file's flux
#     is right (formats/photons.md).
#  2. Rendering: TILES horizontal --crop bands rendered separately (here by GNU parallel; on
#     a cluster, one per machine), merged by adding them with oiiotool: a crop render is a
#     full-size image with zeros outside its band.
#
#   make -j4                       shards by make -j, tiles by GNU parallel
#   make check                     the merged render equals a single render of the same tree
#
# Parameters as in every example (../params.mk): N photons in all (shard s of SHARDS shoots
# N/SHARDS, the first N%SHARDS one more), K (follows N unless set), RES, SHOOT_FLAGS,
# INIT_FLAGS, FIT_FLAGS, TREE_FLAGS, RENDER_FLAGS; and SHARDS, TILES. Shard s has seed
# SEED+s-1.
#
# On real machines, replace the shard rule's command by e.g.
#   ssh host$* 'photon-shoot scene.json -n ... --seed $* -o -' > $@
# and the parallel line by `parallel -S host1,host2 ...`.
RES      ?= 320,240
include ../params.mk
SCENE    ?= ../sphere-caustic/scene.json
OUT      ?= out
SHARDS   ?= 4
TILES    ?= 4
SHARD_IDS := $(shell seq 1 $(SHARDS))
TILE_IDS  := $(shell seq 0 $$(($(TILES) - 1)))
comma := ,
W := $(word 1,$(subst $(comma), ,$(RES)))
H := $(word 2,$(subst $(comma), ,$(RES)))

.PHONY: all check clean
all: $(OUT)/merged.exr

$(OUT):
	mkdir -p $@

$(OUT)/shard%.photons: $(SCENE) | $(OUT)
	$(BIN)/photon-shoot $(SCENE) -q -n $$(( $(N) / $(SHARDS) + ($* <= $(N) % $(SHARDS)) )) \
	  --seed $$(( $(SEED) + $* - 1 )) $(SHOOT_FLAGS) -o $@

$(OUT)/all.photons: $(foreach i,$(SHARD_IDS),$(OUT)/shard$(i).photons)
	cat $^ > $@.tmp && mv $@.tmp $@
	$(BIN)/gmm-info $@ | grep -E '^(batches|photons|emitted paths):'

$(OUT)/init.gmm: $(OUT)/all.photons
	$(BIN)/gmm-init -q $< -k $(K) $(INIT_FLAGS) -o $@
$(OUT)/fit.gmm: $(OUT)/all.photons $(OUT)/init.gmm
	$(BIN)/gmm-fit -q $< --init $(OUT)/init.gmm $(FIT_FLAGS) -o $@
$(OUT)/fit.gtree: $(OUT)/fit.gmm
	$(BIN)/gmm-tree -q $< $(TREE_FLAGS) -o $@

# Tile t covers rows [t*H/TILES, (t+1)*H/TILES).
$(OUT)/merged.exr: $(OUT)/fit.gtree $(SCENE)
	parallel --will-cite --halt now,fail=1 \
	  '$(BIN)/gmm-render -q -t 1 $(SCENE) $< --resolution $(RES) $(RENDER_FLAGS) --crop 0,$$(( {} * $(H) / $(TILES) )),$(W),$$(( ({} + 1) * $(H) / $(TILES) )) -o $(OUT)/tile{}.exr' \
	  ::: $(TILE_IDS)
	oiiotool $(OUT)/tile0.exr $(foreach t,$(wordlist 2,$(TILES),$(TILE_IDS)),$(OUT)/tile$(t).exr --add) -o $@

$(OUT)/single.exr: $(OUT)/fit.gtree $(SCENE)
	$(BIN)/gmm-render -q $(SCENE) $< --resolution $(RES) $(RENDER_FLAGS) -o $@

check: $(OUT)/merged.exr $(OUT)/single.exr
	@e=$$($(BIN)/exr-tool relmse $(OUT)/merged.exr $(OUT)/single.exr); echo "relative MSE of merged tiles vs one render: $$e"; \
	  awk -v e=$$e 'BEGIN{exit !(e < 1e-10)}'

clean:
	rm -rf $(OUT)

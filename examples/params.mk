# The parameters every example takes, with one meaning everywhere (included by common.mk and
# by the examples with their own pipeline):
#
#   N       photons (in all: scale-out splits them over its shards)
#   K       Gaussians; unless set, it follows N: the power of two nearest to N/256, at least 16
#           (1M photons: 4096, 300K: 1024, 4M: 16384), so that lowering N keeps about 256
#           photons a Gaussian instead of a sparse, sparkly fit
#   SEED    random seed of the photons
#   RES     W,H of the renders (empty: the scene's)
#   SHOOT_FLAGS INIT_FLAGS FIT_FLAGS TREE_FLAGS RENDER_FLAGS
#           extra options for photon-shoot (photon-image in image-2d), gmm-init, gmm-fit,
#           gmm-tree and gmm-render

TOP     := $(abspath $(dir $(lastword $(MAKEFILE_LIST)))/..)
BIN     ?= $(TOP)/bin
N       ?= 1000000
SEED    ?= 1
RES     ?=

# k_for_n(N, photons a Gaussian): the power of two nearest (in ratio) to N / that, at least 16.
k_for_n = $(shell awk -v n='$(1)' -v d='$(2)' 'BEGIN { k = n / d; p = 16; while (p * 2 <= k * sqrt(2)) p *= 2; print p }')
# Computed once (not at every use of $(K)), after N is known. An example that fits several
# sizes sets K_PER to a list (one K each).
K_PER   ?= 256
ifeq ($(origin K),undefined)
  K := $(foreach d,$(K_PER),$(call k_for_n,$(N),$(d)))
endif

RES_FLAG = $(if $(RES),--resolution $(RES))

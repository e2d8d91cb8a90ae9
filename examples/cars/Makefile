# Cars: two box cars with headlights and tail lights in fog, street lamps far away, the case
# where the attenuation criterion of the level of detail pays.
N ?= 1000000
K ?= 4096
include ../common.mk

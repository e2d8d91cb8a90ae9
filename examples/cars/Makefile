# Cars: two box cars with headlights and tail lights in fog, street lamps far away, the case
# where the attenuation criterion of the level of detail pays.
include ../common.mk

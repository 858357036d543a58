# Reads the depfile that morph-diff wrote for a .gltf with an external buffer, as a build would.
include d.d
out.mtf: ; @echo rebuild $@

# Reads the depfile that morph-diff wrote, as a build would.
include d.d
out\ put.mtf: ; @echo rebuild $@

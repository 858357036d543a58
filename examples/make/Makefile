# Build a face rig's morph targets with morphpack: one diff, threshold and quantize step per
# target shape, one pack of all targets, one stats gate. See docs/integration.md.
#
#   make -j8                                   # testdata/face (base.obj + one OBJ per shape)
#   make -j8 SRC=/data/FaceXModel BASE_NAME=generic_neutral_mesh OUT=/tmp/rig
#   make MAX_ERROR.jawOpen=5e-4                # one target's setting: only its steps rerun
#   make MORPH_BIN=/path/to/build/bin/         # tools from a build tree instead of PATH
#
# Every step is a pure function of its inputs (the tools print no dates, paths or versions into
# their outputs), so any two builds from the same sources and settings give the same bytes, and
# the steps of different targets are independent: make -j runs them side by side.

# ---- inputs -------------------------------------------------------------------------------------
SRC        ?= ../../testdata/face
BASE_NAME  ?= base
BASE       ?= $(SRC)/$(BASE_NAME).obj
# The target shapes: every OBJ in SRC but the base, by default.
TARGETS    ?= $(sort $(filter-out $(BASE_NAME),$(basename $(notdir $(wildcard $(SRC)/*.obj)))))
OUT        ?= out
RIG        ?= face

# ---- tools --------------------------------------------------------------------------------------
# MORPH_BIN: the tools' folder with a trailing '/', or empty to use PATH. MORPH_RUN: a prefix for
# every tool command (a logger, a build cache client, a remote-execution wrapper).
MORPH_BIN  ?=
MORPH_RUN  ?=
MORPH_FLAGS ?=
DIFF       = $(MORPH_RUN) $(MORPH_BIN)morph-diff $(MORPH_FLAGS)
THRESHOLD  = $(MORPH_RUN) $(MORPH_BIN)morph-threshold $(MORPH_FLAGS)
QUANTIZE   = $(MORPH_RUN) $(MORPH_BIN)morph-quantize $(MORPH_FLAGS)
PACK       = $(MORPH_RUN) $(MORPH_BIN)morph-pack $(MORPH_FLAGS)
STATS      = $(MORPH_RUN) $(MORPH_BIN)morph-stats $(MORPH_FLAGS)
DUMP       = $(MORPH_BIN)morph-dump
# When the tools come from a build tree, a rebuilt tool reruns the steps that use it.
tool_dep    = $(if $(MORPH_BIN),$(MORPH_BIN)morph-$1)

# ---- settings -----------------------------------------------------------------------------------
# Defaults for every target; override one target with SETTING.<target>, e.g. MAX_ERROR.jawOpen.
# POSITION_EPS: morph-threshold --position, drop deltas no longer than this (model units).
# MAX_ERROR: morph-quantize --max-error, the largest error of a quantized delta (model units).
POSITION_EPS   ?= 1e-4
MAX_ERROR      ?= 1e-3
# The gate fails the build (exit 6) when a measured position error exceeds GATE_MAX_ERROR; a
# target's error is at most its POSITION_EPS plus its MAX_ERROR. GATE=stats measures every
# reconstructed delta against the unquantized diffs (morph-stats); GATE=dump only checks the
# recorded bounds and the target count in morph-dump's text.
GATE_MAX_ERROR ?= 2e-3
GATE           ?= stats

# Per-target overrides for testdata/face: the jaw moves furthest and tolerates a coarser step,
# the blinks are small and get a finer one.
MAX_ERROR.jawOpen ?= 1.5e-3
MAX_ERROR.blink_L ?= 5e-4
MAX_ERROR.blink_R ?= 5e-4

setting = $(or $($1.$2),$($1))

# ---- rules --------------------------------------------------------------------------------------
.DELETE_ON_ERROR:
.SUFFIXES:
.SECONDARY:
.PHONY: all clean

all: $(OUT)/$(RIG).stats.txt

# The flags of each step live in a small file that is rewritten (at parse time) only when they
# change, so changing one target's setting reruns that target's step alone.
same = $(and $(findstring x$1x,x$2x),$(findstring x$2x,x$1x))
define remember
$(shell mkdir -p $(dir $1))$(if $(call same,$(strip $2),$(strip $(file <$1))),,$(file >$1,$(strip $2)))
endef
$(foreach t,$(TARGETS),\
  $(call remember,$(OUT)/flags/$t.threshold,--position $(call setting,POSITION_EPS,$t))\
  $(call remember,$(OUT)/flags/$t.quantize,--max-error $(call setting,MAX_ERROR,$t)))
$(call remember,$(OUT)/flags/$(RIG).targets,$(TARGETS))
$(call remember,$(OUT)/flags/$(RIG).gate,$(GATE) $(GATE_MAX_ERROR))

# 1. Diff each target shape against the base: the exact float deltas.
$(OUT)/diff/%.mtf: $(SRC)/%.obj $(BASE) $(call tool_dep,diff)
	@mkdir -p $(@D)
	$(DIFF) $(BASE) $< --name $* -o $@ --depfile $@.d

# 2. Drop the deltas too small to matter (per-target --position).
$(OUT)/thr/%.mtf: $(OUT)/diff/%.mtf $(OUT)/flags/%.threshold $(call tool_dep,threshold)
	@mkdir -p $(@D)
	$(THRESHOLD) $< $(file <$(OUT)/flags/$*.threshold) -o $@ --depfile $@.d

# 3. Quantize within the target's error bound (per-target --max-error).
$(OUT)/q/%.mtf: $(OUT)/thr/%.mtf $(OUT)/flags/%.quantize $(call tool_dep,quantize)
	@mkdir -p $(@D)
	$(QUANTIZE) $< $(file <$(OUT)/flags/$*.quantize) -o $@ --depfile $@.d

# 4. One pack of every target, in TARGETS order. The input list goes through a response file
#    (one argument per line), so a rig with thousands of targets stays under the command-line limit.
$(OUT)/$(RIG).mtp: $(TARGETS:%=$(OUT)/q/%.mtf) $(OUT)/flags/$(RIG).targets $(call tool_dep,pack)
	$(file >$@.rsp)$(foreach f,$(TARGETS:%=$(OUT)/q/%.mtf),$(file >>$@.rsp,$f))
	$(PACK) @$@.rsp -o $@ --depfile $@.d

# The reference for the gate: the exact diffs, packed losslessly into one file.
$(OUT)/reference.mtp: $(TARGETS:%=$(OUT)/diff/%.mtf) $(OUT)/flags/$(RIG).targets $(call tool_dep,pack)
	$(file >$@.rsp)$(foreach f,$(TARGETS:%=$(OUT)/diff/%.mtf),$(file >>$@.rsp,$f))
	$(PACK) @$@.rsp -o $@ --depfile $@.d

# 5. The gate: fail the build when any reconstructed delta is further than GATE_MAX_ERROR from
#    the exact one (morph-stats exits 6). The report is the build's record of sizes and errors.
ifeq ($(GATE),stats)
$(OUT)/$(RIG).stats.txt: $(OUT)/$(RIG).mtp $(OUT)/reference.mtp $(OUT)/flags/$(RIG).gate $(call tool_dep,stats)
	$(STATS) $< --reference $(OUT)/reference.mtp --max-error $(GATE_MAX_ERROR) --check-bounds \
	  -o $@ --depfile $@.d
else
# Without morph-stats: check the target count and that every recorded error bound is within
# GATE_MAX_ERROR. This trusts the bounds the tools recorded instead of measuring the errors.
$(OUT)/$(RIG).stats.txt: $(OUT)/$(RIG).mtp $(OUT)/flags/$(RIG).gate $(call tool_dep,dump)
	$(DUMP) $< > $@.tmp
	awk -v want=$(words $(TARGETS)) -v max=$(GATE_MAX_ERROR) ' \
	  /^total:/ { for (i = 1; i <= NF; i++) if ($$i ~ /^targets=/) { split($$i, kv, "="); n = kv[2] } } \
	  /error-bound=/ { for (i = 1; i <= NF; i++) if ($$i ~ /^error-bound=/) { split($$i, kv, "="); \
	    if (kv[2] + 0 > max + 0) { print "gate: " $$0 ": bound above " max > "/dev/stderr"; bad = 1 } } } \
	  END { if (n != want) { print "gate: " n " targets, expected " want > "/dev/stderr"; bad = 1 } exit bad ? 6 : 0 }' $@.tmp
	mv $@.tmp $@
endif

clean:
	rm -rf $(OUT)

# What each tool read, for the next run (written by --depfile after each output).
-include $(wildcard $(OUT)/*.d $(OUT)/*/*.d)

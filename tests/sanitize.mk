# Included by the Makefile (its variables and rules come first): the sanitizer trees and `make sanitize` (after tests/fuzz/fuzz.mk: its runs need the fuzz targets built).

# ---- sanitizer trees: build/asan (ASan + UBSan) and build/tsan (ThreadSanitizer) ----
# -O1 is the sanitizers' usual level (quicker to build). At -O1 gcc's flow-based
# -Wformat-truncation guesses wider ranges than at -O2 (the main build keeps it); -Wtsan says
# TSan ignores atomic_thread_fence: the only fences are the camera shm and sim clock seqlocks,
# whose other side is another process, which TSan does not see anyway.
SAN_OPT   := -O1 -g1 -fno-omit-frame-pointer -Wno-format-truncation -Wno-mismatched-new-delete
# vptr checks need the RTTI the firmware (and toml++ compiled with it) does not have.
ASAN_SAN  := -fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all
TSAN_SAN  := -fsanitize=thread -Wno-tsan
empty :=
space := $(empty) $(empty)
SRC_DIRS  := $(notdir $(patsubst %/,%,$(wildcard src/*/)))
TOOL_DIRS := $(notdir $(patsubst %/,%,$(wildcard tools/*/)))
SAN_TESTS := $(sort $(shell grep -lE '\#include "($(subst $(space),|,$(SRC_DIRS)))/' $(UNIT_TESTS) /dev/null) \
                    $(shell grep -LE '\#include "($(subst $(space),|,$(TOOL_DIRS)))/' $(UNIT_TESTS) /dev/null))
SAN_TESTS := $(filter-out /dev/null,$(SAN_TESTS))
TOOL_LINKS = $(foreach b,$(TOOL_BINS),$(1)/$(notdir $(b)))

# $(1) tree name, $(2) sanitizer flags
define sanitizer_tree
$(BUILD)/$(1)/obj/src/%.o: src/%.cpp
	@mkdir -p $$(dir $$@)
	@echo "$(1) $$<"
	@$$(CXX) $$(CPPFLAGS) $$(SAN_OPT) $$(FW_COMMON) $(2) -Isrc -c $$< -o $$@
$(BUILD)/$(1)/obj/tests/%.o: tests/%.cpp
	@mkdir -p $$(dir $$@)
	@echo "$(1) $$<"
	@$$(CXX) $$(CPPFLAGS) $$(SAN_OPT) $$(HOST_COMMON) $(2) -Itools -Isrc -c $$< -o $$@
$(BUILD)/$(1)/obj/toml_impl.o: src/core/toml_text.hpp
	@mkdir -p $$(dir $$@)
	@printf $$(TOML_IMPL_CODE) | $$(CXX) $$(CPPFLAGS) -MF $$(@:.o=.d) -MT $$@ $$(SAN_OPT) $$(FW_COMMON) $(2) -Isrc -x c++ -c - -o $$@
# The tree's firmware library holds the core as well.
$(BUILD)/$(1)/libparryd.a: $$(patsubst %.cpp,$(BUILD)/$(1)/obj/%.o,$$(SRC_LIB_SRCS) $$(CORE_SRCS)) $(BUILD)/$(1)/obj/toml_impl.o
	@rm -f $$@ && ar rcs $$@ $$^
$(BUILD)/$(1)/parryd: $(BUILD)/$(1)/obj/$$(SRC_MAIN:.cpp=.o) $(BUILD)/$(1)/libparryd.a
	$$(CXX) $$(SAN_OPT) $$(FW_COMMON) $(2) $$^ -o $$@ $$(PKG_LIBS)
$(BUILD)/$(1)/tests/%: $(BUILD)/$(1)/obj/tests/unit/%_test.o $$(TOOL_LIB) $(BUILD)/$(1)/libparryd.a
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(SAN_OPT) $$(HOST_COMMON) $(2) $$^ -o $$@ $$(PKG_LIBS) $$(HOST_PKG_LIBS) $$(TEST_EXTRA_LIBS) -lgtest -lgtest_main
$(addprefix $(BUILD)/$(1)/tests/,$(ALLOC_COUNTING_TESTS)): $(BUILD)/$(1)/obj/tests/support/count_allocations.o
# The host tools the integration tests call, uninstrumented: links to the main build's.
$(call TOOL_LINKS,$(BUILD)/$(1)): $(BUILD)/$(1)/%: $(BUILD)/%
	@mkdir -p $$(dir $$@)
	@ln -sf ../$$* $$@
$(BUILD)/$(1)/obj/tests/unit/egm_codec_test.o: $(PROTO_DIR)/egm.pb.h
$(BUILD)/$(1)/obj/tests/unit/egm_codec_test.o: CPPFLAGS += -isystem $(PROTO_DIR) $(PROTOBUF_CFLAGS)
$(BUILD)/$(1)/tests/egm_codec: $(BUILD)/obj/proto/egm.pb.o
$(BUILD)/$(1)/tests/egm_codec: TEST_EXTRA_LIBS := $(PROTOBUF_LIBS)
endef
$(eval $(call sanitizer_tree,asan,$(ASAN_SAN)))
$(eval $(call sanitizer_tree,tsan,$(TSAN_SAN)))
ASAN_ALL := $(BUILD)/asan/parryd $(patsubst tests/unit/%_test.cpp,$(BUILD)/asan/tests/%,$(SAN_TESTS)) \
            $(call TOOL_LINKS,$(BUILD)/asan)
# parryd_intercept drives parryd with the main build's EGM test robot (build/tests/parryd_robot).
# frame_recorder: the hand-over between parryd's perception and recorder threads (its stress test).
TSAN_ALL := $(BUILD)/tsan/parryd $(call TOOL_LINKS,$(BUILD)/tsan) $(BUILD)/tsan/tests/parryd_robot \
            $(BUILD)/tsan/tests/frame_recorder
$(BUILD)/tsan/tests/parryd_robot: $(BUILD)/tests/parryd_robot
	@mkdir -p $(dir $@)
	@ln -sf ../../tests/parryd_robot $@

# ---- make sanitize ----
# The firmware's tests once more under sanitizers, then the short fuzz runs (each after the one
# before: they share ports, shm names and the 2 cores). A target of its own, which .ci/run runs
# after make test: it adds minutes of build and runs that would take make test past its
# 20-minute budget from a fresh clone.
.PHONY: _sanitize-runs _sanitize-fuzz
_sanitize: _sanitize-runs _sanitize-fuzz
# Everything is built before the first run: a build on the 2 cores beside parryd's timing checks
# made them fail (a compile of the fuzz targets overlapped the ASan integration tests).
# Continuous mode's first motion must be searched and certified within its 10 ms switch lead; the
# ASan build runs that search 10-20 times slower and misses it, so its parryd tests run in
# commit-once mode and parryd_volley (continuous only) is left to the plain build; the next-ball
# code runs under ASan in the unit tests (aim_search, online_streamer, state_machine).
_sanitize-runs: _all $(ASAN_ALL) $(TSAN_ALL) $(TEST_TABLE) $(FUZZ_BINS) $(FUZZ_SEEDS)
	@PARRY_TEST_TABLE=$(abspath $(TEST_TABLE)) PARRYD_INTERCEPT_MODE=commit-once tests/run-all.sh $(BUILD)/asan all '*parryd_[!v]*'
	@PARRY_TEST_TABLE=$(abspath $(TEST_TABLE)) tests/run-all.sh $(BUILD)/asan none parryd_v4l2_vivid
	@PARRY_TEST_TABLE=$(abspath $(TEST_TABLE)) tests/run-all.sh $(BUILD)/tsan none parryd_intercept
	@TSAN_OPTIONS=halt_on_error=1 $(BUILD)/tsan/tests/frame_recorder >$(BUILD)/tsan/frame_recorder.log 2>&1 || \
		{ cat $(BUILD)/tsan/frame_recorder.log; exit 1; }
	@echo "tsan/frame_recorder                  ok"
_sanitize-fuzz: _sanitize-runs
	@tests/fuzz/run.sh $(BUILD) $(FUZZ_CI_SECONDS) 2

# Included by the Makefile (its variables and rules come first): the fuzz targets.

# ---- fuzzing: libFuzzer targets built by clang 14 with ASan + UBSan ----
FUZZ_CXX        := clang++-14
FUZZ_SECONDS    ?= 600
FUZZ_CI_SECONDS ?= 30
FUZZ_JOBS       ?= 2
FUZZ_SRCS  := $(sort $(wildcard tests/fuzz/*_fuzz.cpp))
FUZZ_NAMES := $(patsubst tests/fuzz/%_fuzz.cpp,%,$(FUZZ_SRCS))
FUZZ_BINS  := $(addprefix $(BUILD)/fuzz/,$(FUZZ_NAMES))
FUZZ_SEEDS := $(BUILD)/fuzz/seeds/.made
FUZZ_FLAGS := $(CXXSTD) -O1 -g1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined \
              -fno-sanitize-recover=all $(WARNINGS) $(PKG_CFLAGS) -pthread -DTOML_HEADER_ONLY=1

$(BUILD)/fuzz/obj/%.o: %.cpp
	@mkdir -p $(dir $@)
	@echo "fuzz $<"
	@$(FUZZ_CXX) $(CPPFLAGS) $(FUZZ_FLAGS) -Itools -Isrc -c $< -o $@

define fuzz_target
$(BUILD)/fuzz/$(1): $(BUILD)/fuzz/obj/tests/fuzz/$(1)_fuzz.o $(patsubst %.cpp,$(BUILD)/fuzz/obj/%.o,$(CORE_SRCS) $(shell sed -n 's|^// fuzz-sources: *||p' tests/fuzz/$(1)_fuzz.cpp))
	$$(FUZZ_CXX) $$(FUZZ_FLAGS) $$^ -o $$@ $$(PKG_LIBS)
endef
$(foreach n,$(FUZZ_NAMES),$(eval $(call fuzz_target,$(n))))

# The seeds come from the project's own producers (tests/fuzz/seed_corpus.cpp, make-corpus.sh).
$(BUILD)/fuzz/seed-corpus: $(BUILD)/obj/tests/fuzz/seed_corpus.o $(TOOL_LIB) $(FIRMWARE_LIB) $(CORE_LIB)
	$(CXX) $(HOST_FLAGS) $^ -o $@ $(PKG_LIBS) $(HOST_PKG_LIBS)
$(FUZZ_SEEDS): $(BUILD)/fuzz/seed-corpus $(BUILD)/parry-table tests/fuzz/make-corpus.sh tests/fuzz/egm.dict \
               $(wildcard board/*/cell.toml tests/cells/*.toml) include/parry/cell_config_toml.hpp
	@tests/fuzz/make-corpus.sh $(BUILD)
	@touch $@

_fuzz: $(FUZZ_BINS) $(FUZZ_SEEDS)
	@tests/fuzz/run.sh $(BUILD) $(FUZZ_SECONDS) $(FUZZ_JOBS)

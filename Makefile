# parry — GNU Make drives everything. `make help` lists the targets.
#
# Layout conventions the rules below rely on (so adding a file never means editing this file):
#   src/**/*.cpp                 firmware sources (-fno-exceptions -fno-rtti): build/libparryd.a,
#   src/parryd_main.cpp          plus this main, is build/parryd; tests link the library too
#   tools/<stage>/*.cpp          host-tool library build/libparrytools.a ...
#   tools/<stage>/*_main.cpp     ... except these: each is a binary, build/<name with _ as ->
#   tests/unit/*_test.cpp        one GoogleTest binary each, build/tests/<name>
#   tests/bench/*_bench.cpp      one benchmark binary each, build/bench/<name>
#   tests/bench/*.sh             whole-process benchmarks run by `make bench`
#   tests/integration/*.sh       shell tests run against the real binaries by `make test`
#   include/parry/*.hpp          the contract; each header must also compile alone as firmware code

BUILD      ?= build
CXX        := g++
CELL       ?= board/sim/cell.toml
TABLE      ?= $(BUILD)/tables/sim.parry
DEMO_THROWS ?= 20
DEMO_PROTOCOL ?= hardware
DEMO_SEED ?= 1
DEMO_PERCEPTION ?= camera

# Packages this project needs, one Debian name each; `make deps` installs the missing ones.
DEB_PACKAGES := g++ make pkg-config libeigen3-dev libtomlplusplus-dev liburdfdom-dev \
                liburdfdom-headers-dev libgtest-dev libbenchmark-dev libpng-dev zlib1g-dev \
                rt-tests protobuf-compiler libprotobuf-dev libopencv-dev libmujoco-dev libompl-dev \
                libegl-dev libosmesa6-dev
# toml++ is used header-only in noexcept mode (cell_config_toml.hpp), so firmware can share it.
PKGS := eigen3 urdfdom libpng zlib
# Host tools and tests only (never the firmware): OpenCV (calibration; the test oracle for
# triangulation), OMPL (the planner baselines), MuJoCo (the simulated cell; it ships no .pc file).
HOST_PKGS := opencv4 ompl

# Evaluated once per make run. The outer targets below run `deps` first and then re-enter make,
# so a fresh machine never parses these before the packages exist.
# Third-party headers are system headers: our warnings are for our code.
# (/usr/include itself is dropped: making it -isystem would break the C++ headers' #include_next.)
PKG_CFLAGS := $(patsubst -I%,-isystem %,$(filter-out -I/usr/include,$(foreach f,$(shell pkg-config --cflags $(PKGS) 2>/dev/null),$(if $(filter -I%,$(f)),-I$(realpath $(patsubst -I%,%,$(f))),$(f)))))
PKG_LIBS   := $(shell pkg-config --libs $(PKGS) 2>/dev/null)
# OMPL's .pc adds -std=c++14 (dropped) and names boost .so files that Debian ships only with the
# -dev packages; libompl.so carries its own dependencies, so -lompl is all it needs. Of OpenCV's
# 55 libraries only the three we call are linked.
HOST_PKG_CFLAGS := $(patsubst -I%,-isystem %,$(filter-out -I/usr/include -std=%,$(shell pkg-config --cflags $(HOST_PKGS) 2>/dev/null)))
HOST_PKG_LIBS   := -lopencv_calib3d -lopencv_imgproc -lopencv_core -lompl -lmujoco

WARNINGS   := -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wdouble-promotion \
              -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference
CXXSTD     := -std=c++20
OPT        ?= -O2 -g
CPPFLAGS   := -Iinclude -MMD -MP
# Eigen's allocation checks are assertions: keep them alive (no NDEBUG) so tests can trip them.
FW_FLAGS   := $(CXXSTD) $(OPT) $(WARNINGS) $(PKG_CFLAGS) -pthread -fno-exceptions -fno-rtti
HOST_FLAGS := $(CXXSTD) $(OPT) $(WARNINGS) $(PKG_CFLAGS) $(HOST_PKG_CFLAGS) -pthread

SRC_SOURCES   := $(shell find src -name '*.cpp' 2>/dev/null | sort)
SRC_MAIN      := src/parryd_main.cpp
SRC_LIB_SRCS  := $(filter-out $(SRC_MAIN),$(SRC_SOURCES))
TOOL_ALL      := $(shell find tools -name '*.cpp' 2>/dev/null | sort)
TOOL_MAINS    := $(filter %_main.cpp,$(TOOL_ALL))
TOOL_LIB_SRCS := $(filter-out %_main.cpp,$(TOOL_ALL))
UNIT_TESTS    := $(sort $(wildcard tests/unit/*_test.cpp))
BENCHES       := $(sort $(wildcard tests/bench/*_bench.cpp))
HEADERS       := $(sort $(wildcard include/parry/*.hpp))

obj = $(patsubst %.cpp,$(BUILD)/obj/%.o,$(1))
TOOL_LIB      := $(BUILD)/libparrytools.a
FIRMWARE_LIB  := $(BUILD)/libparryd.a
TOOL_BINS     := $(foreach m,$(TOOL_MAINS),$(BUILD)/$(subst _,-,$(patsubst %_main.cpp,%,$(notdir $(m)))))
PARRYD        := $(if $(SRC_SOURCES),$(BUILD)/parryd)
TEST_BINS     := $(patsubst tests/unit/%_test.cpp,$(BUILD)/tests/%,$(UNIT_TESTS))
BENCH_BINS    := $(patsubst tests/bench/%_bench.cpp,$(BUILD)/bench/%,$(BENCHES))
HEADER_CHECKS := $(patsubst include/parry/%.hpp,$(BUILD)/header-check/%.o,$(HEADERS))

.PHONY: all deps test demo bench table deploy clean help _all _test _demo _bench _table _deploy soak _soak
# Objects are chained through pattern rules; keep them so rebuilds stay incremental.
.SECONDARY:
.DEFAULT_GOAL := all

# ---- outer targets: install what is missing, then build in a fresh make that sees the packages ----
# The inner make builds on every core (JOBS=1 for a serial build); an explicit -j wins.
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
INNER := $(MAKE) --no-print-directory $(if $(filter -j%,$(MAKEFLAGS)),,-j$(JOBS))
all: deps
	@$(INNER) _all
test: deps
	@$(INNER) _test
demo: deps
	@$(INNER) _demo
bench: deps
	@$(INNER) _bench
table: deps
	@$(INNER) _table
deploy: deps
	@$(INNER) _deploy
soak: deps
	@$(INNER) _soak

deps:
	@tools/install-deps.sh $(DEB_PACKAGES)

help:
	@echo "make            build every binary into $(BUILD)/"
	@echo "make deps       install the missing Debian packages (apt-get, non-interactive)"
	@echo "make test       build, then run every unit and integration test"
	@echo "make demo       build the default table, run parryd against the simulated cell (parry-sim): DEMO_THROWS balls"
	@echo "make bench      run the benchmarks (query, IK, table build throughput)"
	@echo "make table      build $(TABLE) from $(CELL)"
	@echo "make deploy     install parryd, the cell and its table: HOST=user@box or DESTDIR=DIR"
	@echo "make soak       parryd against the EGM test robot for SOAK_SECONDS (600) with throws, then a foreign flood"
	@echo "make clean      remove $(BUILD)/"

# ---- inner targets ----
_all: firmware-rules $(TOOL_BINS) $(PARRYD) $(TEST_BINS) $(BENCH_BINS) $(HEADER_CHECKS)

# The firmware is exception- and RTTI-free by construction; this makes a slip a build error
# even where a construct would still compile (catch in a dead branch, a comment-free typeid).
.PHONY: firmware-rules
firmware-rules:
	@if grep -rnwE 'throw|try|catch|dynamic_cast|typeid' --include='*.cpp' --include='*.hpp' src; then \
		echo "src/ must not use exceptions or RTTI (lines above)" >&2; exit 1; fi

_table: $(TABLE)

$(TABLE): $(BUILD)/parry-table $(CELL) $(shell find board -type f 2>/dev/null)
	@mkdir -p $(dir $@)
	$(BUILD)/parry-table build $(CELL) -o $@

# ---- deploy: board/deploy/deploy.sh does the installing; this builds what it needs first ----
# The table is the cell's own: build/tables/<cell>.parry, <cell> being the folder of a
# board/<cell>/cell.toml or the file name of any other CELL (tests/cells/tiny.toml -> tiny);
# an explicit TABLE=... wins. It is built through `make _table` so its rule stays the only one.
DEPLOY_CELL_NAME := $(if $(filter cell.toml,$(notdir $(CELL))),$(notdir $(patsubst %/,%,$(dir $(CELL)))),$(basename $(notdir $(CELL))))
DEPLOY_TABLE     := $(if $(filter command line environment,$(origin TABLE)),$(TABLE),$(BUILD)/tables/$(DEPLOY_CELL_NAME).parry)
DEPLOY_ARGS       = --build $(BUILD) --cell $(CELL) --table $(DEPLOY_TABLE) $(if $(DRY_RUN),--dry-run)

_deploy: $(TOOL_BINS) $(PARRYD)
	@if [ -n "$(HOST)" ] && [ -n "$(DESTDIR)" ]; then echo "make deploy: give HOST=... or DESTDIR=..., not both" >&2; exit 2; fi
	@if [ -z "$(HOST)" ] && [ -z "$(DESTDIR)" ]; then echo "make deploy: give HOST=user@box (over ssh) or DESTDIR=DIR (a local staging root)" >&2; exit 2; fi
	@$(MAKE) --no-print-directory _table CELL=$(CELL) TABLE=$(DEPLOY_TABLE)
	@sh board/deploy/deploy.sh $(DEPLOY_ARGS) $(if $(HOST),--host $(HOST),--destdir $(DESTDIR))

_test: _all
	@tests/run-all.sh $(BUILD)

_demo: $(TOOL_BINS) $(PARRYD) $(TABLE)
	$(BUILD)/parry-table inspect $(TABLE) --png $(BUILD)/tables/sim-coverage.png --cell $(CELL)
	@sh board/sim/demo.sh $(BUILD) $(CELL) $(TABLE) $(DEMO_THROWS) $(DEMO_PROTOCOL) $(DEMO_SEED) $(DEMO_PERCEPTION)

# The long soak (`make test` runs the same script for SOAK_SECONDS=60).
SOAK_SECONDS ?= 600
_soak: _all
	@SOAK_SECONDS=$(SOAK_SECONDS) sh tests/integration/parryd_soak.sh $(BUILD)

# Shell benches (tests/bench/*.sh BUILD_DIR) measure whole processes, e.g. parryd's EGM latency.
_bench: _all
	@for b in $(BENCH_BINS); do echo "== $$b"; $$b --benchmark_min_time=0.2 || exit 1; done
	@for b in $(wildcard tests/bench/*.sh); do echo "== $$b"; sh $$b $(BUILD) || exit 1; done

# ---- compile rules ----
$(BUILD)/obj/src/%.o: src/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(FW_FLAGS) -Isrc -c $< -o $@

$(BUILD)/obj/tools/%.o: tools/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(HOST_FLAGS) -Itools -c $< -o $@

$(BUILD)/obj/tests/%.o: tests/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(HOST_FLAGS) -Itools -Isrc -c $< -o $@

# Every shared header must stand alone and be firmware-grade: no exceptions, no RTTI.
$(BUILD)/header-check/%.o: include/parry/%.hpp
	@mkdir -p $(dir $@)
	@echo "header-check $<"
	@printf '#include "parry/%s"\n' $(notdir $<) | $(CXX) -Iinclude -MMD -MP -MF $(@:.o=.d) -MT $@ $(FW_FLAGS) -x c++ -c - -o $@

$(TOOL_LIB): $(call obj,$(TOOL_LIB_SRCS))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

define tool_binary
$(BUILD)/$(subst _,-,$(patsubst %_main.cpp,%,$(notdir $(1)))): $(call obj,$(1)) $(TOOL_LIB)
	$$(CXX) $$(HOST_FLAGS) $$^ -o $$@ $$(PKG_LIBS) $$(HOST_PKG_LIBS)
endef
$(foreach m,$(TOOL_MAINS),$(eval $(call tool_binary,$(m))))

$(FIRMWARE_LIB): $(call obj,$(SRC_LIB_SRCS))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/parryd: $(call obj,$(SRC_MAIN)) $(FIRMWARE_LIB)
	$(CXX) $(FW_FLAGS) $^ -o $@ $(PKG_LIBS)

$(BUILD)/tests/%: $(BUILD)/obj/tests/unit/%_test.o $(TOOL_LIB) $(FIRMWARE_LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_FLAGS) $^ -o $@ $(PKG_LIBS) $(HOST_PKG_LIBS) $(TEST_EXTRA_LIBS) -lgtest -lgtest_main

# ---- test-only protobuf peer: egm_codec_test checks our EGM codec against libprotobuf ----
# The firmware never links libprotobuf; only build/tests/egm_codec does.
PROTO_DIR       := $(BUILD)/proto
PROTOBUF_CFLAGS := $(shell pkg-config --cflags protobuf 2>/dev/null)
PROTOBUF_LIBS   := $(shell pkg-config --libs protobuf 2>/dev/null)

# A pattern rule with two targets is one protoc run making both files (safe under -j).
$(PROTO_DIR)/%.pb.cc $(PROTO_DIR)/%.pb.h: tests/proto/%.proto
	@mkdir -p $(PROTO_DIR)
	protoc --proto_path=tests/proto --cpp_out=$(PROTO_DIR) $<

# Generated code is not ours: -isystem and no warnings.
$(BUILD)/obj/proto/%.pb.o: $(PROTO_DIR)/%.pb.cc $(PROTO_DIR)/%.pb.h
	@mkdir -p $(dir $@)
	$(CXX) $(CXXSTD) $(OPT) -MMD -MP -isystem $(PROTO_DIR) $(PROTOBUF_CFLAGS) -w -c $< -o $@

# The test object needs the generated header before it compiles (normal prerequisite: a changed
# .proto also recompiles the test).
$(BUILD)/obj/tests/unit/egm_codec_test.o: $(PROTO_DIR)/egm.pb.h
$(BUILD)/obj/tests/unit/egm_codec_test.o: CPPFLAGS += -isystem $(PROTO_DIR) $(PROTOBUF_CFLAGS)
$(BUILD)/tests/egm_codec: $(BUILD)/obj/proto/egm.pb.o
$(BUILD)/tests/egm_codec: TEST_EXTRA_LIBS := $(PROTOBUF_LIBS)

$(BUILD)/bench/%: $(BUILD)/obj/tests/bench/%_bench.o $(TOOL_LIB) $(FIRMWARE_LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_FLAGS) $^ -o $@ $(PKG_LIBS) $(HOST_PKG_LIBS) -lbenchmark

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)

# parry — GNU Make drives everything. `make help` lists the targets.
#
# Layout conventions the rules below rely on (so adding a file never means editing this file):
#   src/core/*.cpp               the compiled half of include/parry/ (firmware flags) and toml++'s
#                                implementation: build/libparrycore.a, linked by everything
#   src/**/*.cpp                 the other firmware sources (-fno-exceptions -fno-rtti):
#   src/parryd_main.cpp          build/libparryd.a, plus this main, is build/parryd; tests link it too
#   tools/<stage>/*.cpp          host-tool library build/libparrytools.a ...
#   tools/<stage>/*_main.cpp     ... except these: each is a binary, build/<name with _ as ->
#   tests/unit/*_test.cpp        one GoogleTest binary each, build/tests/<name>
#   tests/bench/*_bench.cpp      one benchmark binary each, build/bench/<name>
#   tests/bench/*.sh             whole-process benchmarks run by `make bench`
#   tests/integration/*.sh       shell tests run against the real binaries by `make test`
#   tests/fuzz/*_fuzz.cpp        one libFuzzer target each (clang), build/fuzz/<name>; a line
#                                `// fuzz-sources: FILE...` in it links more project sources;
#                                crashes it once found stay in tests/fuzz/regressions/<name>/
#   include/parry/*.hpp          the contract; each header must also compile alone as firmware code
#   tests/sanitize.mk, tests/fuzz/fuzz.mk, tests/proto/proto.mk   the test trees' rules, included below
# Sanitizers (make sanitize, tests/sanitize.mk): build/asan holds the firmware library, parryd and
# every unit test that includes a src/ header or no tools/ header, under ASan + UBSan; the
# integration tests named *parryd* run once more against it. build/tsan holds parryd under
# ThreadSanitizer for tests/integration/parryd_intercept.sh and the frame recorder's stress test.
# Both reuse the main build's (uninstrumented) host tools.

BUILD      ?= build
CXX        := g++
CELL       ?= board/sim/cell.toml
TABLE      ?= $(BUILD)/tables/sim.parry
DEMO_THROWS ?= 20
DEMO_PROTOCOL ?= hardware
DEMO_SEED ?= 1
DEMO_PERCEPTION ?= camera

# Packages this project needs, one Debian name each; `make deps` installs the missing ones.
# (faketime: tests/integration/parryd_clockstep.sh steps CLOCK_REALTIME for parryd alone;
# gnuplot-nox: the report charts, tools/report/chart.hpp; stress-ng: the load of board/check-rt.sh.)
DEB_PACKAGES := g++ make pkg-config libeigen3-dev libtomlplusplus-dev liburdfdom-dev \
                liburdfdom-headers-dev libgtest-dev libbenchmark-dev libpng-dev zlib1g-dev gnuplot-nox \
                rt-tests protobuf-compiler libprotobuf-dev libopencv-dev libmujoco-dev libompl-dev \
                libegl-dev libosmesa6-dev clang-14 libfuzzer-14-dev libclang-rt-14-dev libssl-dev faketime \
                libglpk-dev stress-ng
# toml++ is used in noexcept mode (cell_config_toml.hpp), so firmware can share it. libcrypto
# (OpenSSL 3): the Ed25519 table signature, verified by parryd and parry-flash, made by parry-table.
PKGS := eigen3 urdfdom libpng zlib libcrypto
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
# 55 libraries only the four we call are linked (imgcodecs: the PNGs of the calibration tools).
HOST_PKG_CFLAGS := $(patsubst -I%,-isystem %,$(filter-out -I/usr/include -std=%,$(shell pkg-config --cflags $(HOST_PKGS) 2>/dev/null)))
HOST_PKG_LIBS   := -lopencv_calib3d -lopencv_imgcodecs -lopencv_imgproc -lopencv_core -lompl -lmujoco

WARNINGS   := -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wdouble-promotion \
              -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference
CXXSTD     := -std=c++20
# -g1 (line tables: file:line in backtraces and sanitizer reports) instead of full -g: full debug
# info made the heavy translation units ~40 % slower to compile. OPT="-O2 -g" for a debugger.
OPT        ?= -O2 -g1
CPPFLAGS   := -Iinclude -MMD -MP
# Eigen's allocation checks are assertions: keep them alive (no NDEBUG) so tests can trip them.
FW_COMMON   := $(CXXSTD) $(WARNINGS) $(PKG_CFLAGS) -pthread -fno-exceptions -fno-rtti
HOST_COMMON := $(CXXSTD) $(WARNINGS) $(PKG_CFLAGS) $(HOST_PKG_CFLAGS) -pthread
FW_FLAGS   := $(OPT) $(FW_COMMON)
HOST_FLAGS := $(OPT) $(HOST_COMMON)

SRC_SOURCES   := $(shell find src -name '*.cpp' 2>/dev/null | sort)
SRC_MAIN      := src/parryd_main.cpp
CORE_SRCS     := $(filter src/core/%,$(SRC_SOURCES))
SRC_LIB_SRCS  := $(filter-out $(SRC_MAIN) $(CORE_SRCS),$(SRC_SOURCES))
TOOL_ALL      := $(shell find tools -name '*.cpp' 2>/dev/null | sort)
TOOL_MAINS    := $(filter %_main.cpp,$(TOOL_ALL))
TOOL_LIB_SRCS := $(filter-out %_main.cpp,$(TOOL_ALL))
UNIT_TESTS    := $(sort $(wildcard tests/unit/*_test.cpp))
BENCHES       := $(sort $(wildcard tests/bench/*_bench.cpp))
HEADERS       := $(sort $(wildcard include/parry/*.hpp))

obj = $(patsubst %.cpp,$(BUILD)/obj/%.o,$(1))
TOOL_LIB      := $(BUILD)/libparrytools.a
FIRMWARE_LIB  := $(BUILD)/libparryd.a
CORE_LIB      := $(BUILD)/libparrycore.a
TOOL_BINS     := $(foreach m,$(TOOL_MAINS),$(BUILD)/$(subst _,-,$(patsubst %_main.cpp,%,$(notdir $(m)))))
PARRYD        := $(if $(SRC_SOURCES),$(BUILD)/parryd)
TEST_BINS     := $(patsubst tests/unit/%_test.cpp,$(BUILD)/tests/%,$(UNIT_TESTS))
BENCH_BINS    := $(patsubst tests/bench/%_bench.cpp,$(BUILD)/bench/%,$(BENCHES))
HEADER_CHECKS := $(patsubst include/parry/%.hpp,$(BUILD)/header-check/%.o,$(HEADERS))

.PHONY: all deps test demo bench table deploy clean help fuzz soak sanitize _all _test _demo _bench _table _deploy _fuzz _soak _sanitize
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
fuzz: deps
	@$(INNER) _fuzz
sanitize: deps
	@$(INNER) _sanitize

deps:
	@tools/install-deps.sh $(DEB_PACKAGES)

help:
	@echo "make            build every binary into $(BUILD)/"
	@echo "make deps       install the missing Debian packages (apt-get, non-interactive)"
	@echo "make test       build, then run every unit and integration test"
	@echo "make demo       build the default table, run parryd against the simulated cell (parry-sim): DEMO_THROWS balls"
	@echo "make bench      run the benchmarks (query, IK, table build throughput)"
	@echo "make sanitize   the firmware's unit and parryd integration tests under ASan+UBSan and TSan, then every fuzz target FUZZ_CI_SECONDS s"
	@echo "make fuzz       run every fuzz target FUZZ_SECONDS (default $(FUZZ_SECONDS)) s, FUZZ_JOBS at a time"
	@echo "make table      build $(TABLE) from $(CELL)"
	@echo "make deploy     install parryd, the cell and its table: HOST=user@box or DESTDIR=DIR"
	@echo "make soak       parryd against the EGM test robot for SOAK_SECONDS (600) with throws and volleys, then a foreign flood"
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

# The tiny test cell's table, without INSAT (tests/integration/lib/parryd_env.sh): built once,
# copied by every integration test that runs parryd on that cell.
TEST_TABLE := $(BUILD)/tables/tiny-test.parry
$(TEST_TABLE): $(BUILD)/parry-table tests/cells/tiny.toml board/robots/irb1600_6_12.urdf
	@mkdir -p $(dir $@)
	$(BUILD)/parry-table build tests/cells/tiny.toml -o $@ --insat off >/dev/null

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
	@sh board/deploy/deploy.sh --check-inputs --cell $(CELL)
	@$(MAKE) --no-print-directory _table CELL=$(CELL) TABLE=$(DEPLOY_TABLE)
	@sh board/deploy/deploy.sh $(DEPLOY_ARGS) $(if $(HOST),--host $(HOST),--destdir $(DESTDIR))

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

# toml++'s implementation, once per tree (src/core/toml_text.hpp), in the core library.
TOML_IMPL_CODE := '\#define TOML_IMPLEMENTATION\n\#include "core/toml_text.hpp"\n'
$(BUILD)/obj/toml_impl.o: src/core/toml_text.hpp
	@mkdir -p $(dir $@)
	@echo "toml++ implementation $@"
	@printf $(TOML_IMPL_CODE) | $(CXX) $(CPPFLAGS) -MF $(@:.o=.d) -MT $@ $(FW_FLAGS) -Isrc -x c++ -c - -o $@

$(TOOL_LIB): $(call obj,$(TOOL_LIB_SRCS))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

define tool_binary
$(BUILD)/$(subst _,-,$(patsubst %_main.cpp,%,$(notdir $(1)))): $(call obj,$(1)) $(TOOL_LIB) $(CORE_LIB)
	$$(CXX) $$(HOST_FLAGS) $$^ -o $$@ $$(PKG_LIBS) $$(HOST_PKG_LIBS)
endef
$(foreach m,$(TOOL_MAINS),$(eval $(call tool_binary,$(m))))

$(FIRMWARE_LIB): $(call obj,$(SRC_LIB_SRCS))
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(CORE_LIB): $(call obj,$(CORE_SRCS)) $(BUILD)/obj/toml_impl.o
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/parryd: $(call obj,$(SRC_MAIN)) $(FIRMWARE_LIB) $(CORE_LIB)
	$(CXX) $(FW_FLAGS) $^ -o $@ $(PKG_LIBS)

$(BUILD)/tests/%: $(BUILD)/obj/tests/unit/%_test.o $(TOOL_LIB) $(FIRMWARE_LIB) $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_FLAGS) $^ -o $@ $(PKG_LIBS) $(HOST_PKG_LIBS) $(TEST_EXTRA_LIBS) -lgtest -lgtest_main
# Tests that count allocations link parryd's interposer (tests/support/count_allocations.cpp).
ALLOC_COUNTING_TESTS := ball_detector trajectory_fit frame_recorder
$(addprefix $(BUILD)/tests/,$(ALLOC_COUNTING_TESTS)): $(BUILD)/obj/tests/support/count_allocations.o

# The test trees: the protobuf peer of the EGM codec test, the fuzz targets, the sanitizer trees
# and `make sanitize`.
include tests/proto/proto.mk tests/fuzz/fuzz.mk tests/sanitize.mk

# GLPK (Debian ships no .pc file for it) solves online_trajectory_test's grid LP
# (tests/support/jerk_limited_oracle.hpp), for that test alone.
$(BUILD)/tests/online_trajectory: TEST_EXTRA_LIBS := -lglpk

$(BUILD)/bench/%: $(BUILD)/obj/tests/bench/%_bench.o $(TOOL_LIB) $(FIRMWARE_LIB) $(CORE_LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(HOST_FLAGS) $^ -o $@ $(PKG_LIBS) $(HOST_PKG_LIBS) -lbenchmark

# ---- make test ----
# make test: every unit and integration test (`make sanitize`, tests/sanitize.mk, is the rest of CI).
_test: _all $(TEST_TABLE)
	@PARRY_TEST_TABLE=$(abspath $(TEST_TABLE)) tests/run-all.sh $(BUILD)

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)

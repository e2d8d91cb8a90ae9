# vpgmm — build, test and demo. Plain GNU make; every source is found by glob, so adding
# lib/WING/foo.cpp, lib/WING/foo_test.cpp or tools/bar.cpp needs no edit here.
#
#   make            library + tools into bin/
#   make test       unit, CLI, Python-reader and brief fuzz tests (SANITIZE=1: ASan+UBSan;
#                   CXX=clang++: built with clang into build/clang)
#   make bench      benchmarks in tests/bench/
#   make fuzz       longer fuzzing of every reader (FUZZ_SECONDS per target)
#   make demo       the sphere-caustic example end to end
#   make deps       install missing Debian packages (apt-get, sudo when not root)

SHELL     := /bin/bash
CXX       ?= g++
SANITIZE  ?= 0
OPT       ?= -O2
JOBS      ?= $(shell nproc 2>/dev/null || echo 2)

# Another compiler builds into its own folder (objects of two compilers must not mix):
# `make test CXX=clang++` builds into build/clang (build/clang-asan with SANITIZE=1).
ifneq ($(findstring clang,$(CXX)),)
  CXXTAG  := clang
else
  CXXTAG  :=
endif

ifeq ($(SANITIZE),1)
  BUILD   := build/$(if $(CXXTAG),$(CXXTAG)-)asan
  BIN     := $(BUILD)/bin
  SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
  OPT     := -O1 -g
else
  BUILD   := $(if $(CXXTAG),build/$(CXXTAG),build/release)
  BIN     := $(if $(CXXTAG),$(BUILD)/bin,bin)
  SANFLAGS :=
endif

PKGS      := OpenEXR tbb epoxy egl glfw3
# pkg-config's -I for OpenEXR/Imath would make their headers warn under our flags: use -isystem.
PKG_CFLAGS = $(patsubst -I%,-isystem %,$(shell pkg-config --cflags $(PKGS) 2>/dev/null))
PKG_LIBS   = $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lembree3 -lOpenImageIO -lOpenImageIO_Util -lcerf

CXXFLAGS  += -std=c++17 $(OPT) -Wall -Wextra -MMD -MP -pthread $(SANFLAGS) -Ilib $(PKG_CFLAGS)
LDFLAGS   += -pthread $(SANFLAGS) -Wl,--as-needed
LDLIBS    += $(PKG_LIBS) -ldl

LIB_SRC   := $(filter-out %_test.cpp,$(wildcard lib/*/*.cpp))
TEST_SRC  := $(wildcard lib/*/*_test.cpp)
TOOL_SRC  := $(wildcard tools/*.cpp)
LIB_OBJ   := $(LIB_SRC:%.cpp=$(BUILD)/%.o)
TEST_OBJ  := $(TEST_SRC:%.cpp=$(BUILD)/%.o)
TOOLS     := $(TOOL_SRC:tools/%.cpp=$(BIN)/%)
LIBA      := $(BUILD)/libvpgmm.a
UNIT      := $(BUILD)/vpgmm_test
# Small helper programs used only by tests and benchmarks (fixture writers, bench drivers).
TESTPROG_SRC := $(wildcard tests/progs/*.cpp)
TESTPROGS := $(TESTPROG_SRC:tests/progs/%.cpp=$(BUILD)/progs/%)

.PHONY: all test bench fuzz demo deps clean help
# Keep the object files of the test programs (they are intermediate to make).
.SECONDARY:
all: $(TOOLS) $(LIBA)

$(BUILD)/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -c $< -o $@

$(LIBA): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BIN)/%: $(BUILD)/tools/%.o $(LIBA)
	@mkdir -p $(BIN)
	$(CXX) $(LDFLAGS) $< $(LIBA) $(LDLIBS) -o $@

$(UNIT): $(TEST_OBJ) $(LIBA)
	$(CXX) $(LDFLAGS) $(TEST_OBJ) $(LIBA) $(LDLIBS) -lgtest -lgtest_main -o $@

$(BUILD)/progs/%: $(BUILD)/tests/progs/%.o $(LIBA)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $< $(LIBA) $(LDLIBS) -lbenchmark -o $@

# ---- dependencies ---------------------------------------------------------------------
DEB_PKGS := g++ make pkg-config libembree-dev libtbb-dev libopenexr-dev libopenimageio-dev \
  openimageio-tools libglm-dev libegl-dev libgl-dev libgles-dev libgl1-mesa-dri libegl-mesa0 \
  libepoxy-dev libglfw3-dev libxcursor1 libxi6 libxinerama1 libxrandr2 xvfb xauth \
  nlohmann-json3-dev libcli11-dev libtinyobjloader-dev libgtest-dev libbenchmark-dev libstb-dev \
  libcerf-dev clang libclang-rt-14-dev python3 python3-numpy python3-sklearn parallel time
deps:
	@missing=""; for p in $(DEB_PKGS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "deps: installing$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends $$missing; \
	fi

# ---- tests ----------------------------------------------------------------------------
# deps runs first and alone: the build needs the headers it installs.
test: deps
	@$(MAKE) --no-print-directory -j$(JOBS) all $(UNIT) $(TESTPROGS)
	@BIN=$(BIN) BUILD=$(BUILD) SANITIZE=$(SANITIZE) tests/run.sh

bench: deps
	@$(MAKE) --no-print-directory -j$(JOBS) all $(TESTPROGS)
	@BIN=$(BIN) BUILD=$(BUILD) tests/bench/run.sh

# ---- fuzzing (clang + libFuzzer) ------------------------------------------------------
FUZZ_SECONDS ?= 60
FUZZ_BUILD   := build/fuzz
FUZZ_LIBSRC  := lib/io/crc32.cpp lib/io/metadata.cpp lib/util/error.cpp lib/io/stream.cpp lib/util/signals.cpp \
                lib/io/format_common.cpp lib/io/photon_file.cpp lib/io/gmm_file.cpp lib/io/gmm_tree_file.cpp lib/util/linalg.cpp
FUZZ_SRC     := $(wildcard tests/fuzz/fuzz_*.cpp)
FUZZ_BINS    := $(FUZZ_SRC:tests/fuzz/%.cpp=$(FUZZ_BUILD)/%)
FUZZ_FLAGS   := -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION \
                -Ilib -isystem /usr/include/glm
$(FUZZ_BUILD)/%: tests/fuzz/%.cpp $(FUZZ_LIBSRC) $(wildcard lib/*/*.h) tests/fuzz/fuzz_common.h
	@mkdir -p $(FUZZ_BUILD)
	clang++ $(FUZZ_FLAGS) $< $(FUZZ_LIBSRC) -o $@
fuzz-build: $(FUZZ_BINS)
fuzz: deps
	@$(MAKE) --no-print-directory -j$(JOBS) fuzz-build
	@for f in $(FUZZ_BINS); do echo "fuzz: $$f for $(FUZZ_SECONDS) s"; \
	  mkdir -p build/fuzz/corpus/$$(basename $$f); \
	  $$f -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 build/fuzz/corpus/$$(basename $$f) tests/fuzz/seeds/$$(basename $$f | sed 's/fuzz_//') || exit 1; done

# ---- demo -----------------------------------------------------------------------------
demo: deps
	@$(MAKE) --no-print-directory -j$(JOBS) all
	@$(MAKE) --no-print-directory -C examples/sphere-caustic demo

clean:
	rm -rf build bin out

help:
	@sed -n '2,10p' Makefile

-include $(LIB_OBJ:.o=.d) $(TEST_OBJ:.o=.d) $(TOOL_SRC:tools/%.cpp=$(BUILD)/tools/%.d)

# vpgmm — build, test and demo. Plain GNU make; every source is found by glob, so adding
# lib/WING/foo.cpp, lib/WING/foo_test.cpp or tools/bar.cpp needs no edit here.
#
#   make            library + tools into bin/, their man pages and bash completion into build/
#   make test       unit, CLI, Python-package, Slurm and brief fuzz tests (SANITIZE=1:
#                   ASan+UBSan; CXX=clang++: built with clang into build/clang)
#   make test-slurm the examples/slurm jobs on a private single-node Slurm (root)
#   make bench      benchmarks in tests/bench/
#   make mutate     mutation testing: each tests/mutations/*.mut bug must fail the tests
#   make fuzz       longer fuzzing of every reader (FUZZ_SECONDS per target)
#   make demo       the sphere-caustic example end to end
#   make deps       install missing Debian packages (apt-get, sudo when not root)
#   make python     pip install of the Python package (python/) into $(PYTHON)
#   make install    PREFIX=/usr/local (DESTDIR too); make uninstall

SHELL     := /bin/bash
CXX       ?= g++
SANITIZE  ?= 0
OPT       ?= -O2
JOBS      ?= $(shell nproc 2>/dev/null || echo 2)
# Parallel by default; an explicit -jN on the command line wins. Sub-makes (make test's build
# step) share the top make's jobserver: setting -j again there would reset it, with a warning.
ifeq ($(MAKELEVEL)$(filter -j%,$(MAKEFLAGS)),0)
  MAKEFLAGS += -j$(JOBS)
endif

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
PKG_LIBS   = $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lembree3 -lcerf

# -ffp-contract=off: no fused multiply-adds the source does not write, so that our own code
# rounds alike with FMA (OPT="-O2 -march=native"; aarch64, where GCC fuses by default) and
# without: the tests that pin bits hold there too (docs/building.md §3.2).
CXXFLAGS  += -std=c++17 $(OPT) -ffp-contract=off -Wall -Wextra -MMD -MP -pthread $(SANFLAGS) -Ilib $(PKG_CFLAGS)
LDFLAGS   += -pthread $(SANFLAGS) -Wl,--as-needed
# -lz: CRC-32 of every file (io/crc32) comes from zlib. OpenVDB is linked only into its plugin
# (below).
LDLIBS    += $(PKG_LIBS) -lz -ldl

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

.PHONY: all test test-slurm bench fuzz demo deps clean help mutate
# OpenImageIO is linked only into this plugin, which io/image.cpp dlopens for the formats it
# does not handle itself: linking it into a tool costs ~0.3 s at every start (§5.2).
OIIO_PLUGIN := $(BIN)/vpgmm-oiio.so
# OpenVDB likewise, in the plugin io/vdb_grid.cpp dlopens for grid media: libopenvdb resolves
# ~69 000 symbols at every start of a program linking it, ~60 ms (io/vdb_plugin.h).
VDB_PLUGIN  := $(BIN)/vpgmm-vdb.so
PLUGINS     := $(OIIO_PLUGIN) $(VDB_PLUGIN)
all: $(TOOLS) $(LIBA) $(PLUGINS)

PLUGIN_CXX = $(CXX) -std=c++17 $(OPT) -ffp-contract=off -Wall -Wextra -fPIC -shared -fvisibility=hidden $(SANFLAGS) -Ilib
$(OIIO_PLUGIN): lib/io/oiio/vpgmm-oiio.cpp lib/io/oiio_plugin.h
	@mkdir -p $(BIN)
	$(PLUGIN_CXX) $< -Wl,-soname,vpgmm-oiio.so -o $@ -lOpenImageIO -lOpenImageIO_Util
$(VDB_PLUGIN): lib/io/vdb/vpgmm-vdb.cpp lib/io/vdb_plugin.h lib/io/vdb_grid.h lib/util/error.cpp lib/util/error.h
	@mkdir -p $(BIN)
	$(PLUGIN_CXX) $< lib/util/error.cpp -Wl,-soname,vpgmm-vdb.so -o $@ -lopenvdb
# The unit tests and the test programs read and write grids: they link the OpenVDB plugin at
# start, where io/plugin.cpp's dlopen by name finds it.
LINK_VDB_PLUGIN := -Wl,--no-as-needed $(VDB_PLUGIN) -Wl,--as-needed -Wl,-rpath,$(abspath $(BIN))

# Under SANITIZE=1 the tools load the plugin at start instead of by dlopen: GCC 12's LeakSanitizer
# crashes at exit ("Tracer caught signal 11") scanning the dynamic TLS of a dlopened OpenImageIO;
# loaded at start, its TLS is static. io/image.cpp's dlopen then finds it already loaded.
ifeq ($(SANITIZE),1)
  TOOL_PLUGIN_DEP  := $(PLUGINS)
  TOOL_PLUGIN_LINK := -Wl,--no-as-needed $(PLUGINS) -Wl,--as-needed \
    -Wl,-rpath,'$$ORIGIN' -Wl,-rpath,'$$ORIGIN/../lib/vpgmm'
endif

$(BUILD)/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -c $< -o $@

$(LIBA): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

# Static pattern rules: their objects are explicit prerequisites, not intermediate files that
# make would delete after the link. (A bare .SECONDARY kept them before, but it made every
# target secondary, and with build/ deleted and bin/ kept make rebuilt the library and left
# the tools as they were: a missing secondary prerequisite counts as up to date.)
$(TOOLS): $(BIN)/%: $(BUILD)/tools/%.o $(LIBA) $(TOOL_PLUGIN_DEP)
	@mkdir -p $(BIN)
	$(CXX) $(LDFLAGS) $< $(LIBA) $(LDLIBS) $(TOOL_PLUGIN_LINK) -o $@

$(UNIT): $(TEST_OBJ) $(LIBA) $(VDB_PLUGIN)
	$(CXX) $(LDFLAGS) $(TEST_OBJ) $(LIBA) $(LDLIBS) $(LINK_VDB_PLUGIN) -lgtest -lgtest_main -o $@

$(TESTPROGS): $(BUILD)/progs/%: $(BUILD)/tests/progs/%.o $(LIBA) $(VDB_PLUGIN)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $< $(LIBA) $(LDLIBS) $(LINK_VDB_PLUGIN) -lbenchmark -o $@

# ---- dependencies ---------------------------------------------------------------------
DEB_PKGS := g++ make pkg-config libembree-dev libtbb-dev libopenexr-dev libopenimageio-dev \
  openimageio-tools libglm-dev libegl-dev libgl-dev libgles-dev libgl1-mesa-dri libegl-mesa0 \
  libepoxy-dev libglfw3-dev libxcursor1 libxi6 libxinerama1 libxrandr2 xvfb xauth \
  nlohmann-json3-dev libcli11-dev libtinyobjloader-dev libgtest-dev libbenchmark-dev libstb-dev \
  libcerf-dev clang libclang-rt-14-dev python3 python3-numpy python3-sklearn parallel time slurm-wlm munge \
  zlib1g-dev libopenvdb-dev help2man python3-setuptools python3-venv python3-pip bash-completion man-db \
  gnuplot-nox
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
	@$(MAKE) --no-print-directory all $(UNIT) $(TESTPROGS)
	@BIN=$(BIN) BUILD=$(BUILD) SANITIZE=$(SANITIZE) tests/run.sh

# The Slurm stage alone, where a Slurm that cannot start (not root) fails instead of skipping.
test-slurm: deps
	@$(MAKE) --no-print-directory all
	@BIN=$(BIN) BUILD=$(BUILD) STAGES=slurm SLURM_REQUIRED=1 tests/run.sh

# Not part of test: plants each listed bug in a copy of the sources (build/mutate) in turn.
mutate: deps
	@$(MAKE) --no-print-directory all $(UNIT) $(TESTPROGS)
	@tests/mutate.sh $(MUTATIONS)

bench: deps
	@$(MAKE) --no-print-directory all $(TESTPROGS)
	@BIN=$(BIN) BUILD=$(BUILD) tests/bench/run.sh

# ---- fuzzing (clang + libFuzzer) ------------------------------------------------------
FUZZ_SECONDS ?= 60
FUZZ_BUILD   := build/fuzz
FUZZ_LIBSRC  := lib/io/crc32.cpp lib/io/metadata.cpp lib/util/error.cpp lib/io/stream.cpp lib/util/signals.cpp \
                lib/io/format_common.cpp lib/io/path_batches.cpp lib/io/photon_file.cpp lib/io/beam_file.cpp lib/io/gmm_file.cpp \
                lib/io/gmm_tree_file.cpp lib/util/linalg.cpp
# Sources only one target needs, as FUZZ_EXTRA_<target> (mesh and grid files are stubbed out there).
FUZZ_EXTRA_fuzz_scene := lib/scene/scene.cpp lib/scene/shapes.cpp lib/scene/lights.cpp lib/scene/camera.cpp \
                lib/scene/materials.cpp lib/scene/grid_medium.cpp lib/util/log.cpp
FUZZ_SRC     := $(wildcard tests/fuzz/fuzz_*.cpp)
FUZZ_BINS    := $(FUZZ_SRC:tests/fuzz/%.cpp=$(FUZZ_BUILD)/%)
FUZZ_FLAGS   := -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION \
                -Ilib -isystem /usr/include/glm
$(FUZZ_BUILD)/%: tests/fuzz/%.cpp $(FUZZ_LIBSRC) $(wildcard lib/*/*.h) tests/fuzz/fuzz_common.h
	@mkdir -p $(FUZZ_BUILD)
	clang++ $(FUZZ_FLAGS) $< $(FUZZ_LIBSRC) $(FUZZ_EXTRA_$*) -lz -o $@
$(FUZZ_BUILD)/fuzz_scene: $(FUZZ_EXTRA_fuzz_scene)
fuzz-build: $(FUZZ_BINS)
fuzz: deps
	@$(MAKE) --no-print-directory fuzz-build
	@for f in $(FUZZ_BINS); do echo "fuzz: $$f for $(FUZZ_SECONDS) s"; \
	  mkdir -p build/fuzz/corpus/$$(basename $$f); \
	  $$f -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 build/fuzz/corpus/$$(basename $$f) tests/fuzz/seeds/$$(basename $$f | sed 's/fuzz_//') || exit 1; done

# ---- Python package -------------------------------------------------------------------
# Installs into the environment of $(PYTHON) (a venv's python, or python3 with PIP_FLAGS=--user):
# built with the installed setuptools, no package index asked.
PYTHON    ?= python3
PIP_FLAGS ?=
.PHONY: python
python:
	$(PYTHON) -m pip install --no-build-isolation --no-index $(PIP_FLAGS) ./python

# ---- man pages, completion, install ---------------------------------------------------
# Man pages from each tool's --help (help2man) with the hand-written sections of
# dist/vpgmm.h2m (exit status, file formats); bash completion from --help (dist/completion.sh).
# Both are built by `make` when help2man is present (`make deps` installs it).
MANDIR_B  := $(BUILD)/man
COMPDIR_B := $(BUILD)/completion
TOOL_NAMES := $(TOOL_SRC:tools/%.cpp=%)
MAN_PAGES := $(TOOL_NAMES:%=$(MANDIR_B)/%.1)
COMPLETIONS := $(TOOL_NAMES:%=$(COMPDIR_B)/%)
HAVE_HELP2MAN := $(shell command -v help2man 2>/dev/null)
VERSION   := $(or $(shell sed -n 's/.*kVersion = "\([^"]*\)".*/\1/p' lib/io/metadata.cpp),0)
.PHONY: man completion install uninstall
man: $(MAN_PAGES)
completion: $(COMPLETIONS)
all: completion $(if $(HAVE_HELP2MAN),man)

# NAME line: the first sentence of the --help description; subcommands' help goes in a section.
$(MANDIR_B)/%.1: $(BIN)/% dist/vpgmm.h2m
	@mkdir -p $(dir $@)
	@cp dist/vpgmm.h2m $@.h2m; \
	subs=$$($< --help | sed -n '/^Subcommands:/,/^$$/p' | sed -n 's/^  \([a-z][a-z0-9-]*\) .*/\1/p'); \
	if [ -n "$$subs" ]; then { echo '[SUBCOMMANDS]'; for s in $$subs; do \
	  echo ".SS $$s"; echo '.nf'; $< $$s --help | sed 's/\\/\\e/g; s/^[.'"'"']/\\\&&/'; echo '.fi'; done; } >> $@.h2m; fi; \
	desc=$$($< --help | sed '/^Usage:/,$$d' | tr '\n' ' ' | sed 's/[.:;,] .*//; s/ *$$//'); \
	help2man --no-info --no-discard-stderr -N --version-string=$(VERSION) --source='vpgmm $(VERSION)' -n "$$desc" -i $@.h2m -o $@.tmp $< && mv $@.tmp $@ && rm -f $@.h2m

$(COMPDIR_B)/%: $(BIN)/% dist/completion.sh
	@mkdir -p $(dir $@)
	dist/completion.sh $< > $@.tmp && mv $@.tmp $@

# The public library: the formats (io/), fitting (fit/), trees (tree/) and the util/ headers
# they include; installed under include/vpgmm/WING/ so that their own includes
# ("io/gmm_file.h") work with the pkg-config Cflags. The rest of lib/ is internal: its headers
# may change with any commit (tests/cli/install.sh checks that the public set is closed).
PUBLIC_HEADERS := $(addprefix lib/,util/error.h util/linalg.h util/box_bvh.h util/vmf.h util/huge_pages.h \
  io/crc32.h io/metadata.h io/stream.h io/format_common.h io/path_batches.h io/photon_file.h io/beam_file.h io/gmm_file.h \
  io/gmm_tree_file.h io/any_file.h io/ply.h io/inspect.h \
  fit/cells.h fit/em.h fit/photon_feed.h fit/fit.h tree/hierarchy.h tree/integrals.h)
PREFIX    ?= /usr/local
DESTDIR   ?=
D         := $(DESTDIR)$(PREFIX)
INSTALLED := $(TOOL_NAMES:%=$(D)/bin/%) $(TOOL_NAMES:%=$(D)/share/man/man1/%.1) \
  $(TOOL_NAMES:%=$(D)/share/bash-completion/completions/%) \
  $(PUBLIC_HEADERS:lib/%=$(D)/include/vpgmm/%) $(D)/lib/libvpgmm.a $(D)/lib/pkgconfig/vpgmm.pc $(D)/lib/vpgmm/vpgmm-oiio.so $(D)/lib/vpgmm/vpgmm-vdb.so \
  $(patsubst %,$(D)/share/doc/vpgmm/formats/%,$(notdir $(wildcard formats/*.md)))

install: $(TOOLS) $(LIBA) $(PLUGINS) $(MAN_PAGES) $(COMPLETIONS)
	@[ -n "$(HAVE_HELP2MAN)" ] || { echo "install: help2man is missing (make deps)"; exit 1; }
	install -d $(D)/bin $(D)/lib/pkgconfig $(D)/share/man/man1 $(D)/share/bash-completion/completions \
	  $(D)/share/doc/vpgmm/formats $(sort $(dir $(PUBLIC_HEADERS:lib/%=$(D)/include/vpgmm/%)))
	install -m 755 $(TOOLS) $(D)/bin/
	install -d $(D)/lib/vpgmm && install -m 755 $(PLUGINS) $(D)/lib/vpgmm/
	install -m 644 $(MAN_PAGES) $(D)/share/man/man1/
	install -m 644 $(COMPLETIONS) $(D)/share/bash-completion/completions/
	for h in $(PUBLIC_HEADERS:lib/%=%); do install -m 644 lib/$$h $(D)/include/vpgmm/$$h || exit 1; done
	install -m 644 $(LIBA) $(D)/lib/libvpgmm.a
	install -m 644 formats/*.md $(D)/share/doc/vpgmm/formats/
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|$(VERSION)|' -e 's|@REQUIRES_PRIVATE@|$(PKGS)|' \
	  -e 's|@LIBS_PRIVATE@|-lembree3 -lcerf -ldl|' \
	  dist/vpgmm.pc.in > $(D)/lib/pkgconfig/vpgmm.pc

# Removes exactly what install wrote, then those of its folders left empty (deepest first; never
# PREFIX itself or anything above it).
INSTALL_DIRS := $(sort $(dir $(PUBLIC_HEADERS:lib/%=$(D)/include/vpgmm/%))) $(D)/include/vpgmm \
  $(D)/include $(D)/share/doc/vpgmm/formats $(D)/share/doc/vpgmm $(D)/share/doc \
  $(D)/share/bash-completion/completions $(D)/share/bash-completion $(D)/share/man/man1 \
  $(D)/share/man $(D)/share $(D)/lib/pkgconfig $(D)/lib/vpgmm $(D)/lib $(D)/bin
uninstall:
	rm -f $(INSTALLED)
	@for d in $(INSTALL_DIRS); do [ ! -d $$d ] || rmdir --ignore-fail-on-non-empty $$d; done

# ---- demo -----------------------------------------------------------------------------
demo: deps
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory -C examples/sphere-caustic demo

clean:
	rm -rf build bin out python/build python/*.egg-info

help:
	@sed -n '2,14p' Makefile

-include $(LIB_OBJ:.o=.d) $(TEST_OBJ:.o=.d) $(TOOL_SRC:tools/%.cpp=$(BUILD)/tools/%.d) \
         $(TESTPROG_SRC:tests/progs/%.cpp=$(BUILD)/tests/progs/%.d)

# hullcast: the one build. See README.md.
BUILD    ?= build
CC       ?= cc
CXX      ?= c++
OPT      ?= -O2
SAN      ?=
CFLAGS   += -std=gnu11 $(OPT) -g -Wall -Wextra -Werror -ffp-contract=off -fno-strict-aliasing -MMD -MP $(SAN)
CXXFLAGS += -std=c++17 $(OPT) -g -Wall -Wextra -Werror -MMD -MP -I/usr/include/opencv4 -I/usr/include/libcamera $(SAN)
# The OpenCV subset has no opencv4.pc: name the libraries.
OPENCV_LIBS = -lopencv_video -lopencv_videoio -lopencv_imgcodecs -lopencv_imgproc -lopencv_core
LDLIBS   += $(OPENCV_LIBS) -lembree3 -lzstd -ldeflate -lzmq -lgpiod -lv4l2 -lcamera -lcamera-base -lOpenCL -lm -lpthread -lstdc++
LDFLAGS  += $(SAN)

LIB_C    := $(filter-out src/node/% src/fuse/%,$(wildcard src/*/*.c))
LIB_CXX  := $(wildcard src/shim/*.cpp)
KERNELS  := kernels/shared.h kernels/common.h $(sort $(wildcard kernels/*.cl))
GEN_C    := $(BUILD)/gen/kernels.c
LIB_OBJ  := $(LIB_C:%.c=$(BUILD)/obj/%.o) $(LIB_CXX:%.cpp=$(BUILD)/obj/%.o) $(BUILD)/obj/gen/kernels.o
LIB      := $(BUILD)/libhullcast.a

TOOLS    := $(patsubst tools/%.c,$(BUILD)/bin/hullcast-%,$(wildcard tools/*.c))
TESTS    := $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/test_*.c))
# Daemons: every .c under src/node and src/fuse is one binary's own code.
DAEMONS  := $(if $(wildcard src/node/*.c),$(BUILD)/bin/hullcast-node) $(if $(wildcard src/fuse/*.c),$(BUILD)/bin/hullcast-fuse)
BINS     := $(TOOLS) $(DAEMONS)

.PHONY: all deps test check-asan bench eval format lint clean tests fuzz fuzz-packet fuzz-files fuzz-seg install demo
# Objects of the tools and tests are intermediate files to make: keep them,
# or every later make recompiles and relinks each tool and test once.
.SECONDARY:
all: $(BINS) $(TESTS)

deps:
	@scripts/deps.sh

$(GEN_C): $(KERNELS) scripts/embed_kernels.sh
	@mkdir -p $(dir $@)
	scripts/embed_kernels.sh $@ $(KERNELS)

$(BUILD)/obj/gen/kernels.o: $(GEN_C)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

# The renderer's per-pixel code stores points and colours as three floats
# and reads them back at once; GCC's pairing of such accesses (SLP) reads
# two stored floats as one, which waits for both stores to retire. Its
# vector code is written out by hand (lanes.h), so nothing is lost: the
# per-camera cache loop takes 7-10 % fewer samples without it.
$(BUILD)/obj/src/synth/render.o: CFLAGS += -fno-tree-slp-vectorize

$(BUILD)/obj/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/bin/hullcast-%: $(BUILD)/obj/tools/%.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $< $(LIB) $(LDLIBS) -o $@

$(BUILD)/bin/hullcast-node: $(patsubst %.c,$(BUILD)/obj/%.o,$(wildcard src/node/*.c)) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $(filter %.o,$^) $(LIB) $(LDLIBS) -o $@

$(BUILD)/bin/hullcast-fuse: $(patsubst %.c,$(BUILD)/obj/%.o,$(wildcard src/fuse/*.c)) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $(filter %.o,$^) $(LIB) $(LDLIBS) -o $@

# Hardware tests replace the library calls with fakes by link-time wrapping.
WRAP_test_v4l2 = -Wl,--wrap=v4l2_open,--wrap=v4l2_ioctl,--wrap=v4l2_mmap,--wrap=v4l2_munmap,--wrap=v4l2_close,--wrap=poll
WRAP_test_trigger_gpiod = -Wl,--wrap=gpiod_chip_open_lookup,--wrap=gpiod_chip_close,--wrap=gpiod_chip_num_lines,--wrap=gpiod_chip_get_line,--wrap=gpiod_line_request_rising_edge_events,--wrap=gpiod_line_request_output,--wrap=gpiod_line_set_value,--wrap=gpiod_line_event_wait,--wrap=gpiod_line_event_read,--wrap=gpiod_line_release,--wrap=clock_nanosleep,--wrap=clock_gettime,--wrap=nanosleep
WRAP_test_cl_runtime = -Wl,--wrap=clGetPlatformIDs,--wrap=clGetPlatformInfo,--wrap=clGetDeviceIDs,--wrap=clGetDeviceInfo,--wrap=clBuildProgram,--wrap=clGetProgramBuildInfo
WRAP_test_node_plate = -Wl,--wrap=gpiod_chip_open_lookup,--wrap=gpiod_chip_close,--wrap=gpiod_chip_num_lines,--wrap=gpiod_chip_get_line,--wrap=gpiod_line_request_rising_edge_events,--wrap=gpiod_line_event_wait,--wrap=gpiod_line_event_read,--wrap=gpiod_line_release
WRAP_test_libcamera = -Wl,--wrap=hc_lc_open,--wrap=hc_lc_start,--wrap=hc_lc_requeue,--wrap=hc_lc_close

# Tests of a daemon's own code (not in the library) link its objects.
OBJS_test_fuse_recon = $(BUILD)/obj/src/fuse/recon.o
$(BUILD)/tests/test_fuse_recon: $(OBJS_test_fuse_recon)

$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $(WRAP_$*) $< $(OBJS_$*) $(LIB) $(LDLIBS) -lcmocka -o $@

tests: $(TESTS)

# Every cmocka test, on PoCL's CPU device unless HC_CL_PLATFORM/DEVICE say otherwise.
test: deps
	@$(MAKE) --no-print-directory all
	@scripts/run_tests.sh $(BUILD)/tests

# Sanitizer build of the tests (ASan + UBSan). LeakSanitizer reports leaks
# inside libpocl/LLVM, so OpenCL tests run with detect_leaks=0 (DESIGN.md).
check-asan:
	@$(MAKE) --no-print-directory BUILD=build-asan OPT=-O1 \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" tests
	@SANITIZE=1 scripts/run_tests.sh build-asan/tests

# The README's first command: a synthetic studio take through nodes and the
# fusion host on loopback (scripts/demo.sh says what it measures).
demo: deps
	@$(MAKE) --no-print-directory all
	@BIN=$(BUILD)/bin OUT=$(BUILD)/demo scripts/demo.sh

bench: all
	$(BUILD)/bin/hullcast-bench seg $(if $(DATA),--data $(DATA))
	$(BUILD)/bin/hullcast-bench hull $(if $(DATA),--data $(DATA))
	$(BUILD)/bin/hullcast-bench codec $(if $(DATA),--data $(DATA))
	$(BUILD)/bin/hullcast-bench transport

eval: all
	scripts/eval_real.sh $(if $(DATA),$(DATA),../shared/data)

# libFuzzer targets (clang): fuzz-packet for the packet parser and the
# silhouette decoder, fuzz-files for the readers of user-supplied files
# (calibration, PLY, config, key and take files), fuzz-seg for the studio
# pipeline under any accepted options (FUZZ_SEG_CL=1: against OpenCL too,
# mask for mask). `make fuzz` runs all three.
# A few bytes of JPEG header may legitimately declare an image up to
# HC_IMAGE_MAX_SIDE a side, a gigabyte or more to decode: fuzz-files gets
# 4 GB of RSS instead of libFuzzer's 2.
FUZZ_SECONDS ?= 180
FUZZ_CFLAGS = -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -std=gnu11 -Wall -Wextra -Werror
FUZZ_FILES_SRC = src/geom/calib.c src/geom/rig.c src/geom/rig_read.c src/geom/camera.c src/hull/mesh.c \
  src/hull/mesh_read.c src/net/conf.c src/net/take.c src/net/transport.c src/core/status.c \
  src/core/log.c src/core/image.c src/core/png.c src/core/huffdeflate.c src/core/runs.c \
  src/codec/crc32c.c src/core/pattern.c src/eval/score.c
fuzz: fuzz-packet fuzz-files fuzz-seg

# The OpenCV shim for the fuzz targets: instrumented, built once.
build-fuzz/opencv.o: src/shim/opencv.cpp src/shim/opencv_shim.h $(wildcard src/core/*.h)
	@mkdir -p build-fuzz
	clang++ -g -O1 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=vptr \
	  -fno-sanitize-recover=undefined -std=c++17 -Wall -Wextra -Werror -I/usr/include/opencv4 \
	  -c src/shim/opencv.cpp -o build-fuzz/opencv.o

fuzz-packet:
	@mkdir -p build-fuzz/corpus
	clang $(FUZZ_CFLAGS) tests/fuzz_packet.c src/codec/crc32c.c src/codec/packet.c \
	  src/codec/silhouette.c src/core/runs.c src/core/status.c src/core/image.c -lzstd -lpthread -o build-fuzz/fuzz_packet
	build-fuzz/fuzz_packet -max_total_time=$(FUZZ_SECONDS) -max_len=4096 build-fuzz/corpus

fuzz-files: build-fuzz/opencv.o
	@mkdir -p build-fuzz/files-corpus
	clang $(FUZZ_CFLAGS) tests/fuzz_files.c $(FUZZ_FILES_SRC) build-fuzz/opencv.o \
	  $(OPENCV_LIBS) -lzmq -ldeflate -lm -lpthread -lstdc++ -o build-fuzz/fuzz_files
	build-fuzz/fuzz_files -max_total_time=$(FUZZ_SECONDS) -max_len=8192 -rss_limit_mb=4096 \
	  build-fuzz/files-corpus tests/fuzz-seed/files

fuzz-seg: $(GEN_C) build-fuzz/opencv.o
	@mkdir -p build-fuzz/seg-corpus
	clang $(FUZZ_CFLAGS) tests/fuzz_seg.c $(wildcard src/seg/*.c src/cl/*.c src/core/*.c) $(GEN_C) \
	  build-fuzz/opencv.o $(OPENCV_LIBS) -lOpenCL -lzstd -ldeflate -lm -lpthread -lstdc++ \
	  -o build-fuzz/fuzz_seg
	ASAN_OPTIONS=detect_leaks=$(if $(FUZZ_SEG_CL),0,1) build-fuzz/fuzz_seg -max_total_time=$(FUZZ_SECONDS) \
	  -max_len=8192 -timeout=30 build-fuzz/seg-corpus tests/fuzz-seed/seg

# Binaries, systemd units and example configs; DESTDIR and PREFIX as usual.
install: all
	DESTDIR="$(DESTDIR)" PREFIX="$(or $(PREFIX),/usr/local)" scripts/install.sh $(BUILD)

format:
	clang-format -i $(wildcard src/*/*.c src/*/*.h tools/*.c tests/*.c tests/*.h)

lint:
	cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability \
	  --inline-suppr --suppress=missingIncludeSystem -I src $(LIB_C) $(wildcard tools/*.c)

clean:
	rm -rf build build-asan

-include $(shell find $(BUILD) build-asan -name '*.d' 2>/dev/null)

# Included by the Makefile (its variables and rules come first): the EGM protobuf peer.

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

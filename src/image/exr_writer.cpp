#include "image/exr_writer.h"

#include <Imath/half.h>
#include <OpenEXR/openexr.h>
#include <isa-l/igzip_lib.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string_view>

namespace hf::image::detail {

namespace {

// The packing below writes the file's little-endian values straight from memory.
static_assert(std::endian::native == std::endian::little, "the EXR encoder assumes a little-endian machine");

// OpenEXRCore delivers its messages to a callback on the thread that caused them; the context's
// own user data belongs to its file stream, so the last message is kept per thread instead.
thread_local std::string tLastExrMessage;
void rememberExrMessage(exr_const_context_t, exr_result_t, const char* message) {
  tLastExrMessage = message ? message : "";
}

void check(exr_result_t result, std::string_view what) {
  if (result == EXR_ERR_SUCCESS) return;
  std::string message(what);
  message += ": ";
  message += tLastExrMessage.empty() ? exr_get_default_error_message(result) : tLastExrMessage;
  throw std::runtime_error(message);
}

bool isColourChannel(const std::string& name) { return name == "R" || name == "G" || name == "B" || name == "A"; }

// One channel of the file, in the file's order (OpenEXR sorts channels by name).
struct SourceChannel {
  int frameIndex = 0;  // the channel in the frame's interleaved pixels
  bool half = false;   // stored as half (R G B A), else as float
};

// Splits one scanline chunk into ZIP's two halves as it packs it. The file format stores a
// chunk per scanline and per channel, little-endian; ZIP then puts the even bytes of that
// stream first and the odd ones after them. Every value is a whole number of 16-bit words, so
// word k of the stream gives its low byte to lo[k] and its high byte to hi[k].
void packSplit(const render::Frame& frame, const std::vector<SourceChannel>& channels, int line,
               unsigned char* lo, unsigned char* hi) {
  const std::size_t stride = frame.channelCount();
  const std::size_t width = static_cast<std::size_t>(frame.width);
  const float* row = frame.pixels.data() + static_cast<std::size_t>(line) * width * stride;
  std::size_t k = 0;
  for (const SourceChannel& channel : channels) {
    const float* src = row + channel.frameIndex;
    if (channel.half) {
      for (std::size_t x = 0; x < width; ++x) {
        const std::uint16_t bits = Imath::half(src[x * stride]).bits();
        lo[k + x] = static_cast<unsigned char>(bits);
        hi[k + x] = static_cast<unsigned char>(bits >> 8);
      }
      k += width;
    } else {
      for (std::size_t x = 0; x < width; ++x) {
        const std::uint32_t bits = std::bit_cast<std::uint32_t>(src[x * stride]);
        lo[k + 2 * x] = static_cast<unsigned char>(bits);
        hi[k + 2 * x] = static_cast<unsigned char>(bits >> 8);
        lo[k + 2 * x + 1] = static_cast<unsigned char>(bits >> 16);
        hi[k + 2 * x + 1] = static_cast<unsigned char>(bits >> 24);
      }
      k += 2 * width;
    }
  }
}

// A thread's buffers for encodeChunk, kept for the thread's life: no allocations per chunk or
// per frame on TBB's workers (per-chunk buffers made glibc trim and regrow its heap around every
// EXR, which cost the PNG written next 20 ms of page faults).
struct ChunkScratch {
  std::vector<unsigned char> split, predicted;
  std::vector<std::uint8_t> deflateState;  // ISA-L's level 1 hash tables
};
thread_local ChunkScratch tScratch;

// Encodes one scanline chunk into `out` (room for `chunkBytes`) and returns its size: ZIP (a zlib
// stream of the split and predicted bytes), or the packed bytes themselves when compression would
// not make them smaller, as the format asks (a reader inflates a chunk only when it is smaller
// than the packed data).
std::size_t encodeChunk(const render::Frame& frame, const std::vector<SourceChannel>& channels, int line,
                        std::size_t chunkBytes, unsigned char* out) {
  ChunkScratch& scratch = tScratch;
  if (scratch.split.size() < chunkBytes) {
    scratch.split.resize(chunkBytes);
    scratch.predicted.resize(chunkBytes);
  }
  if (scratch.deflateState.empty()) scratch.deflateState.resize(ISAL_DEF_LVL1_DEFAULT);
  const std::size_t half = chunkBytes / 2;
  unsigned char* split = scratch.split.data();
  packSplit(frame, channels, line, split, split + half);
  // ZIP's predictor: each byte as its difference to the one before, plus 128.
  unsigned char* predicted = scratch.predicted.data();
  predicted[0] = split[0];
  for (std::size_t i = 1; i < chunkBytes; ++i)
    predicted[i] = static_cast<unsigned char>(split[i] - split[i - 1] + 128);

  isal_zstream stream;
  isal_deflate_stateless_init(&stream);
  stream.gzip_flag = IGZIP_ZLIB;
  stream.level = 1;
  stream.level_buf = scratch.deflateState.data();
  stream.level_buf_size = static_cast<std::uint32_t>(scratch.deflateState.size());
  stream.next_in = predicted;
  stream.avail_in = static_cast<std::uint32_t>(chunkBytes);
  stream.end_of_stream = 1;
  stream.flush = NO_FLUSH;
  stream.next_out = out;
  stream.avail_out = static_cast<std::uint32_t>(chunkBytes - 1);
  const int result = isal_deflate_stateless(&stream);
  if (result == COMP_OK) return stream.total_out;
  if (result != STATELESS_OVERFLOW)
    throw std::runtime_error("ISA-L deflate failed with code " + std::to_string(result));
  // Incompressible: the packed bytes, put back together from the two halves.
  for (std::size_t k = 0; k < half; ++k) {
    out[2 * k] = split[k];
    out[2 * k + 1] = split[half + k];
  }
  return chunkBytes;
}

exr_attr_m44f_t toExr(const Mat44f& matrix) {
  exr_attr_m44f_t out;
  std::memcpy(out.m, matrix.getValue(), sizeof out.m);  // Imath's memory order is the file's
  return out;
}

// Owns an OpenEXRCore write context; finish() writes the offset table and closes the file.
class WriteContext {
 public:
  explicit WriteContext(const std::filesystem::path& file) {
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = &rememberExrMessage;
    tLastExrMessage.clear();
    check(exr_start_write(&context_, file.c_str(), EXR_WRITE_FILE_DIRECTLY, &init), "cannot create the EXR");
  }
  WriteContext(const WriteContext&) = delete;
  WriteContext& operator=(const WriteContext&) = delete;
  ~WriteContext() {
    if (context_) exr_finish(&context_);  // after a failure: frees it; the caller removes the file
  }
  exr_context_t get() const { return context_; }
  void finish() {
    const exr_result_t result = exr_finish(&context_);
    context_ = nullptr;
    check(result, "cannot finish the EXR");
  }

 private:
  exr_context_t context_ = nullptr;
};

}  // namespace

void writeZipExr(const render::Frame& frame, const std::filesystem::path& file, const ExrAttributes& attributes,
                 bool parallel) {
  WriteContext context(file);
  exr_context_t ctx = context.get();
  int part = 0;
  check(exr_add_part(ctx, nullptr, EXR_STORAGE_SCANLINE, &part), "cannot add the image part");
  check(exr_initialize_required_attr_simple(ctx, part, frame.width, frame.height, EXR_COMPRESSION_ZIPS),
        "cannot set up the EXR header");
  // Names beyond 31 bytes need the file's long-name flag, as OpenEXR's C++ writer sets it; only
  // then, so that ordinary frames stay readable by the oldest readers.
  bool longNames = false;
  for (const std::string& name : frame.channelNames) longNames |= name.size() > 31;
  for (const auto& extra : attributes.extra) longNames |= extra.first.size() > 31;
  if (longNames) check(exr_set_longname_support(ctx, 1), "cannot allow long names");
  for (const std::string& name : frame.channelNames)
    check(exr_add_channel(ctx, part, name.c_str(), isColourChannel(name) ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                          EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1),
          "cannot add a channel");
  if (attributes.worldToCamera) {
    const exr_attr_m44f_t m = toExr(*attributes.worldToCamera);
    check(exr_attr_set_m44f(ctx, part, "worldToCamera", &m), "cannot set worldToCamera");
  }
  if (attributes.worldToScreen) {
    const exr_attr_m44f_t m = toExr(*attributes.worldToScreen);
    check(exr_attr_set_m44f(ctx, part, "worldToScreen", &m), "cannot set worldToScreen");
  }
  check(exr_attr_set_int(ctx, part, "handfactory:frame", attributes.frame), "cannot set handfactory:frame");
  if (!attributes.script.empty())
    check(exr_attr_set_string(ctx, part, "handfactory:script", attributes.script.c_str()), "cannot set handfactory:script");
  if (!attributes.software.empty())
    check(exr_attr_set_string(ctx, part, "Software", attributes.software.c_str()), "cannot set Software");
  for (const auto& [name, value] : attributes.extra) {
    if (name.empty()) continue;
    const exr_attribute_t* existing = nullptr;
    if (exr_get_attribute_by_name(ctx, part, name.c_str(), &existing) == EXR_ERR_SUCCESS) continue;
    check(exr_attr_set_string(ctx, part, name.c_str(), value.c_str()), "cannot set an attribute");
  }

  // The file's channel order, mapped back to the frame's channels.
  const exr_attr_chlist_t* list = nullptr;
  check(exr_get_channels(ctx, part, &list), "cannot list the channels");
  std::vector<SourceChannel> channels;
  std::size_t lineBytes = 0;
  for (int i = 0; i < list->num_channels; ++i) {
    const std::string name(list->entries[i].name.str, static_cast<std::size_t>(list->entries[i].name.length));
    SourceChannel channel;
    channel.frameIndex = frame.channelIndex(name);
    channel.half = list->entries[i].pixel_type == EXR_PIXEL_HALF;
    if (channel.frameIndex < 0) throw std::runtime_error("OpenEXR lists a channel \"" + name + "\" the frame lacks");
    lineBytes += static_cast<std::size_t>(frame.width) * (channel.half ? 2 : 4);
    channels.push_back(channel);
  }
  check(exr_write_header(ctx), "cannot write the EXR header");

  // ZIPS: one scanline per chunk. Encoded in batches, each in parallel into slots of its own,
  // then written in order; the batch bounds the memory (64 packed lines, 6 MB at 1080p with
  // every AOV) and the slots are reused.
  constexpr int kBatchLines = 64;
  const int batch = std::min(kBatchLines, frame.height);
  std::vector<unsigned char> slots(static_cast<std::size_t>(batch) * lineBytes);
  std::vector<std::size_t> sizes(static_cast<std::size_t>(batch));
  for (int first = 0; first < frame.height; first += batch) {
    const int count = std::min(batch, frame.height - first);
    auto encodeLines = [&](const tbb::blocked_range<int>& lines) {
      for (int i = lines.begin(); i < lines.end(); ++i)
        sizes[static_cast<std::size_t>(i)] = encodeChunk(frame, channels, first + i, lineBytes, slots.data() + static_cast<std::size_t>(i) * lineBytes);
    };
    if (parallel)
      tbb::parallel_for(tbb::blocked_range<int>(0, count, 4), encodeLines);
    else
      encodeLines(tbb::blocked_range<int>(0, count));
    for (int i = 0; i < count; ++i)
      check(exr_write_scanline_chunk(ctx, part, first + i, slots.data() + static_cast<std::size_t>(i) * lineBytes, sizes[static_cast<std::size_t>(i)]),
            "cannot write scanline " + std::to_string(first + i));
  }
  context.finish();
}

}  // namespace hf::image::detail

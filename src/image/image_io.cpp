#include "image/image_io.h"

#include "image/exr_header.h"
#include "image/file_check.h"
#include "image/srgb.h"
#include "image/temporary_files.h"

#include <Imath/half.h>
#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <new>
#include <set>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <vector>

namespace hf::image {

namespace fs = std::filesystem;

namespace {

// Appending rather than `"\"" + string` sidesteps a false -Wrestrict in GCC 12 (bug 105329).
std::string quoted(const fs::path& path) {
  std::string out(1, '"');
  out += path.string();
  out += '"';
  return out;
}

[[noreturn]] void fail(const fs::path& path, const std::string& what, const std::string& oiioError = {}) {
  std::string message = what + " " + quoted(path);
  if (!oiioError.empty()) message += ": " + oiioError;
  throw ImageError(message);
}

void checkFrame(const render::Frame& frame, const fs::path& path) {
  if (frame.width <= 0 || frame.height <= 0 || frame.channelCount() == 0)
    fail(path, "cannot write an empty frame (" + std::to_string(frame.width) + "x" +
                   std::to_string(frame.height) + ", " + std::to_string(frame.channelCount()) +
                   " channels) to");
  const std::size_t expected = static_cast<std::size_t>(frame.width) * frame.height * frame.channelCount();
  if (frame.pixels.size() != expected)
    fail(path, "frame holds " + std::to_string(frame.pixels.size()) + " values instead of " +
                   std::to_string(expected) + ", not writing");
  // OpenEXR files hold one channel per name, so a repeated name would silently lose a channel.
  std::set<std::string> seen;
  for (const std::string& name : frame.channelNames) {
    if (name.empty()) fail(path, "frame has a channel without a name, not writing");
    if (!seen.insert(name).second) fail(path, "frame has two channels named \"" + name + "\", not writing");
  }
}

void checkMatrix(const std::optional<Mat44f>& matrix, const char* name, const fs::path& path) {
  if (!matrix) return;
  const float* values = matrix->getValue();
  for (int i = 0; i < 16; ++i)
    if (!std::isfinite(values[i]))
      fail(path, std::string(name) + " has a non-finite entry (row " + std::to_string(i / 4) + ", column " +
                     std::to_string(i % 4) + "), not writing");
}

// Removes the temporary file unless the write got as far as renaming it into place.
class TempFileGuard {
 public:
  explicit TempFileGuard(fs::path path) : path_(std::move(path)) {}
  TempFileGuard(const TempFileGuard&) = delete;
  TempFileGuard& operator=(const TempFileGuard&) = delete;
  ~TempFileGuard() {
    if (!committed_) {
      std::error_code ignored;
      fs::remove(path_, ignored);
    }
  }
  const fs::path& path() const { return path_; }
  void commit() { committed_ = true; }

 private:
  fs::path path_;
  bool committed_ = false;
};

// Hidden, in the same directory (rename is only atomic within one file system), and unique per
// process and per call so that concurrent writers of the same frame never share a temporary. A
// long final name is shortened so that the temporary's stays within NAME_MAX (255 bytes).
fs::path temporaryPathFor(const fs::path& finalPath) {
  static std::atomic<unsigned> counter{0};
  const std::string suffix = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  std::string name(1, '.');
  name += finalPath.filename().string().substr(0, 255 - 1 - suffix.size());
  name += suffix;
  return finalPath.parent_path() / name;
}

std::string errnoText(int error) { return std::error_code(error, std::generic_category()).message(); }

// The temporary file a frame is written to, every step checked: each write(2) to its end (short
// writes continued, EINTR retried), then fsync(2), the size on disk against the bytes written, the
// image's structure (file_check.h) and close(2). The first failure is kept (later writes do
// nothing), so an error that a library swallows (OpenEXR's OutputFile writes its line offset
// table in its destructor and ignores failures there; OpenImageIO's PNG writer reports success at
// close whatever its writes did) still fails the frame. Writes are gathered in a 1 MiB buffer:
// OpenEXR writes a scan-line file in thousands of small pieces.
class CheckedFile {
 public:
  explicit CheckedFile(const fs::path& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);  // read too: finish() checks what it wrote
    if (fd_ < 0) error_ = errno;
    buffer_.reserve(kBufferBytes);
  }
  ~CheckedFile() {
    if (fd_ >= 0) ::close(fd_);  // abandoned: the caller removes the file
  }
  CheckedFile(const CheckedFile&) = delete;
  CheckedFile& operator=(const CheckedFile&) = delete;

  // Writes at the current position; false (and nothing more ever written) after a failure.
  bool write(const void* data, std::size_t size) {
    if (error_) return false;
    if (position_ != bufferStart_ + buffer_.size()) {  // a seek: the buffer holds another stretch
      if (!flush()) return false;
      bufferStart_ = position_;
    }
    const char* bytes = static_cast<const char*>(data);
    if (buffer_.size() + size > kBufferBytes) {
      if (!flush()) return false;
      bufferStart_ = position_;
      if (size >= kBufferBytes) {
        if (!writeAt(bytes, size, position_)) return false;
        position_ += size;
        bufferStart_ = position_;
        end_ = std::max(end_, position_);
        return true;
      }
    }
    buffer_.insert(buffer_.end(), bytes, bytes + size);
    position_ += size;
    end_ = std::max(end_, position_);
    return true;
  }
  void seek(std::uint64_t position) { position_ = position; }
  std::uint64_t tell() const { return position_; }
  std::uint64_t end() const { return end_; }
  int error() const { return error_; }

  // Everything on disk and the file closed, or ImageError naming `finalPath` with the reason.
  void finish(const fs::path& finalPath, Format format) {
    flush();
    // fsync: on ext4 and xfs the data could otherwise reach the disk after the rename (an empty
    // frame after a crash), and on NFS a full disk or quota often shows only here or at close.
    if (!error_ && ::fsync(fd_) != 0) error_ = errno;
    if (error_) fail(finalPath, "cannot write", errnoText(error_));
    struct stat info {};
    if (::fstat(fd_, &info) != 0) fail(finalPath, "cannot write", errnoText(errno));
    if (static_cast<std::uint64_t>(info.st_size) != end_)
      fail(finalPath, "cannot write", std::to_string(end_) + " bytes written but the file holds " + std::to_string(info.st_size));
    if (const std::string problem = wholeImageProblem(fd_, format, path_); !problem.empty())
      fail(finalPath, "cannot write", "the image written is not whole (it " + problem + ")");
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail(finalPath, "cannot write", errnoText(errno));  // NFS reports late errors here too
  }

 private:
  static constexpr std::size_t kBufferBytes = 1 << 20;

  bool writeAt(const char* bytes, std::size_t size, std::uint64_t offset) {
    while (size > 0) {
      const ssize_t n = ::pwrite(fd_, bytes, size, static_cast<off_t>(offset));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        error_ = n < 0 ? errno : EIO;
        return false;
      }
      bytes += n;
      size -= static_cast<std::size_t>(n);
      offset += static_cast<std::uint64_t>(n);
    }
    return true;
  }
  bool flush() {
    if (error_) return false;
    const bool ok = writeAt(buffer_.data(), buffer_.size(), bufferStart_);
    bufferStart_ += buffer_.size();
    buffer_.clear();
    return ok;
  }

  fs::path path_;
  int fd_ = -1;
  int error_ = 0;
  std::vector<char> buffer_;
  std::uint64_t bufferStart_ = 0;  // the file offset of buffer_[0]
  std::uint64_t position_ = 0;
  std::uint64_t end_ = 0;          // one past the last byte written
};

// OpenEXR's output through a CheckedFile: a failed write throws (OpenEXR stops), and stays failed
// in the CheckedFile even where OpenEXR catches it (its destructor).
class ExrStream : public Imf::OStream {
 public:
  ExrStream(CheckedFile& file, const std::string& name) : Imf::OStream(name.c_str()), file_(file) {}
  void write(const char c[], int n) override {
    if (n < 0 || !file_.write(c, static_cast<std::size_t>(n))) throw Iex::IoExc(errnoText(file_.error() ? file_.error() : EIO));
  }
  std::uint64_t tellp() override { return file_.tell(); }
  void seekp(std::uint64_t position) override { file_.seek(position); }

 private:
  CheckedFile& file_;
};

// OpenImageIO's PNG output through a CheckedFile.
class PngProxy : public OIIO::Filesystem::IOProxy {
 public:
  PngProxy(CheckedFile& file, const std::string& name) : IOProxy(name, Write), file_(file) {}
  const char* proxytype() const override { return "checkedfile"; }
  int64_t tell() override { return static_cast<int64_t>(file_.tell()); }
  bool seek(int64_t offset) override {
    if (offset < 0) return false;
    file_.seek(static_cast<std::uint64_t>(offset));
    return true;
  }
  size_t write(const void* buffer, size_t size) override { return file_.write(buffer, size) ? size : 0; }
  size_t pwrite(const void* buffer, size_t size, int64_t offset) override {
    const std::uint64_t here = file_.tell();
    file_.seek(static_cast<std::uint64_t>(offset));
    const bool ok = file_.write(buffer, size);
    file_.seek(here);
    return ok ? size : 0;
  }
  size_t size() const override { return static_cast<size_t>(file_.end()); }

 private:
  CheckedFile& file_;
};

// Extras first, then our fields, then the settings the format depends on, so that a clashing
// extra name can never change how the file is encoded.
void addPngMetadata(OIIO::ImageSpec& spec, const FrameInfo& info) {
  for (const auto& [name, value] : info.extra) spec.attribute(name, value);
  spec.attribute("handfactory:frame", info.frame);
  if (!info.script.empty()) spec.attribute("handfactory:script", info.script);
  if (!info.software.empty()) spec.attribute("Software", info.software);
  // Review PNGs: zlib level 3 instead of 6 writes a 1080p frame in about half the time for a few
  // percent more bytes; libpng's one "sub" filter instead of its adaptive choice among all five
  // halves that again for the same size on rendered frames (docs/benchmarks.md).
  spec.attribute("png:compressionLevel", 3);
  spec.attribute("png:filter", 0x10);  // PNG_FILTER_SUB
  // Our bytes are straight alpha already; without this OIIO's PNG writer would divide again.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  spec.attribute("oiio:ColorSpace", "sRGB");
}
// Scratch buffers reused from one frame to the next: a fresh buffer per frame (40 MB of halves at
// 1080p with the default AOVs) costs its zero fill and its page faults, a tenth of the EXR's
// writing (perf on `render --resolution 1920x1080`). Every value is overwritten before use, so the
// bytes written do not depend on what a buffer held before.
template <class T>
class ScratchPool {
 public:
  // A buffer of `size` elements, from the pool when it has one (the pool keeps at most two: a
  // frame's EXR and its PNG, or two frames written side by side).
  std::vector<T> take(std::size_t size) {
    std::vector<T> buffer;
    {
      std::lock_guard lock(mutex_);
      if (!free_.empty()) {
        buffer = std::move(free_.back());
        free_.pop_back();
      }
    }
    buffer.resize(size);
    return buffer;
  }
  void give(std::vector<T>&& buffer) {
    std::lock_guard lock(mutex_);
    if (free_.size() < 2) free_.push_back(std::move(buffer));
  }

 private:
  std::mutex mutex_;
  std::vector<std::vector<T>> free_;
};

// Hands a pool's buffer back when it goes out of scope.
template <class T>
struct Scratch {
  ScratchPool<T>& pool;
  std::vector<T> buffer;
  Scratch(ScratchPool<T>& from, std::size_t size) : pool(from), buffer(from.take(size)) {}
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch() { pool.give(std::move(buffer)); }
};

ScratchPool<Imath::half>& halfScratch() {
  static ScratchPool<Imath::half> pool;
  return pool;
}
ScratchPool<std::uint8_t>& pngScratch() {
  static ScratchPool<std::uint8_t> pool;
  return pool;
}

// A PNG ready for OpenImageIO: its 8-bit sRGB bytes and their spec.
struct EncodedPng {
  OIIO::ImageSpec spec;
  std::vector<std::uint8_t> bytes;
};

float clamp01(float value) {
  if (!(value > 0.0f)) return 0.0f;  // also catches NaN
  return std::min(value, 1.0f);
}

std::uint8_t toByte(float unitValue) { return static_cast<std::uint8_t>(std::lround(unitValue * 255.0f)); }

void encodePng(const render::Frame& frame, const fs::path& path, const FrameInfo& info, EncodedPng& out) {
  const bool opaque = info.opaquePng;
  const int red = frame.channelIndex("R"), green = frame.channelIndex("G"), blue = frame.channelIndex("B");
  const int coverage = frame.channelIndex("A");
  const int alpha = opaque ? -1 : coverage;
  const float plate[3] = {info.background.x, info.background.y, info.background.z};
  if (red < 0 || green < 0 || blue < 0)
    fail(path, "a PNG needs R, G and B channels and the frame lacks some; not writing");
  const int colour[3] = {red, green, blue};
  const int outChannels = alpha >= 0 ? 4 : 3;
  const detail::SrgbEncoder& srgb = detail::srgbEncoder();

  out.bytes = pngScratch().take(static_cast<std::size_t>(frame.width) * frame.height * outChannels);
  // Rows in parallel (within the caller's TBB thread limit): each writes its own bytes.
  tbb::parallel_for(tbb::blocked_range<int>(0, frame.height, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      std::uint8_t* dst = out.bytes.data() + static_cast<std::size_t>(y) * frame.width * outChannels;
      for (int x = 0; x < frame.width; ++x) {
        const float a = alpha >= 0 ? frame.at(x, y, alpha) : 1.0f;
        // PNG stores straight colour; leave A = 0 pixels alone, as OIIO's unpremult does.
        const bool unpremultiply = alpha >= 0 && a > 0.0f && a < 1.0f;
        // Opaque: the premultiplied colour over the plate (nothing to add where A = 1).
        const float uncovered = opaque && coverage >= 0 ? 1.0f - frame.at(x, y, coverage) : 0.0f;
        for (int k = 0; k < 3; ++k) {
          float value = frame.at(x, y, colour[k]);
          if (unpremultiply) value /= a;
          if (uncovered != 0.0f) value += uncovered * plate[k];
          *dst++ = srgb(value);
        }
        if (alpha >= 0) *dst++ = toByte(clamp01(a));
      }
    }
  });

  OIIO::ImageSpec& spec = out.spec;
  spec = OIIO::ImageSpec(frame.width, frame.height, outChannels, OIIO::TypeDesc::UINT8);
  spec.channelnames = alpha >= 0 ? std::vector<std::string>{"R", "G", "B", "A"}
                                 : std::vector<std::string>{"R", "G", "B"};
  spec.alpha_channel = alpha >= 0 ? 3 : -1;
}

// OpenEXR's worker pool compresses an EXR's line blocks in parallel. Its size follows
// setWriterThreads (the CLI's --threads), else one thread per core.
std::mutex gWriterThreadsMutex;
int gWriterThreads = -1;  // -1: not configured yet

int hardwareThreads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// With gWriterThreadsMutex held.
void applyWriterThreads(int threads) {
  gWriterThreads = threads;
  // One thread is the calling thread itself: OpenEXR's pool of 0 compresses in line.
  const int pool = threads == 1 ? 0 : threads;
  Imf::setGlobalThreadCount(pool);
  // OpenImageIO resizes OpenEXR's (process-wide) pool to its own "exr_threads" whenever it opens
  // an EXR (an ENVIRONMENT map, say), which would undo the above: tell it the same (-1: none).
  OIIO::attribute("exr_threads", pool == 0 ? -1 : pool);
}

// The writer's thread count, the pool sized to the default first if nobody has set it.
int configureWriterPool() {
  std::lock_guard lock(gWriterThreadsMutex);
  if (gWriterThreads < 0) applyWriterThreads(hardwareThreads());
  return gWriterThreads;
}

// The EXR, written with OpenEXR itself rather than through OpenImageIO: OpenEXR reads the frame's
// interleaved float channels in place (each a slice with the frame's stride; only the half
// channels, detail::isHalfChannel, are converted first, in parallel over rows) and compresses in
// parallel over its line blocks. Through OpenImageIO the same file took a single-threaded
// conversion of every channel into a second 108 MB buffer first (frame_bench: 180 ms of a 1080p
// frame with every AOV). The attributes are OpenEXR's standard ones (exr_header.h), so
// OpenImageIO's reader and every reader of OpenEXR's standard attributes sees them.
void writeExr(const render::Frame& frame, CheckedFile& file, const std::string& fileName, const FrameInfo& info) {
  configureWriterPool();
  Imf::Header header(frame.width, frame.height);
  header.compression() = Imf::ZIPS_COMPRESSION;
  // zlib's fastest level: a third less time than OpenEXR's default of 4 on these frames, a few
  // percent larger (the background and the flat AOVs compress either way).
  header.zipCompressionLevel() = 1;
  const std::size_t channels = frame.channelCount();
  const std::size_t width = static_cast<std::size_t>(frame.width);
  // OpenEXR writes a half channel only from half data: those are converted here; the float
  // channels are read from the frame in place.
  std::vector<std::size_t> halfChannels;
  for (std::size_t c = 0; c < channels; ++c)
    if (detail::isHalfChannel(frame.channelNames[c])) halfChannels.push_back(c);
  const std::size_t halfCount = halfChannels.size();
  Scratch<Imath::half> scratch(halfScratch(), width * static_cast<std::size_t>(frame.height) * halfCount);
  std::vector<Imath::half>& halves = scratch.buffer;
  tbb::parallel_for(tbb::blocked_range<int>(0, frame.height, 16), [&](const tbb::blocked_range<int>& rows) {
    const std::size_t first = static_cast<std::size_t>(rows.begin()) * width, last = static_cast<std::size_t>(rows.end()) * width;
    detail::toFiniteHalves(frame.pixels.data(), channels, halfChannels, first, last, halves.data() + first * halfCount);
  });
  Imf::FrameBuffer slices;
  const std::size_t xStride = channels * sizeof(float), yStride = xStride * width;
  const std::size_t halfXStride = halfCount * sizeof(Imath::half), halfYStride = halfXStride * width;
  for (std::size_t c = 0, h = 0; c < channels; ++c) {
    const std::string& name = frame.channelNames[c];
    // OpenEXR's slices are char*; it only reads from them when writing.
    if (h < halfCount && halfChannels[h] == c) {
      header.channels().insert(name, Imf::Channel(Imf::HALF));
      slices.insert(name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.data() + h), halfXStride, halfYStride));
      ++h;
    } else {
      header.channels().insert(name, Imf::Channel(Imf::FLOAT));
      char* base = const_cast<char*>(reinterpret_cast<const char*>(frame.pixels.data() + c));
      slices.insert(name, Imf::Slice(Imf::FLOAT, base, xStride, yStride));
    }
  }
  detail::addFrameAttributes(header, info);
  ExrStream stream(file, fileName);
  Imf::OutputFile out(stream, header);
  out.setFrameBuffer(slices);
  out.writePixels(frame.height);
}  // ~OutputFile writes the line offset table (failures there stay in `file`)

// A 4x4 float or double matrix attribute, looked up case-insensitively (OpenImageIO's OpenEXR
// reader may report "worldtocamera" under the file's own spelling, "worldToCamera").
std::optional<Mat44f> matrixAttribute(const OIIO::ImageSpec& spec, const char* name) {
  const OIIO::ParamValue* param = spec.find_attribute(name);
  if (!param || param->nvalues() != 1 || param->type().aggregate != OIIO::TypeDesc::MATRIX44 ||
      param->type().arraylen != 0)
    return std::nullopt;
  Mat44f matrix;
  float* out = matrix.getValue();
  if (param->type().basetype == OIIO::TypeDesc::FLOAT) {
    std::memcpy(out, param->data(), 16 * sizeof(float));
  } else if (param->type().basetype == OIIO::TypeDesc::DOUBLE) {
    const auto* in = static_cast<const double*>(param->data());
    for (int i = 0; i < 16; ++i) out[i] = static_cast<float>(in[i]);
  } else {
    return std::nullopt;
  }
  return matrix;
}

}  // namespace

std::optional<Format> formatFromName(std::string_view name) {
  if (!name.empty() && name.front() == '.') name.remove_prefix(1);
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (lower == "exr") return Format::Exr;
  if (lower == "png") return Format::Png;
  return std::nullopt;
}

std::optional<Format> formatFromPath(const fs::path& path) {
  const std::string extension = path.extension().string();
  if (extension.empty()) return std::nullopt;
  return formatFromName(extension);
}

void writeFrame(const render::Frame& frame, const fs::path& path, Format format, const FrameInfo& info) {
  if (path.filename().empty() || path.filename() == "." || path.filename() == "..")
    fail(path, "not a file name:");
  checkFrame(frame, path);
  checkMatrix(info.worldToCamera, "worldToCamera", path);
  checkMatrix(info.worldToScreen, "worldToScreen", path);
  checkMatrix(info.worldToNDC, "worldToNDC", path);

  EncodedPng encoded;  // an EXR goes straight to OpenEXR
  if (format == Format::Png) {
    encodePng(frame, path, info, encoded);
    addPngMetadata(encoded.spec, info);
  }

  if (const fs::path parent = path.parent_path(); !parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) fail(path, "cannot create the directory " + quoted(parent) + " (" + ec.message() + ") for");
  }

  const fs::path temporary = temporaryPathFor(path);
  TemporaryFile listed(temporary.c_str());  // before the file exists: a signal handler removes it
  TempFileGuard temp(temporary);
  CheckedFile file(temp.path());
  if (file.error()) fail(path, "cannot create a temporary file for", errnoText(file.error()));
  if (format == Format::Exr) {
    try {
      writeExr(frame, file, temp.path().string(), info);
    } catch (const std::exception& e) {
      // The OS's reason when it was a write that failed, else OpenEXR's.
      if (file.error()) fail(path, "cannot write", errnoText(file.error()));
      fail(path, "cannot write", e.what());
    }
  } else {
    // The plugin comes from the format, not the file name: the temporary's extension means nothing.
    auto output = OIIO::ImageOutput::create("png");
    if (!output) fail(path, "no OpenImageIO writer for", OIIO::geterror());
    PngProxy proxy(file, temp.path().string());
    if (!output->supports("ioproxy") || !output->set_ioproxy(&proxy)) fail(path, "OpenImageIO's PNG writer takes no IOProxy, cannot write");
    if (!output->open(temp.path().string(), encoded.spec))
      fail(path, "cannot open a temporary file for", file.error() ? errnoText(file.error()) : output->geterror());
    const bool written = output->write_image(OIIO::TypeDesc::UINT8, encoded.bytes.data());
    const std::string writeError = written ? std::string() : output->geterror();
    // close() flushes the last compressed block; its failure is as fatal as a failed write.
    const bool closed = output->close();
    if (file.error()) fail(path, "cannot write", errnoText(file.error()));
    if (!written) fail(path, "cannot write", writeError);
    if (!closed) fail(path, "cannot finish writing", output->geterror());
    pngScratch().give(std::move(encoded.bytes));
  }
  file.finish(path, format);  // flushed, on disk, the right size, a whole image, closed

  std::error_code ec;
  fs::rename(temp.path(), path, ec);
  if (ec) fail(path, "cannot move the finished image into place at", ec.message());
  temp.commit();
}

std::vector<std::uint8_t> reviewRgb8(const render::Frame& frame, Color3f background, const fs::path& what) {
  checkFrame(frame, what);
  FrameInfo info;
  info.opaquePng = true;
  info.background = background;
  EncodedPng encoded;
  encodePng(frame, what, info, encoded);
  return std::move(encoded.bytes);  // the caller keeps it: not handed back to the scratch pool
}

void setWriterThreads(int threads) {
  if (threads < 0) throw std::invalid_argument("setWriterThreads: negative thread count " + std::to_string(threads));
  std::lock_guard lock(gWriterThreadsMutex);
  applyWriterThreads(threads == 0 ? hardwareThreads() : threads);
}

void writeFrames(const render::Frame& frame, const std::vector<OutputFile>& files, const FrameInfo& info) {
  const int threads = configureWriterPool();
  // Every file is attempted, so one failure never leaves another file unwritten silently.
  std::vector<std::exception_ptr> errors(files.size());
  auto write = [&](std::size_t i) {
    try {
      writeFrame(frame, files[i].path, files[i].format, info);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  };
  if (files.size() < 2 || threads < 2) {
    for (std::size_t i = 0; i < files.size(); ++i) write(i);
  } else {
    // Side by side: the PNG's libpng deflate is single-threaded and would otherwise wait for the
    // EXR's compression.
    tbb::task_group group;
    for (std::size_t i = 0; i < files.size(); ++i) group.run([&write, i] { write(i); });
    group.wait();
  }
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
}

void requireRegularFile(const fs::path& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return;  // missing: the reader's own message says so
  if (!S_ISREG(info.st_mode))
    fail(path, S_ISDIR(info.st_mode) ? "not a regular file (a directory), not reading" : "not a regular file (a device, FIFO or socket), not reading");
}

render::Frame readFrame(const fs::path& path) {
  requireRegularFile(path);
  // Raw stored values: without this the PNG reader premultiplies colour by alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto input = OIIO::ImageInput::open(path.string(), &config);
  if (!input) fail(path, "cannot open", OIIO::geterror());

  const OIIO::ImageSpec& spec = input->spec();
  if (spec.deep) fail(path, "deep images are not supported:");
  if (spec.depth > 1) fail(path, "volume images are not supported:");
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) fail(path, "empty image in");

  render::Frame frame;
  frame.width = spec.width;
  frame.height = spec.height;
  frame.channelNames = spec.channelnames;
  frame.channelNames.resize(spec.nchannels);  // a reader may name fewer channels than it has
  try {
    frame.pixels.resize(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
  } catch (const std::bad_alloc&) {
    fail(path, "not enough memory for the " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                   " image in");
  } catch (const std::length_error&) {
    fail(path, "image too large in");
  }
  if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, frame.pixels.data()))
    fail(path, "cannot read", input->geterror());
  return frame;
}

FrameHeader readFrameHeader(const fs::path& path) {
  requireRegularFile(path);
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) fail(path, "cannot open", OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();

  FrameHeader header;
  header.width = spec.width;
  header.height = spec.height;
  header.format = input->format_name();
  for (int c = 0; c < spec.nchannels; ++c) {
    header.channelNames.push_back(c < static_cast<int>(spec.channelnames.size()) ? spec.channelnames[c] : std::string());
    header.channelTypes.emplace_back(spec.channelformat(c).c_str());
  }
  header.compression = spec.get_string_attribute("compression");
  header.worldToCamera = matrixAttribute(spec, "worldtocamera");
  header.worldToScreen = matrixAttribute(spec, "worldtoscreen");
  if (const OIIO::ParamValue* frame = spec.find_attribute("handfactory:frame", OIIO::TypeInt))
    header.frame = frame->get_int();
  header.script = spec.get_string_attribute("handfactory:script");
  return header;
}

}  // namespace hf::image

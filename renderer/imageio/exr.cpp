#include "imageio/exr.h"

#include "core/error.h"

#include <ImfChannelList.h>
#include <ImfChromaticitiesAttribute.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfRationalAttribute.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>
#include <half.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <ctime>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <istream>
#include <span>
#include <streambuf>
#include <map>
#include <set>
#include <stdexcept>

namespace orbitrace {
namespace {

// Header attributes the writer owns (single-part scanline files) or that describe file
// structure; users cannot set them and read_exr does not return them.
const std::set<std::string> kReservedAttributes = {
    "channels",   "compression", "dataWindow", "displayWindow", "lineOrder",
    "pixelAspectRatio", "screenWindowCenter", "screenWindowWidth", "tiles",
    "name",       "type",        "version",    "chunkCount"};

std::string describe_errno(int err) {
    if (err == ENOSPC || err == EDQUOT) return std::string("disk full (") + std::strerror(err) + ")";
    return std::strerror(err);
}

// glm storage is column-major, m[col][row]; Imath's x[row][col] is the transpose in maths, as
// explained in exr.h. Copying element [i][j] to [i][j] therefore converts in both directions.
Imath::M44f to_imath(const glm::mat4& m) {
    Imath::M44f r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) r.x[i][j] = m[i][j];
    return r;
}
template <typename T>
glm::mat4 to_glm(const Imath::Matrix44<T>& m) {
    glm::mat4 r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) r[i][j] = float(m.x[i][j]);
    return r;
}

Imf::Compression to_imf(ExrCompression c) {
    switch (c) {
    case ExrCompression::none: return Imf::NO_COMPRESSION;
    case ExrCompression::zip: return Imf::ZIP_COMPRESSION;
    case ExrCompression::piz: return Imf::PIZ_COMPRESSION;
    case ExrCompression::dwaa: return Imf::DWAA_COMPRESSION;
    }
    throw std::invalid_argument("write_exr: unknown compression");
}

std::string full_channel_name(const ExrLayer& layer, const std::string& channel) {
    return layer.name.empty() ? channel : layer.name + "." + channel;
}

void validate(const ExrImage& image) {
    auto fail = [](const std::string& what) { throw std::invalid_argument("write_exr: " + what); };
    if (image.width <= 0 || image.height <= 0)
        fail("image size must be positive, found " + std::to_string(image.width) + "x" +
             std::to_string(image.height));
    if (image.layers.empty()) fail("no layers");
    std::set<std::string> names;
    const size_t pixel_count = size_t(image.width) * size_t(image.height);
    for (const ExrLayer& layer : image.layers) {
        if (layer.channels.empty()) fail("layer '" + layer.name + "' has no channels");
        if (layer.pixels.size() != pixel_count * layer.channels.size())
            fail("layer '" + layer.name + "' has " + std::to_string(layer.pixels.size()) +
                 " values; expected " + std::to_string(pixel_count * layer.channels.size()));
        for (const std::string& c : layer.channels) {
            if (c.empty() || c.find('.') != std::string::npos)
                fail("bad channel name '" + c + "' in layer '" + layer.name + "'");
            if (!names.insert(full_channel_name(layer, c)).second)
                fail("duplicate channel '" + full_channel_name(layer, c) + "'");
        }
    }
    std::set<std::string> attribute_names;
    for (const auto& [name, value] : image.attributes) {
        if (name.empty() || kReservedAttributes.count(name))
            fail("attribute name '" + name + "' is empty or reserved by OpenEXR");
        if (!attribute_names.insert(name).second) fail("duplicate attribute '" + name + "'");
    }
}

void insert_attribute(Imf::Header& header, const std::string& name, const ExrAttributeValue& v) {
    std::visit(
        [&](const auto& x) {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, int>) header.insert(name, Imf::IntAttribute(x));
            else if constexpr (std::is_same_v<T, float>) header.insert(name, Imf::FloatAttribute(x));
            else if constexpr (std::is_same_v<T, double>) header.insert(name, Imf::DoubleAttribute(x));
            else if constexpr (std::is_same_v<T, std::string>) header.insert(name, Imf::StringAttribute(x));
            else if constexpr (std::is_same_v<T, glm::mat4>) header.insert(name, Imf::M44fAttribute(to_imath(x)));
            else if constexpr (std::is_same_v<T, glm::vec3>)
                header.insert(name, Imf::V3fAttribute(Imath::V3f(x.x, x.y, x.z)));
            else if constexpr (std::is_same_v<T, std::vector<float>>) header.insert(name, Imf::FloatVectorAttribute(x));
            else if constexpr (std::is_same_v<T, ExrRational>)
                header.insert(name, Imf::RationalAttribute(Imf::Rational(x.numerator, x.denominator)));
            else if constexpr (std::is_same_v<T, ExrChromaticities>)
                header.insert(name, Imf::ChromaticitiesAttribute(Imf::Chromaticities(
                                        Imath::V2f(x.red.x, x.red.y), Imath::V2f(x.green.x, x.green.y),
                                        Imath::V2f(x.blue.x, x.blue.y), Imath::V2f(x.white.x, x.white.y))));
        },
        v);
}

// An OStream over a file descriptor with a write buffer. The first failure is remembered:
// OpenEXR's OutputFile destructor writes the line offset table and swallows exceptions, so
// finish() re-raises it instead of letting a file with a broken table pass as written.
class FdOStream : public Imf::OStream {
public:
    FdOStream(int fd, const std::string& final_name)
        : Imf::OStream(final_name.c_str()), m_fd(fd), m_final_name(final_name) {}

    void write(const char c[], int n) override {
        check();
        m_buffer.insert(m_buffer.end(), c, c + n);
        if (m_buffer.size() >= kFlushBytes) flush();
    }
    uint64_t tellp() override { return m_file_pos + m_buffer.size(); }
    void seekp(uint64_t pos) override {
        flush();
        if (::lseek(m_fd, off_t(pos), SEEK_SET) < 0) fail(errno);
        m_file_pos = pos;
    }
    void finish() {
        flush();
        if (::fsync(m_fd) != 0) fail(errno);
    }
    const std::string& error() const { return m_error; }

private:
    static constexpr size_t kFlushBytes = 1 << 20;

    void check() const {
        if (!m_error.empty()) throw std::runtime_error(m_error);
    }
    [[noreturn]] void fail(int err) {
        if (m_error.empty()) m_error = "writing " + m_final_name + ": " + describe_errno(err);
        throw std::runtime_error(m_error);
    }
    void flush() {
        check();
        size_t done = 0;
        while (done < m_buffer.size()) {
            const ssize_t n = ::write(m_fd, m_buffer.data() + done, m_buffer.size() - done);
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) fail(errno);
            if (n == 0) fail(ENOSPC);
            done += size_t(n);
        }
        m_file_pos += m_buffer.size();
        m_buffer.clear();
    }

    int m_fd;
    std::string m_final_name;
    std::vector<char> m_buffer;
    uint64_t m_file_pos = 0;  // file offset of m_buffer[0]
    std::string m_error;
};

// The temp file's descriptor and name; closes and unlinks it unless committed by rename.
// Temporary files are named ".<frame file>.tmp-<host>-<pid>-<n>" and hold an exclusive flock(2)
// while they are written; see remove_abandoned_temp_files for how a dead writer's file is told
// from a live one's.
std::string temp_host_name() {
    static const std::string host = [] {
        char buf[256] = {};
        if (::gethostname(buf, sizeof buf - 1) != 0 || !buf[0]) return std::string("host");
        std::string h;
        for (const char* c = buf; *c && h.size() < 64; ++c)
            h += std::isalnum(static_cast<unsigned char>(*c)) || *c == '.' || *c == '_' ? *c : '_';
        return h;
    }();
    return host;
}

class TempOutput {
public:
    TempOutput(const std::filesystem::path& file) : m_final(file) {
        static std::atomic<unsigned> counter{0};
        const std::filesystem::path folder =
            file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
        std::error_code ec;
        if (!std::filesystem::is_directory(folder, ec))
            throw input_error(folder.string(), "cannot write output: the folder does not exist");
        if (std::filesystem::is_directory(file, ec))
            throw input_error(file.string(), "cannot write output: a folder has this name");
        // Hidden, and unique per process and call, so concurrent writers never share one.
        std::string temp_name = ".";  // appended piecewise: GCC 12 warns falsely on "." + s
        temp_name += file.filename().string();
        temp_name += ".tmp-" + temp_host_name() + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
        m_temp = folder / temp_name;
        m_fd = ::open(m_temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (m_fd < 0) {
            const int err = errno;
            if (err == ENOSPC || err == EDQUOT)
                throw std::runtime_error("writing " + file.string() + ": " + describe_errno(err));
            throw input_error(folder.string(), "cannot write to the output folder",
                              "a writable folder", std::strerror(err));
        }
        // Held until the file is renamed or removed: a live writer's file is never taken for an
        // abandoned one, across PID namespaces and (where the file system forwards locks, as
        // NFS does) hosts. A file system without locks still has the age rule.
        ::flock(m_fd, LOCK_EX | LOCK_NB);
    }
    ~TempOutput() {
        if (m_fd >= 0) ::close(m_fd);
        if (!m_committed) ::unlink(m_temp.c_str());
    }
    TempOutput(const TempOutput&) = delete;
    TempOutput& operator=(const TempOutput&) = delete;

    int fd() const { return m_fd; }
    // The data is already synced (FdOStream::finish). Renamed while the lock is still held, so
    // no one can take the temporary name for an abandoned file between close and rename.
    void commit() {
        if (::rename(m_temp.c_str(), m_final.c_str()) != 0)
            throw std::runtime_error("writing " + m_final.string() + ": cannot rename " +
                                     m_temp.filename().string() + ": " + std::strerror(errno));
        m_committed = true;
        const int fd = m_fd;
        m_fd = -1;
        if (::close(fd) != 0)
            throw std::runtime_error("writing " + m_final.string() + ": " + describe_errno(errno));
        // Make the rename itself durable; a failure here loses nothing already visible.
        const std::filesystem::path folder =
            m_final.parent_path().empty() ? std::filesystem::path(".") : m_final.parent_path();
        const int dir_fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (dir_fd >= 0) {
            ::fsync(dir_fd);
            ::close(dir_fd);
        }
    }

private:
    std::filesystem::path m_final;
    std::filesystem::path m_temp;
    int m_fd = -1;
    bool m_committed = false;
};

int channel_rank(const std::string& c) {
    static const char* const kOrder[] = {"R", "G", "B", "A"};
    for (int i = 0; i < 4; ++i)
        if (c == kOrder[i]) return i;
    return 4;
}

// OpenEXR sizes its buffers from the header before it reads anything else: a string attribute
// claiming 2 GB is a 2 GB zero-filled std::string, a data window of 65536^2 one-pixel tiles a 32 GB
// offset table, each refused only when the bytes run out. An 8 KB file then costs seconds and
// gigabytes (the EXR fuzzer found it), and --resume reads whatever file is at a frame's path. So
// the headers are walked here first, with nothing allocated from what they claim: every
// attribute must fit in the file, and the offset table (8 bytes a chunk) too.
class HeaderWalk {
public:
    // `in` holds the whole file, `size` bytes.
    HeaderWalk(std::istream& in, int64_t size, const std::string& where) : m_in(in), m_where(where), m_size(size) {}

    void check() {
        uint8_t magic[4];
        read(magic, 4);
        if (!(magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01))
            throw input_error(m_where, "cannot read OpenEXR file: not an OpenEXR file (no magic number)");
        const uint32_t version = u32();
        const size_t max_name = (version & 0x400) ? 255 : 31;  // "long names" flag
        const bool multipart = version & 0x1000, single_tiled = version & 0x200;
        int64_t chunks = 0;
        for (int part = 0;; ++part) {
            Part p;
            p.tiled = single_tiled;
            for (;;) {
                const std::string name = text(max_name, "attribute name");
                if (name.empty()) break;  // the end of this header
                const std::string type = text(max_name, "type of attribute '" + name + "'");
                const int32_t size = int32_t(u32());
                const int64_t left = m_size - int64_t(m_in.tellg());
                if (size < 0 || size > left)
                    throw input_error(m_where, "cannot read OpenEXR file: attribute '" + name + "' claims " + std::to_string(size) +
                                                   " bytes, the file has " + std::to_string(left) + " after it");
                p.note(name, type, size, *this);
            }
            if (p.empty) break;  // a multi-part file's list of headers ends with an empty one
            chunks += p.chunk_count(m_where);
            if (!multipart) break;
        }
        if (chunks > m_size / 8)
            throw input_error(m_where, "cannot read OpenEXR file: its headers claim " + std::to_string(chunks) +
                                           " chunks, more than the file's " + std::to_string(m_size) + " bytes can index");
    }

private:
    struct Part {
        bool empty = true, tiled = false;
        int64_t width = 0, height = 0, tile_x = 0, tile_y = 0, chunk_attr = -1;
        int compression = 0;
        void note(const std::string& name, const std::string& type, int32_t size, HeaderWalk& walk) {
            empty = false;
            if (name == "dataWindow" && type == "box2i" && size == 16) {
                const int64_t x0 = int32_t(walk.u32()), y0 = int32_t(walk.u32()), x1 = int32_t(walk.u32()), y1 = int32_t(walk.u32());
                width = x1 - x0 + 1;
                height = y1 - y0 + 1;
            } else if (name == "compression" && type == "compression" && size == 1) {
                compression = walk.byte();
            } else if (name == "tiles" && type == "tiledesc" && size == 9) {
                tile_x = walk.u32();
                tile_y = walk.u32();
                walk.byte();
            } else if (name == "chunkCount" && type == "int" && size == 4) {
                chunk_attr = int32_t(walk.u32());
            } else if (name == "type" && type == "string") {
                const std::string t = walk.text(size_t(size), "type", size);
                tiled = t == "tiledimage" || t == "deeptile";
            } else {
                walk.skip(size);
            }
        }
        // The chunks of this part, at least: tiles of level 0 only (mip and rip levels add fewer).
        int64_t chunk_count(const std::string& where) const {
            if (width < 1 || height < 1 || width > 65536 || height > 65536)
                throw input_error(where, "data window out of range", "1 to 65536 pixels a side",
                                  std::to_string(width) + " x " + std::to_string(height));
            if (chunk_attr >= 0) return chunk_attr;
            if (tiled) {
                if (tile_x < 1 || tile_y < 1) throw input_error(where, "cannot read OpenEXR file: tile size out of range");
                return ((width + tile_x - 1) / tile_x) * ((height + tile_y - 1) / tile_y);
            }
            static const int kLines[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};  // per compression, OpenEXR's table
            const int lines = compression >= 0 && compression < 10 ? kLines[compression] : 1;
            return (height + lines - 1) / lines;
        }
    };

    void read(void* to, size_t n) {
        if (!m_in.read(static_cast<char*>(to), std::streamsize(n)))
            throw input_error(m_where, "cannot read OpenEXR file: the header ends early");
    }
    void skip(int64_t n) {
        m_in.seekg(n, std::ios::cur);
        if (!m_in) throw input_error(m_where, "cannot read OpenEXR file: the header ends early");
    }
    uint8_t byte() {
        uint8_t b;
        read(&b, 1);
        return b;
    }
    uint32_t u32() {
        uint8_t b[4];
        read(b, 4);
        return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
    }
    // A NUL-terminated string of at most `max` characters (or, with `exact`, a value of that many bytes).
    std::string text(size_t max, const std::string& what, int32_t exact = -1) {
        std::string s;
        if (exact >= 0) {
            s.resize(size_t(exact));  // exact <= the bytes left in the file: checked by the caller
            read(s.data(), s.size());
            return s;
        }
        for (char c; (c = char(byte())) != 0;) {
            if (s.size() == max) throw input_error(m_where, "cannot read OpenEXR file: " + what + " longer than " + std::to_string(max) + " characters");
            s.push_back(c);
        }
        return s;
    }

    std::istream& m_in;
    std::string m_where;
    int64_t m_size = 0;
};

// An istream over bytes in memory, without a copy (std::spanstream is C++23).
class MemoryBuffer : public std::streambuf {
public:
    explicit MemoryBuffer(std::span<const uint8_t> bytes) {
        char* p = const_cast<char*>(reinterpret_cast<const char*>(bytes.data()));  // read only: no put area
        setg(p, p, p + bytes.size());
    }

protected:
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
        const off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::end ? egptr() - eback() : gptr() - eback();
        const off_type to = base + off;
        if (to < 0 || to > egptr() - eback()) return pos_type(off_type(-1));
        setg(eback(), eback() + to, egptr());
        return pos_type(to);
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override { return seekoff(off_type(pos), std::ios_base::beg, which); }
};

}  // namespace

std::vector<std::filesystem::path> remove_abandoned_temp_files(const std::filesystem::path& file,
                                                               double min_age_seconds) {
    namespace fs = std::filesystem;
    const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
    std::string prefix = ".";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "." + s
    prefix += file.filename().string();
    prefix += ".tmp-";
    std::vector<fs::path> removed;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind(prefix, 0) != 0) continue;
        // "<host>-<pid>-<n>" (hosts may contain '-': the last two fields are the numbers), or
        // "<pid>-<n>" as orbitrace 0.1 wrote them.
        const std::string tail = name.substr(prefix.size());
        const size_t last = tail.rfind('-');
        const size_t before = last == std::string::npos || last == 0 ? std::string::npos : tail.rfind('-', last - 1);
        const std::string host = before == std::string::npos ? temp_host_name() : tail.substr(0, before);
        const std::string pid_text = before == std::string::npos ? tail.substr(0, last) : tail.substr(before + 1, last - before - 1);
        const long pid = std::strtol(pid_text.c_str(), nullptr, 10);
        const int fd = ::open(e.path().c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
        if (fd < 0) continue;
        struct stat st {};
        bool abandoned = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && ::flock(fd, LOCK_EX | LOCK_NB) == 0;
        if (abandoned) {
            // Nobody holds its lock. A writer of this host whose process is gone is certainly
            // dead; any other writer's file must also be old (locks may not cross hosts).
            const bool local_and_dead = host == temp_host_name() && pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH;
            const double age = double(::time(nullptr)) - double(st.st_mtime);
            abandoned = local_and_dead || age >= min_age_seconds;
        }
        if (abandoned && ::unlink(e.path().c_str()) == 0) removed.push_back(e.path());
        ::close(fd);
    }
    return removed;
}

const ExrLayer* ExrImage::find_layer(const std::string& name) const {
    for (const ExrLayer& l : layers)
        if (l.name == name) return &l;
    return nullptr;
}

const ExrAttributeValue* ExrImage::find_attribute(const std::string& name) const {
    for (const auto& [n, v] : attributes)
        if (n == name) return &v;
    return nullptr;
}

void write_exr(const std::filesystem::path& file, const ExrImage& image, ExrPixelType type,
               ExrCompression compression) {
    validate(image);
    Imf::Header header(image.width, image.height);
    header.compression() = to_imf(compression);
    // OutputFile wants slices of the file's pixel type (only InputFile converts), so half
    // layers are converted up front; values beyond 65504 become infinity.
    std::vector<std::vector<Imath::half>> halves(image.layers.size());
    auto is_half = [&](const ExrLayer& layer) { return type == ExrPixelType::half && !layer.always_float; };
    for (size_t l = 0; l < image.layers.size(); ++l)
        if (is_half(image.layers[l])) halves[l].assign(image.layers[l].pixels.begin(), image.layers[l].pixels.end());
    Imf::FrameBuffer frame;
    for (size_t l = 0; l < image.layers.size(); ++l) {
        const ExrLayer& layer = image.layers[l];
        const size_t n = layer.channels.size();
        const Imf::PixelType file_type = is_half(layer) ? Imf::HALF : Imf::FLOAT;
        const size_t value_size = is_half(layer) ? sizeof(Imath::half) : sizeof(float);
        // OpenEXR only reads through the slice pointers while writing.
        char* base = is_half(layer)
                         ? reinterpret_cast<char*>(halves[l].data())
                         : reinterpret_cast<char*>(const_cast<float*>(layer.pixels.data()));
        for (size_t c = 0; c < n; ++c) {
            const std::string name = full_channel_name(layer, layer.channels[c]);
            header.channels().insert(name, Imf::Channel(file_type));
            frame.insert(name, Imf::Slice(file_type, base + c * value_size, n * value_size,
                                          n * value_size * size_t(image.width)));
        }
    }
    for (const auto& [name, value] : image.attributes) insert_attribute(header, name, value);

    TempOutput temp(file);
    FdOStream stream(temp.fd(), file.string());
    try {
        {
            Imf::OutputFile out(stream, header);
            out.setFrameBuffer(frame);
            out.writePixels(image.height);
        }  // the destructor writes the line offset table
        stream.finish();
    } catch (const std::exception& e) {
        throw std::runtime_error(!stream.error().empty() ? stream.error()
                                                         : "writing " + file.string() + ": " + e.what());
    }
    temp.commit();
}

void check_exr_headers(std::span<const uint8_t> bytes, const std::string& where) {
    MemoryBuffer buffer(bytes);
    std::istream in(&buffer);
    HeaderWalk(in, int64_t(bytes.size()), where).check();
}

ExrImage read_exr(const std::filesystem::path& file, int64_t max_values) {
    const std::string where = file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(where, std::filesystem::exists(file, ec) ? "not a regular file"
                                                                  : "EXR file does not exist");
    {
        std::ifstream in(file, std::ios::binary);
        const int64_t size = int64_t(std::filesystem::file_size(file, ec));
        if (ec || !in) throw input_error(where, "cannot read OpenEXR file: cannot be opened");
        HeaderWalk(in, size, where).check();
    }
    try {
        Imf::InputFile in(file.c_str());
        const Imf::Header& header = in.header();
        const Imath::Box2i dw = header.dataWindow();
        ExrImage image;
        const int64_t w = int64_t(dw.max.x) - int64_t(dw.min.x) + 1, h = int64_t(dw.max.y) - int64_t(dw.min.y) + 1;
        if (w < 1 || h < 1 || w > 65536 || h > 65536)
            throw input_error(where, "data window out of range", "1 to 65536 pixels a side",
                              std::to_string(w) + " x " + std::to_string(h));
        int64_t channel_count = 0;
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it) ++channel_count;
        if (w * h * channel_count > max_values)
            throw input_error(where, "image too large to read", "at most " + std::to_string(max_values) + " channel values",
                              std::to_string(w) + " x " + std::to_string(h) + " x " + std::to_string(channel_count) + " channels");
        image.width = int(w);
        image.height = int(h);

        // Layer name -> its channels; std::map sorts layers by name, putting "" first.
        std::map<std::string, std::vector<std::string>> grouped;
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
            const std::string name = it.name();
            if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
                throw input_error(where, "subsampled channel '" + name + "' is not supported");
            const size_t dot = name.rfind('.');
            if (dot == std::string::npos) grouped[""].push_back(name);
            else grouped[name.substr(0, dot)].push_back(name.substr(dot + 1));
        }
        const size_t pixel_count = size_t(image.width) * size_t(image.height);
        image.layers.reserve(grouped.size());
        for (auto& [layer_name, channels] : grouped) {
            std::stable_sort(channels.begin(), channels.end(), [](const auto& a, const auto& b) {
                return channel_rank(a) < channel_rank(b);
            });
            image.layers.push_back({layer_name, channels, std::vector<float>(pixel_count * channels.size())});
        }
        Imf::FrameBuffer frame;
        for (ExrLayer& layer : image.layers) {
            const size_t n = layer.channels.size();
            for (size_t c = 0; c < n; ++c)
                frame.insert(full_channel_name(layer, layer.channels[c]),
                             Imf::Slice::Make(Imf::FLOAT, layer.pixels.data() + c, dw,
                                              n * sizeof(float), n * sizeof(float) * image.width));
        }
        in.setFrameBuffer(frame);
        in.readPixels(dw.min.y, dw.max.y);

        for (auto it = header.begin(); it != header.end(); ++it) {
            const std::string name = it.name();
            if (kReservedAttributes.count(name)) continue;
            const Imf::Attribute& a = it.attribute();
            if (auto* i = dynamic_cast<const Imf::IntAttribute*>(&a)) image.attributes.emplace_back(name, i->value());
            else if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a)) image.attributes.emplace_back(name, f->value());
            else if (auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&a)) image.attributes.emplace_back(name, d->value());
            else if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&a)) image.attributes.emplace_back(name, s->value());
            else if (auto* m = dynamic_cast<const Imf::M44fAttribute*>(&a)) image.attributes.emplace_back(name, to_glm(m->value()));
            else if (auto* md = dynamic_cast<const Imf::M44dAttribute*>(&a)) image.attributes.emplace_back(name, to_glm(md->value()));
            else if (auto* v = dynamic_cast<const Imf::V3fAttribute*>(&a))
                image.attributes.emplace_back(name, glm::vec3(v->value().x, v->value().y, v->value().z));
            else if (auto* vd = dynamic_cast<const Imf::V3dAttribute*>(&a))
                image.attributes.emplace_back(name, glm::vec3(glm::dvec3(vd->value().x, vd->value().y, vd->value().z)));
            else if (auto* fv = dynamic_cast<const Imf::FloatVectorAttribute*>(&a)) image.attributes.emplace_back(name, fv->value());
            else if (auto* r = dynamic_cast<const Imf::RationalAttribute*>(&a))
                image.attributes.emplace_back(name, ExrRational{r->value().n, r->value().d});
            else if (auto* c = dynamic_cast<const Imf::ChromaticitiesAttribute*>(&a)) {
                const Imf::Chromaticities& ch = c->value();
                image.attributes.emplace_back(name, ExrChromaticities{{ch.red.x, ch.red.y}, {ch.green.x, ch.green.y},
                                                                      {ch.blue.x, ch.blue.y}, {ch.white.x, ch.white.y}});
            }
        }
        return image;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw input_error(where, std::string("cannot read OpenEXR file: ") + e.what());
    }
}

ExrCompression parse_exr_compression(const std::string& name) {
    for (ExrCompression c : {ExrCompression::none, ExrCompression::zip, ExrCompression::piz,
                             ExrCompression::dwaa})
        if (name == to_string(c)) return c;
    throw input_error("EXR compression", "unknown compression", "none, zip, piz or dwaa",
                      "'" + name + "'");
}

const char* to_string(ExrCompression compression) {
    switch (compression) {
    case ExrCompression::none: return "none";
    case ExrCompression::zip: return "zip";
    case ExrCompression::piz: return "piz";
    case ExrCompression::dwaa: return "dwaa";
    }
    return "?";
}

}  // namespace orbitrace

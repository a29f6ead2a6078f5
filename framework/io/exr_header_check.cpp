#include "io/exr_header_check.h"

#include <cstring>
#include <string>

#include "core/error.h"

namespace nm {
namespace {

constexpr std::uint8_t kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
constexpr std::uint32_t kTiledFlag = 0x200, kLongNamesFlag = 0x400, kMultiPartFlag = 0x1000;
// The most scanlines OpenEXR stores per chunk (DWAB): every scanline image has at least
// ceil(height / 256) entries of 8 bytes in its offset table.
constexpr std::int64_t kMaxLinesPerChunk = 256;

class HeaderReader {
public:
    HeaderReader(std::span<const std::uint8_t> bytes, std::uint64_t fileSize, const std::filesystem::path& path)
        : bytes_(bytes), fileSize_(fileSize), path_(path) {}

    std::size_t offset() const { return at_; }
    bool atEnd() const { return at_ >= bytes_.size(); }

    std::uint8_t peek() const {
        if (atEnd()) endsEarly("a header terminator");
        return bytes_[at_];
    }
    void skip(std::size_t n) { at_ += n; }

    std::uint32_t u32(const char* what) {
        if (at_ > bytes_.size() || bytes_.size() - at_ < 4) endsEarly(what);
        std::uint32_t v = 0;
        for (int i = 3; i >= 0; --i) v = (v << 8) | bytes_[at_ + i];
        at_ += 4;
        return v;
    }

    // A NUL-terminated name of at most maxLength characters.
    std::string name(std::size_t maxLength, const char* what) {
        const std::size_t start = at_;
        while (at_ < bytes_.size() && bytes_[at_] != 0) {
            if (at_ - start >= maxLength)
                failAtOffset(path_, start, std::string("the OpenEXR ") + what + " is longer than " +
                                               std::to_string(maxLength) + " characters");
            ++at_;
        }
        if (atEnd()) endsEarly(std::string("the end of the ") + what);
        ++at_;
        return std::string(reinterpret_cast<const char*>(bytes_.data() + start), at_ - start - 1);
    }

    // The bytes of the next `size` bytes, or an empty span when they lie past what was read.
    std::span<const std::uint8_t> next(std::size_t size) const {
        if (at_ > bytes_.size() || bytes_.size() - at_ < size) return {};
        return bytes_.subspan(at_, size);
    }
    std::uint64_t bytesLeftInFile() const { return fileSize_ - at_; }

private:
    // Past the prefix that was read but inside the file, the header is too large to check.
    [[noreturn]] void endsEarly(const std::string& what) const {
        if (at_ < fileSize_)
            failAtOffset(path_, at_, "the OpenEXR header is larger than the " + std::to_string(bytes_.size()) +
                                         " bytes nmkit checks (" + what + " was expected there)");
        failAtOffset(path_, at_, "the OpenEXR header ends early (" + what + " was expected)");
    }

    std::span<const std::uint8_t> bytes_;
    std::uint64_t fileSize_;
    const std::filesystem::path& path_;
    std::size_t at_ = 0;
};

std::int32_t i32At(std::span<const std::uint8_t> b, std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | b[at + i];
    return static_cast<std::int32_t>(v);
}

struct PartSummary {
    bool hasDataWindow = false;
    std::int64_t width = 0, height = 0;
    std::size_t dataWindowOffset = 0;
};

void checkDataWindow(const PartSummary& s, const std::filesystem::path& path, std::uint64_t maxValues, int maxSide) {
    if (s.width <= 0 || s.height <= 0 || s.width > maxSide || s.height > maxSide ||
        static_cast<std::uint64_t>(s.width) * static_cast<std::uint64_t>(s.height) > maxValues)
        failAtOffset(path, s.dataWindowOffset,
                     "the OpenEXR data window is " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                         "; 1 to " + std::to_string(maxValues) + " pixels and at most " + std::to_string(maxSide) +
                         " a side were expected");
}

}  // namespace

bool looksLikeExr(std::span<const std::uint8_t> bytes) {
    return bytes.size() >= 4 && std::memcmp(bytes.data(), kMagic, 4) == 0;
}

void checkExrHeader(std::span<const std::uint8_t> prefix, std::uint64_t fileSize, const std::filesystem::path& path,
                    std::uint64_t maxValues, int maxSide) {
    HeaderReader in(prefix, fileSize, path);
    in.skip(4);
    const std::uint32_t version = in.u32("the version field");
    const std::size_t nameLimit = (version & kLongNamesFlag) ? 255 : 31;
    const bool multiPart = (version & kMultiPartFlag) != 0;
    std::int64_t minimumChunks = 0;
    for (int part = 0;; ++part) {
        if (multiPart && part > 0 && in.peek() == 0) {
            in.skip(1);  // the empty header that ends a multi-part file's headers
            break;
        }
        PartSummary summary;
        while (in.peek() != 0) {
            const std::string attribute = in.name(nameLimit, "attribute name");
            const std::string type = in.name(nameLimit, "attribute type name");
            const std::size_t sizeAt = in.offset();
            const std::int64_t size = static_cast<std::int32_t>(in.u32("an attribute size"));
            const std::uint64_t left = in.bytesLeftInFile();
            if (size < 0 || static_cast<std::uint64_t>(size) > left)
                failAtOffset(path, sizeAt,
                             "OpenEXR attribute '" + attribute + "' claims " + std::to_string(size) +
                                 " bytes, but " + std::to_string(left) + " bytes are left in the file");
            const auto box = in.next(16);
            if (attribute == "dataWindow" && type == "box2i" && size == 16 && !box.empty()) {
                const std::int64_t xMin = i32At(box, 0), yMin = i32At(box, 4), xMax = i32At(box, 8),
                                   yMax = i32At(box, 12);
                summary = {true, xMax - xMin + 1, yMax - yMin + 1, sizeAt};
                checkDataWindow(summary, path, maxValues, maxSide);
            }
            in.skip(static_cast<std::size_t>(size));
        }
        in.skip(1);  // the header's terminating NUL
        if (!summary.hasDataWindow) fail(path, "an OpenEXR header has no dataWindow attribute (box2i) where one was expected");
        const bool tiled = multiPart || (version & kTiledFlag) != 0;  // parts may be tiled: count one chunk
        minimumChunks += tiled ? 1 : (summary.height + kMaxLinesPerChunk - 1) / kMaxLinesPerChunk;
        if (!multiPart) break;
    }
    const std::uint64_t left = in.bytesLeftInFile();
    if (static_cast<std::uint64_t>(minimumChunks) * 8 > left)
        failAtOffset(path, in.offset(),
                     "the OpenEXR file ends before its chunk offset table (" + std::to_string(minimumChunks * 8) +
                         " bytes or more were expected, " + std::to_string(left) + " are left)");
}

}  // namespace nm

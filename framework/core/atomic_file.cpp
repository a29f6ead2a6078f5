#include "core/atomic_file.h"

#include <atomic>
#include <fmt/format.h>
#include <system_error>
#include <unistd.h>

#include "core/error.h"

namespace nm {

void writeAtomically(const std::filesystem::path& target,
                     const std::function<void(const std::filesystem::path&)>& write) {
    static std::atomic<unsigned> counter{0};
    std::filesystem::path tmp = target;
    tmp.replace_filename(fmt::format(".{}.{}-{}.tmp{}", target.stem().string(), ::getpid(), counter++,
                                     target.extension().string()));
    try {
        write(tmp);
        std::error_code ec;
        std::filesystem::rename(tmp, target, ec);
        if (ec) fail(target, "cannot move the finished file into place: " + ec.message());
    } catch (...) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw;
    }
}

}  // namespace nm

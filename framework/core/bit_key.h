#pragma once
// Hash-map keys made of the exact bits of N floats: welding by bit identity (NMF corners, frame
// groups, smooth-normal groups) must not merge values that merely compare equal.
#include <array>
#include <cstdint>
#include <cstring>

namespace nm {

template <std::size_t N>
struct BitKey {
    std::array<std::uint32_t, N> bits{};

    // Appends the bits of `count` floats at `offset`.
    void set(std::size_t offset, const float* values, std::size_t count) {
        std::memcpy(bits.data() + offset, values, count * sizeof(float));
    }
    bool operator==(const BitKey&) const = default;
};

struct BitKeyHash {
    template <std::size_t N>
    std::size_t operator()(const BitKey<N>& k) const {
        std::uint64_t h = 1469598103934665603ull;  // FNV-1a over 32-bit words
        for (std::uint32_t b : k.bits) h = (h ^ b) * 1099511628211ull;
        return static_cast<std::size_t>(h ^ (h >> 29));
    }
};

}  // namespace nm

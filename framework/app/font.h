#pragma once
// The overlay's bitmap font: 5x7 glyphs drawn for this project (ASCII 32..95 plus '|'; lower case
// shows as upper case). Pure data and lookups, no GL, so it can be tested.
#include <string_view>

#include "io/image.h"

namespace nm::app {

struct BitmapFont {
    static constexpr int kGlyphWidth = 5;
    static constexpr int kGlyphHeight = 7;
    static constexpr int kAdvance = 6;      // pixels from one character to the next
    static constexpr int kLineHeight = 10;  // pixels from one line to the next

    // The glyph drawn for c ('?' for characters the font lacks).
    static char glyphFor(char c);
    static bool has(char c);
    // Whether pixel (x, y) of c's glyph is set; y = 0 is the top row.
    static bool pixel(char c, int x, int y);

    // Every glyph side by side in one row of kAdvance-wide cells (1 channel, 1 = ink), cell i
    // holding the i-th character of atlasCharacters().
    static Image atlas();
    static std::string_view atlasCharacters();
    // Cell of c's glyph in atlas().
    static int atlasIndex(char c);

    // Size in pixels of a block of text (lines separated by '\n') at scale 1.
    static int textWidth(std::string_view text);
    static int textHeight(std::string_view text);
};

}  // namespace nm::app

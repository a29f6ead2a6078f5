// framework/app: the bitmap font, key names, overlay line sets, the viewer offscreen (scripted keys,
// split screen, map view, equality with the renderer) and in a window under Xvfb (xdotool keys,
// screenshots against `nmkit render`, quitting). Every demo runs headless and in a window in
// tests/demo_smoke.sh, one ctest entry per demo.
#include <regex>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "app/font.h"
#include "app/overlay.h"
#include "app/viewer.h"
#include "core/error.h"
#include "gl/context.h"
#include "io/image.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "support/image_compare.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

using nm::app::BitmapFont;

constexpr int kWidth = 160, kHeight = 120;

using nm::test::readText;

nm::Image rgbOf(const nm::Image& rgba) {
    nm::Image rgb(rgba.width, rgba.height, 3);
    for (std::size_t i = 0; i < rgb.pixels.size() / 3; ++i)
        for (int c = 0; c < 3; ++c) rgb.pixels[i * 3 + c] = rgba.pixels[i * 4 + c];
    return rgb;
}

// Made once: the procedural map takes a while.
const nm::app::SceneData& defaultScene() {
    static const nm::app::SceneData scene = nm::app::SceneData::from(nm::render::defaultScene());
    return scene;
}

// Offscreen at the test size, one sample, no overlay, the last frame written to `screenshot`.
nm::app::ViewerOptions headless(const std::filesystem::path& screenshot) {
    nm::app::ViewerOptions o;
    o.width = kWidth;
    o.height = kHeight;
    o.samples = 1;
    o.offscreen = true;
    o.noOverlay = true;
    o.screenshot = screenshot.string();
    return o;
}

// The viewer on the default scene, offscreen, after `keys`; returns its last frame.
nm::Image viewOffscreen(const std::string& keys, nm::app::ViewerOptions o = {},
                        const nm::app::SceneData* scene = nullptr) {
    const auto shot = nm::test::scratchDir() / "view.png";
    o.width = kWidth;
    o.height = kHeight;
    o.samples = 1;
    o.offscreen = true;
    o.keys = keys;
    o.screenshot = shot.string();
    nm::app::Viewer viewer(scene ? *scene : defaultScene(), o);
    EXPECT_EQ(viewer.run(), 0);
    return nm::readImage(shot);
}

// What `nmkit render --effect NAME --samples 1` draws for the default scene.
nm::Image renderOffscreen(const std::string& effect, bool tight) {
    const nm::app::SceneData& scene = defaultScene();
    auto context = nm::gl::createOffscreenContext(kWidth, kHeight, 1);
    nm::render::Renderer renderer(*context);
    renderer.setMesh(scene.mesh);
    renderer.setTexture("normal-map", scene.maps.at("normal-map"));
    renderer.setEffect(effect);
    const float aspect = float(kWidth) / kHeight;
    const auto camera = tight ? nm::render::Camera::fit(scene.mesh, aspect, scene.yawDeg, scene.pitchDeg)
                              : nm::render::Camera::framing(scene.mesh, aspect, scene.yawDeg, scene.pitchDeg);
    return rgbOf(renderer.renderImage(camera, nm::render::Lighting{}));
}

int differingPixels(const nm::Image& a, const nm::Image& b, int x0 = 0, int x1 = -1) {
    if (x1 < 0) x1 = a.width;
    int n = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 3; ++c)
                if (std::abs(a.at(x, y)[c] - b.at(x, y)[c]) > 0.5f / 255.0f) {
                    ++n;
                    break;
                }
    return n;
}

// Fraction of pixels that differ from the default background (i.e. show the mesh or the overlay).
double coverage(const nm::Image& image) {
    const glm::vec3 background = nm::render::Lighting{}.background;
    int covered = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            for (int c = 0; c < 3; ++c)
                if (std::abs(image.at(x, y)[c] - background[c]) > 2.0f / 255.0f) {
                    ++covered;
                    break;
                }
    return static_cast<double>(covered) / (image.width * image.height);
}

}  // namespace

TEST(BitmapFont, EveryGlyphIsFiveBySevenInkOnlyInside) {
    for (char c : BitmapFont::atlasCharacters()) {
        int ink = 0;
        for (int y = 0; y < BitmapFont::kGlyphHeight; ++y)
            for (int x = 0; x < BitmapFont::kGlyphWidth; ++x) ink += BitmapFont::pixel(c, x, y);
        if (c == ' ') EXPECT_EQ(ink, 0);
        else EXPECT_GT(ink, 1) << "glyph '" << c << "'";
        EXPECT_FALSE(BitmapFont::pixel(c, BitmapFont::kGlyphWidth, 0));
        EXPECT_FALSE(BitmapFont::pixel(c, 0, BitmapFont::kGlyphHeight));
    }
}

TEST(BitmapFont, GlyphsAreDistinctAndLowerCaseShowsAsUpperCase) {
    std::set<std::string> bitmaps;
    for (char c : BitmapFont::atlasCharacters()) {
        std::string bits;
        for (int y = 0; y < BitmapFont::kGlyphHeight; ++y)
            for (int x = 0; x < BitmapFont::kGlyphWidth; ++x) bits += BitmapFont::pixel(c, x, y) ? '#' : '.';
        EXPECT_TRUE(bitmaps.insert(bits).second) << "glyph '" << c << "' repeats another";
    }
    EXPECT_EQ(BitmapFont::glyphFor('q'), 'Q');
    EXPECT_EQ(BitmapFont::glyphFor('~'), '?');
    // 'A': a closed top, a bar across the middle, open bottom corners.
    EXPECT_FALSE(BitmapFont::pixel('A', 0, 0));
    EXPECT_TRUE(BitmapFont::pixel('A', 2, 0));
    for (int x = 0; x < 5; ++x) EXPECT_TRUE(BitmapFont::pixel('A', x, 3));
    EXPECT_TRUE(BitmapFont::pixel('A', 0, 6));
    EXPECT_FALSE(BitmapFont::pixel('A', 2, 6));
}

TEST(BitmapFont, AtlasHoldsEachGlyphInItsCell) {
    const nm::Image atlas = BitmapFont::atlas();
    const auto chars = BitmapFont::atlasCharacters();
    ASSERT_EQ(atlas.width, static_cast<int>(chars.size()) * BitmapFont::kAdvance);
    ASSERT_EQ(atlas.height, BitmapFont::kGlyphHeight);
    for (char c : chars)
        for (int y = 0; y < BitmapFont::kGlyphHeight; ++y)
            for (int x = 0; x < BitmapFont::kAdvance; ++x)
                EXPECT_EQ(*atlas.at(BitmapFont::atlasIndex(c) * BitmapFont::kAdvance + x, y) > 0.5f,
                          BitmapFont::pixel(c, x, y));
}

TEST(BitmapFont, TextMetrics) {
    EXPECT_EQ(BitmapFont::textWidth(""), 0);
    EXPECT_EQ(BitmapFont::textWidth("AB"), 11);
    EXPECT_EQ(BitmapFont::textWidth("A\nBCD"), 17);
    EXPECT_EQ(BitmapFont::textHeight("A"), 7);
    EXPECT_EQ(BitmapFont::textHeight("A\nB"), 17);
}

TEST(ViewerKeys, NamesRoundTripAndUnknownNamesAreRejected) {
    for (const std::string name : {"a", "1", "q", "Esc", "F1", "left", "right", "up", "down"})
        EXPECT_EQ(nm::app::keyName(nm::app::keyCode(name)), name);
    EXPECT_EQ(nm::app::keyCode("A"), 'A');
    EXPECT_EQ(nm::app::keyCode("escape"), nm::gl::Window::KeyEscape);
    EXPECT_THROW(nm::app::keyCode("ctrl"), nm::Error);
    EXPECT_THROW(nm::app::keyCode(""), nm::Error);
}

TEST(ViewerKeys, EachNumberKeyNamesAnEffectOrNothing) {
    const auto& slots = nm::app::effectSlots();
    ASSERT_EQ(slots.size(), 9u);
    for (std::size_t i = 0; i < slots.size(); ++i) EXPECT_EQ(slots[i].key, static_cast<int>('1' + i));
    EXPECT_EQ(slots[0].effect, "gouraud");
    EXPECT_EQ(slots[1].effect, "object-space");
}

TEST(ViewerMaps, RoleComesFromTheArgumentOrDefaultsToNormalMap) {
    auto [role, path] = nm::app::parseMapArgument("occlusion=maps/ao.png");
    EXPECT_EQ(role, "occlusion");
    EXPECT_EQ(path, "maps/ao.png");
    auto [role2, path2] = nm::app::parseMapArgument("bunny.png");
    EXPECT_EQ(role2, "normal-map");
    EXPECT_EQ(path2, "bunny.png");
    EXPECT_EQ(nm::app::parseMapArgument("out/Bunny_Occlusion.png").first, "occlusion-map");
    EXPECT_EQ(nm::app::parseMapArgument("car_ao.tga").first, "occlusion-map");
    EXPECT_EQ(nm::app::parseMapArgument("bunny_bent.png").first, "bent-normal-map");
    EXPECT_EQ(nm::app::parseMapArgument("bricks-detail.png").first, "detail-map");
    EXPECT_EQ(nm::app::parseMapArgument("bunny-tangent.png").first, "tangent-normal-map");
    EXPECT_EQ(nm::app::parseMapArgument("CarNormalsWS.tga").first, "normal-map");
    // A '=' after something that is no role name belongs to the path.
    EXPECT_EQ(nm::app::parseMapArgument("./x=y.png").second, "./x=y.png");
}

TEST(OverlayLines, WireframeHasEachEdgeOnceAndVectorsHaveTheirLength) {
    nm::Mesh quad;
    quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    quad.normals = {{0, 0, 2}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
    quad.indices = {0, 1, 2, 0, 2, 3};
    EXPECT_EQ(nm::app::wireframeLines(quad).size(), 10u);  // 4 sides + 1 diagonal
    const auto normals = nm::app::vertexVectorLines(quad, nm::app::VertexVector::Normal, 0.5f);
    ASSERT_EQ(normals.size(), 8u);
    EXPECT_FLOAT_EQ(normals[1].z, 0.5f);  // normalised, then scaled
    EXPECT_TRUE(nm::app::vertexVectorLines(quad, nm::app::VertexVector::Tangent, 0.5f).empty());
}

TEST(ViewerOffscreen, TightFrameWithoutOverlayEqualsTheRenderer) {
    nm::app::ViewerOptions o;
    o.tight = true;
    o.noOverlay = true;
    for (const std::string effect : {"gouraud", "object-space"}) {
        o.effect = effect;
        const auto d = nm::test::compareImages(viewOffscreen("", o), renderOffscreen(effect, true), {0, 0.0, 0.0});
        EXPECT_TRUE(d.sameShape);
        EXPECT_EQ(d.maxChannelDiff, 0) << effect << ": " << d.summary();
    }
}

TEST(ViewerOffscreen, EffectKeysChangeTheImageAndUnavailableOnesDoNot) {
    nm::app::ViewerOptions o;
    o.noOverlay = true;
    const nm::Image objectSpace = viewOffscreen("", o);
    const nm::Image gouraud = viewOffscreen("1", o);
    EXPECT_GT(differingPixels(objectSpace, gouraud), kWidth * kHeight / 10);
    EXPECT_EQ(differingPixels(gouraud, renderOffscreen("gouraud", false)), 0);
    EXPECT_EQ(differingPixels(viewOffscreen("1 2", o), objectSpace), 0);
    // With only the object-space map the tangent-space keys say why not and change nothing.
    nm::app::SceneData objectOnly = defaultScene();
    std::erase_if(objectOnly.maps, [](const auto& m) { return m.first != "normal-map"; });
    const nm::Image objectOnlyImage = viewOffscreen("", o, &objectOnly);
    for (const std::string key : {"3", "4", "5", "6", "7", "9"})
        EXPECT_EQ(differingPixels(viewOffscreen(key, o, &objectOnly), objectOnlyImage), 0) << "key " << key;
}

TEST(ViewerOffscreen, SplitScreenIsGouraudLeftAndNormalMappedRight) {
    nm::app::ViewerOptions o;
    o.noOverlay = true;
    const nm::Image split = viewOffscreen("s", o);
    const nm::Image gouraud = renderOffscreen("gouraud", false), objectSpace = renderOffscreen("object-space", false);
    const int half = kWidth / 2;
    // The divider covers columns half-1 and half.
    EXPECT_EQ(differingPixels(split, gouraud, 0, half - 1), 0);
    EXPECT_EQ(differingPixels(split, objectSpace, half + 1, kWidth), 0);
    EXPECT_GT(differingPixels(split, objectSpace, 0, half - 1), kWidth * kHeight / 20);
}

TEST(ViewerOffscreen, OverlayWireframeNormalsHelpAndMapViewEachChangeTheImage) {
    nm::app::ViewerOptions o;
    o.noOverlay = true;
    const nm::Image plain = viewOffscreen("", o);
    const int frame = kWidth * kHeight, ring = static_cast<int>(std::lround(coverage(plain) * frame)), background = frame - ring;
    // Where the viewer's start camera puts the front-facing vertices, and how long the front-facing
    // triangles' edges are on screen (a line covers about its longer axis in pixels).
    const nm::app::SceneData& scene = defaultScene();
    const float aspect = float(kWidth) / kHeight;
    const auto camera = nm::render::Camera::framing(scene.mesh, aspect, scene.yawDeg, scene.pitchDeg);
    const glm::mat4 viewProjection = camera.projection(aspect) * camera.view();
    const glm::vec3 eye(glm::inverse(camera.view())[3]);
    auto pixelOf = [&](const glm::vec3& p) {
        const glm::vec4 c = viewProjection * glm::vec4(p, 1.0f);
        return glm::vec2((c.x / c.w * 0.5f + 0.5f) * kWidth, (0.5f - c.y / c.w * 0.5f) * kHeight);
    };
    std::set<std::pair<int, int>> frontVertexPixels;
    for (std::size_t v = 0; v < scene.mesh.vertexCount(); ++v)
        if (glm::dot(scene.mesh.normals[v], eye - scene.mesh.positions[v]) > 0) {
            const glm::vec2 q = pixelOf(scene.mesh.positions[v]);
            frontVertexPixels.insert({static_cast<int>(q.x), static_cast<int>(q.y)});
        }
    const int frontVertices = static_cast<int>(frontVertexPixels.size());
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    double edgePixels = 0;
    for (std::size_t t = 0; t < scene.mesh.triangleCount(); ++t) {
        const std::uint32_t* i = &scene.mesh.indices[3 * t];
        const glm::vec2 a = pixelOf(scene.mesh.positions[i[0]]), b = pixelOf(scene.mesh.positions[i[1]]),
                        c = pixelOf(scene.mesh.positions[i[2]]);
        if ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y) >= 0) continue;  // y runs down: front faces turn negative
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t p = std::min(i[k], i[(k + 1) % 3]), q = std::max(i[k], i[(k + 1) % 3]);
            if (!edges.insert({p, q}).second) continue;
            const glm::vec2 d = pixelOf(scene.mesh.positions[p]) - pixelOf(scene.mesh.positions[q]);
            edgePixels += std::max(std::abs(d.x), std::abs(d.y));
        }
    }
    // The overlay's panel darkens (by 55%) a rectangle at least its five lines of text tall and as
    // wide as its "triangles: N" line.
    const std::string triangles = fmt::format("triangles: {}", scene.mesh.triangleCount());
    const int panel = (BitmapFont::textHeight("e\nt\nf\nm\nh") + 8) * (BitmapFont::textWidth(triangles) + 8);
    const nm::Image& map = scene.maps.at("normal-map");
    const int mapRectangle = kWidth * (kWidth * map.height / map.width);  // fitted to the width
    struct Expected {
        const char* keys;
        int atLeast, atMost;
        const char* why;
    };
    const Expected expected[] = {
        {"o", panel, frame, "the overlay's panel"},
        // Depth-tested lines: the far side of the tube hides some edges, and lines meet (measured 0.55).
        {"w", static_cast<int>(edgePixels / 3), frame, "a line along each front-facing edge"},
        {"n", frontVertices, frame, "a normal from each front-facing vertex"},
        {"t", 2 * frontVertices, frame, "a tangent and a bitangent from each front-facing vertex"},
        {"h", frame, frame, "the help panel, larger than the frame, darkens all of it"},
        {"f1", frame, frame, "the help panel, larger than the frame, darkens all of it"},
        {"b", background, background, "a new background: exactly its pixels"},
        {"a", mapRectangle - mapRectangle / 50, frame, "the map over the frame (a few texels may match what was there)"},
        {"left", 3 * ring / 4, ring, "the light moves: the ring's lit pixels, nothing else"},
    };
    for (const Expected& e : expected) {
        const int changed = differingPixels(viewOffscreen(e.keys, o), plain);
        EXPECT_GE(changed, e.atLeast) << "keys " << e.keys << ": " << e.why;
        EXPECT_LE(changed, e.atMost) << "keys " << e.keys << ": " << e.why;
    }
    // Toggling twice gives the original back.
    EXPECT_EQ(differingPixels(viewOffscreen("w w", o), plain), 0);
    EXPECT_EQ(differingPixels(viewOffscreen("left right", o), plain), 0);
}

TEST(ViewerOffscreen, MapViewShowsTheMapFittedInTheFrame) {
    nm::app::ViewerOptions o;
    o.noOverlay = true;
    const nm::Image shown = viewOffscreen("a", o);
    const nm::Image& map = defaultScene().maps.at("normal-map");  // 1024x512: fills the width
    const int mapHeight = kWidth * map.height / map.width, top = (kHeight - mapHeight) / 2;
    const glm::vec3 background = nm::render::Lighting{}.background;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(shown.at(kWidth / 2, top - 3)[c], background[c], 1.0f / 255) << "above the map";
    // Mean colour of each cell of an 8x4 grid, on screen and in the map (the map's cells are
    // minified through mipmaps, so means agree where single pixels need not); upside down would fail.
    auto cellMean = [](const nm::Image& image, int x0, int y0, int w, int h, int cx, int cy, int c) {
        double sum = 0;
        for (int y = y0 + cy * h / 4; y < y0 + (cy + 1) * h / 4; ++y)
            for (int x = x0 + cx * w / 8; x < x0 + (cx + 1) * w / 8; ++x) sum += image.at(x, y)[c];
        return sum / ((w / 8) * (h / 4));
    };
    for (int cy = 0; cy < 4; ++cy)
        for (int cx = 0; cx < 8; ++cx)
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(cellMean(shown, 0, top, kWidth, mapHeight, cx, cy, c),
                            cellMean(map, 0, 0, map.width, map.height, cx, cy, c), 0.03)
                    << "cell " << cx << "," << cy << " channel " << c;
}

TEST(ViewerOffscreen, UnknownStartEffectAndMissingMapsFail) {
    nm::app::ViewerOptions o;
    o.offscreen = true;
    o.effect = "phong";
    EXPECT_THROW(nm::app::Viewer(nm::app::SceneData::from(nm::render::defaultScene()), o), nm::Error);
    nm::app::SceneData bare = nm::app::SceneData::from(nm::render::defaultScene());
    bare.maps.clear();
    o.effect = "object-space";
    try {
        nm::app::Viewer viewer(bare, o);
        ADD_FAILURE() << "object-space without its map was accepted";
    } catch (const nm::Error& e) {
        EXPECT_NE(std::string(e.what()).find("normal-map"), std::string::npos) << e.what();
    }
}

TEST(ViewerOffscreen, DroppedMeshesAndMapsAreLoadedAndBadFilesOnlyReported) {
    NMKIT_REQUIRE_SHARED("ati/CarLow.nmf");
    const auto dir = nm::test::scratchDir();
    nm::app::ViewerOptions o = headless(dir / "car.png");
    nm::app::Viewer viewer(defaultScene(), o);
    viewer.load({(dir / "missing.obj").string(), nm::test::sharedData("ati/CarLow.nmf").string(),
                 nm::test::sharedData("ati/CarNormalsWS.tga").string()});
    ASSERT_EQ(viewer.run(), 0);
    // The car with its own object-space map, framed anew: the offscreen renderer's image of it.
    nm::app::SceneData car = nm::app::loadScene(nm::test::sharedData("ati/CarLow.nmf").string(),
                                                {nm::test::sharedData("ati/CarNormalsWS.tga").string()});
    auto context = nm::gl::createOffscreenContext(kWidth, kHeight, 1);
    nm::render::Renderer renderer(*context);
    renderer.setMesh(car.mesh);
    renderer.setTexture("normal-map", car.maps.at("normal-map"));
    renderer.setEffect("object-space");
    const auto camera = nm::render::Camera::framing(car.mesh, float(kWidth) / kHeight, 50.0f, 20.0f);
    const auto d = nm::test::compareImages(nm::readImage(dir / "car.png"), rgbOf(renderer.renderImage(camera, {})),
                                           {0, 0.0, 0.0});
    EXPECT_EQ(d.maxChannelDiff, 0) << d.summary();
}

// Under Xvfb: the window, xdotool keys and the 'p' screenshots.
namespace {

struct Session {
    int status;
    std::string log;
    std::filesystem::path dir;
};

// Runs tests/viewer_session.sh in a fresh folder (where 'p' writes nmkit-view-NNN.png).
Session runSession(const std::string& title, const std::string& keys, const std::string& command) {
    Session s;
    s.dir = nm::test::scratchDir();
    const auto log = s.dir / "log.txt";
    const auto run = nm::test::runCommand(
        fmt::format("cd '{}' && timeout 240 xvfb-run -a -s '-screen 0 640x480x24' bash '{}/viewer_session.sh' '{}' '{}' "
                    "'{}' {}",
                    s.dir.string(), NMKIT_TESTS_DIR, log.string(), title, keys, command),
        s.dir);
    s.status = run.status;
    s.log = readText(log) + run.output();
    return s;
}

std::string viewCommand(const std::string& args) {
    return fmt::format("'{}/nmkit' view --size {}x{} --samples 1 {}", NMKIT_BIN_DIR, kWidth, kHeight, args);
}

}  // namespace

TEST(ViewerWindow, StartsPrintsItsFirstFrameAndQuitsWithZeroOnQAndEsc) {
    NMKIT_REQUIRE_XVFB();
    for (const std::string quit : {"q", "Escape"}) {
        const Session s = runSession("nmkit view", quit, viewCommand(""));
        EXPECT_EQ(s.status, 0) << s.log;
        EXPECT_NE(s.log.find("first frame after"), std::string::npos) << s.log;
        EXPECT_NE(s.log.find(quit == "q" ? "key q: quit" : "key Esc: quit"), std::string::npos) << s.log;
    }
}

TEST(ViewerWindow, EachEffectKeyChangesTheImageOrSaysWhyNot) {
    NMKIT_REQUIRE_XVFB();
    // Start on gouraud so every working effect key changes something.
    const Session s = runSession("nmkit view", "p 2 p 3 p 4 p 5 p 6 p 7 p 8 p 9 p 1 p q",
                                 viewCommand("--no-overlay --effect gouraud"));
    ASSERT_EQ(s.status, 0) << s.log;
    const std::regex answer("^key ([0-9]): (.*)$");
    std::istringstream lines(s.log);
    int shot = 1;
    std::string switchedKeys, stayedKeys;
    nm::Image previous = nm::readImage(s.dir / "nmkit-view-001.png");
    for (std::string line; std::getline(lines, line);) {
        std::smatch m;
        if (!std::regex_match(line, m, answer)) continue;
        const nm::Image next = nm::readImage(s.dir / fmt::format("nmkit-view-{:03}.png", ++shot));
        const bool switched = m[2].str().find("staying with") == std::string::npos;
        if (switched) {
            EXPECT_EQ(m[2].str().rfind("effect ", 0), 0u) << line;
            EXPECT_GT(differingPixels(next, previous), kWidth * kHeight / 20) << line;
            switchedKeys += m[1].str();
        } else {
            EXPECT_EQ(differingPixels(next, previous), 0) << line;
            stayedKeys += m[1].str();
        }
        previous = next;
    }
    EXPECT_EQ(shot, 10) << s.log;
    // The default scene has every map, so each bound key switches; only 9 has no effect.
    EXPECT_EQ(switchedKeys, "23456781") << s.log;
    EXPECT_EQ(stayedKeys, "9") << s.log;
}

TEST(ViewerWindow, ScreenshotOfEachModeMatchesTheOffscreenRender) {
    NMKIT_REQUIRE_XVFB();
    // --screenshot in a window writes the first frame (the default object-space effect), 'p' the later ones.
    const Session s = runSession("nmkit view", "1 p 2 p q", viewCommand("--no-overlay --tight --screenshot first.png"));
    ASSERT_EQ(s.status, 0) << s.log;
    // GLX and OSMesa are both llvmpipe and were measured bit-identical: allow one level of rounding.
    const std::vector<std::pair<std::string, std::string>> shots{
        {"nmkit-view-001.png", "gouraud"}, {"nmkit-view-002.png", "object-space"}, {"first.png", "object-space"}};
    for (const auto& [mine, effect] : shots) {
        const auto theirs = s.dir / (effect + ".png");
        if (!std::filesystem::exists(theirs)) {
            const auto render = nm::test::runNmkit(fmt::format("render --effect {} --size {}x{} --samples 1 -o {}", effect,
                                                               kWidth, kHeight, nm::test::quote(theirs)),
                                                   s.dir);
            ASSERT_EQ(render.status, 0) << render.output();
        }
        ASSERT_TRUE(std::filesystem::exists(s.dir / mine)) << mine << "\n" << s.log;
        const auto d = nm::test::compareImages(nm::readImage(s.dir / mine), nm::readImage(theirs), {1, 0.0, 0.01});
        EXPECT_TRUE(d.sameShape) << mine;
        EXPECT_LE(d.maxChannelDiff, 1) << mine << " against " << effect << ": " << d.summary();
    }
}

TEST(ViewerWindow, ResizingTheWindowResizesTheFrame) {
    NMKIT_REQUIRE_XVFB();
    const Session s = runSession("nmkit view", "p resize:200x100 p q", viewCommand(""));
    ASSERT_EQ(s.status, 0) << s.log;
    EXPECT_NE(s.log.find("resize: 200x100"), std::string::npos) << s.log;
    const nm::Image before = nm::readImage(s.dir / "nmkit-view-001.png"), after = nm::readImage(s.dir / "nmkit-view-002.png");
    EXPECT_EQ(before.width, kWidth);
    EXPECT_EQ(after.width, 200);
    EXPECT_EQ(after.height, 100);
    // The mesh is still in view, not stretched off the frame.
    EXPECT_GT(coverage(after), 0.1);
}

TEST(ViewerWindow, MouseOrbitsPansAndZoomsAndResetRestoresTheView) {
    NMKIT_REQUIRE_XVFB();
    const Session s = runSession("nmkit view",
                                 "p drag:1:40,0 p drag:2:0,20 p drag:3:0,-30 p wheel:down p r p q",
                                 viewCommand("--no-overlay"));
    ASSERT_EQ(s.status, 0) << s.log;
    for (const char* line : {"drag: orbit to yaw", "drag: pan to target", "drag: zoom to distance", "wheel: zoom to distance",
                             "key r: view reset"})
        EXPECT_NE(s.log.find(line), std::string::npos) << line << "\n" << s.log;
    std::vector<nm::Image> shots;
    for (int i = 1; i <= 6; ++i) shots.push_back(nm::readImage(s.dir / fmt::format("nmkit-view-{:03}.png", i)));
    for (int i = 1; i <= 4; ++i) EXPECT_GT(differingPixels(shots[i], shots[i - 1]), 100) << "step " << i;
    EXPECT_EQ(differingPixels(shots[5], shots[0]), 0);  // r: back to the first view
}

TEST(ViewerWindow, LoadPromptLoadsATypedMeshKeepsTheSceneOnABadPathAndCancelsOnEsc) {
    NMKIT_REQUIRE_XVFB();
    const std::string bunny = nm::test::sharedData("models/bunny-low-4800.obj").string();
    if (!std::filesystem::exists(bunny)) GTEST_SKIP() << "no shared data";
    // A bad path (its last character typed by mistake and erased), a good one, then text full of
    // action keys (p screenshot, t tangents, w wireframe, q quit) that Esc throws away.
    const Session s = runSession(
        "nmkit view",
        fmt::format("p l type:/no/such/mesh.objx key:BackSpace Return p l type:{} Return p l type:ptwq key:Escape p q", bunny),
        viewCommand("--no-overlay"));
    ASSERT_EQ(s.status, 0) << s.log;
    for (const std::string& line : {std::string("key l: load: type a mesh"), std::string("key Backspace: load: /no/such/mesh.obj\n"),
                                   std::string("key Enter: load failed: /no/such/mesh.obj: "),
                                   fmt::format("key Enter: load: mesh {} loaded (4800 triangles)", bunny),
                                   std::string("key Esc: load cancelled")})
        EXPECT_NE(s.log.find(line), std::string::npos) << line << "\n" << s.log;
    EXPECT_EQ(s.log.find("objx:"), std::string::npos) << s.log;
    EXPECT_EQ(s.log.find("key q: quit"), s.log.rfind("key q: quit")) << "q typed into the prompt quit:\n" << s.log;
    std::vector<nm::Image> shots;
    for (int i = 1; i <= 4; ++i) shots.push_back(nm::readImage(s.dir / fmt::format("nmkit-view-{:03}.png", i)));
    EXPECT_FALSE(std::filesystem::exists(s.dir / "nmkit-view-005.png")) << "p typed into the prompt took a screenshot";
    EXPECT_EQ(differingPixels(shots[1], shots[0]), 0);                     // the bad path kept the scene
    EXPECT_GT(differingPixels(shots[2], shots[1]), kWidth * kHeight / 20);  // the bunny replaced it
    EXPECT_EQ(differingPixels(shots[3], shots[2]), 0);                     // typed t, w did nothing
}

// The load prompt without a window: what the char callback and the keys would do.
TEST(ViewerOffscreen, LoadPromptTypesTextLoadsOnEnterAndKeepsTheSceneOnErrors) {
    const std::string bunny = nm::test::sharedData("models/bunny-low-4800.obj").string();
    if (!std::filesystem::exists(bunny)) GTEST_SKIP() << "no shared data";
    const auto shot = nm::test::scratchDir() / "prompt.png";
    nm::app::ViewerOptions o = headless(shot);
    auto type = [](nm::app::Viewer& v, const std::string& text) {
        for (unsigned char c : text) v.handleChar(c);
    };
    testing::internal::CaptureStdout();
    {
        nm::app::Viewer viewer(defaultScene(), o);
        viewer.handleChar('x');  // no prompt open: ignored
        viewer.handleKey('L');
        type(viewer, "/no/such/file.png");
        viewer.handleKey('Q');  // text while the prompt is open, not quit
        viewer.handleKey(nm::gl::Window::KeyEnter);
        viewer.handleKey('L');
        type(viewer, bunny + "zz");
        viewer.handleKey(nm::gl::Window::KeyBackspace);
        viewer.handleKey(nm::gl::Window::KeyBackspace);
        viewer.handleKey(nm::gl::Window::KeyEnter);
        viewer.handleKey('L');
        viewer.handleKey(nm::gl::Window::KeyEnter);  // nothing typed
        viewer.handleKey('L');
        viewer.handleKey(nm::gl::Window::KeyEscape);  // cancels, does not quit
        EXPECT_EQ(viewer.run(), 0);
    }
    const std::string out = testing::internal::GetCapturedStdout();
    for (const std::string& line :
         {std::string("key Enter: load failed: /no/such/file.png: "), fmt::format("key Backspace: load: {}z\n", bunny),
          fmt::format("key Enter: load: mesh {} loaded (4800 triangles)", bunny),
          std::string("key Enter: load failed: no path typed"), std::string("key Esc: load cancelled")})
        EXPECT_NE(out.find(line), std::string::npos) << line << "\n" << out;
    EXPECT_EQ(out.find("quit"), std::string::npos) << out;
    EXPECT_NE(out.find("first frame"), std::string::npos) << out;
    // The frame shows the bunny, not the default scene.
    nm::app::ViewerOptions plain;
    plain.noOverlay = true;
    const nm::Image loaded = nm::readImage(shot);
    EXPECT_GT(differingPixels(loaded, viewOffscreen("", plain)), kWidth * kHeight / 20);
    // A loaded mesh keeps the scene's maps and environment, as a dropped one does.
    nm::app::SceneData bunnyScene = nm::app::loadScene(bunny, {});
    bunnyScene.maps = defaultScene().maps;
    bunnyScene.environment = defaultScene().environment;
    EXPECT_EQ(differingPixels(loaded, viewOffscreen("", plain, &bunnyScene)), 0);
}

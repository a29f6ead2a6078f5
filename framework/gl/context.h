#pragma once
// A GL context the renderer draws into, without knowing whether it is an offscreen OSMesa buffer
// or a GLFW window. No GL headers here: the function table is only forward-declared.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"

namespace nm::gl {

struct Functions;

class Context {
public:
    virtual ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    virtual void makeCurrent() = 0;
    // Size of the default framebuffer in pixels.
    virtual int width() const = 0;
    virtual int height() const = 0;
    // Shows the finished frame (window) or resolves and waits for it (offscreen).
    virtual void present() = 0;
    // Binds the framebuffer drawing goes to (the renderer calls it before each frame).
    virtual void bindDrawTarget() = 0;

    // The entry points of this context (valid while it is current).
    const Functions& gl() const { return *functions_; }
    // e.g. "4.5 (Core Profile) Mesa 22.3.6, llvmpipe (LLVM 15.0.6, 256 bits)"
    std::string description() const;

    // The default framebuffer's colour as RGBA floats in [0,1], row 0 = top row (after present()
    // for an offscreen context; before it for a window, whose back buffer a swap invalidates).
    Image readback() const;

protected:
    Context();
    // Loads the table and checks the version (>= 3.3 core); call with the context current.
    void initFunctions(void* (*getProcAddress)(const char*), const std::string& contextName);

private:
    std::unique_ptr<Functions> functions_;
};

// OSMesa (llvmpipe) core-profile context rendering into its own RGBA buffer with a 24-bit depth
// buffer. With samples > 1 drawing goes to a multisampled framebuffer object that present()
// resolves into that buffer (so call present() before readback()). Needs no display. Throws
// nm::Error when no context >= 3.3 can be made.
std::unique_ptr<Context> createOffscreenContext(int width, int height, int samples = 1);

// A GLFW window with a core-profile context. Input arrives through callbacks during pollEvents().
class Window : public Context {
public:
    struct Callbacks {
        std::function<void(int key)> onKey;                       // GLFW key code (ASCII for letters/digits)
        // A typed character (Unicode code point, after the keyboard layout), for text entry; it
        // follows the onKey of the same key press.
        std::function<void(unsigned codepoint)> onChar;
        std::function<void(double dx, double dy)> onDrag;         // pointer motion with the left button held
        // Pointer motion with any button held (MouseLeft/Middle/Right); called besides onDrag.
        std::function<void(int button, double dx, double dy)> onButtonDrag;
        std::function<void(int button, bool pressed)> onButton;  // a mouse button went down or up
        std::function<void(double offset)> onScroll;              // wheel
        std::function<void(int width, int height)> onResize;      // framebuffer size in pixels
        std::function<void(const std::vector<std::string>& paths)> onDrop;  // files dropped on the window
    };
    // GLFW's codes, so callers need no GLFW header.
    static constexpr int KeyEscape = 256;  // GLFW_KEY_ESCAPE
    static constexpr int KeyEnter = 257, KeyBackspace = 259, KeyKeypadEnter = 335;
    static constexpr int KeyRight = 262, KeyLeft = 263, KeyDown = 264, KeyUp = 265;
    static constexpr int KeyF1 = 290;
    static constexpr int MouseLeft = 0, MouseRight = 1, MouseMiddle = 2;

    virtual void setCallbacks(Callbacks callbacks) = 0;
    virtual void pollEvents() = 0;
    // Sleeps until an event arrives or `timeoutSeconds` pass, then handles events.
    virtual void waitEvents(double timeoutSeconds) = 0;
    virtual bool shouldClose() const = 0;
    virtual void requestClose() = 0;
    virtual void setTitle(const std::string& title) = 0;
    // Maps a window made hidden (createWindow's `visible`); nothing for a visible one.
    virtual void show() = 0;
    // 1 = wait for vertical sync on present() (the default), 0 = present at once.
    virtual void setSwapInterval(int interval) = 0;
};

// Throws nm::Error when there is no display or no suitable context. samples > 1 asks for a
// multisampled default framebuffer.
// visible = false makes it hidden until show() (its context works meanwhile).
std::unique_ptr<Window> createWindow(int width, int height, const std::string& title, int samples = 1,
                                     bool visible = true);

}  // namespace nm::gl

// GLFW window context. GLFW loads libGL itself; we never link it (STACK.md pitfall 3).
#include "gl/functions.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <fmt/format.h>

#include "core/error.h"
#include "gl/context.h"

namespace nm::gl {
namespace {

void* glfwProcAddress(const char* name) { return reinterpret_cast<void*>(glfwGetProcAddress(name)); }

class GlfwWindow final : public Window {
public:
    GlfwWindow(int width, int height, const std::string& title, int samples, bool visible) {
        glfwSetErrorCallback([](int, const char* description) { lastError() = description; });
        if (!glfwInit()) throw Error("window: GLFW could not initialise (no display?): " + lastError());
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        glfwWindowHint(GLFW_DEPTH_BITS, 24);
        glfwWindowHint(GLFW_SAMPLES, samples > 1 ? samples : 0);
        glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
        window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
        if (!window_) {
            glfwTerminate();
            throw Error("window: could not create a GL 3.3 core window: " + lastError());
        }
        glfwSetWindowUserPointer(window_, this);
        makeCurrent();
        glfwSwapInterval(1);
        initFunctions(glfwProcAddress, "window (GLFW)");
        glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int, int action, int) {
            auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(w));
            // Backspace repeats while held (text entry); every other key acts once per press.
            const bool acts = action == GLFW_PRESS || (action == GLFW_REPEAT && key == GLFW_KEY_BACKSPACE);
            if (acts && self->callbacks_.onKey) self->callbacks_.onKey(key);
        });
        glfwSetCharCallback(window_, [](GLFWwindow* w, unsigned codepoint) {
            auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(w));
            if (self->callbacks_.onChar) self->callbacks_.onChar(codepoint);
        });
        glfwSetCursorPosCallback(window_, [](GLFWwindow* w, double x, double y) {
            auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(w));
            if (self->havePointer_) {
                const double dx = x - self->lastX_, dy = y - self->lastY_;
                if (glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS && self->callbacks_.onDrag)
                    self->callbacks_.onDrag(dx, dy);
                for (int button : {GLFW_MOUSE_BUTTON_LEFT, GLFW_MOUSE_BUTTON_RIGHT, GLFW_MOUSE_BUTTON_MIDDLE})
                    if (glfwGetMouseButton(w, button) == GLFW_PRESS && self->callbacks_.onButtonDrag)
                        self->callbacks_.onButtonDrag(button, dx, dy);
            }
            self->lastX_ = x;
            self->lastY_ = y;
            self->havePointer_ = true;
        });
        glfwSetMouseButtonCallback(window_, [](GLFWwindow* w, int button, int action, int) {
            auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(w));
            if (self->callbacks_.onButton && action != GLFW_REPEAT) self->callbacks_.onButton(button, action == GLFW_PRESS);
        });
        glfwSetScrollCallback(window_, [](GLFWwindow* w, double, double dy) {
            auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(w));
            if (self->callbacks_.onScroll) self->callbacks_.onScroll(dy);
        });
        glfwSetDropCallback(window_, [](GLFWwindow* w, int count, const char** paths) {
            auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(w));
            if (self->callbacks_.onDrop) self->callbacks_.onDrop(std::vector<std::string>(paths, paths + count));
        });
        glfwSetFramebufferSizeCallback(window_, [](GLFWwindow* w, int fw, int fh) {
            auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(w));
            if (self->callbacks_.onResize) self->callbacks_.onResize(fw, fh);
        });
    }
    ~GlfwWindow() override {
        glfwDestroyWindow(window_);
        glfwTerminate();
    }

    void makeCurrent() override { glfwMakeContextCurrent(window_); }
    int width() const override {
        int w = 0, h = 0;
        glfwGetFramebufferSize(window_, &w, &h);
        return w;
    }
    int height() const override {
        int w = 0, h = 0;
        glfwGetFramebufferSize(window_, &w, &h);
        return h;
    }
    void present() override { glfwSwapBuffers(window_); }
    void bindDrawTarget() override { gl().BindFramebuffer(GL_FRAMEBUFFER, 0); }

    void setCallbacks(Callbacks callbacks) override { callbacks_ = std::move(callbacks); }
    void pollEvents() override { glfwPollEvents(); }
    void waitEvents(double timeoutSeconds) override { glfwWaitEventsTimeout(timeoutSeconds); }
    bool shouldClose() const override { return glfwWindowShouldClose(window_); }
    void requestClose() override { glfwSetWindowShouldClose(window_, GLFW_TRUE); }
    void setTitle(const std::string& title) override { glfwSetWindowTitle(window_, title.c_str()); }
    void show() override { glfwShowWindow(window_); }
    void setSwapInterval(int interval) override {
        makeCurrent();
        glfwSwapInterval(interval);
    }

private:
    static std::string& lastError() {
        static std::string message;
        return message;
    }
    GLFWwindow* window_ = nullptr;
    Callbacks callbacks_;
    double lastX_ = 0, lastY_ = 0;
    bool havePointer_ = false;
};

}  // namespace

static_assert(Window::KeyEscape == GLFW_KEY_ESCAPE && Window::KeyF1 == GLFW_KEY_F1);
static_assert(Window::KeyEnter == GLFW_KEY_ENTER && Window::KeyBackspace == GLFW_KEY_BACKSPACE &&
              Window::KeyKeypadEnter == GLFW_KEY_KP_ENTER);
static_assert(Window::KeyRight == GLFW_KEY_RIGHT && Window::KeyLeft == GLFW_KEY_LEFT && Window::KeyDown == GLFW_KEY_DOWN &&
              Window::KeyUp == GLFW_KEY_UP);
static_assert(Window::MouseLeft == GLFW_MOUSE_BUTTON_LEFT && Window::MouseRight == GLFW_MOUSE_BUTTON_RIGHT &&
              Window::MouseMiddle == GLFW_MOUSE_BUTTON_MIDDLE);

std::unique_ptr<Window> createWindow(int width, int height, const std::string& title, int samples, bool visible) {
    return std::make_unique<GlfwWindow>(width, height, title, samples, visible);
}

}  // namespace nm::gl

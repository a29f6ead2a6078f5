#include "support/shared.h"

#include <map>
#include <memory>
#include <tuple>

#include "core/error.h"

namespace nm::test {

std::string errorOf(const std::function<void()>& action) {
    try {
        action();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

gl::Context& offscreenContext(int width, int height, int samples) {
    // Never destroyed: Mesa registers its own exit handlers while the first context is made, and they
    // run before the destructor of a static made earlier, which then crashed in OSMesaDestroyContext.
    static auto* contexts = new std::map<std::tuple<int, int, int>, std::unique_ptr<gl::Context>>();
    auto& context = (*contexts)[{width, height, samples}];
    if (!context) context = gl::createOffscreenContext(width, height, samples);
    context->makeCurrent();
    return *context;
}

}  // namespace nm::test

// OSMesa context creation and GL entry-point loading (see gl.h).
#include "render/gl.h"
#include "core/error.h"

#include <GL/osmesa.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace asmplan::gl {

struct Context::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> buffer = std::vector<unsigned char>(4, 0);  // the 1x1 default framebuffer
};

namespace {
const int kAttribs[] = {OSMESA_FORMAT,
                        OSMESA_RGBA,
                        OSMESA_DEPTH_BITS,
                        0,
                        OSMESA_STENCIL_BITS,
                        0,
                        OSMESA_ACCUM_BITS,
                        0,
                        OSMESA_PROFILE,
                        OSMESA_CORE_PROFILE,
                        OSMESA_CONTEXT_MAJOR_VERSION,
                        3,
                        OSMESA_CONTEXT_MINOR_VERSION,
                        3,
                        0};

// Mesa can crash instead of failing when no driver loads (e.g. a bad GALLIUM_DRIVER): create a throw-away
// context in a child process first, so that a broken OSMesa is a clear error, not a segfault.
std::string probe_failure() {
  std::fflush(nullptr);
  pid_t pid = ::fork();
  if (pid < 0) return "";  // cannot probe: try directly
  if (pid == 0) {
    unsigned char px[4];
    OSMesaContext c = OSMesaCreateContextAttribs(kAttribs, nullptr);
    if (!c) ::_exit(3);
    if (!OSMesaMakeCurrent(c, px, GL_UNSIGNED_BYTE, 1, 1)) ::_exit(4);
    ::_exit(0);
  }
  int status = 0;
  for (int waited_ms = 0;; waited_ms += 10) {  // a wedged driver must not hang the stage
    pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return "";
    if (waited_ms > 60000) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return "creating a context took more than a minute";
    }
    ::usleep(10000);
  }
  if (WIFSIGNALED(status)) {
    const char* drv = std::getenv("GALLIUM_DRIVER");
    return std::string("OSMesa crashed while creating a context (signal ") + std::to_string(WTERMSIG(status)) + ", " +
           ::strsignal(WTERMSIG(status)) + ")" + (drv ? std::string("; GALLIUM_DRIVER=") + drv + " is set" : std::string());
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 3) return "OSMesaCreateContextAttribs failed";
  if (WIFEXITED(status) && WEXITSTATUS(status) == 4) return "OSMesaMakeCurrent failed";
  return "";
}
}  // namespace

Context::Context() : impl_(std::make_unique<Impl>()) {
  // Probe once per process, before any context (and its llvmpipe threads) exists: forking a process
  // whose other threads might hold Mesa's locks is not safe.
  static bool probed = false;
  std::string failure = probed ? std::string() : probe_failure();
  probed = failure.empty();
  if (!failure.empty())
    throw InputError("cannot create an OSMesa context with an OpenGL 3.3 core profile: " + failure +
                     " (libOSMesa from libosmesa6, Mesa's llvmpipe)");
  impl_->ctx = OSMesaCreateContextAttribs(kAttribs, nullptr);
  if (!impl_->ctx)
    throw InputError(
        "cannot create an OSMesa context with an OpenGL 3.3 core profile (libOSMesa from libosmesa6; "
        "is Mesa's llvmpipe available?)");
  if (!OSMesaMakeCurrent(impl_->ctx, impl_->buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
    OSMesaDestroyContext(impl_->ctx);
    impl_->ctx = nullptr;
    throw InputError("cannot make the OSMesa context current");
  }
  std::string missing;
#define ASMPLAN_GL_LOAD(ret, name, params)                                                   \
  api_.name = reinterpret_cast<ret(APIENTRY*) params>(OSMesaGetProcAddress("gl" #name)); \
  if (!api_.name) missing += std::string(missing.empty() ? "" : ", ") + "gl" #name;
  ASMPLAN_GL_FUNCTIONS(ASMPLAN_GL_LOAD)
#undef ASMPLAN_GL_LOAD
  if (!missing.empty()) {
    OSMesaDestroyContext(impl_->ctx);
    impl_->ctx = nullptr;
    throw InputError("the OSMesa library lacks OpenGL functions: " + missing);
  }
}

Context::~Context() {
  if (impl_ && impl_->ctx) OSMesaDestroyContext(impl_->ctx);
}

std::string Context::version() const {
  auto str = [&](GLenum e) {
    const GLubyte* s = api_.GetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  return str(GL_VERSION) + " / " + str(GL_RENDERER);
}

void Context::check(const char* what) const {
  GLenum e = api_.GetError();
  if (e != GL_NO_ERROR) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "0x%04x", static_cast<unsigned>(e));
    throw std::runtime_error(std::string("OpenGL error ") + buf + " in " + what);
  }
}

namespace {
// Whether shader or program `id` failed to compile or link (`status` through get_iv); if so its info
// log goes into `log` and it is deleted.
template <class GetIv, class GetLog, class Delete>
bool failed(GLuint id, GLenum status, GetIv get_iv, GetLog get_log, Delete del, std::string& log) {
  GLint ok = 0;
  get_iv(id, status, &ok);
  if (ok) return false;
  char text[4096] = {0};
  get_log(id, sizeof text, nullptr, text);
  del(id);
  log = text;
  return true;
}

GLuint compile(const Api& gl, const char* name, GLenum type, const char* src) {
  GLuint s = gl.CreateShader(type);
  gl.ShaderSource(s, 1, &src, nullptr);
  gl.CompileShader(s);
  std::string log;
  if (failed(s, GL_COMPILE_STATUS, gl.GetShaderiv, gl.GetShaderInfoLog, gl.DeleteShader, log))
    throw std::runtime_error(std::string("shader ") + name + (type == GL_VERTEX_SHADER ? " (vertex)" : " (fragment)") +
                             " does not compile: " + log);
  return s;
}
}  // namespace

GLuint build_program(const Api& gl, const char* name, const char* vertex_src, const char* fragment_src) {
  GLuint vs = compile(gl, name, GL_VERTEX_SHADER, vertex_src);
  GLuint fs = compile(gl, name, GL_FRAGMENT_SHADER, fragment_src);
  GLuint p = gl.CreateProgram();
  gl.AttachShader(p, vs);
  gl.AttachShader(p, fs);
  gl.LinkProgram(p);
  gl.DeleteShader(vs);
  gl.DeleteShader(fs);
  std::string log;
  if (failed(p, GL_LINK_STATUS, gl.GetProgramiv, gl.GetProgramInfoLog, gl.DeleteProgram, log))
    throw std::runtime_error(std::string("shader program ") + name + " does not link: " + log);
  return p;
}

}  // namespace asmplan::gl

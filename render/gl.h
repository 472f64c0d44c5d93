// Offscreen OpenGL for the render stage: an OSMesa context (Mesa's llvmpipe, no display) with a GL 3.3+
// core profile, and the table of GL entry points loaded through OSMesaGetProcAddress (no GLEW).
// Only render/ includes this header: nothing else in asmplan knows OpenGL.
#pragma once
#include <GL/glcorearb.h>
#include <memory>
#include <string>

namespace asmplan::gl {

// X(return type, name, parameter list) for every GL function the renderer calls.
#define ASMPLAN_GL_FUNCTIONS(X)                                                                            \
  X(const GLubyte*, GetString, (GLenum))                                                                   \
  X(void, GetIntegerv, (GLenum, GLint*))                                                                   \
  X(GLenum, GetError, (void))                                                                              \
  X(void, Viewport, (GLint, GLint, GLsizei, GLsizei))                                                      \
  X(void, Scissor, (GLint, GLint, GLsizei, GLsizei))                                                       \
  X(void, ClearColor, (GLfloat, GLfloat, GLfloat, GLfloat))                                                \
  X(void, ClearDepth, (GLdouble))                                                                          \
  X(void, Clear, (GLbitfield))                                                                             \
  X(void, ClearBufferuiv, (GLenum, GLint, const GLuint*))                                                  \
  X(void, Enable, (GLenum))                                                                                \
  X(void, Disable, (GLenum))                                                                               \
  X(void, DepthFunc, (GLenum))                                                                             \
  X(void, DepthMask, (GLboolean))                                                                          \
  X(void, CullFace, (GLenum))                                                                              \
  X(void, FrontFace, (GLenum))                                                                             \
  X(void, PixelStorei, (GLenum, GLint))                                                                    \
  X(void, ReadPixels, (GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*))                             \
  X(void, Finish, (void))                                                                                  \
  X(void, GenBuffers, (GLsizei, GLuint*))                                                                  \
  X(void, DeleteBuffers, (GLsizei, const GLuint*))                                                         \
  X(void, BindBuffer, (GLenum, GLuint))                                                                    \
  X(void, BufferData, (GLenum, GLsizeiptr, const void*, GLenum))                                           \
  X(void, GenVertexArrays, (GLsizei, GLuint*))                                                             \
  X(void, DeleteVertexArrays, (GLsizei, const GLuint*))                                                    \
  X(void, BindVertexArray, (GLuint))                                                                       \
  X(void, VertexAttribPointer, (GLuint, GLint, GLenum, GLboolean, GLsizei, const void*))                   \
  X(void, EnableVertexAttribArray, (GLuint))                                                               \
  X(GLuint, CreateShader, (GLenum))                                                                        \
  X(void, DeleteShader, (GLuint))                                                                          \
  X(void, ShaderSource, (GLuint, GLsizei, const GLchar* const*, const GLint*))                             \
  X(void, CompileShader, (GLuint))                                                                         \
  X(void, GetShaderiv, (GLuint, GLenum, GLint*))                                                           \
  X(void, GetShaderInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                                          \
  X(GLuint, CreateProgram, (void))                                                                         \
  X(void, DeleteProgram, (GLuint))                                                                         \
  X(void, AttachShader, (GLuint, GLuint))                                                                  \
  X(void, LinkProgram, (GLuint))                                                                           \
  X(void, GetProgramiv, (GLuint, GLenum, GLint*))                                                          \
  X(void, GetProgramInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                                         \
  X(void, UseProgram, (GLuint))                                                                            \
  X(GLint, GetUniformLocation, (GLuint, const GLchar*))                                                    \
  X(void, Uniform1i, (GLint, GLint))                                                                       \
  X(void, Uniform1f, (GLint, GLfloat))                                                                     \
  X(void, Uniform1ui, (GLint, GLuint))                                                                     \
  X(void, Uniform3f, (GLint, GLfloat, GLfloat, GLfloat))                                                   \
  X(void, GenTextures, (GLsizei, GLuint*))                                                                 \
  X(void, DeleteTextures, (GLsizei, const GLuint*))                                                        \
  X(void, BindTexture, (GLenum, GLuint))                                                                   \
  X(void, ActiveTexture, (GLenum))                                                                         \
  X(void, TexImage2D, (GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum, const void*))        \
  X(void, TexSubImage2D, (GLenum, GLint, GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, const void*))     \
  X(void, TexParameteri, (GLenum, GLenum, GLint))                                                          \
  X(void, GenFramebuffers, (GLsizei, GLuint*))                                                             \
  X(void, DeleteFramebuffers, (GLsizei, const GLuint*))                                                    \
  X(void, BindFramebuffer, (GLenum, GLuint))                                                               \
  X(void, FramebufferTexture2D, (GLenum, GLenum, GLenum, GLuint, GLint))                                   \
  X(GLenum, CheckFramebufferStatus, (GLenum))                                                              \
  X(void, DrawBuffers, (GLsizei, const GLenum*))                                                           \
  X(void, ReadBuffer, (GLenum))                                                                            \
  X(void, BlitFramebuffer, (GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield, GLenum))     \
  X(void, DrawArrays, (GLenum, GLint, GLsizei))                                                            \
  X(void, DrawElementsBaseVertex, (GLenum, GLsizei, GLenum, const void*, GLint))

struct Api {
#define ASMPLAN_GL_MEMBER(ret, name, params) ret(APIENTRY* name) params = nullptr;
  ASMPLAN_GL_FUNCTIONS(ASMPLAN_GL_MEMBER)
#undef ASMPLAN_GL_MEMBER
};

// An OSMesa context made current on this thread, with its function table. Rendering goes to framebuffer
// objects; the context's own 1x1 buffer is never read. Throws InputError when no context can be created
// (no OSMesa, or no GL 3.3 core profile), naming what failed.
class Context {
 public:
  Context();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const Api& api() const { return api_; }
  std::string version() const;   // "4.5 (Core Profile) Mesa 22.3.6 / llvmpipe (...)"
  // Throws std::runtime_error naming `what` if GL reported an error since the last check.
  void check(const char* what) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Api api_;
};

// Compiles and links a vertex + fragment shader pair; throws std::runtime_error with the info log.
GLuint build_program(const Api& gl, const char* name, const char* vertex_src, const char* fragment_src);

}  // namespace asmplan::gl

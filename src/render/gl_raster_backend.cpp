// SPDX-License-Identifier: MIT
// Headless OpenGL rasterizer: EGL (device or surfaceless platform, never a
// display server), functions loaded with libepoxy, an FBO with an R32UI
// primitive-id and an R32F inverse-depth attachment read back into the same
// VisibilityBuffer the CPU backend fills.
//
// The projection maps camera pixel centres (OpenCV convention) exactly onto
// GL pixel centres with v growing with window y, so rows need no flip on
// readback; that mirror turns front faces clockwise in window coordinates.
#include <kinetrack/build_config.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/render/raster.h>

#include <mutex>

#if KINETRACK_HAVE_OPENGL
#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <malloc.h>

#include <map>
#endif

namespace kinetrack {

#if KINETRACK_HAVE_OPENGL
namespace {

const char *kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 geometry2camera;
uniform mat4 projection;
out float camera_z;
void main() {
  vec4 p = geometry2camera * vec4(position, 1.0);
  camera_z = p.z;
  gl_Position = projection * p;
}
)";

const char *kFragmentShader = R"(#version 330 core
in float camera_z;
uniform uint slot_bits;
layout(location = 0) out uint primitive;
layout(location = 1) out float inverse_depth;
void main() {
  primitive = slot_bits | uint(gl_PrimitiveID);
  inverse_depth = 1.0 / camera_z;
}
)";

// One EGL display per process, initialized on first use.
struct EglDisplay {
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string error;
  std::string description;
};

bool HasExtension(const char *extensions, const char *name) {
  return extensions &&
         std::string(" ")
                 .append(extensions)
                 .append(" ")
                 .find(std::string(" ") + name + " ") != std::string::npos;
}

EglDisplay OpenDisplay() {
  EglDisplay result;
  const char *client_extensions =
      eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  std::vector<std::pair<EGLDisplay, std::string>> candidates;
  if (HasExtension(client_extensions, "EGL_EXT_device_enumeration") &&
      HasExtension(client_extensions, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[16];
    EGLint n_devices = 0;
    if (eglQueryDevicesEXT(16, devices, &n_devices)) {
      std::vector<std::pair<EGLDeviceEXT, bool>> ordered;
      for (int i = 0; i < n_devices; ++i) {
        const char *device_extensions =
            eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS);
        ordered.emplace_back(
            devices[i],
            HasExtension(device_extensions, "EGL_MESA_device_software"));
      }
      // Hardware devices first.
      std::stable_sort(
          ordered.begin(), ordered.end(),
          [](const auto &a, const auto &b) { return !a.second && b.second; });
      for (const auto &[device, software] : ordered) {
        EGLDisplay display =
            eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
        if (display != EGL_NO_DISPLAY)
          candidates.emplace_back(display,
                                  software ? "device (software)" : "device");
      }
    }
  }
  if (HasExtension(client_extensions, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA,
                                                  EGL_DEFAULT_DISPLAY, nullptr);
    if (display != EGL_NO_DISPLAY)
      candidates.emplace_back(display, "surfaceless");
  }
  for (const auto &[display, kind] : candidates) {
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) continue;
    const char *extensions = eglQueryString(display, EGL_EXTENSIONS);
    if (!HasExtension(extensions, "EGL_KHR_surfaceless_context")) {
      eglTerminate(display);
      continue;
    }
    result.display = display;
    result.description = "EGL " + std::to_string(major) + "." +
                         std::to_string(minor) + " " + kind;
    return result;
  }
  result.error =
      candidates.empty()
          ? "no EGL device or surfaceless platform (install libegl1 and mesa)"
          : "no EGL display could be initialized with surfaceless contexts";
  return result;
}

const EglDisplay &SharedDisplay() {
  static const EglDisplay display = [] {
    try {
      return OpenDisplay();
    } catch (...) {
      EglDisplay failed;
      failed.error = "EGL threw while starting";
      return failed;
    }
  }();
  return display;
}

GLuint CompileShader(GLenum type, const char *source, std::string *error) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    *error = std::string("shader compilation failed: ") + log;
    glDeleteShader(shader);
    return 0;
  }
  return shader;
}

class GlRasterBackend final : public RasterBackend {
 public:
  static std::unique_ptr<GlRasterBackend> Create(std::string *error);
  ~GlRasterBackend() override;
  void Render(const RendererGeometry &geometry, const RasterView &view,
              VisibilityBuffer *buffer) override;
  RenderBackendKind kind() const override { return RenderBackendKind::kOpenGL; }
  std::string description() const override { return description_; }

 private:
  struct BodyBuffers {
    GLuint vao = 0, vbo = 0, ibo = 0;
    GLsizei n_indices = 0;
  };
  GlRasterBackend() = default;
  bool Initialize(std::string *error);
  void MakeCurrent() const;
  void ResizeTargets(int width, int height);
  void SyncGeometry(const RendererGeometry &geometry);
  void ReleaseBodies();

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  GLuint program_ = 0, fbo_ = 0, primitive_texture_ = 0, depth_texture_ = 0,
         depth_buffer_ = 0;
  GLint location_geometry2camera_ = -1, location_projection_ = -1,
        location_slot_bits_ = -1;
  int width_ = 0, height_ = 0;
  const RendererGeometry *synced_geometry_ = nullptr;
  uint64_t synced_revision_ = ~0ull;
  std::map<const Body *, BodyBuffers> body_buffers_;
  std::string description_;
};

std::unique_ptr<GlRasterBackend> GlRasterBackend::Create(std::string *error) {
  std::unique_ptr<GlRasterBackend> backend(new GlRasterBackend());
  if (!backend->Initialize(error)) return nullptr;
  return backend;
}

bool GlRasterBackend::Initialize(std::string *error) {
  const EglDisplay &shared = SharedDisplay();
  if (shared.display == EGL_NO_DISPLAY) {
    *error = shared.error;
    return false;
  }
  display_ = shared.display;
  const EGLint config_attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                                      EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                      EGL_NONE};
  EGLConfig config;
  EGLint n_configs = 0;
  if (!eglChooseConfig(display_, config_attributes, &config, 1, &n_configs) ||
      n_configs < 1) {
    // Surfaceless contexts need no config on Mesa.
    config = EGL_NO_CONFIG_KHR;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    *error = "eglBindAPI(EGL_OPENGL_API) failed";
    return false;
  }
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                       3,
                                       EGL_CONTEXT_MINOR_VERSION,
                                       3,
                                       EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                       EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                       EGL_NONE};
  context_ =
      eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attributes);
  if (context_ == EGL_NO_CONTEXT) {
    *error = "eglCreateContext for OpenGL 3.3 core failed (error " +
             std::to_string(eglGetError()) + ")";
    return false;
  }
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
    *error = "eglMakeCurrent without a surface failed";
    return false;
  }
  const char *renderer =
      reinterpret_cast<const char *>(glGetString(GL_RENDERER));
  description_ = std::string("opengl: ") + (renderer ? renderer : "unknown") +
                 " (" + shared.description + ")";

  const GLuint vertex = CompileShader(GL_VERTEX_SHADER, kVertexShader, error);
  if (!vertex) return false;
  const GLuint fragment =
      CompileShader(GL_FRAGMENT_SHADER, kFragmentShader, error);
  if (!fragment) return false;
  program_ = glCreateProgram();
  glAttachShader(program_, vertex);
  glAttachShader(program_, fragment);
  glLinkProgram(program_);
  glDeleteShader(vertex);
  glDeleteShader(fragment);
  GLint linked = 0;
  glGetProgramiv(program_, GL_LINK_STATUS, &linked);
  if (!linked) {
    *error = "shader program failed to link";
    return false;
  }
  location_geometry2camera_ = glGetUniformLocation(program_, "geometry2camera");
  location_projection_ = glGetUniformLocation(program_, "projection");
  location_slot_bits_ = glGetUniformLocation(program_, "slot_bits");
  glGenFramebuffers(1, &fbo_);
  // glibc trims and regrows its heap around every large readback on Mesa's
  // software rasterizer (measured: +3.5 ms per frame); keep the memory.
  static std::once_flag malloc_tuned;
  std::call_once(malloc_tuned, [] {
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  });
  // Warm up: the first draw compiles the pipeline (20-35 ms on llvmpipe).
  ResizeTargets(16, 16);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glUseProgram(program_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    *error = "the R32UI + R32F framebuffer is not supported";
    return false;
  }
  glFinish();
  return true;
}

GlRasterBackend::~GlRasterBackend() {
  if (context_ == EGL_NO_CONTEXT) return;
  MakeCurrent();
  ReleaseBodies();
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (primitive_texture_) glDeleteTextures(1, &primitive_texture_);
  if (depth_texture_) glDeleteTextures(1, &depth_texture_);
  if (depth_buffer_) glDeleteRenderbuffers(1, &depth_buffer_);
  if (program_) glDeleteProgram(program_);
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display_, context_);
}

void GlRasterBackend::MakeCurrent() const {
  if (eglGetCurrentContext() != context_)
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
}

void GlRasterBackend::ResizeTargets(int width, int height) {
  if (width == width_ && height == height_) return;
  width_ = width;
  height_ = height;
  if (primitive_texture_) glDeleteTextures(1, &primitive_texture_);
  if (depth_texture_) glDeleteTextures(1, &depth_texture_);
  if (depth_buffer_) glDeleteRenderbuffers(1, &depth_buffer_);
  glGenTextures(1, &primitive_texture_);
  glBindTexture(GL_TEXTURE_2D, primitive_texture_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R32UI, width, height, 0, GL_RED_INTEGER,
               GL_UNSIGNED_INT, nullptr);
  glGenTextures(1, &depth_texture_);
  glBindTexture(GL_TEXTURE_2D, depth_texture_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, width, height, 0, GL_RED, GL_FLOAT,
               nullptr);
  glGenRenderbuffers(1, &depth_buffer_);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_buffer_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                         primitive_texture_, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D,
                         depth_texture_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT,
                            GL_RENDERBUFFER, depth_buffer_);
  const GLenum draw_buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, draw_buffers);
}

void GlRasterBackend::ReleaseBodies() {
  for (auto &[body, buffers] : body_buffers_) {
    glDeleteVertexArrays(1, &buffers.vao);
    glDeleteBuffers(1, &buffers.vbo);
    glDeleteBuffers(1, &buffers.ibo);
  }
  body_buffers_.clear();
}

void GlRasterBackend::SyncGeometry(const RendererGeometry &geometry) {
  if (synced_geometry_ == &geometry && synced_revision_ == geometry.revision())
    return;
  ReleaseBodies();
  for (const Body *body : geometry.bodies()) {
    BodyBuffers buffers;
    const Mesh &mesh = body->mesh();
    glGenVertexArrays(1, &buffers.vao);
    glBindVertexArray(buffers.vao);
    glGenBuffers(1, &buffers.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, buffers.vbo);
    glBufferData(GL_ARRAY_BUFFER,
                 mesh.vertices.size() * sizeof(Eigen::Vector3f),
                 mesh.vertices.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector3f),
                          nullptr);
    glGenBuffers(1, &buffers.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 mesh.triangles.size() * sizeof(std::array<int, 3>),
                 mesh.triangles.data(), GL_STATIC_DRAW);
    buffers.n_indices = static_cast<GLsizei>(mesh.triangles.size() * 3);
    glBindVertexArray(0);
    body_buffers_[body] = buffers;
  }
  synced_geometry_ = &geometry;
  synced_revision_ = geometry.revision();
}

void GlRasterBackend::Render(const RendererGeometry &geometry,
                             const RasterView &view, VisibilityBuffer *buffer) {
  MakeCurrent();
  const Intrinsics &k = view.intrinsics;
  buffer->Resize(k.width, k.height);
  buffer->MarkAllDirty();  // the read-back fills every pixel
  ResizeTargets(k.width, k.height);
  SyncGeometry(geometry);

  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, k.width, k.height);
  const GLuint zero_id[4] = {0, 0, 0, 0};
  const GLfloat zero_depth[4] = {0, 0, 0, 0};
  const GLfloat far_depth = 1.0f;
  glClearBufferuiv(GL_COLOR, 0, zero_id);
  glClearBufferfv(GL_COLOR, 1, zero_depth);
  glClearBufferfv(GL_DEPTH, 0, &far_depth);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glFrontFace(GL_CW);  // see the file comment
  glCullFace(GL_BACK);
  glUseProgram(program_);

  // Camera frame -> clip space; window x = u + 0.5, window y = v + 0.5.
  const float n = view.z_min, f = view.z_max;
  Eigen::Matrix4f projection = Eigen::Matrix4f::Zero();
  projection(0, 0) = 2.0f * k.f_u / k.width;
  projection(0, 2) = 2.0f * (k.pp_x + 0.5f) / k.width - 1.0f;
  projection(1, 1) = 2.0f * k.f_v / k.height;
  projection(1, 2) = 2.0f * (k.pp_y + 0.5f) / k.height - 1.0f;
  projection(2, 2) = (f + n) / (f - n);
  projection(2, 3) = -2.0f * f * n / (f - n);
  projection(3, 2) = 1.0f;
  glUniformMatrix4fv(location_projection_, 1, GL_FALSE, projection.data());

  const auto &bodies = geometry.bodies();
  for (size_t slot = 0; slot < bodies.size(); ++slot) {
    const Body &body = *bodies[slot];
    const auto it = body_buffers_.find(&body);
    if (it == body_buffers_.end()) continue;
    const Eigen::Matrix4f geometry2camera =
        (view.world2camera_pose * view.Body2WorldPose(body, slot) *
         body.options().geometry2body_pose)
            .matrix();
    glUniformMatrix4fv(location_geometry2camera_, 1, GL_FALSE,
                       geometry2camera.data());
    glUniform1ui(location_slot_bits_, static_cast<GLuint>(slot + 1) << 24);
    if (body.options().geometry_enable_culling)
      glEnable(GL_CULL_FACE);
    else
      glDisable(GL_CULL_FACE);
    glBindVertexArray(it->second.vao);
    glDrawElements(GL_TRIANGLES, it->second.n_indices, GL_UNSIGNED_INT,
                   nullptr);
  }
  glBindVertexArray(0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, k.width, k.height, GL_RED_INTEGER, GL_UNSIGNED_INT,
               buffer->primitive.data());
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, k.width, k.height, GL_RED, GL_FLOAT,
               buffer->inverse_depth.data());
}

}  // namespace
#endif  // KINETRACK_HAVE_OPENGL

bool IsOpenGLAvailable(std::string *reason) {
#if KINETRACK_HAVE_OPENGL
  static std::mutex mutex;
  static int state = -1;
  static std::string cached_reason;
  std::lock_guard<std::mutex> lock(mutex);
  if (state < 0) {
    std::string error;
    auto backend = GlRasterBackend::Create(&error);
    state = backend ? 1 : 0;
    cached_reason = error;
  }
  if (reason) *reason = cached_reason;
  return state == 1;
#else
  if (reason)
    *reason =
        "this build of kinetrack has no OpenGL backend (KINETRACK_WITH_OPENGL)";
  return false;
#endif
}

std::unique_ptr<RasterBackend> CreateRasterBackend(RenderBackendKind kind) {
  if (kind == RenderBackendKind::kCpu) return CreateCpuRasterBackend();
  std::string error;
#if KINETRACK_HAVE_OPENGL
  if (auto backend = GlRasterBackend::Create(&error)) return backend;
#else
  IsOpenGLAvailable(&error);
#endif
  static std::once_flag warned;
  std::call_once(warned, [&] {
    KINETRACK_LOG(kWarning) << "OpenGL renderer unavailable (" << error
                            << "); rendering on the CPU instead";
  });
  return CreateCpuRasterBackend();
}

}  // namespace kinetrack

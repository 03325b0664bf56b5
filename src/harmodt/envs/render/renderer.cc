// Renderer: EGL surfaceless context, MuJoCo offscreen rendering, PNG and ffmpeg video output.
#include "harmodt/envs/render/renderer.h"

#include <EGL/egl.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>

namespace harmodt::envs::render {

namespace {

constexpr const char* kEglHint =
    "HINT: headless rendering needs Mesa's EGL (apt-get install libegl-mesa0 libgl1-mesa-dri); "
    "EGL_PLATFORM=surfaceless is set automatically";

// One EGL display + context for the process's renderers (made current on the calling thread).
struct EglContext {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;

  EglContext() {
    ::setenv("EGL_PLATFORM", "surfaceless", /*overwrite=*/0);
    display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, nullptr, nullptr)) {
      throw std::runtime_error(std::string("cannot initialise an EGL display. ") + kEglHint);
    }
    const EGLint attribs[] = {EGL_RED_SIZE,
                              8,
                              EGL_GREEN_SIZE,
                              8,
                              EGL_BLUE_SIZE,
                              8,
                              EGL_DEPTH_SIZE,
                              24,
                              EGL_SURFACE_TYPE,
                              EGL_PBUFFER_BIT,
                              EGL_RENDERABLE_TYPE,
                              EGL_OPENGL_BIT,
                              EGL_NONE};
    EGLConfig config;
    EGLint n = 0;
    if (!eglChooseConfig(display, attribs, &config, 1, &n) || n < 1) {
      throw std::runtime_error(std::string("no suitable EGL config. ") + kEglHint);
    }
    eglBindAPI(EGL_OPENGL_API);
    context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT)
      throw std::runtime_error(std::string("cannot create an EGL context. ") + kEglHint);
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      throw std::runtime_error(std::string("cannot make the EGL context current. ") + kEglHint);
    }
  }
  ~EglContext() {
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display, context);
    eglTerminate(display);
  }
};

}  // namespace

struct Renderer::Impl {
  RenderConfig config;
  std::unique_ptr<EglContext> egl;
  mujoco::ModelPtr model;
  mujoco::DataPtr scratch;  // a data to copy the rendered state into (mjv_updateScene needs mjData*)
  mjvScene scene;
  mjrContext context;
  mjvCamera camera;
  mjvOption option;
  int hand = -1;             // "follow": the hand body
  std::vector<int> objects;  // "follow": the bodies with joints outside the gripper
  double distance = -1;      // "follow": the smoothed camera distance
  void Follow(const mjData* d);
};

// The follow camera: lookat the midpoint of the hand and the objects' centroid; distance grows with
// their separation (smoothed, so the view does not jump), clamped to the table's scale.
void Renderer::Impl::Follow(const mjData* d) {
  double c[3] = {0, 0, 0};
  for (int b : objects)
    for (int k = 0; k < 3; ++k) c[k] += d->xpos[3 * b + k] / objects.size();
  double sep = 0;
  for (int k = 0; k < 3; ++k) {
    const double h = d->xpos[3 * hand + k], o = objects.empty() ? h : c[k];
    camera.lookat[k] = 0.5 * (h + o);
    sep += (h - o) * (h - o);
  }
  const double want = std::clamp(1.6 * std::sqrt(sep) + 0.55, 0.6, 1.3);
  distance = distance < 0 ? want : 0.85 * distance + 0.15 * want;
  camera.distance = distance;
}

Renderer::Renderer(const mjModel* m, RenderConfig config) : impl_(new Impl) {
  Impl& r = *impl_;
  r.config = config;
  try {
    r.egl = std::make_unique<EglContext>();
  } catch (...) {
    delete impl_;
    throw;
  }
  r.model = mujoco::ModelPtr(mj_copyModel(nullptr, m));
  r.model->vis.global.offwidth = std::max(r.model->vis.global.offwidth, config.width);
  r.model->vis.global.offheight = std::max(r.model->vis.global.offheight, config.height);
  r.scratch = mujoco::DataPtr(mj_makeData(r.model.get()));
  mjv_defaultScene(&r.scene);
  mjv_makeScene(r.model.get(), &r.scene, 2000);
  mjr_defaultContext(&r.context);
  mjr_makeContext(r.model.get(), &r.context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &r.context);
  mjv_defaultOption(&r.option);
  mjv_defaultCamera(&r.camera);
  const mjModel* mm = r.model.get();
  const int hand = mj_name2id(mm, mjOBJ_BODY, "hand");
  std::string camera = config.camera;
  if (camera == "auto") camera = hand >= 0 ? "follow" : "track";
  const int cam = mj_name2id(mm, mjOBJ_CAMERA, camera.c_str());
  if (camera == "follow" && hand >= 0) {
    r.hand = hand;
    for (int b = 1; b < mm->nbody; ++b) {  // bodies that move by a joint and are not the gripper
      bool gripper = false;
      for (int p = b; p > 0; p = mm->body_parentid[p]) gripper = gripper || p == hand;
      if (!gripper && mm->body_jntnum[b] > 0) r.objects.push_back(b);
    }
    r.camera.type = mjCAMERA_FREE;
    r.camera.azimuth = 125;  // from the front left of the table (the robot stands at -y)
    r.camera.elevation = -28;
  } else if (cam >= 0) {
    r.camera.type = mjCAMERA_FIXED;
    r.camera.fixedcamid = cam;
  } else {
    r.camera.type = mjCAMERA_FREE;
    for (int k = 0; k < 3; ++k) r.camera.lookat[k] = r.model->stat.center[k];
    r.camera.distance = 1.5 * r.model->stat.extent;
    r.camera.elevation = -25;
  }
}

Renderer::~Renderer() {
  mjr_freeContext(&impl_->context);
  mjv_freeScene(&impl_->scene);
  delete impl_;
}

Frame Renderer::Render(const mjData* d) {
  Impl& r = *impl_;
  mj_copyData(r.scratch.get(), r.model.get(), d);
  if (r.hand >= 0) r.Follow(d);
  mjv_updateScene(r.model.get(), r.scratch.get(), &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);
  mjrRect viewport = {0, 0, r.config.width, r.config.height};
  mjr_render(viewport, &r.scene, &r.context);
  Frame f;
  f.width = r.config.width;
  f.height = r.config.height;
  std::vector<uint8_t> upside_down(size_t(f.width) * f.height * 3);
  mjr_readPixels(upside_down.data(), nullptr, viewport, &r.context);
  f.rgb.resize(upside_down.size());
  const size_t row = size_t(f.width) * 3;
  for (int y = 0; y < f.height; ++y) {  // OpenGL rows run bottom to top
    std::copy_n(&upside_down[(f.height - 1 - y) * row], row, &f.rgb[y * row]);
  }
  return f;
}

void WritePng(const std::string& path, const Frame& frame) {
  std::unique_ptr<FILE, int (*)(FILE*)> fp(std::fopen(path.c_str(), "wb"), std::fclose);
  if (!fp) throw std::runtime_error("cannot write PNG " + path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng failed writing " + path);
  }
  png_init_io(png, fp.get());
  png_set_IHDR(png, info, frame.width, frame.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < frame.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(&frame.rgb[size_t(y) * frame.width * 3]));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

void EncodeVideo(const std::string& path, const std::vector<Frame>& frames, double fps) {
  if (frames.empty()) throw std::runtime_error("no frames to encode for " + path);
  const Frame& f0 = frames.front();
  bool gif = path.size() >= 4 && path.compare(path.size() - 4, 4, ".gif") == 0;
  // GIF: a palette made from the clip itself keeps colours clean; MP4: H.264, yuv420p for players.
  std::string filter = gif ? "-filter_complex \"split[a][b];[a]palettegen[p];[b][p]paletteuse\""
                           : "-c:v libx264 -pix_fmt yuv420p -preset veryfast";
  std::string cmd = "ffmpeg -hide_banner -loglevel error -y -f rawvideo -pix_fmt rgb24 -s " +
                    std::to_string(f0.width) + "x" + std::to_string(f0.height) + " -r " +
                    std::to_string(fps) + " -i - " + filter + " '" + path + "'";
  FILE* pipe = ::popen(cmd.c_str(), "w");
  if (pipe == nullptr) throw std::runtime_error("cannot start ffmpeg (apt-get install ffmpeg)");
  for (const Frame& f : frames) std::fwrite(f.rgb.data(), 1, f.rgb.size(), pipe);
  int rc = ::pclose(pipe);
  if (rc != 0) {
    throw std::runtime_error("ffmpeg failed writing " + path + " (exit status " + std::to_string(rc) +
                             "; HINT: apt-get install ffmpeg)");
  }
}

Recording RecordEpisode(mujoco::MjEnv& env, Policy& policy, uint64_t seed, const RenderConfig& config,
                        int max_steps, const std::function<void(int, const StepResult&)>& on_step) {
  Renderer renderer(env.model(), config);
  Recording rec;
  std::vector<float> obs = env.Reset(seed);
  policy.Reset(seed);
  rec.frames.push_back(renderer.Render(env.data()));
  const int horizon = max_steps > 0 ? std::min(max_steps, env.MaxEpisodeSteps()) : env.MaxEpisodeSteps();
  for (int t = 0; t < horizon; ++t) {
    StepResult r = env.Step(policy.Act(obs));
    rec.ret += r.reward, ++rec.steps;
    rec.success = rec.success || r.info.success;
    rec.frames.push_back(renderer.Render(env.data()));
    if (on_step) on_step(t, r);
    obs = std::move(r.obs);
    if (r.terminated || r.truncated) break;
  }
  return rec;
}

}  // namespace harmodt::envs::render

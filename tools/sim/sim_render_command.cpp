// parry-sim render: one picture of the simulated cell, rendered headless with OSMesa (software
// OpenGL, no display, no GPU; toolchain.md §3). libOSMesa is opened at run time (dlopen), so the
// binary links no GL library: MuJoCo's own loader finds the context's functions through
// OSMesaGetProcAddress once the library is loaded globally.
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "sim/sim_cell.hpp"
#include "sim/sim_commands.hpp"
#include "report/png_image.hpp"

namespace parry::sim {
namespace {

void usage(FILE* out) {
    std::fprintf(out,
                 "usage: parry-sim render --out FILE.png [--cell CELL.toml] [--size WxH] [--seed S]\n"
                 "                        [--joints Q1,..,Q6] [--ball X,Y,Z]\n"
                 "  The cell at home with the domes (D_i red, D_o blue, translucent) and the ball of the seed's\n"
                 "  first throw (protocol sim) at 70 %% of its flight. Size at most 1280x960 (default 960x720).\n"
                 "  --joints: the arm there instead (rad); --ball: the ball there instead (world, m), e.g. a\n"
                 "  blocked throw at its decision (throws.csv decided_q*, decided_ball_*).\n");
}

using CreateContextExt = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
using MakeCurrent = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
using DestroyContext = void (*)(OSMesaContext);

// An OSMesa context bound to a pixel buffer for the lifetime of the object.
class SoftwareContext {
public:
    bool open(int width, int height, std::string& error) {
        library_ = ::dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_GLOBAL);
        if (library_ == nullptr) library_ = ::dlopen("libOSMesa.so", RTLD_NOW | RTLD_GLOBAL);
        if (library_ == nullptr) {
            error = std::string("cannot load libOSMesa (Debian package libosmesa6): ") + ::dlerror();
            return false;
        }
        const auto create = reinterpret_cast<CreateContextExt>(::dlsym(library_, "OSMesaCreateContextExt"));
        const auto make_current = reinterpret_cast<MakeCurrent>(::dlsym(library_, "OSMesaMakeCurrent"));
        destroy_ = reinterpret_cast<DestroyContext>(::dlsym(library_, "OSMesaDestroyContext"));
        if (create == nullptr || make_current == nullptr || destroy_ == nullptr) {
            error = "libOSMesa lacks OSMesaCreateContextExt/OSMesaMakeCurrent/OSMesaDestroyContext";
            return false;
        }
        context_ = create(OSMESA_RGBA, 24, 8, 0, nullptr);
        buffer_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
        if (context_ == nullptr || !make_current(context_, buffer_.data(), GL_UNSIGNED_BYTE, width, height)) {
            error = "OSMesa: cannot create or bind a context";
            return false;
        }
        return true;
    }
    ~SoftwareContext() {
        if (context_ != nullptr && destroy_ != nullptr) destroy_(context_);
        // The library stays loaded: MuJoCo's loader may still hold its function pointers.
    }

private:
    void* library_ = nullptr;
    OSMesaContext context_ = nullptr;
    DestroyContext destroy_ = nullptr;
    std::vector<unsigned char> buffer_;
};

void add_box(mjvScene& scene, const Eigen::Vector3d& centre, const Eigen::Vector3d& half, const float rgba[4]) {
    if (scene.ngeom >= scene.maxgeom) return;
    const mjtNum size[3] = {half.x(), half.y(), half.z()};
    const mjtNum pos[3] = {centre.x(), centre.y(), centre.z()};
    const mjtNum mat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    mjv_initGeom(&scene.geoms[scene.ngeom++], mjGEOM_BOX, size, pos, mat, rgba);
}

}  // namespace

int render_command(int argc, char** argv) {
    std::string out, cell_path = "board/sim/cell.toml";
    int width = 960, height = 720;
    std::uint64_t seed = 1;
    std::vector<double> joints, ball;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has_value = i + 1 < argc;
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        } else if (a == "--out" && has_value) {
            out = argv[++i];
        } else if (a == "--cell" && has_value) {
            cell_path = argv[++i];
        } else if ((a == "--joints" || a == "--ball") && has_value) {
            const char* v = argv[++i];
            std::vector<double>& into = a == "--joints" ? joints : ball;
            const std::size_t want = a == "--joints" ? 6 : 3;
            std::string text = v;
            for (char& c : text) c = c == ',' ? ' ' : c;
            std::istringstream in(text);
            into.clear();
            for (double x = 0.0; in >> x;) into.push_back(x);
            if (!in.eof() || into.size() != want) {
                std::fprintf(stderr, "parry-sim render: %s '%s': want %zu comma-separated numbers\n", a.c_str(), v,
                             want);
                return 2;
            }
        } else if (a == "--seed" && has_value) {
            seed = std::strtoull(argv[++i], nullptr, 10);
        } else if (a == "--size" && has_value) {
            const char* v = argv[++i];
            if (std::sscanf(v, "%dx%d", &width, &height) != 2 || width < 16 || height < 16 || width > 1280 ||
                height > 960) {
                std::fprintf(stderr, "parry-sim render: --size '%s': want WxH within 16x16..1280x960\n", v);
                return 2;
            }
        } else {
            std::fprintf(stderr, "parry-sim render: unknown option or missing value '%s'\n", a.c_str());
            usage(stderr);
            return 2;
        }
    }
    if (out.empty()) {
        usage(stderr);
        return 2;
    }
    CellSetup cell;
    std::string error;
    if (!load_cell_setup(cell_path, cell, error)) {
        std::fprintf(stderr, "parry-sim render: %s\n", error.c_str());
        return 1;
    }
    std::unique_ptr<SimModel> model = SimModel::load(cell, error);
    if (!model) {
        std::fprintf(stderr, "parry-sim render: %s\n", error.c_str());
        return 1;
    }
    EgmMotionConfig motion;
    motion.velocity_limit = cell.limits().velocity;
    SimCell world(cell, *model, motion, ArmModel::kKinematic);  // a still scene: no drives needed
    Launcher launcher(cell.config, protocol_distribution(Protocol::kSim), seed);
    const Throw t = launcher.next();
    Throw shown = t;
    const int steps = static_cast<int>(std::lround(0.7 * t.flight_time / kFlightStep));
    shown.launch = ball_flight(t.launch, kFlightStep, steps, launcher.drag()).back();
    if (ball.size() == 3) shown.launch.position = Eigen::Vector3d(ball[0], ball[1], ball[2]);
    world.launch(shown);
    world.sync_model();
    mjModel* m = model->model();
    mjData* d = model->data();
    for (std::size_t j = 0; j < joints.size(); ++j) d->qpos[model->joint_qpos[j]] = joints[j];
    mj_forward(m, d);

    SoftwareContext gl;
    if (!gl.open(width, height, error)) {
        std::fprintf(stderr, "parry-sim render: %s\n", error.c_str());
        return 1;
    }
    mjvScene scene;
    mjvCamera camera;
    mjvOption option;
    mjrContext context;
    mjv_defaultScene(&scene);
    mjv_defaultCamera(&camera);
    mjv_defaultOption(&option);
    mjr_defaultContext(&context);
    mjv_makeScene(m, &scene, 2000);
    mjr_makeContext(m, &context, mjFONTSCALE_100);
    mjr_setBuffer(mjFB_OFFSCREEN, &context);
    camera.type = mjCAMERA_FREE;
    for (int k = 0; k < 3; ++k) camera.lookat[k] = cell.config.domes.center[k];
    camera.lookat[0] += 1.2;
    camera.distance = 5.5;
    camera.azimuth = 215.0;
    camera.elevation = -22.0;
    mjv_updateScene(m, d, &option, nullptr, &camera, mjCAT_ALL, &scene);
    const float inner_rgba[4] = {0.9f, 0.2f, 0.2f, 0.18f};
    const float outer_rgba[4] = {0.2f, 0.4f, 0.95f, 0.10f};
    add_box(scene, cell.config.domes.center, cell.config.domes.inner_half, inner_rgba);
    add_box(scene, cell.config.domes.center, cell.config.domes.outer_half, outer_rgba);
    const mjrRect viewport{0, 0, width, height};
    mjr_render(viewport, &scene, &context);
    std::vector<unsigned char> rgb(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
    mjr_readPixels(rgb.data(), nullptr, viewport, &context);
    mjr_freeContext(&context);
    mjv_freeScene(&scene);

    PngImage image(width, height, Rgb{});
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            const std::size_t i = (static_cast<std::size_t>(height - 1 - y) * static_cast<std::size_t>(width) +
                                   static_cast<std::size_t>(x)) *
                                  3;  // OpenGL rows run bottom-up
            image.fill_rect(x, y, 1, 1, Rgb{rgb[i], rgb[i + 1], rgb[i + 2]});
        }
    }
    if (!image.write(out, error)) {
        std::fprintf(stderr, "parry-sim render: %s\n", error.c_str());
        return 1;
    }
    std::printf("wrote %s (%dx%d): cell %s, arm %s, ball %s\n", out.c_str(), width, height, cell.config.name,
                joints.empty() ? "at home" : "at --joints",
                ball.empty() ? "of throw 0 at 70 % of its flight" : "at --ball");
    return 0;
}

}  // namespace parry::sim

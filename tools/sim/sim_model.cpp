#include "sim/sim_model.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <sstream>

#include "sim/ball_contact.hpp"

namespace parry::sim {
namespace {

const char* const kBodyNames[kCollisionBodyCount] = {"base_link", "link_1", "link_2", "link_3",
                                                     "link_4",    "link_5", "link_6", "tool0"};

struct GeomEntry {
    std::string name;
    int body = -1;  // 0..7 robot body, -1 static or ball
};

// Numbers written so that MuJoCo reads back the exact doubles.
class Xml {
public:
    Xml() { out_ << std::setprecision(17); }
    std::ostringstream& out() { return out_; }
    void vec(const char* attribute, const Eigen::Vector3d& v) {
        out_ << ' ' << attribute << "=\"" << v.x() << ' ' << v.y() << ' ' << v.z() << '"';
    }
    void quat(const Eigen::Matrix3d& rotation) {
        Eigen::Quaterniond q(rotation);
        q.normalize();
        out_ << " quat=\"" << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << '"';
    }
    void pose(const Eigen::Isometry3d& T) {
        vec("pos", T.translation());
        quat(T.linear());
    }
    void inertial(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& I) {
        out_ << "<inertial";
        vec("pos", com);
        out_ << " mass=\"" << mass << "\" fullinertia=\"" << I(0, 0) << ' ' << I(1, 1) << ' ' << I(2, 2) << ' '
             << I(0, 1) << ' ' << I(0, 2) << ' ' << I(1, 2) << "\"/>\n";
    }

private:
    std::ostringstream out_;
};

Eigen::Matrix3d box_inertia(double mass, const Eigen::Vector3d& half) {
    const Eigen::Vector3d s = 2.0 * half;
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    I(0, 0) = mass / 12.0 * (s.y() * s.y() + s.z() * s.z());
    I(1, 1) = mass / 12.0 * (s.x() * s.x() + s.z() * s.z());
    I(2, 2) = mass / 12.0 * (s.x() * s.x() + s.y() * s.y());
    return I;
}

void write_primitive(Xml& xml, const LinkPrimitive& p, const std::string& name, const char* rgba) {
    auto& o = xml.out();
    o << "<geom name=\"" << name << "\" rgba=\"" << rgba << '"';
    if (p.kind == PrimitiveKind::kBox) {
        o << " type=\"box\"";
        xml.vec("pos", p.p0);
        xml.quat(p.rotation);
        xml.vec("size", p.half);
    } else if (p.kind == PrimitiveKind::kSphere || (p.p1 - p.p0).norm() < 1e-12) {
        o << " type=\"sphere\"";
        xml.vec("pos", p.p0);
        o << " size=\"" << p.radius << '"';
    } else {
        o << " type=\"capsule\" fromto=\"" << p.p0.x() << ' ' << p.p0.y() << ' ' << p.p0.z() << ' ' << p.p1.x() << ' '
          << p.p1.y() << ' ' << p.p1.z() << "\" size=\"" << p.radius << '"';
    }
    o << "/>\n";
}

// The geom names and body of every collision geom, in the order generate_mjcf writes them.
struct Layout {
    std::vector<LinkPrimitive> primitives;
    std::vector<std::string> primitive_names;
    std::vector<GeomEntry> robot;  // primitives + shield
    bool pedestal = false;
    std::vector<std::string> obstacles;
};

Layout layout_of(const CellSetup& cell) {
    Layout l;
    l.primitives = link_primitives(cell.robot);
    int per_body[kCollisionBodyCount] = {};
    for (const LinkPrimitive& p : l.primitives) {
        const std::string name = std::string(kBodyNames[p.link]) + "_" + std::to_string(per_body[p.link]++);
        l.primitive_names.push_back(name);
        l.robot.push_back({name, p.link});
    }
    l.robot.push_back({"shield", kBodyTool0});
    const RobotConfig& r = cell.config.robot;
    l.pedestal = r.pedestal_height > 0.0 && r.pedestal_half_xy.x() > 0.0 && r.pedestal_half_xy.y() > 0.0;
    for (int i = 0; i < cell.config.obstacle_count; ++i) l.obstacles.push_back("obstacle_" + std::to_string(i));
    return l;
}

// Ball 0 is "ball", as it was when the cell had one; the others "ball_2" .. "ball_K".
std::string ball_name(int ball) { return ball == 0 ? "ball" : "ball_" + std::to_string(ball + 1); }

struct PairSpec {
    std::string a;
    std::string b;
    PairRole role;
};

std::vector<PairSpec> pairs_of(const CellSetup& cell, const Layout& l, int balls) {
    std::vector<PairSpec> pairs;
    for (const BodyPair& bp : default_self_pairs()) {
        for (const GeomEntry& a : l.robot) {
            if (a.body != bp.a) continue;
            for (const GeomEntry& b : l.robot) {
                if (b.body == bp.b) pairs.push_back({a.name, b.name, PairRole::kSelf});
            }
        }
    }
    for (const GeomEntry& g : l.robot) {
        const BodyMask bit = body_bit(g.body);
        if (cell.config.collision.floor && (kBodiesLink2ToTool0 & bit))
            pairs.push_back({g.name, "floor", PairRole::kFloor});
        if (l.pedestal && (kBodiesLink2ToTool0 & bit)) pairs.push_back({g.name, "pedestal", PairRole::kPedestal});
        if (kBodiesLink1ToTool0 & bit) {
            for (const std::string& o : l.obstacles) pairs.push_back({g.name, o, PairRole::kObstacle});
        }
    }
    // The ball meets the shield, not the flange behind it: link 6's conservative capsule (and any
    // tool0 primitive) reaches a centimetre or two past the plate's front face, where the real
    // flange sits behind the plate, in its shadow.
    constexpr int kLink6 = kBodyTool0 - 1;
    // Balls never meet each other: no ball-ball pairs.
    for (int k = 0; k < balls; ++k) {
        const std::string ball = ball_name(k);
        for (const GeomEntry& g : l.robot) {
            if (g.name == "shield") {
                pairs.push_back({ball, g.name, PairRole::kBallShield});
            } else if (g.body != kLink6 && g.body != kBodyTool0) {
                pairs.push_back({ball, g.name, PairRole::kBallRobot});
            }
        }
        pairs.push_back({ball, "floor", PairRole::kBallStatic});
        if (l.pedestal) pairs.push_back({ball, "pedestal", PairRole::kBallStatic});
        for (const std::string& o : l.obstacles) pairs.push_back({ball, o, PairRole::kBallStatic});
    }
    return pairs;
}

constexpr const char* kArmRgba = "0.93 0.55 0.12 1";
constexpr const char* kBaseRgba = "0.35 0.35 0.38 1";

}  // namespace

std::string generate_mjcf(const CellSetup& cell, int balls) {
    const Layout l = layout_of(cell);
    const CellConfig& c = cell.config;
    Xml xml;
    auto& o = xml.out();
    o << "<mujoco model=\"parry-" << c.name << "\">\n"
      << "<compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>\n"
      << "<option timestep=\"" << kPhysicsStep << "\" gravity=\"0 0 -9.81\"/>\n"
      << "<default><geom contype=\"0\" conaffinity=\"0\" condim=\"3\" friction=\"0.6 0.005 0.0001\"/></default>\n"
      << "<visual><global offwidth=\"1280\" offheight=\"960\"/><quality shadowsize=\"2048\"/></visual>\n"
      << "<worldbody>\n"
      << "<light pos=\"2 -2 4\" dir=\"-0.4 0.4 -1\" directional=\"true\" diffuse=\"0.8 0.8 0.8\"/>\n"
      << "<geom name=\"floor\" type=\"plane\" size=\"20 20 0.1\" rgba=\"0.72 0.74 0.70 1\"/>\n";

    const Eigen::Isometry3d T_world_base = c.robot.T_world_base();
    if (l.pedestal) {
        Eigen::Isometry3d T = T_world_base;
        T.translate(Eigen::Vector3d(0.0, 0.0, -0.5 * c.robot.pedestal_height));
        o << "<geom name=\"pedestal\" type=\"box\" rgba=\"0.25 0.27 0.30 1\"";
        xml.pose(T);
        xml.vec("size", Eigen::Vector3d(c.robot.pedestal_half_xy.x(), c.robot.pedestal_half_xy.y(),
                                        0.5 * c.robot.pedestal_height));
        o << "/>\n";
    }
    for (int i = 0; i < c.obstacle_count; ++i) {
        const Obstacle& ob = c.obstacles[i];
        o << "<geom name=\"" << l.obstacles[static_cast<std::size_t>(i)] << "\" rgba=\"0.95 0.45 0.75 1\"";
        if (ob.kind == ObstacleKind::kCylinder) {
            o << " type=\"cylinder\"";
            xml.vec("pos", ob.center + Eigen::Vector3d(0.0, 0.0, 0.5 * ob.height));
            o << " size=\"" << ob.radius << ' ' << 0.5 * ob.height << '"';
        } else {
            o << " type=\"box\"";
            xml.vec("pos", ob.center);
            xml.vec("size", ob.half);
        }
        o << "/>\n";
    }

    // The arm: base_link on the pedestal, then the chain.
    o << "<body name=\"base_link\"";
    xml.pose(T_world_base);
    o << ">\n";
    std::size_t next = 0;
    auto primitives_of = [&](int body, const char* rgba) {
        for (std::size_t i = 0; i < l.primitives.size(); ++i) {
            if (l.primitives[i].link == body) write_primitive(xml, l.primitives[i], l.primitive_names[i], rgba);
        }
    };
    primitives_of(0, kBaseRgba);
    for (int j = 0; j < kJointCount; ++j) {
        const auto js = static_cast<std::size_t>(j);
        const ChainJoint& joint = cell.robot.joints[js];
        const LinkInertial& in = cell.robot.arm_links[js].inertial;
        o << "<body name=\"" << kBodyNames[j + 1] << '"';
        xml.pose(joint.origin);
        o << ">\n";
        if (in.mass > 0.0) xml.inertial(in.mass, in.com, in.inertia);
        o << "<joint name=\"joint_" << j + 1 << "\" type=\"hinge\"";
        xml.vec("axis", joint.axis);
        o << " range=\"" << c.robot.limits.lower[j] << ' ' << c.robot.limits.upper[j] << "\"/>\n";
        primitives_of(j + 1, kArmRgba);
        ++next;
    }
    // tool0 with the shield: welded to link_6 (no joint).
    o << "<body name=\"tool0\"";
    xml.pose(cell.robot.link6_to_tool0);
    o << ">\n";
    const Eigen::Vector3d shield_half(0.5 * c.shield.side, 0.5 * c.shield.side, 0.5 * c.shield.thickness);
    const Eigen::Vector3d shield_centre(0.0, 0.0, c.shield.offset - 0.5 * c.shield.thickness);
    xml.inertial(c.shield.mass, shield_centre, box_inertia(c.shield.mass, shield_half));
    o << "<site name=\"tool0\" size=\"0.01\"/>\n"
      << "<geom name=\"shield\" type=\"box\" rgba=\"0.2 0.45 0.9 1\"";
    xml.vec("pos", shield_centre);
    xml.vec("size", shield_half);
    o << "/>\n";
    primitives_of(kBodyTool0, kArmRgba);
    o << "</body>\n";
    for (std::size_t j = 0; j < next; ++j) o << "</body>\n";
    o << "</body>\n";

    // The balls, parked far from everything until a launch.
    const double r = c.ball_radius;
    for (int k = 0; k < balls; ++k) {
        const std::string name = ball_name(k);
        o << "<body name=\"" << name << "\" pos=\"50 50 50\">\n<freejoint name=\"" << name << "\"/>\n";
        xml.inertial(kBallMass, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * (0.4 * kBallMass * r * r));
        o << "<geom name=\"" << name << "\" type=\"sphere\" size=\"" << r << "\" rgba=\"0.95 0.85 0.1 1\"/>\n</body>\n";
    }
    o << "</worldbody>\n<contact>\n";
    // The ball's pairs: its bounce (ball_contact.hpp), included from kBallContactMargin on but
    // inactive (gap) until it touches, so that the cell knows when to step finer.
    const BallContactLaw law = ball_contact_law(c.ball_contact.restitution);
    const double mu = c.ball_contact.friction;
    for (const PairSpec& p : pairs_of(cell, l, balls)) {
        o << "<pair geom1=\"" << p.a << "\" geom2=\"" << p.b << '"';
        if (p.role >= PairRole::kBallShield) {
            o << " condim=\"3\" friction=\"" << mu << ' ' << mu << " 0.005 0.0001 0.0001\" solref=\"" << -law.stiffness
              << ' ' << -law.damping << "\" solimp=\"0.99 0.99 0.001 0.5 2\" margin=\"" << kBallContactMargin
              << "\" gap=\"" << kBallContactMargin << '"';
        }
        o << "/>\n";
    }
    o << "</contact>\n</mujoco>\n";
    return o.str();
}

std::unique_ptr<SimModel> SimModel::load(const CellSetup& cell, std::string& error, int balls) {
    if (balls < 1 || balls > kMaxBalls) {
        error = "the simulated cell holds 1 to " + std::to_string(kMaxBalls) + " balls, not " + std::to_string(balls);
        return nullptr;
    }
    std::unique_ptr<SimModel> sim(new SimModel());
    sim->mjcf_ = generate_mjcf(cell, balls);
    // mjVFS is about 2 MB: on the heap (toolchain.md).
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* file = "parry_cell.xml";
    const int size = static_cast<int>(sim->mjcf_.size());
    if (mj_makeEmptyFileVFS(vfs.get(), file, size) != 0) {
        error = "MuJoCo: cannot create the in-memory model file";
        return nullptr;
    }
    const int index = mj_findFileVFS(vfs.get(), file);
    std::memcpy(vfs->filedata[index], sim->mjcf_.data(), sim->mjcf_.size());
    char message[1024] = {};
    sim->model_ = mj_loadXML(file, vfs.get(), message, sizeof message);
    mj_deleteVFS(vfs.get());
    if (sim->model_ == nullptr) {
        error = std::string("MuJoCo rejected the generated model of ") + cell.config_path + ": " + message;
        return nullptr;
    }
    sim->data_ = mj_makeData(sim->model_);
    const mjModel* m = sim->model_;
    for (int j = 0; j < kJointCount; ++j) {
        const std::string name = "joint_" + std::to_string(j + 1);
        const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
        sim->joint_qpos[j] = m->jnt_qposadr[id];
        sim->joint_dof[j] = m->jnt_dofadr[id];
    }
    for (int b = 1; b < kCollisionBodyCount; ++b) sim->link_body[b - 1] = mj_name2id(m, mjOBJ_BODY, kBodyNames[b]);
    sim->tool0_site = mj_name2id(m, mjOBJ_SITE, "tool0");
    sim->shield_geom = mj_name2id(m, mjOBJ_GEOM, "shield");
    sim->ball_count = balls;
    for (int k = 0; k < balls; ++k) {
        const std::string name = ball_name(k);
        BallIds& b = sim->balls[static_cast<std::size_t>(k)];
        b.body = mj_name2id(m, mjOBJ_BODY, name.c_str());
        b.geom = mj_name2id(m, mjOBJ_GEOM, name.c_str());
        const int joint = mj_name2id(m, mjOBJ_JOINT, name.c_str());
        b.qpos = m->jnt_qposadr[joint];
        b.dof = m->jnt_dofadr[joint];
    }
    // MuJoCo's compiler sorts the pairs (by body), so roles are matched by geom names.
    const std::vector<PairSpec> specs = pairs_of(cell, layout_of(cell), balls);
    for (int i = 0; i < m->npair; ++i) {
        const std::string a = sim->geom_name(m->pair_geom1[i]);
        const std::string b = sim->geom_name(m->pair_geom2[i]);
        const auto spec = std::find_if(specs.begin(), specs.end(), [&](const PairSpec& p) {
            return (p.a == a && p.b == b) || (p.a == b && p.b == a);
        });
        if (spec == specs.end()) {
            error = "MuJoCo model of " + cell.config_path + ": unexpected contact pair " + a + " vs " + b;
            return nullptr;
        }
        sim->pair_roles_.push_back(spec->role);
    }
    return sim;
}

SimModel::~SimModel() {
    if (data_ != nullptr) mj_deleteData(data_);
    if (model_ != nullptr) mj_deleteModel(model_);
}

int SimModel::contact_role(int geom1, int geom2) const {
    for (int i = 0; i < model_->npair; ++i) {
        const int a = model_->pair_geom1[i];
        const int b = model_->pair_geom2[i];
        if ((a == geom1 && b == geom2) || (a == geom2 && b == geom1))
            return static_cast<int>(pair_roles_[static_cast<std::size_t>(i)]);
    }
    return -1;
}

int SimModel::ball_of_geom(int geom) const {
    for (int k = 0; k < ball_count; ++k) {
        if (balls[static_cast<std::size_t>(k)].geom == geom) return k;
    }
    return -1;
}

std::string SimModel::geom_name(int geom) const {
    const char* name = mj_id2name(model_, mjOBJ_GEOM, geom);
    return name != nullptr ? name : "geom " + std::to_string(geom);
}

}  // namespace parry::sim

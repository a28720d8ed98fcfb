// armsim physics plant: URDF (urdfdom) -> fixed-base btMultiBody (Bullet, double precision).
//
// Frames. For each multibody link ("body") B: its URDF frame is the frame of the child link of
// its movable joint (= the joint frame at q = 0, the URDF convention); links hanging off B
// through fixed (or locked) joints are merged into B with their pose T_B_L. Bullet wants each
// link's frame at its centre of mass with the inertia diagonal, so B's inertia tensor (about
// its COM, in B's URDF frame) is diagonalised, I = R diag(d) R^T, and the COM frame
// C_B = (R, c_B) is what Bullet calls "this link's frame". The joint set-up then follows
// Bullet's own URDF importer (URDF2Bullet.cpp):
//   offsetInA = C_P^-1 * T_P_J     joint frame in the parent's COM frame
//   offsetInB = C_B^-1             joint frame in this link's COM frame
//   rotParentToThis = rot(offsetInB) * rot(offsetInA)^-1
//   jointAxis (in C_B) = rot(offsetInB) * axis_J
//   parentComToThisPivotOffset = origin(offsetInA), thisPivotToThisComOffset = -origin(offsetInB)
// The fixed base is the URDF root frame placed at the world origin (its COM frame = identity).

#include "plant.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <urdf_parser/urdf_parser.h>

#include "armctl_limits.h"

#ifndef BT_USE_DOUBLE_PRECISION
#error "armsim needs Bullet in double precision (pkg-config bullet-float64)"
#endif

namespace {

struct Body {                 // one multibody link (index = Bullet link index)
    int parent;               // parent body, -1 = base
    bool prismatic;
    btTransform T_parent_joint;  // joint frame in the parent's URDF frame
    btVector3 axis_J;         // joint axis in the joint frame (unit)
    double mass_kg;
    btVector3 com_m;          // COM in this body's URDF frame (mass-weighted sum while building)
    btMatrix3x3 inertia;      // about the body's URDF origin while building, about COM after
    double damping, friction; // URDF <dynamics>
    std::string joint_name;
};

struct Builder {
    std::vector<Body> bodies;
    char *err;
    size_t errlen;
    const char *source;
    const char *const *names;
    size_t n;
    std::vector<int> cfg_to_body;   // config index -> body
    std::string warnings;           // printed only when the build succeeds
    bool failed = false;

    void fail(const char *fmt, ...) __attribute__((format(printf, 2, 3)))
    {
        if (failed) return;
        failed = true;
        if (!err || errlen == 0) return;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
};

btTransform to_bt(const urdf::Pose &p)
{
    return btTransform(btQuaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                       btVector3(p.position.x, p.position.y, p.position.z));
}

int config_index(const Builder &b, const std::string &name)
{
    for (size_t i = 0; i < b.n; i++)
        if (name == b.names[i]) return static_cast<int>(i);
    return -1;
}

// Adds link L's inertial, L posed at T_B_L in body B's URDF frame. Accumulates the mass, the
// first moment (sum m c) and the second moment about B's origin (parallel-axis theorem:
// I_O = I_c + m (|c|^2 E - c c^T)); finish_body() moves it to the COM.
void add_inertial(Builder &b, int body, const urdf::Link &L, const btTransform &T_B_L)
{
    if (body < 0 || !L.inertial) return;             // base mass is irrelevant (fixed)
    const urdf::Inertial &in = *L.inertial;
    if (!std::isfinite(in.mass) || in.mass < 0.0) {
        b.fail("%s: link '%s': mass %g is not a finite value >= 0", b.source, L.name.c_str(),
               in.mass);
        return;
    }
    btTransform T_B_I = T_B_L * to_bt(in.origin);
    btMatrix3x3 I_in(in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz);
    btMatrix3x3 R = T_B_I.getBasis();
    btMatrix3x3 I_c = R * I_in * R.transpose();      // about the COM, axes of B
    btVector3 c = T_B_I.getOrigin();
    double m = in.mass;
    btMatrix3x3 shift(c.dot(c) - c.x() * c.x(), -c.x() * c.y(), -c.x() * c.z(),
                      -c.y() * c.x(), c.dot(c) - c.y() * c.y(), -c.y() * c.z(),
                      -c.z() * c.x(), -c.z() * c.y(), c.dot(c) - c.z() * c.z());
    Body &B = b.bodies[static_cast<size_t>(body)];
    B.mass_kg += m;
    B.com_m += m * c;
    B.inertia = B.inertia + I_c + shift * m;
}

void visit(Builder &b, const urdf::Link &L, int body, const btTransform &T_B_L, int depth)
{
    if (b.failed) return;
    if (depth > 1000) { b.fail("%s: kinematic tree too deep", b.source); return; }
    add_inertial(b, body, L, T_B_L);
    for (size_t k = 0; k < L.child_joints.size() && !b.failed; k++) {
        const urdf::Joint &J = *L.child_joints[k];
        const urdf::Link *child = nullptr;           // child_links is not ordered like
        for (const auto &cl : L.child_links)         // child_joints in every urdfdom
            if (cl && cl->name == J.child_link_name) child = cl.get();
        if (!child) { b.fail("%s: joint '%s': child link missing", b.source, J.name.c_str()); return; }
        btTransform T_B_J = T_B_L * to_bt(J.parent_to_joint_origin_transform);
        int ci = config_index(b, J.name);
        bool movable = J.type == urdf::Joint::REVOLUTE || J.type == urdf::Joint::CONTINUOUS ||
                       J.type == urdf::Joint::PRISMATIC;
        if (J.type == urdf::Joint::FLOATING || J.type == urdf::Joint::PLANAR ||
            J.type == urdf::Joint::UNKNOWN) {
            b.fail("%s: joint '%s': type %s is not supported (revolute, continuous, prismatic, "
                   "fixed)", b.source, J.name.c_str(),
                   J.type == urdf::Joint::FLOATING ? "floating" :
                   J.type == urdf::Joint::PLANAR ? "planar" : "unknown");
            return;
        }
        if (ci >= 0 && !movable) {
            b.fail("%s: joint '%s' is in the config but fixed in the URDF", b.source,
                   J.name.c_str());
            return;
        }
        if (ci < 0) {
            if (movable)
                b.warnings += std::string("armsim: ") + b.source + ": joint '" + J.name +
                              "' is not in the config: locked at 0\n";
            visit(b, *child, body, T_B_J, depth + 1);      // merged into this body
            continue;
        }
        btVector3 axis(J.axis.x, J.axis.y, J.axis.z);
        double len = axis.length();
        if (!std::isfinite(len) || len < 1e-9) {
            b.fail("%s: joint '%s': axis has zero length", b.source, J.name.c_str());
            return;
        }
        Body nb;
        nb.parent = body;
        nb.prismatic = J.type == urdf::Joint::PRISMATIC;
        nb.T_parent_joint = T_B_J;
        nb.axis_J = axis / len;
        nb.mass_kg = 0.0;
        nb.com_m = btVector3(0, 0, 0);
        nb.inertia = btMatrix3x3(0, 0, 0, 0, 0, 0, 0, 0, 0);
        nb.damping = J.dynamics ? J.dynamics->damping : 0.0;
        nb.friction = J.dynamics ? J.dynamics->friction : 0.0;
        nb.joint_name = J.name;
        if (!std::isfinite(nb.damping) || nb.damping < 0.0 || !std::isfinite(nb.friction) ||
            nb.friction < 0.0) {
            b.fail("%s: joint '%s': dynamics damping/friction must be finite and >= 0",
                   b.source, J.name.c_str());
            return;
        }
        b.bodies.push_back(nb);
        int idx = static_cast<int>(b.bodies.size()) - 1;
        b.cfg_to_body[static_cast<size_t>(ci)] = idx;
        visit(b, *child, idx, btTransform::getIdentity(), depth + 1);
    }
}

}  // namespace

struct plant {
    btDefaultCollisionConfiguration *coll_cfg = nullptr;
    btCollisionDispatcher *dispatcher = nullptr;
    btBroadphaseInterface *broadphase = nullptr;
    btMultiBodyConstraintSolver *solver = nullptr;
    btMultiBodyDynamicsWorld *world = nullptr;
    btMultiBody *mb = nullptr;
    size_t n = 0;
    double dt_s = 0.0;
    double band = PLANT_FRICTION_BAND_DEFAULT;
    uint64_t steps = 0;
    int link[ARMCTL_MAX_JOINTS] = {};          // config index -> Bullet link
    double damping[ARMCTL_MAX_JOINTS] = {};
    double friction[ARMCTL_MAX_JOINTS] = {};
    bool prismatic[ARMCTL_MAX_JOINTS] = {};
};

static void plant_free(plant *pl)
{
    if (!pl) return;
    if (pl->world && pl->mb) pl->world->removeMultiBody(pl->mb);
    delete pl->mb;
    delete pl->world;
    delete pl->solver;
    delete pl->broadphase;
    delete pl->dispatcher;
    delete pl->coll_cfg;
    delete pl;
}

static plant *build(const urdf::ModelInterfaceSharedPtr &model, const char *source,
                    const char *const *names, size_t n, const plant_params *p, char *err,
                    size_t errlen)
{
    Builder b;
    b.err = err;
    b.errlen = errlen;
    b.source = source;
    b.names = names;
    b.n = n;
    b.cfg_to_body.assign(n, -1);
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < i; j++)
            if (std::strcmp(names[i], names[j]) == 0) {
                b.fail("%s: joint '%s' is named twice in the config", source, names[i]);
                return nullptr;
            }
    if (!model->getRoot()) { b.fail("%s: URDF has no root link", source); return nullptr; }
    visit(b, *model->getRoot(), -1, btTransform::getIdentity(), 0);
    if (b.failed) return nullptr;
    for (size_t i = 0; i < n; i++)
        if (b.cfg_to_body[i] < 0) {
            if (!model->getJoint(names[i]))
                b.fail("%s: joint '%s' (from the config) is not in the URDF", source, names[i]);
            else
                b.fail("%s: joint '%s' is not reachable from the root link", source, names[i]);
            return nullptr;
        }

    // Centre of mass and principal axes of every body.
    std::vector<btTransform> C(b.bodies.size());
    std::vector<btVector3> diag(b.bodies.size());
    for (size_t k = 0; k < b.bodies.size(); k++) {
        Body &B = b.bodies[k];
        if (!(B.mass_kg > 0.0)) {
            b.fail("%s: joint '%s': the links it moves have no mass (Bullet needs mass > 0)",
                   source, B.joint_name.c_str());
            return nullptr;
        }
        btVector3 c = B.com_m / B.mass_kg;
        btMatrix3x3 shift(c.dot(c) - c.x() * c.x(), -c.x() * c.y(), -c.x() * c.z(),
                          -c.y() * c.x(), c.dot(c) - c.y() * c.y(), -c.y() * c.z(),
                          -c.z() * c.x(), -c.z() * c.y(), c.dot(c) - c.z() * c.z());
        btMatrix3x3 I_c = B.inertia - shift * B.mass_kg;   // back from the origin to the COM
        btMatrix3x3 R;
        btMatrix3x3 D = I_c;
        D.diagonalize(R, 1e-14, 64);                       // I_c = R D R^T
        diag[k] = btVector3(D[0][0], D[1][1], D[2][2]);
        for (int a = 0; a < 3; a++)
            if (!std::isfinite(diag[k][a]) || diag[k][a] < -1e-12) {
                b.fail("%s: joint '%s': moved inertia is not positive semi-definite "
                       "(principal moment %g)", source, B.joint_name.c_str(), diag[k][a]);
                return nullptr;
            }
        for (int a = 0; a < 3; a++)
            if (diag[k][a] < 0.0) diag[k][a] = 0.0;
        C[k] = btTransform(R, c);
    }

    plant *pl = new (std::nothrow) plant;
    if (!pl) { b.fail("%s: out of memory", source); return nullptr; }
    pl->n = n;
    pl->dt_s = p->dt_s;
    pl->band = p->friction_band > 0.0 ? p->friction_band : PLANT_FRICTION_BAND_DEFAULT;
    int nl = static_cast<int>(b.bodies.size());
    pl->mb = new btMultiBody(nl, 1.0, btVector3(1, 1, 1), true, false);
    pl->mb->setBasePos(btVector3(0, 0, 0));
    pl->mb->setWorldToBaseRot(btQuaternion::getIdentity());
    for (int k = 0; k < nl; k++) {
        const Body &B = b.bodies[static_cast<size_t>(k)];
        btTransform C_P = B.parent < 0 ? btTransform::getIdentity()
                                       : C[static_cast<size_t>(B.parent)];
        btTransform offA = C_P.inverse() * B.T_parent_joint;
        btTransform offB = C[static_cast<size_t>(k)].inverse();
        btQuaternion rot = offB.getRotation() * offA.getRotation().inverse();
        btVector3 axis = quatRotate(offB.getRotation(), B.axis_J);
        if (B.prismatic)
            pl->mb->setupPrismatic(k, B.mass_kg, diag[static_cast<size_t>(k)], B.parent, rot,
                                   axis, offA.getOrigin(), -offB.getOrigin(), true);
        else
            pl->mb->setupRevolute(k, B.mass_kg, diag[static_cast<size_t>(k)], B.parent, rot,
                                  axis, offA.getOrigin(), -offB.getOrigin(), true);
    }
    pl->mb->finalizeMultiDof();
    // Plain rigid-body dynamics: no artificial damping, gyroscopic terms on, no clamps.
    pl->mb->setLinearDamping(0.0);
    pl->mb->setAngularDamping(0.0);
    pl->mb->setUseGyroTerm(true);
    pl->mb->setMaxCoordinateVelocity(1e9);
    pl->mb->setMaxAppliedImpulse(1e9);
    pl->mb->setCanSleep(false);
    pl->mb->setHasSelfCollision(false);
    pl->mb->useRK4Integration(p->integrator == PLANT_INTEGRATOR_RK4);

    pl->coll_cfg = new btDefaultCollisionConfiguration();
    pl->dispatcher = new btCollisionDispatcher(pl->coll_cfg);
    pl->broadphase = new btDbvtBroadphase();
    pl->solver = new btMultiBodyConstraintSolver();
    pl->world = new btMultiBodyDynamicsWorld(pl->dispatcher, pl->broadphase, pl->solver,
                                             pl->coll_cfg);
    pl->world->setGravity(btVector3(0, 0, -p->gravity_m_s2));
    pl->world->addMultiBody(pl->mb);

    for (size_t i = 0; i < n; i++) {
        const Body &B = b.bodies[static_cast<size_t>(b.cfg_to_body[i])];
        pl->link[i] = b.cfg_to_body[i];
        pl->damping[i] = B.damping;
        pl->friction[i] = B.friction;
        pl->prismatic[i] = B.prismatic;
    }
    plant_set_state(pl, nullptr, nullptr);
    if (!b.warnings.empty()) fputs(b.warnings.c_str(), stderr);
    return pl;
}

static bool check_args(const char *source, const char *const *names, size_t n,
                       const plant_params *p, char *err, size_t errlen)
{
    if (!names || n == 0 || n > ARMCTL_MAX_JOINTS) {
        snprintf(err, errlen, "%s: %zu joints (need 1..%d)", source, n, ARMCTL_MAX_JOINTS);
        return false;
    }
    if (!p || !(p->dt_s > 0.0) || !std::isfinite(p->dt_s) || !std::isfinite(p->gravity_m_s2)) {
        snprintf(err, errlen, "%s: dt must be > 0 and gravity finite", source);
        return false;
    }
    if (p->integrator != PLANT_INTEGRATOR_RK4 &&
        p->integrator != PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER) {
        snprintf(err, errlen, "%s: unknown integrator %d", source, static_cast<int>(p->integrator));
        return false;
    }
    return true;
}

extern "C" plant *plant_create_from_xml(const char *urdf_xml, const char *source,
                                        const char *const *names, size_t n,
                                        const plant_params *p, char *err, size_t errlen)
{
    if (!source) source = "<urdf>";
    if (!check_args(source, names, n, p, err, errlen)) return nullptr;
    try {
        urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml ? urdf_xml : "");
        if (!model) {
            snprintf(err, errlen, "%s: URDF does not parse (see the urdfdom message above)",
                     source);
            return nullptr;
        }
        return build(model, source, names, n, p, err, errlen);
    } catch (const std::exception &e) {
        snprintf(err, errlen, "%s: %s", source, e.what());
    } catch (...) {
        snprintf(err, errlen, "%s: unknown error while building the plant", source);
    }
    return nullptr;
}

extern "C" plant *plant_create(const char *urdf_path, const char *const *names, size_t n,
                               const plant_params *p, char *err, size_t errlen)
{
    try {
        std::ifstream f(urdf_path ? urdf_path : "");
        if (!f) {
            snprintf(err, errlen, "%s: cannot open URDF file", urdf_path ? urdf_path : "(null)");
            return nullptr;
        }
        std::stringstream ss;
        ss << f.rdbuf();
        std::string xml = ss.str();
        return plant_create_from_xml(xml.c_str(), urdf_path, names, n, p, err, errlen);
    } catch (...) {
        snprintf(err, errlen, "%s: cannot read URDF file", urdf_path ? urdf_path : "(null)");
    }
    return nullptr;
}

extern "C" void plant_destroy(plant *pl) { plant_free(pl); }

extern "C" size_t plant_n_joints(const plant *pl) { return pl->n; }
extern "C" double plant_dt_s(const plant *pl) { return pl->dt_s; }
extern "C" uint64_t plant_steps(const plant *pl) { return pl->steps; }
extern "C" double plant_joint_damping(const plant *pl, size_t i)
{
    return i < pl->n ? pl->damping[i] : 0.0;
}
extern "C" double plant_joint_friction(const plant *pl, size_t i)
{
    return i < pl->n ? pl->friction[i] : 0.0;
}
extern "C" bool plant_joint_prismatic(const plant *pl, size_t i)
{
    return i < pl->n && pl->prismatic[i];
}

extern "C" void plant_set_state(plant *pl, const double *q, const double *qd)
{
    for (size_t i = 0; i < pl->n; i++) {
        pl->mb->setJointPos(pl->link[i], q ? q[i] : 0.0);
        pl->mb->setJointVel(pl->link[i], qd ? qd[i] : 0.0);
    }
}

extern "C" void plant_get_state(const plant *pl, double *q, double *qd)
{
    for (size_t i = 0; i < pl->n; i++) {
        if (q) q[i] = pl->mb->getJointPos(pl->link[i]);
        if (qd) qd[i] = pl->mb->getJointVel(pl->link[i]);
    }
}

extern "C" void plant_step(plant *pl, const double *tau, double *tau_joint_out)
{
    for (size_t i = 0; i < pl->n; i++) {
        double v = pl->mb->getJointVel(pl->link[i]);
        double s = v / pl->band;                      // sat(v / band): smoothed sign(v)
        if (s > 1.0) s = 1.0;
        if (s < -1.0) s = -1.0;
        double t = (tau ? tau[i] : 0.0) - pl->damping[i] * v - pl->friction[i] * s;
        pl->mb->addJointTorque(pl->link[i], t);
        if (tau_joint_out) tau_joint_out[i] = t;
    }
    // maxSubSteps = 0: exactly one internal step of dt (no interpolation, no accumulator).
    pl->world->stepSimulation(pl->dt_s, 0, pl->dt_s);
    pl->steps++;
}

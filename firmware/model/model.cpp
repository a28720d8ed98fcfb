/* Robot model from URDF: recursive rigid-body dynamics in body coordinates (Featherstone,
 * "Rigid Body Dynamics Algorithms", 2008, ch. 5-6; textbook ch. 3). See model.h.
 *
 * Representation. Body i (the child link of movable joint i, with every link attached to it by
 * fixed joints merged in) has its frame on the joint axis. Its placement in the parent body
 * frame is R_i = R_tree,i R_J(q_i) (child -> parent rotation) and p_i = p_tree,i (+ R_tree a q_i
 * for a prismatic joint). Spatial motion vectors are [omega; v], force vectors [n; f]; both are
 * kept as pairs of 3-vectors so no 6x6 matrix is ever formed. A body's inertia is stored as
 * (m, h = m c, I_o) about the body origin: the ten standard inertial parameters (3.2.27).
 *
 * Storage. Everything has a fixed capacity (ARMCTL_MAX_JOINTS); the only heap use is the model
 * itself and the scratch of the base-parameter QR, both inside model_build().
 */
#include "model.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/QR>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
constexpr int NMAX = ARMCTL_MAX_JOINTS;
constexpr int PMAX = MODEL_MAX_PARAMS;

struct Body {
    char name[ARMCTL_NAME_LEN];  /* joint name */
    int parent;                  /* body index, -1 = base */
    bool prismatic;
    Matrix3d R_tree;             /* joint frame at q = 0 in the parent body frame */
    Vector3d p_tree;
    Vector3d axis;               /* unit joint axis in the body frame */
    int axis_kind;               /* 0, 1, 2: axis is +-x, +-y, +-z (axis_sign); 3: general */
    double axis_sign;
    double mass;                 /* [kg] */
    Vector3d h;                  /* first moment m c about the body origin [kg m] */
    Matrix3d I_o;                /* rotational inertia about the body origin [kg m^2] */
    double armature;             /* gear^2 * rotor inertia [kg m^2] */
    double fv, fc;               /* viscous, Coulomb friction */
    double lower, upper;
};

struct Frame {
    char name[ARMCTL_NAME_LEN];  /* URDF link name */
    int body;                    /* -1 = base */
    Matrix3d R;                  /* frame in the body frame */
    Vector3d p;
};

/* Per-call kinematics scratch (on the stack of each algorithm; ~1 kB at 12 joints). */
struct Kin {
    Matrix3d R[NMAX];
    Vector3d p[NMAX];
};

struct Motion { Vector3d w, v; };   /* [omega; v] */
struct Force  { Vector3d n, f; };   /* [n; f] */

}  // namespace

struct model {
    int n;
    Body b[NMAX];
    int nframes;
    Frame fr[MODEL_MAX_FRAMES];
    Vector3d gravity;                /* base coordinates [m/s^2] */
    double total_mass;
    int nb;                          /* base parameters */
    size_t base_cols[PMAX];
    double K[PMAX][PMAX];            /* theta_b = K theta, rows 0..nb-1, cols 0..np-1 */
};

namespace {

/* R_J(q) about unit axis a: Rodrigues, R = I + s [a]x + (1 - c) [a]x^2. */
inline Matrix3d axis_rotation(const Vector3d &a, double q)
{
    const double s = std::sin(q), c = std::cos(q), t = 1.0 - c;
    Matrix3d R;
    R << t * a.x() * a.x() + c,       t * a.x() * a.y() - s * a.z(), t * a.x() * a.z() + s * a.y(),
         t * a.x() * a.y() + s * a.z(), t * a.y() * a.y() + c,       t * a.y() * a.z() - s * a.x(),
         t * a.x() * a.z() - s * a.y(), t * a.y() * a.z() + s * a.x(), t * a.z() * a.z() + c;
    return R;
}

/* skip_roots: leave the placement of bodies on the base unset (the mass matrix never uses it:
 * M does not depend on the joints next to the fixed base) */
inline void kinematics(const model *m, const double *q, Kin &k, bool skip_roots = false)
{
    for (int i = 0; i < m->n; ++i) {
        const Body &b = m->b[i];
        if (skip_roots && b.parent < 0) continue;
        if (b.prismatic) {
            k.R[i] = b.R_tree;
            k.p[i] = b.p_tree + b.R_tree * (b.axis * q[i]);
            continue;
        }
        k.p[i] = b.p_tree;
        if (b.axis_kind == 3) {
            k.R[i] = b.R_tree * axis_rotation(b.axis, q[i]);
            continue;
        }
        /* R_tree R_axis(q) for a coordinate axis: two columns of R_tree mix (12 products
         * instead of 27 + Rodrigues); this is most joints of most arms */
        double s, c;
        sincos(b.axis_sign * q[i], &s, &c);
        const Matrix3d &T = b.R_tree;
        Matrix3d &R = k.R[i];
        switch (b.axis_kind) {
        case 0:   /* Rx: col1 = c T1 + s T2, col2 = -s T1 + c T2 */
            R.col(0) = T.col(0);
            R.col(1) = c * T.col(1) + s * T.col(2);
            R.col(2) = c * T.col(2) - s * T.col(1);
            break;
        case 1:   /* Ry: col0 = c T0 - s T2, col2 = s T0 + c T2 */
            R.col(0) = c * T.col(0) - s * T.col(2);
            R.col(1) = T.col(1);
            R.col(2) = s * T.col(0) + c * T.col(2);
            break;
        default:  /* Rz: col0 = c T0 + s T1, col1 = -s T0 + c T1 */
            R.col(0) = c * T.col(0) + s * T.col(1);
            R.col(1) = c * T.col(1) - s * T.col(0);
            R.col(2) = T.col(2);
            break;
        }
    }
}

/* Motion transform parent -> child (X_i): w_c = R^T w_p, v_c = R^T (v_p + w_p x p). */
inline Motion to_child(const Kin &k, int i, const Motion &x)
{
    return Motion{k.R[i].transpose() * x.w, k.R[i].transpose() * (x.v + x.w.cross(k.p[i]))};
}

/* Force transform child -> parent (X_i^T): f_p = R f_c, n_p = R n_c + p x f_p. */
inline Force to_parent(const Kin &k, int i, const Force &f)
{
    const Vector3d fp = k.R[i] * f.f;
    return Force{k.R[i] * f.n + k.p[i].cross(fp), fp};
}

/* Spatial inertia times motion: I [w; v] = [I_o w + h x v; m v - h x w]. */
inline Force inertia_times(const Body &b, const Motion &x)
{
    return Force{b.I_o * x.w + b.h.cross(x.v), b.mass * x.v - b.h.cross(x.w)};
}

/* Motion cross motion: [w; v] x [w2; v2] = [w x w2; w x v2 + v x w2]. */
inline Motion crm(const Motion &a, const Motion &x)
{
    return Motion{a.w.cross(x.w), a.w.cross(x.v) + a.v.cross(x.w)};
}

/* Motion cross force: [w; v] x* [n; f] = [w x n + v x f; w x f]. */
inline Force crf(const Motion &a, const Force &f)
{
    return Force{a.w.cross(f.n) + a.v.cross(f.f), a.w.cross(f.f)};
}

inline Motion joint_motion(const Body &b, double qd)
{
    return b.prismatic ? Motion{Vector3d::Zero(), b.axis * qd} : Motion{b.axis * qd, Vector3d::Zero()};
}

inline double joint_force(const Body &b, const Force &f)
{
    return b.prismatic ? b.axis.dot(f.f) : b.axis.dot(f.n);
}

inline double sgn(double x) { return (x > 0) - (x < 0); }

/* The one recursion behind RNEA, N, G and the Slotine-Li torque:
 *   v_i  = X_i v_p + S_i qd_i                     (actual velocity)
 *   w_i  = X_i w_p + S_i qdr_i                    (reference velocity)
 *   a_i  = X_i a_p + S_i qddr_i + v_i x S_i qdr_i (reference acceleration, a_0 = -g)
 *   f_i  = I_i a_i + B_i(v_i) w_i,  B(v) w = 1/2 (v x* I w - I (v x w) + w x* I v)
 *   tau_i = S_i^T f_i,  f_p += X_i^T f_i
 * B(v) v = v x* I v, so with qdr = qd this is the RNEA (Featherstone Table 5.1). B is the body
 * Coriolis matrix of Echeandia & Wensing (2021) (Niemeyer & Slotine 1991): the C it induces
 * satisfies Mdot - 2C skew-symmetric (3.3), because B + B^T = v x* I - I v x = dI/dt. */
void recursion(const model *m, const Kin &k, const double *qd, const double *qdr,
               const double *qddr, bool gravity, bool joint_terms, double *tau)
{
    const int n = m->n;
    Motion v[NMAX], w[NMAX], a[NMAX];
    Force f[NMAX];
    const bool same = (qd == qdr);
    for (int i = 0; i < n; ++i) {
        const Body &b = m->b[i];
        const int p = b.parent;
        const double qdi = qd ? qd[i] : 0.0, qdri = qdr ? qdr[i] : 0.0, qddi = qddr ? qddr[i] : 0.0;
        Motion vp{Vector3d::Zero(), Vector3d::Zero()}, wp = vp, ap = vp;
        if (p >= 0) { vp = v[p]; wp = w[p]; ap = a[p]; }
        else if (gravity) { ap.v = -m->gravity; }
        v[i] = to_child(k, i, vp);
        const Motion Sqd = joint_motion(b, qdi);
        v[i].w += Sqd.w; v[i].v += Sqd.v;
        const Motion Sqdr = joint_motion(b, qdri);
        if (same) w[i] = v[i];
        else { w[i] = to_child(k, i, wp); w[i].w += Sqdr.w; w[i].v += Sqdr.v; }
        a[i] = to_child(k, i, ap);
        const Motion Sqdd = joint_motion(b, qddi);
        const Motion vxS = crm(v[i], Sqdr);
        a[i].w += Sqdd.w + vxS.w; a[i].v += Sqdd.v + vxS.v;
        const Force Ia = inertia_times(b, a[i]);
        if (same) {
            const Force vIv = crf(v[i], inertia_times(b, v[i]));
            f[i] = Force{Ia.n + vIv.n, Ia.f + vIv.f};
        } else {
            const Force Iv = inertia_times(b, v[i]), Iw = inertia_times(b, w[i]);
            const Force t1 = crf(v[i], Iw), t2 = inertia_times(b, crm(v[i], w[i])), t3 = crf(w[i], Iv);
            f[i] = Force{Ia.n + 0.5 * (t1.n - t2.n + t3.n), Ia.f + 0.5 * (t1.f - t2.f + t3.f)};
        }
    }
    for (int i = n - 1; i >= 0; --i) {
        const Body &b = m->b[i];
        tau[i] = joint_force(b, f[i]);
        if (joint_terms) {
            const double qdi = qd ? qd[i] : 0.0, qddi = qddr ? qddr[i] : 0.0;
            tau[i] += b.armature * qddi + b.fv * qdi + b.fc * sgn(qdi);
        }
        if (b.parent >= 0) {
            const Force fp = to_parent(k, i, f[i]);
            f[b.parent].n += fp.n; f[b.parent].f += fp.f;
        }
    }
}

/* ---------------------------------------------------------------------------------------- */
/* Building                                                                                  */

struct BuildError {
    std::string msg;
};

[[noreturn]] void fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void fail(const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    throw BuildError{buf};
}

/* Collects urdfdom's messages during parsing so a refusal can quote them. */
class Capture : public console_bridge::OutputHandler {
public:
    std::string text;
    void log(const std::string &t, console_bridge::LogLevel level, const char *, int) override
    {
        if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
            if (!text.empty()) text += "; ";
            text += t;
        }
    }
};

Matrix3d to_matrix(const urdf::Rotation &r)
{
    double x, y, z, w;
    r.getQuaternion(x, y, z, w);
    return Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
}

Vector3d to_vector(const urdf::Vector3 &v) { return Vector3d(v.x, v.y, v.z); }

void copy_name(char *dst, const std::string &src, const char *what)
{
    if (src.size() >= ARMCTL_NAME_LEN)
        fail("%s '%s': name longer than %d characters", what, src.c_str(), ARMCTL_NAME_LEN - 1);
    std::memcpy(dst, src.c_str(), src.size() + 1);
}

struct Builder {
    model *m;
    std::vector<Body> bodies;
    std::vector<Frame> frames;

    /* Adds link's inertia (checked) to body bi, the link sitting at (R, p) in the body frame. */
    void add_inertia(const urdf::Link &link, int bi, const Matrix3d &R, const Vector3d &p)
    {
        if (!link.inertial) return;
        const urdf::Inertial &in = *link.inertial;
        if (!(in.mass > 0.0) || !std::isfinite(in.mass))
            fail("link '%s': mass %g kg is not positive", link.name.c_str(), in.mass);
        Matrix3d Ic;
        Ic << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
        if (!Ic.allFinite()) fail("link '%s': inertia is not finite", link.name.c_str());
        /* Physical inertia: principal moments non-negative and each at most the sum of the other
         * two (triangle inequality; a body's mass distribution in 3-D requires it). */
        Eigen::SelfAdjointEigenSolver<Matrix3d> es(Ic);
        const Vector3d l = es.eigenvalues();
        const double tol = 1e-9 * std::max(1.0, l.cwiseAbs().maxCoeff());
        if (l.minCoeff() < -tol)
            fail("link '%s': inertia has a negative principal moment (%g kg m^2)", link.name.c_str(),
                 l.minCoeff());
        if (l(0) + l(1) < l(2) - tol)
            fail("link '%s': inertia violates the triangle inequality (principal moments %g, %g, %g kg m^2)",
                 link.name.c_str(), l(0), l(1), l(2));
        if (bi < 0) return;   /* the fixed base: its inertia never matters */
        const Matrix3d Rc = R * to_matrix(in.origin.rotation);
        const Vector3d c = p + R * to_vector(in.origin.position);
        const Matrix3d I_c = Rc * Ic * Rc.transpose();
        Body &b = bodies[bi];
        b.mass += in.mass;
        b.h += in.mass * c;
        /* parallel axis: I_o = I_c + m (c^T c 1 - c c^T) */
        b.I_o += I_c + in.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
    }

    void add_frame(const std::string &name, int bi, const Matrix3d &R, const Vector3d &p)
    {
        if (frames.size() >= MODEL_MAX_FRAMES)
            fail("link '%s': more than %d links (MODEL_MAX_FRAMES)", name.c_str(), MODEL_MAX_FRAMES);
        Frame f;
        copy_name(f.name, name, "link");
        f.body = bi;
        f.R = R;
        f.p = p;
        frames.push_back(f);
    }

    /* Depth first from link (which sits at (R, p) in body bi), children by joint name. */
    void visit(const urdf::Link &link, int bi, const Matrix3d &R, const Vector3d &p)
    {
        std::vector<urdf::JointSharedPtr> joints = link.child_joints;
        std::sort(joints.begin(), joints.end(),
                  [](const urdf::JointSharedPtr &a, const urdf::JointSharedPtr &b) { return a->name < b->name; });
        for (const urdf::JointSharedPtr &j : joints) {
            urdf::LinkConstSharedPtr cl;
            for (const urdf::LinkSharedPtr &c : link.child_links)
                if (c->name == j->child_link_name) cl = c;
            if (!cl) fail("joint '%s': child link '%s' not found", j->name.c_str(), j->child_link_name.c_str());
            const Matrix3d Rj = R * to_matrix(j->parent_to_joint_origin_transform.rotation);
            const Vector3d pj = p + R * to_vector(j->parent_to_joint_origin_transform.position);
            switch (j->type) {
            case urdf::Joint::FIXED:
                add_frame(cl->name, bi, Rj, pj);
                add_inertia(*cl, bi, Rj, pj);
                visit(*cl, bi, Rj, pj);
                break;
            case urdf::Joint::REVOLUTE:
            case urdf::Joint::CONTINUOUS:
            case urdf::Joint::PRISMATIC: {
                if (j->mimic)
                    fail("joint '%s': mimic joints (coupled to '%s') are not supported", j->name.c_str(),
                         j->mimic->joint_name.c_str());
                if ((int)bodies.size() >= NMAX)
                    fail("joint '%s': more than %d movable joints (ARMCTL_MAX_JOINTS)", j->name.c_str(), NMAX);
                Body b{};
                copy_name(b.name, j->name, "joint");
                b.parent = bi;
                b.prismatic = j->type == urdf::Joint::PRISMATIC;
                b.R_tree = Rj;
                b.p_tree = pj;
                const Vector3d ax = to_vector(j->axis);
                if (!(ax.norm() > 1e-9) || !ax.allFinite())
                    fail("joint '%s': axis (%g, %g, %g) has no direction", j->name.c_str(), ax.x(), ax.y(), ax.z());
                b.axis = ax.normalized();
                b.axis_kind = 3;
                b.axis_sign = 1.0;
                for (int c = 0; c < 3; ++c)
                    if (std::fabs(std::fabs(b.axis(c)) - 1.0) < 1e-15) {
                        b.axis_kind = c;
                        b.axis_sign = b.axis(c) > 0 ? 1.0 : -1.0;
                        b.axis = Vector3d::Zero();
                        b.axis(c) = b.axis_sign;
                    }
                b.mass = 0;
                b.h.setZero();
                b.I_o.setZero();
                b.lower = -std::numeric_limits<double>::infinity();
                b.upper = std::numeric_limits<double>::infinity();
                if (j->type != urdf::Joint::CONTINUOUS && j->limits && j->limits->upper > j->limits->lower) {
                    b.lower = j->limits->lower;
                    b.upper = j->limits->upper;
                }
                if (j->dynamics) {   /* URDF <dynamics>: default friction, the extras override it */
                    b.fv = j->dynamics->damping;
                    b.fc = j->dynamics->friction;
                }
                bodies.push_back(b);
                const int nbi = (int)bodies.size() - 1;
                add_frame(cl->name, nbi, Matrix3d::Identity(), Vector3d::Zero());
                add_inertia(*cl, nbi, Matrix3d::Identity(), Vector3d::Zero());
                visit(*cl, nbi, Matrix3d::Identity(), Vector3d::Zero());
                break;
            }
            case urdf::Joint::FLOATING:
                fail("joint '%s': floating joint (floating base) is not supported; the base must be fixed", j->name.c_str());
            case urdf::Joint::PLANAR:
                fail("joint '%s': unsupported joint type planar", j->name.c_str());
            default:
                fail("joint '%s': unsupported joint type", j->name.c_str());
            }
        }
    }
};

/* Small deterministic generator for the identification states (no global state). */
struct Lcg {
    unsigned long long s;
    double uniform(double lo, double hi)
    {
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        return lo + (hi - lo) * (double)(s >> 11) * (1.0 / 9007199254740992.0);
    }
};

/* Base parameters (Gautier 1990, numerical): W = [Y(s_1); ...; Y(s_K)] over random states,
 * W P = Q [R11 R12; 0 0], rank r; theta_b = theta_1 + R11^-1 R12 theta_2. */
void find_base_parameters(model *m)
{
    const int n = m->n;
    const int np = (int)model_param_count(m);
    const int K = std::max(40, 3 * np / std::max(1, n) + 20);
    Eigen::MatrixXd W(K * n, np);
    std::vector<double> Y((size_t)n * np), q(n), qd(n), qdr(n), qddr(n);
    Lcg rng{0x5eedULL};
    for (int s = 0; s < K; ++s) {
        for (int i = 0; i < n; ++i) {
            const Body &b = m->b[i];
            const double lo = std::isfinite(b.lower) ? b.lower : (b.prismatic ? -1.0 : -M_PI);
            const double hi = std::isfinite(b.upper) ? b.upper : (b.prismatic ? 1.0 : M_PI);
            q[i] = rng.uniform(lo, hi);
            qd[i] = rng.uniform(-2, 2);
            qdr[i] = rng.uniform(-2, 2);
            qddr[i] = rng.uniform(-2, 2);
        }
        model_regressor(m, q.data(), qd.data(), qdr.data(), qddr.data(), Y.data());
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < np; ++c) W(s * n + r, c) = Y[(size_t)r * np + c];
    }
    /* Scale columns so the rank decision does not depend on units. */
    Eigen::VectorXd scale(np);
    for (int c = 0; c < np; ++c) {
        const double nc = W.col(c).norm();
        scale(c) = nc > 0 ? 1.0 / nc : 1.0;
        W.col(c) *= scale(c);
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(W);
    qr.setThreshold(1e-9);
    const int r = (int)qr.rank();
    const Eigen::MatrixXd R = qr.matrixR().topRows(r).template triangularView<Eigen::Upper>();
    const Eigen::MatrixXd R11 = R.leftCols(r).template triangularView<Eigen::Upper>();
    const Eigen::MatrixXd Kd = R11.template triangularView<Eigen::Upper>().solve(R.rightCols(np - r));
    const auto &perm = qr.colsPermutation().indices();
    /* sort the base columns ascending, keep K rows consistent */
    std::vector<int> order(r);
    for (int i = 0; i < r; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return perm(a) < perm(b); });
    m->nb = r;
    for (int row = 0; row < r; ++row) {
        const int i = order[row];
        const int ci = perm(i);
        m->base_cols[row] = (size_t)ci;
        for (int c = 0; c < PMAX; ++c) m->K[row][c] = 0.0;
        /* scaled: theta_s = theta / scale, theta_b,s(i) = theta_s(ci) + sum Kd(i,j) theta_s(cj);
         * unscaled Y_b column ci = W column / scale(ci), so theta_b(i) = theta_b,s(i) / scale(ci). */
        m->K[row][ci] = 1.0;
        for (int j = 0; j < np - r; ++j) {
            const int cj = perm(r + j);
            m->K[row][cj] = Kd(i, j) * scale(ci) / scale(cj);
        }
    }
}

model *build(const std::string &xml, const model_extras *ex, char *err, size_t errlen)
{
    Capture cap;
    console_bridge::useOutputHandler(&cap);
    std::unique_ptr<model> mp;
    try {
        urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(xml);
        console_bridge::restorePreviousOutputHandler();
        /* urdfdom links hold shared pointers to their children: a loop in the file is a cycle
         * of shared pointers that would never be freed, so cut them when we are done */
        struct Unlink {
            urdf::ModelInterfaceSharedPtr u;
            ~Unlink()
            {
                if (!u) return;
                for (auto &kv : u->links_) {
                    kv.second->child_links.clear();
                    kv.second->child_joints.clear();
                    kv.second->parent_joint.reset();
                }
            }
        } unlink{u};
        if (!u)
            fail("malformed URDF (urdfdom: %s)", cap.text.empty() ? "no detail" : cap.text.c_str());
        /* a kinematic loop: some link is the child of two joints (urdfdom keeps the last) */
        std::map<std::string, std::string> parent_joint;
        for (const auto &kv : u->joints_) {
            const std::string &c = kv.second->child_link_name;
            auto it = parent_joint.find(c);
            if (it != parent_joint.end())
                fail("joint '%s': link '%s' is already the child of joint '%s' (a kinematic loop; only trees are supported)",
                     kv.first.c_str(), c.c_str(), it->second.c_str());
            parent_joint[c] = kv.first;
        }
        urdf::LinkConstSharedPtr root = u->getRoot();
        if (!root) fail("URDF has no root link");
        mp.reset(new model());
        model *m = mp.get();
        Builder bld{m, {}, {}};
        bld.add_frame(root->name, -1, Matrix3d::Identity(), Vector3d::Zero());
        bld.add_inertia(*root, -1, Matrix3d::Identity(), Vector3d::Zero());
        bld.visit(*root, -1, Matrix3d::Identity(), Vector3d::Zero());
        const int n = (int)bld.bodies.size();
        if (n == 0) fail("URDF '%s' has no movable joint", u->getName().c_str());

        /* joint order: the extras' order (parents first), else depth first */
        std::vector<int> order(n);   /* order[k] = DFS index of model joint k */
        if (ex && ex->n_joints > 0) {
            if ((int)ex->n_joints != n)
                fail("extras list %zu joints, URDF has %d movable joints", ex->n_joints, n);
            std::vector<int> pos(n, -1);
            for (int k = 0; k < n; ++k) {
                int found = -1;
                for (int i = 0; i < n; ++i)
                    if (std::strncmp(bld.bodies[i].name, ex->joint[k].name, ARMCTL_NAME_LEN) == 0) found = i;
                if (found < 0) fail("joint '%.*s': not a movable joint of the URDF", ARMCTL_NAME_LEN, ex->joint[k].name);
                if (pos[found] >= 0) fail("joint '%.*s': listed twice", ARMCTL_NAME_LEN, ex->joint[k].name);
                pos[found] = k;
                order[k] = found;
            }
            for (int k = 0; k < n; ++k) {
                const int par = bld.bodies[order[k]].parent;
                if (par >= 0 && pos[par] > k)
                    fail("joint '%s': listed before its parent joint '%s'", bld.bodies[order[k]].name,
                         bld.bodies[par].name);
            }
        } else {
            for (int k = 0; k < n; ++k) order[k] = k;
        }
        std::vector<int> newidx(n);
        for (int k = 0; k < n; ++k) newidx[order[k]] = k;
        m->n = n;
        m->total_mass = 0;
        for (int k = 0; k < n; ++k) {
            m->b[k] = bld.bodies[order[k]];
            if (m->b[k].parent >= 0) m->b[k].parent = newidx[m->b[k].parent];
            m->total_mass += m->b[k].mass;
            if (ex && ex->n_joints > 0) {
                const model_joint_extra &je = ex->joint[k];
                const double G = je.gear_ratio == 0.0 ? 1.0 : je.gear_ratio;
                /* friction NaN: keep the URDF's <dynamics> value */
                if (!(je.rotor_inertia_kg_m2 >= 0) || !(std::isnan(je.viscous_Nm_s_rad) || je.viscous_Nm_s_rad >= 0) ||
                    !(std::isnan(je.coulomb_Nm) || je.coulomb_Nm >= 0))
                    fail("joint '%s': rotor inertia and friction must be non-negative", m->b[k].name);
                m->b[k].armature = G * G * je.rotor_inertia_kg_m2;
                if (!std::isnan(je.viscous_Nm_s_rad)) m->b[k].fv = je.viscous_Nm_s_rad;
                if (!std::isnan(je.coulomb_Nm)) m->b[k].fc = je.coulomb_Nm;
            }
        }
        m->nframes = (int)bld.frames.size();
        for (int f = 0; f < m->nframes; ++f) {
            m->fr[f] = bld.frames[f];
            if (m->fr[f].body >= 0) m->fr[f].body = newidx[m->fr[f].body];
        }
        m->gravity = Vector3d(0, 0, -9.81);
        if (ex && ex->gravity_set)
            m->gravity = Vector3d(ex->gravity_m_s2[0], ex->gravity_m_s2[1], ex->gravity_m_s2[2]);
        find_base_parameters(m);
        return mp.release();
    } catch (const BuildError &e) {
        console_bridge::restorePreviousOutputHandler();
        if (err && errlen) snprintf(err, errlen, "%s", e.msg.c_str());
    } catch (const std::exception &e) {
        console_bridge::restorePreviousOutputHandler();
        if (err && errlen) snprintf(err, errlen, "malformed URDF: %s", e.what());
    }
    return nullptr;
}


}  // namespace

/* ---------------------------------------------------------------------------------------- */
/* C interface                                                                               */

extern "C" {

model *model_build_string(const char *urdf_xml, const model_extras *extras, char *err, size_t errlen)
{
    if (!urdf_xml) {
        if (err && errlen) snprintf(err, errlen, "no URDF text");
        return nullptr;
    }
    return build(std::string(urdf_xml), extras, err, errlen);
}

model *model_build(const char *urdf_path, const model_extras *extras, char *err, size_t errlen)
{
    std::ifstream in(urdf_path ? urdf_path : "");
    if (!in) {
        if (err && errlen) snprintf(err, errlen, "%s: cannot read", urdf_path ? urdf_path : "(null)");
        return nullptr;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    char sub[512];
    model *m = build(ss.str(), extras, sub, sizeof sub);
    if (!m && err && errlen) snprintf(err, errlen, "%s: %s", urdf_path, sub);
    return m;
}

void model_free(model *m) { delete m; }

size_t model_dof(const model *m) { return (size_t)m->n; }
const char *model_joint_name(const model *m, size_t i) { return i < (size_t)m->n ? m->b[i].name : nullptr; }
int model_joint_is_prismatic(const model *m, size_t i) { return i < (size_t)m->n && m->b[i].prismatic; }
double model_joint_lower(const model *m, size_t i) { return m->b[i].lower; }
double model_joint_upper(const model *m, size_t i) { return m->b[i].upper; }
double model_body_mass_kg(const model *m, size_t i) { return m->b[i].mass; }
double model_total_mass_kg(const model *m) { return m->total_mass; }
size_t model_frame_count(const model *m) { return (size_t)m->nframes; }
const char *model_frame_name(const model *m, size_t k) { return k < (size_t)m->nframes ? m->fr[k].name : nullptr; }
int model_frame_index(const model *m, const char *name)
{
    for (int k = 0; k < m->nframes; ++k)
        if (std::strncmp(m->fr[k].name, name, ARMCTL_NAME_LEN) == 0) return k;
    return -1;
}

void model_rnea(const model *m, const double *q, const double *qd, const double *qdd, double *tau)
{
    if (!qd || !qdd) {   /* the general recursion handles the missing terms */
        Kin k;
        kinematics(m, q, k);
        recursion(m, k, qd, qd, qdd, true, true, tau);
        return;
    }
    /* The RNEA of recursion() with qdr = qd written out (Featherstone Table 5.1), the hot path of
     * computed torque:  v_i = X_i v_p + S qd,  a_i = X_i a_p + S qdd + v_i x S qd,
     * f_i = I a_i + v_i x* I v_i,  tau_i = S^T f_i,  f_p += X_i^T f_i. */
    Kin k;
    kinematics(m, q, k);
    const int n = m->n;
    Vector3d w[NMAX], v[NMAX], dw[NMAX], dv[NMAX], fn[NMAX], ff[NMAX];
    for (int i = 0; i < n; ++i) {
        const Body &b = m->b[i];
        const Matrix3d &R = k.R[i];
        const int p = b.parent;
        if (p >= 0) {
            w[i].noalias() = R.transpose() * w[p];
            v[i].noalias() = R.transpose() * (v[p] + w[p].cross(k.p[i]));
            dw[i].noalias() = R.transpose() * dw[p];
            dv[i].noalias() = R.transpose() * (dv[p] + dw[p].cross(k.p[i]));
        } else {
            w[i].setZero();
            v[i].setZero();
            dw[i].setZero();
            dv[i].noalias() = R.transpose() * (-m->gravity);
        }
        const Vector3d s = b.axis * qd[i];
        if (b.prismatic) {
            v[i] += s;
            dv[i] += b.axis * qdd[i] + w[i].cross(s);
        } else {
            w[i] += s;
            dw[i] += b.axis * qdd[i] + w[i].cross(s);
            dv[i] += v[i].cross(s);
        }
        /* I v = [I_o w + h x v; m v - h x w], then f = I a + v x* (I v) */
        const Vector3d Ivn = b.I_o * w[i] + b.h.cross(v[i]);
        const Vector3d Ivf = b.mass * v[i] - b.h.cross(w[i]);
        fn[i] = b.I_o * dw[i] + b.h.cross(dv[i]) + w[i].cross(Ivn) + v[i].cross(Ivf);
        ff[i] = b.mass * dv[i] - b.h.cross(dw[i]) + w[i].cross(Ivf);
    }
    for (int i = n - 1; i >= 0; --i) {
        const Body &b = m->b[i];
        const double qdi = qd[i];
        tau[i] = (b.prismatic ? b.axis.dot(ff[i]) : b.axis.dot(fn[i])) + b.armature * qdd[i] + b.fv * qdi +
                 b.fc * sgn(qdi);
        const int p = b.parent;
        if (p >= 0) {
            const Vector3d fp = k.R[i] * ff[i];
            fn[p] += k.R[i] * fn[i] + k.p[i].cross(fp);
            ff[p] += fp;
        }
    }
}

void model_gravity(const model *m, const double *q, double *g)
{
    /* RNEA at rest: friction sign(0) = 0 and armature * 0 vanish */
    const double zero[NMAX] = {0};
    model_rnea(m, q, zero, zero, g);
}

void model_nonlinear(const model *m, const double *q, const double *qd, double *nl)
{
    const double zero[NMAX] = {0};
    model_rnea(m, q, qd, zero, nl);
}

void model_slotine_li(const model *m, const double *q, const double *qd, const double *qd_r,
                      const double *qdd_r, double *tau)
{
    Kin k;
    kinematics(m, q, k);
    recursion(m, k, qd, qd_r, qdd_r, true, true, tau);
    /* friction acts on the actual velocity qd (recursion used qd for it) */
}

void model_coriolis_matrix(const model *m, const double *q, const double *qd, double *C)
{
    /* Column j = C e_j from the Coriolis-form recursion with qdr = e_j, qddr = 0, no gravity:
     * the recursion is linear in (qdr, qddr) for fixed (q, qd). */
    Kin k;
    kinematics(m, q, k);
    const int n = m->n;
    double e[NMAX] = {0}, col[NMAX];
    for (int j = 0; j < n; ++j) {
        e[j] = 1.0;
        recursion(m, k, qd, e, nullptr, false, false, col);
        e[j] = 0.0;
        for (int i = 0; i < n; ++i) C[i * n + j] = col[i];
    }
}

void model_mass_matrix(const model *m, const double *q, double *M)
{
    /* Composite-rigid-body algorithm (Featherstone Table 6.2): Ic_p += X_i^T Ic_i X_i, then
     * M_ii = S_i^T Ic_i S_i and M_ij = S_j^T X^T ... Ic_i S_i up the ancestors. One backward
     * sweep: when body i is reached every child (index > i) has been added into Ic_i, so its
     * column F = Ic_i S_i is formed and carried up at once (two 3-vectors), then Ic_i is shifted
     * into the parent. Composite rotational inertias are kept as their six distinct entries
     * [xx xy xz yy yz zz] and rotated as R I R^T on the upper triangle only. */
    Kin k;
    kinematics(m, q, k, true);   /* no X_i of a root body below: M does not depend on its q */
    const int n = m->n;
    double mc[NMAX], hc[NMAX][3], Ic[NMAX][6];
    /* entries of joints on different branches of a tree stay zero */
    for (int i = 0; i < n * n; ++i) M[i] = 0.0;
    for (int i = 0; i < n; ++i) {
        const Body &b = m->b[i];
        mc[i] = b.mass;
        hc[i][0] = b.h.x(); hc[i][1] = b.h.y(); hc[i][2] = b.h.z();
        Ic[i][0] = b.I_o(0, 0); Ic[i][1] = b.I_o(0, 1); Ic[i][2] = b.I_o(0, 2);
        Ic[i][3] = b.I_o(1, 1); Ic[i][4] = b.I_o(1, 2); Ic[i][5] = b.I_o(2, 2);
    }
    /* index of entry (r, c) in the six distinct entries */
    static const int sym[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
    for (int i = n - 1; i >= 0; --i) {
        const Body &b = m->b[i];
        const double mi = mc[i];
        const Vector3d hi(hc[i][0], hc[i][1], hc[i][2]);
        const double *I = Ic[i];
        /* F = Ic_i S_i */
        Vector3d Fn, Ff;
        if (b.prismatic) { Fn = hi.cross(b.axis); Ff = mi * b.axis; }
        else if (b.axis_kind == 3) {
            const Vector3d &a = b.axis;
            Fn = Vector3d(I[0] * a.x() + I[1] * a.y() + I[2] * a.z(), I[1] * a.x() + I[3] * a.y() + I[4] * a.z(),
                          I[2] * a.x() + I[4] * a.y() + I[5] * a.z());
            Ff = -hi.cross(a);
        } else {
            /* axis = sign e_c: I a is a column of I, -h x a = sign (e_c x h) */
            const int c = b.axis_kind;
            const double sg = b.axis_sign;
            Fn = Vector3d(sg * I[sym[0][c]], sg * I[sym[1][c]], sg * I[sym[2][c]]);
            const int c1 = c == 2 ? 0 : c + 1, c2 = c == 0 ? 2 : c - 1;
            Ff(c) = 0.0;
            Ff(c1) = -sg * hi(c2);
            Ff(c2) = sg * hi(c1);
        }
        M[i * n + i] = (b.prismatic ? b.axis.dot(Ff) : b.axis.dot(Fn)) + b.armature;
        for (int j = i; m->b[j].parent >= 0;) {
            const Matrix3d &R = k.R[j];
            const int jp = m->b[j].parent;
            const Body &bq = m->b[jp];
            if (bq.parent < 0 && !bq.prismatic && bq.axis_kind != 3) {
                /* the last step, into a root body with a coordinate axis: only component c of
                 * n_p = R n + p x (R f) is needed */
                const int c = bq.axis_kind, c1 = c == 2 ? 0 : c + 1, c2 = c == 0 ? 2 : c - 1;
                const Vector3d &pj = k.p[j];
                const double f1 = R.row(c1).dot(Ff), f2 = R.row(c2).dot(Ff);
                const double v = bq.axis_sign * (R.row(c).dot(Fn) + (pj(c1) * f2 - pj(c2) * f1));
                M[i * n + jp] = v;
                M[jp * n + i] = v;
                break;
            }
            const Vector3d fp = R * Ff;
            const Vector3d np = R * Fn + k.p[j].cross(fp);
            Ff = fp;
            Fn = np;
            j = m->b[j].parent;
            const Body &bj = m->b[j];
            const double v = bj.prismatic ? bj.axis.dot(Ff) : bj.axis.dot(Fn);
            M[i * n + j] = v;
            M[j * n + i] = v;
        }
        const int p = b.parent;
        if (p < 0) continue;
        /* (m, h, I) of body i in the parent frame: h' = R h + m p,
         * I' = R I R^T - [p]x[Rh]x - [Rh]x[p]x - m [p]x^2 (parallel axis, 3.2.27) */
        /* with [a]x[b]x = b a^T - (a.b) 1 and u = R h + m/2 p the shift terms are
         * -[p]x[Rh]x - [Rh]x[p]x - m [p]x^2 = 2 (p.u) 1 - (u p^T + p u^T) */
        const Matrix3d &R = k.R[i];
        const Vector3d &pp = k.p[i];
        const Vector3d Rh = R * hi;
        const Vector3d u = Rh + (0.5 * mi) * pp;
        const Body &bp = m->b[p];
        if (bp.parent < 0 && !bp.prismatic && bp.axis_kind != 3) {
            /* a root body with a coordinate axis c: of its composite only I_cc enters M */
            const int c = bp.axis_kind;
            const double a0 = R(c, 0), a1 = R(c, 1), a2 = R(c, 2);
            const double t0 = a0 * I[0] + a1 * I[1] + a2 * I[2];
            const double t1 = a0 * I[1] + a1 * I[3] + a2 * I[4];
            const double t2 = a0 * I[2] + a1 * I[4] + a2 * I[5];
            Ic[p][sym[c][c]] += t0 * a0 + t1 * a1 + t2 * a2 - (u(c) * pp(c) + pp(c) * u(c)) + 2.0 * pp.dot(u);
            continue;
        }
        const Vector3d dh = Rh + mi * pp;
        mc[p] += mi;
        hc[p][0] += dh.x(); hc[p][1] += dh.y(); hc[p][2] += dh.z();
        /* T = R I (rows of T), then the upper triangle of T R^T */
        double T[3][3];
        for (int r = 0; r < 3; ++r) {
            const double a0 = R(r, 0), a1 = R(r, 1), a2 = R(r, 2);
            T[r][0] = a0 * I[0] + a1 * I[1] + a2 * I[2];
            T[r][1] = a0 * I[1] + a1 * I[3] + a2 * I[4];
            T[r][2] = a0 * I[2] + a1 * I[4] + a2 * I[5];
        }
        const double d = 2.0 * pp.dot(u);
        double *Ip = Ic[p];
        for (int r = 0; r < 3; ++r)
            for (int c = r; c < 3; ++c) {
                double v = T[r][0] * R(c, 0) + T[r][1] * R(c, 1) + T[r][2] * R(c, 2) - (u(r) * pp(c) + pp(r) * u(c));
                if (r == c) v += d;
                Ip[sym[r][c]] += v;
            }
    }
}

size_t model_param_count(const model *m) { return (size_t)m->n * (MODEL_PARAMS_PER_LINK + MODEL_PARAMS_PER_JOINT); }

void model_params(const model *m, double *th)
{
    const int n = m->n;
    for (int i = 0; i < n; ++i) {
        const Body &b = m->b[i];
        double *t = th + 10 * i;
        t[0] = b.mass;
        t[1] = b.h.x(); t[2] = b.h.y(); t[3] = b.h.z();
        t[4] = b.I_o(0, 0); t[5] = b.I_o(0, 1); t[6] = b.I_o(0, 2);
        t[7] = b.I_o(1, 1); t[8] = b.I_o(1, 2); t[9] = b.I_o(2, 2);
        double *u = th + 10 * n + 3 * i;
        u[0] = b.armature; u[1] = b.fv; u[2] = b.fc;
    }
}

namespace {
/* K(x): I x = K(x) pi for pi = [m, hx, hy, hz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]. Stored 6 x 10
 * (rows n0..n2, f0..f2). */
typedef Eigen::Matrix<double, 6, 10> Mat6x10;

inline Mat6x10 Kmat(const Motion &x)
{
    const Vector3d &w = x.w, &v = x.v;
    Mat6x10 K = Mat6x10::Zero();
    /* n = I_o w + h x v */
    K(0, 4) = w.x(); K(0, 5) = w.y(); K(0, 6) = w.z();
    K(1, 5) = w.x(); K(1, 7) = w.y(); K(1, 8) = w.z();
    K(2, 6) = w.x(); K(2, 8) = w.y(); K(2, 9) = w.z();
    /* h x v = [hy vz - hz vy; hz vx - hx vz; hx vy - hy vx] */
    K(0, 2) += v.z(); K(0, 3) -= v.y();
    K(1, 3) += v.x(); K(1, 1) -= v.z();
    K(2, 1) += v.y(); K(2, 2) -= v.x();
    /* f = m v - h x w */
    K(3, 0) = v.x(); K(4, 0) = v.y(); K(5, 0) = v.z();
    K(3, 2) -= w.z(); K(3, 3) += w.y();
    K(4, 3) -= w.x(); K(4, 1) += w.z();
    K(5, 1) -= w.y(); K(5, 2) += w.x();
    return K;
}

inline void crf_cols(const Motion &a, Mat6x10 &K)
{
    for (int c = 0; c < 10; ++c) {
        const Force f{K.col(c).head<3>(), K.col(c).tail<3>()};
        const Force g = crf(a, f);
        K.col(c).head<3>() = g.n;
        K.col(c).tail<3>() = g.f;
    }
}
}  // namespace

void model_regressor(const model *m, const double *q, const double *qd, const double *qdr,
                     const double *qddr, double *Y)
{
    Kin k;
    kinematics(m, q, k);
    const int n = m->n;
    const int np = (int)model_param_count(m);
    Motion v[NMAX], w[NMAX], a[NMAX];
    Motion Sdown[NMAX][NMAX];   /* Sdown[i][j]: joint j's axis (j an ancestor of i) in body i's frame */
    for (int i = 0; i < n * np; ++i) Y[i] = 0.0;
    for (int i = 0; i < n; ++i) {
        const Body &b = m->b[i];
        const int p = b.parent;
        Motion vp{Vector3d::Zero(), Vector3d::Zero()}, wp = vp, ap = vp;
        if (p >= 0) { vp = v[p]; wp = w[p]; ap = a[p]; }
        else ap.v = -m->gravity;
        const Motion Sqd = joint_motion(b, qd[i]), Sqdr = joint_motion(b, qdr[i]), Sqdd = joint_motion(b, qddr[i]);
        v[i] = to_child(k, i, vp); v[i].w += Sqd.w; v[i].v += Sqd.v;
        w[i] = to_child(k, i, wp); w[i].w += Sqdr.w; w[i].v += Sqdr.v;
        a[i] = to_child(k, i, ap);
        const Motion vxS = crm(v[i], Sqdr);
        a[i].w += Sqdd.w + vxS.w; a[i].v += Sqdd.v + vxS.v;
        /* A = K(a) + 1/2 [ (v x*) K(w) - K(v x w) + (w x*) K(v) ]  (see recursion());
         * with qd_r = qd (the joint-torque regressor) it is K(a) + (v x*) K(v) */
        Mat6x10 A;
        if (qdr == qd) {
            /* closed form of K(a) + (v x*) K(v) (body regressor): with the classical
             * acceleration c = a_v + w x v of the origin and [v]x[w]x - [w]x[v]x = [v x w]x,
             *   m:  [0; c]
             *   h:  [-[c]x; [dw]x + [w]x^2]
             *   I:  [L(dw) + [w]x L(w); 0],  L(x) i = I_o x for i = (Ixx Ixy Ixz Iyy Iyz Izz) */
            const Vector3d &wv = v[i].w, &dw = a[i].w;
            const Vector3d c = a[i].v + wv.cross(v[i].v);
            A.setZero();
            A.block<3, 1>(3, 0) = c;
            Eigen::Matrix3d Cx, Wx, DWx;
            Cx << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
            Wx << 0, -wv.z(), wv.y(), wv.z(), 0, -wv.x(), -wv.y(), wv.x(), 0;
            DWx << 0, -dw.z(), dw.y(), dw.z(), 0, -dw.x(), -dw.y(), dw.x(), 0;
            A.block<3, 3>(0, 1) = -Cx;
            A.block<3, 3>(3, 1) = DWx + Wx * Wx;
            Eigen::Matrix<double, 3, 6> Ld, Lw;
            Ld << dw.x(), dw.y(), dw.z(), 0, 0, 0, 0, dw.x(), 0, dw.y(), dw.z(), 0, 0, 0, dw.x(), 0, dw.y(), dw.z();
            Lw << wv.x(), wv.y(), wv.z(), 0, 0, 0, 0, wv.x(), 0, wv.y(), wv.z(), 0, 0, 0, wv.x(), 0, wv.y(), wv.z();
            A.block<3, 6>(0, 4) = Ld + Wx * Lw;
        } else {
            A = Kmat(a[i]);
            Mat6x10 t1 = Kmat(w[i]);
            crf_cols(v[i], t1);
            Mat6x10 t3 = Kmat(v[i]);
            crf_cols(w[i], t3);
            A += 0.5 * (t1 - Kmat(crm(v[i], w[i])) + t3);
        }
        /* Y_{j, body i} = S_j^T X_{j<-i}^T A_i = (X_{i<-j} S_j)^T A_i: carry the ancestors' joint
         * axes down into body i's frame (one motion transform each) instead of carrying the ten
         * force columns of A up (ten force transforms each) */
        Sdown[i][i] = joint_motion(b, 1.0);
        for (int j = p; j >= 0; j = m->b[j].parent) Sdown[i][j] = to_child(k, i, Sdown[p][j]);
        for (int j = i; j >= 0; j = m->b[j].parent) {
            const Motion &S = Sdown[i][j];
            double *yrow = Y + j * np + 10 * i;
            for (int c = 0; c < 10; ++c)
                yrow[c] = S.w.dot(A.col(c).head<3>()) + S.v.dot(A.col(c).tail<3>());
        }
        double *yj = Y + i * np + 10 * n + 3 * i;
        yj[0] = qddr[i];
        yj[1] = qd[i];
        yj[2] = sgn(qd[i]);
    }
}

size_t model_base_param_count(const model *m) { return (size_t)m->nb; }
const size_t *model_base_columns(const model *m) { return m->base_cols; }

void model_base_params(const model *m, const double *theta, double *theta_b)
{
    const int np = (int)model_param_count(m);
    for (int r = 0; r < m->nb; ++r) {
        double s = 0;
        for (int c = 0; c < np; ++c) s += m->K[r][c] * theta[c];
        theta_b[r] = s;
    }
}

void model_base_regressor(const model *m, const double *q, const double *qd, const double *qd_r,
                          const double *qdd_r, double *Yb)
{
    double Y[NMAX * PMAX];
    model_regressor(m, q, qd, qd_r, qdd_r, Y);
    const int n = m->n, np = (int)model_param_count(m), nb = m->nb;
    for (int i = 0; i < n; ++i)
        for (int r = 0; r < nb; ++r) Yb[i * nb + r] = Y[i * np + (int)m->base_cols[r]];
}

void model_energy(const model *m, const double *q, const double *qd, double *kinetic_J,
                  double *potential_J)
{
    Kin k;
    kinematics(m, q, k);
    Motion v[NMAX];
    Matrix3d R0[NMAX];
    Vector3d p0[NMAX];
    double T = 0, P = 0;
    for (int i = 0; i < m->n; ++i) {
        const Body &b = m->b[i];
        const int p = b.parent;
        if (p < 0) {
            v[i] = to_child(k, i, Motion{Vector3d::Zero(), Vector3d::Zero()});
            R0[i] = k.R[i]; p0[i] = k.p[i];
        } else {
            v[i] = to_child(k, i, v[p]);
            R0[i] = R0[p] * k.R[i]; p0[i] = p0[p] + R0[p] * k.p[i];
        }
        const Motion S = joint_motion(b, qd[i]);
        v[i].w += S.w; v[i].v += S.v;
        const Force Iv = inertia_times(b, v[i]);
        T += 0.5 * (v[i].w.dot(Iv.n) + v[i].v.dot(Iv.f)) + 0.5 * b.armature * qd[i] * qd[i];
        P -= m->gravity.dot(b.mass * p0[i] + R0[i] * b.h);   /* (3.2.32) */
    }
    if (kinetic_J) *kinetic_J = T;
    if (potential_J) *potential_J = P;
}

static void frame_pose(const model *m, const Kin &k, int frame, Matrix3d &R0, Vector3d &p0,
                       Matrix3d *Rb, Vector3d *pb)
{
    /* world pose of every body: R0_i = R0_p R_i, p0_i = p0_p + R0_p p_i */
    for (int i = 0; i < m->n; ++i) {
        const int p = m->b[i].parent;
        if (p < 0) { Rb[i] = k.R[i]; pb[i] = k.p[i]; }
        else { Rb[i] = Rb[p] * k.R[i]; pb[i] = pb[p] + Rb[p] * k.p[i]; }
    }
    const Frame &f = m->fr[frame];
    if (f.body < 0) { R0 = f.R; p0 = f.p; }
    else { R0 = Rb[f.body] * f.R; p0 = pb[f.body] + Rb[f.body] * f.p; }
}

void model_fk(const model *m, const double *q, int frame, double pos_m[3], double rot[9])
{
    Kin k;
    kinematics(m, q, k);
    Matrix3d Rb[NMAX], R0;
    Vector3d pb[NMAX], p0;
    frame_pose(m, k, frame, R0, p0, Rb, pb);
    for (int r = 0; r < 3; ++r) {
        pos_m[r] = p0(r);
        for (int c = 0; c < 3; ++c) rot[3 * r + c] = R0(r, c);
    }
}

void model_jacobian(const model *m, const double *q, int frame, double *J)
{
    Kin k;
    kinematics(m, q, k);
    Matrix3d Rb[NMAX], R0;
    Vector3d pb[NMAX], p0;
    frame_pose(m, k, frame, R0, p0, Rb, pb);
    const int n = m->n;
    for (int i = 0; i < 6 * n; ++i) J[i] = 0.0;
    /* column j for each ancestor joint j: revolute [z x (p - o_j); z], prismatic [z; 0] (A.3) */
    for (int j = m->fr[frame].body; j >= 0; j = m->b[j].parent) {
        const Vector3d z = Rb[j] * m->b[j].axis;
        Vector3d lin, ang;
        if (m->b[j].prismatic) { lin = z; ang.setZero(); }
        else { lin = z.cross(p0 - pb[j]); ang = z; }
        for (int r = 0; r < 3; ++r) { J[r * n + j] = lin(r); J[(3 + r) * n + j] = ang(r); }
    }
}

model_pd_status model_solve_spd(size_t n, const double *A, const double *b, double margin,
                                const double *q_rad, double *L, double *x, model_pd_report *rep)
{
    /* A = L D L^T, unit lower L (strictly lower part of work), pivots D on the diagonal of work.
     * d_k = a_kk - sum_j<k L_kj^2 d_j; the factorisation stops at the first pivot <= margin:
     * a matrix that is not positive definite (or too close to it) is never inverted. */
    model_pd_status st = MODEL_PD_OK;
    size_t imin = 0;
    double dmin = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < n; ++k) {
        double d = A[k * n + k];
        for (size_t j = 0; j < k; ++j) d -= L[k * n + j] * L[k * n + j] * L[j * n + j];
        if (!std::isfinite(d)) { dmin = d; imin = k; st = MODEL_PD_NOT_PD; break; }
        if (d < dmin) { dmin = d; imin = k; }
        if (!(d > 0.0)) { st = MODEL_PD_NOT_PD; break; }
        if (!(d > margin)) { st = MODEL_PD_BELOW_MARGIN; break; }
        L[k * n + k] = d;
        for (size_t i = k + 1; i < n; ++i) {
            double s = A[i * n + k];
            for (size_t j = 0; j < k; ++j) s -= L[i * n + j] * L[k * n + j] * L[j * n + j];
            L[i * n + k] = s / d;
        }
    }
    if (rep) {
        rep->status = st;
        rep->pivot_index = imin;
        rep->min_pivot = dmin;
        rep->margin = margin;
        rep->n = q_rad ? std::min(n, (size_t)ARMCTL_MAX_JOINTS) : 0;
        for (size_t i = 0; i < rep->n; ++i) rep->q_rad[i] = q_rad[i];
    }
    if (st != MODEL_PD_OK) return st;
    /* forward L y = b, diagonal D z = y, backward L^T x = z */
    for (size_t i = 0; i < n; ++i) {
        double s = b[i];
        for (size_t j = 0; j < i; ++j) s -= L[i * n + j] * x[j];
        x[i] = s;
    }
    for (size_t i = 0; i < n; ++i) x[i] /= L[i * n + i];
    for (size_t i = n; i-- > 0;) {
        double s = x[i];
        for (size_t j = i + 1; j < n; ++j) s -= L[j * n + i] * x[j];
        x[i] = s;
    }
    return MODEL_PD_OK;
}

}  // extern "C"

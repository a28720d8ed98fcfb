/* Dynamics benchmark: armctl's model against Orocos KDL (same process) and Pinocchio (results
 * of bench_pinocchio, same states), on the same URDFs.
 *   bench_dynamics --states DIR COUNT ROBOT...   write DIR/ROBOT.states (random states)
 *   bench_dynamics DIR ROBOT...                  time ours and KDL, read Pinocchio's, print
 * Per call: median and 99th percentile over every state (the clock's own cost subtracted). */
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/tree.hpp>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Core>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "bench_common.h"
#include "model.h"

namespace {

/* --- URDF -> KDL (what ROS's kdl_parser does; it is not packaged in Debian) --- */
KDL::Frame to_kdl(const urdf::Pose &p)
{
    double x, y, z, w;
    p.rotation.getQuaternion(x, y, z, w);
    return KDL::Frame(KDL::Rotation::Quaternion(x, y, z, w), KDL::Vector(p.position.x, p.position.y, p.position.z));
}

KDL::RigidBodyInertia to_kdl(const urdf::InertialSharedPtr &i)
{
    if (!i) return KDL::RigidBodyInertia();
    const KDL::Frame o = to_kdl(i->origin);
    const KDL::RotationalInertia Ic(i->ixx, i->iyy, i->izz, i->ixy, i->ixz, i->iyz);
    const KDL::RigidBodyInertia rot = o.M * KDL::RigidBodyInertia(0, KDL::Vector::Zero(), Ic);
    return KDL::RigidBodyInertia(i->mass, o.p, rot.getRotationalInertia());
}

void add_children(KDL::Tree &tree, const urdf::LinkConstSharedPtr &link, std::string &deepest, int depth, int &best)
{
    if (depth > best) { best = depth; deepest = link->name; }
    for (const urdf::LinkSharedPtr &c : link->child_links) {
        const urdf::JointSharedPtr &j = c->parent_joint;
        const KDL::Frame F = to_kdl(j->parent_to_joint_origin_transform);
        const KDL::Vector ax(j->axis.x, j->axis.y, j->axis.z);
        KDL::Joint kj(j->name, KDL::Joint::None);
        if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS)
            kj = KDL::Joint(j->name, F.p, F.M * ax, KDL::Joint::RotAxis);
        else if (j->type == urdf::Joint::PRISMATIC)
            kj = KDL::Joint(j->name, F.p, F.M * ax, KDL::Joint::TransAxis);
        tree.addSegment(KDL::Segment(c->name, kj, F, to_kdl(c->inertial)), link->name);
        add_children(tree, c, deepest, depth + 1, best);
    }
}

bool kdl_chain(const std::string &path, KDL::Chain &chain)
{
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(ss.str());
    if (!u) return false;
    KDL::Tree tree(u->getRoot()->name);
    std::string deepest;
    int best = -1;
    add_children(tree, u->getRoot(), deepest, 0, best);
    return tree.getChain(u->getRoot()->name, deepest, chain);
}

struct PinResult {
    bool ok = false;
    std::map<std::string, bench::Stat> t;
    std::vector<double> data;   /* per state: tau (n), M (n n), Y (n 10n) */
};

PinResult read_pin(const std::string &dir, const std::string &robot, int n, long count)
{
    PinResult r;
    std::ifstream t(dir + "/" + robot + ".pin.txt");
    if (!t) return r;
    std::string key;
    for (int i = 0; i < 4 && t >> key; ++i) {
        bench::Stat s;
        t >> s.median_us >> s.p99_us;
        r.t[key] = s;
    }
    FILE *b = std::fopen((dir + "/" + robot + ".pin.bin").c_str(), "rb");
    if (!b) return r;
    const size_t per = (size_t)n + (size_t)n * n + (size_t)n * 10 * n;
    r.data.resize(per * (size_t)std::min(count, bench::AGREE));
    r.ok = std::fread(r.data.data(), sizeof(double), r.data.size(), b) == r.data.size();
    std::fclose(b);
    return r;
}

void print_row(const char *what, const bench::Stat &o, const bench::Stat *k, const bench::Stat *p)
{
    std::printf("  %-16s %8.3f %8.3f", what, o.median_us, o.p99_us);
    if (k) std::printf(" %8.3f %8.3f %7.1fx", k->median_us, k->p99_us, k->median_us / o.median_us);
    else std::printf(" %8s %8s %8s", "n/a", "", "");
    if (p) std::printf(" %8.3f %8.3f %7.2fx", p->median_us, p->p99_us, p->median_us / o.median_us);
    else std::printf(" %8s %8s %8s", "n/a", "", "");
    std::printf("\n");
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc >= 5 && !std::strcmp(argv[1], "--states")) {
        const std::string dir = argv[2];
        const long count = std::atol(argv[3]);
        for (int a = 4; a < argc; ++a) {
            char err[512];
            const std::string path = std::string("robots/") + argv[a] + "/" + argv[a] + ".urdf";
            model *m = model_build(path.c_str(), nullptr, err, sizeof err);
            if (!m) { std::fprintf(stderr, "%s\n", err); return 1; }
            bench::States s;
            s.n = (int)model_dof(m);
            s.count = count;
            unsigned long long seed = 0x1234567ULL + (unsigned long long)a;
            auto uni = [&](double lo, double hi) {
                seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
                return lo + (hi - lo) * (double)(seed >> 11) * (1.0 / 9007199254740992.0);
            };
            for (long k = 0; k < count; ++k)
                for (int i = 0; i < s.n; ++i) {
                    double lo = model_joint_lower(m, i), hi = model_joint_upper(m, i);
                    if (!std::isfinite(lo) || !std::isfinite(hi)) { lo = -M_PI; hi = M_PI; }
                    s.q.push_back(uni(lo, hi));
                    s.qd.push_back(uni(-2, 2));
                    s.qdd.push_back(uni(-2, 2));
                }
            model_free(m);
            if (!bench::write_states(dir + "/" + argv[a] + ".states", s)) return 1;
        }
        return 0;
    }
    if (argc < 3) { std::fprintf(stderr, "usage: bench_dynamics [--states DIR COUNT] DIR ROBOT...\n"); return 2; }
    const std::string dir = argv[1];
    const double over = bench::timer_overhead_ns();
    std::printf("Dynamics per call [us]: median and 99th percentile; ratio = their median / ours (>1: we are faster)\n");
    std::printf("(clock overhead %.0f ns subtracted; ours as built for the firmware (-O3), KDL Debian build, Pinocchio PyPI pin, -O3)\n", over);
    for (int a = 2; a < argc; ++a) {
        const std::string robot = argv[a];
        bench::States s;
        if (!bench::read_states(dir + "/" + robot + ".states", s)) { std::fprintf(stderr, "no states for %s\n", robot.c_str()); return 1; }
        const int n = s.n;
        char err[512];
        const std::string path = "robots/" + robot + "/" + robot + ".urdf";
        model_extras ex;
        std::memset(&ex, 0, sizeof ex);
        model *m0 = model_build(path.c_str(), nullptr, err, sizeof err);
        ex.n_joints = (size_t)n;   /* frictionless, no rotors: the peers model neither */
        for (int i = 0; i < n; ++i) std::snprintf(ex.joint[i].name, ARMCTL_NAME_LEN, "%s", model_joint_name(m0, (size_t)i));
        model_free(m0);
        model *m = model_build(path.c_str(), &ex, err, sizeof err);
        if (!m) { std::fprintf(stderr, "%s\n", err); return 1; }
        const size_t np = model_param_count(m);
        std::vector<double> tau(n), M((size_t)n * n), Nl(n), acc(n), Y((size_t)n * np);
        const double *Q = s.q.data(), *V = s.qd.data(), *A = s.qdd.data();
        const bench::Stat o_rnea = bench::time_each(s.count, over, [&](long k) { model_rnea(m, Q + k * n, V + k * n, A + k * n, tau.data()); });
        const bench::Stat o_mass = bench::time_each(s.count, over, [&](long k) { model_mass_matrix(m, Q + k * n, M.data()); });
        const bench::Stat o_reg = bench::time_each(s.count, over, [&](long k) {
            model_regressor(m, Q + k * n, V + k * n, V + k * n, A + k * n, Y.data());
        });
        const bench::Stat o_ct = bench::time_each(s.count, over, [&](long k) {
            model_mass_matrix(m, Q + k * n, M.data());
            model_nonlinear(m, Q + k * n, V + k * n, Nl.data());
            for (int i = 0; i < n; ++i) acc[i] = A[k * n + i] + bench::KV * 0.01 + bench::KP * 0.001;
            for (int i = 0; i < n; ++i) {
                double t = Nl[i];
                for (int j = 0; j < n; ++j) t += M[i * n + j] * acc[j];
                tau[i] = t;
            }
        });

        /* KDL */
        KDL::Chain chain;
        if (!kdl_chain(path, chain) || (int)chain.getNrOfJoints() != n) { std::fprintf(stderr, "%s: KDL chain\n", robot.c_str()); return 1; }
        KDL::ChainIdSolver_RNE kid(chain, KDL::Vector(0, 0, -9.81));
        KDL::ChainDynParam kdp(chain, KDL::Vector(0, 0, -9.81));
        KDL::JntArray kq(n), kv(n), ka(n), kt(n), kz(n), knl(n), kacc(n);
        KDL::Wrenches fext(chain.getNrOfSegments(), KDL::Wrench::Zero());
        KDL::JntSpaceInertiaMatrix kM(n);
        auto load = [&](long k) {
            for (int i = 0; i < n; ++i) { kq(i) = Q[k * n + i]; kv(i) = V[k * n + i]; ka(i) = A[k * n + i]; }
        };
        const bench::Stat k_rnea = bench::time_each(s.count, over, [&](long k) { load(k); kid.CartToJnt(kq, kv, ka, fext, kt); });
        const bench::Stat k_mass = bench::time_each(s.count, over, [&](long k) { load(k); kdp.JntToMass(kq, kM); });
        const bench::Stat k_ct = bench::time_each(s.count, over, [&](long k) {
            load(k);
            kdp.JntToMass(kq, kM);
            kid.CartToJnt(kq, kv, kz, fext, knl);
            for (int i = 0; i < n; ++i) kacc(i) = ka(i) + bench::KV * 0.01 + bench::KP * 0.001;
            kt.data.noalias() = kM.data * kacc.data;
            kt.data += knl.data;
        });

        /* agreement on the first AGREE states */
        const PinResult pr = read_pin(dir, robot, n, s.count);
        double d_kdl_tau = 0, d_kdl_M = 0, d_pin_tau = 0, d_pin_M = 0, d_pin_Y = 0;
        const long ma = std::min(s.count, bench::AGREE);
        const size_t per = (size_t)n + (size_t)n * n + (size_t)n * 10 * n;
        /* our inertial columns [m h Ixx Ixy Ixz Iyy Iyz Izz] vs Pinocchio's [m h Ixx Ixy Iyy Ixz Iyz Izz] */
        static const int perm[10] = {0, 1, 2, 3, 4, 5, 7, 6, 8, 9};
        for (long k = 0; k < ma; ++k) {
            model_rnea(m, Q + k * n, V + k * n, A + k * n, tau.data());
            model_mass_matrix(m, Q + k * n, M.data());
            model_regressor(m, Q + k * n, V + k * n, V + k * n, A + k * n, Y.data());
            load(k);
            kid.CartToJnt(kq, kv, ka, fext, kt);
            kdp.JntToMass(kq, kM);
            double ts = 1, Ms = 1e-300;
            for (int i = 0; i < n; ++i) ts = std::max(ts, std::fabs(tau[i]));
            for (int i = 0; i < n * n; ++i) Ms = std::max(Ms, std::fabs(M[i]));
            for (int i = 0; i < n; ++i) {
                d_kdl_tau = std::max(d_kdl_tau, std::fabs(kt(i) - tau[i]) / ts);
                for (int j = 0; j < n; ++j) d_kdl_M = std::max(d_kdl_M, std::fabs(kM(i, j) - M[i * n + j]) / Ms);
            }
            if (pr.ok) {
                const double *pt = &pr.data[per * k], *pM = pt + n, *pY = pM + n * n;
                double Ys = 1;
                for (size_t i = 0; i < (size_t)n * np; ++i) Ys = std::max(Ys, std::fabs(Y[i]));
                for (int i = 0; i < n; ++i) {
                    d_pin_tau = std::max(d_pin_tau, std::fabs(pt[i] - tau[i]) / ts);
                    for (int j = 0; j < n; ++j) d_pin_M = std::max(d_pin_M, std::fabs(pM[i * n + j] - M[i * n + j]) / Ms);
                    for (int b = 0; b < n; ++b)
                        for (int c = 0; c < 10; ++c)
                            d_pin_Y = std::max(d_pin_Y, std::fabs(pY[i * 10 * n + 10 * b + c] - Y[i * np + 10 * b + perm[c]]) / Ys);
                }
            }
        }
        std::printf("\n%s (%d joints, %ld random states)          ours              KDL                       Pinocchio\n",
                    robot.c_str(), n, s.count);
        std::printf("  %-16s %8s %8s %8s %8s %8s %8s %8s %8s\n", "", "median", "p99", "median", "p99", "ratio", "median",
                    "p99", "ratio");
        const bench::Stat *p = pr.ok ? &pr.t.at("rnea") : nullptr;
        print_row("RNEA", o_rnea, &k_rnea, p);
        print_row("mass matrix", o_mass, &k_mass, pr.ok ? &pr.t.at("mass") : nullptr);
        print_row("regressor", o_reg, nullptr, pr.ok ? &pr.t.at("regressor") : nullptr);
        print_row("computed torque", o_ct, &k_ct, pr.ok ? &pr.t.at("ct") : nullptr);
        std::printf("  agreement (max relative, %ld states): KDL tau %.1e M %.1e", ma, d_kdl_tau, d_kdl_M);
        if (pr.ok) std::printf(" | Pinocchio tau %.1e M %.1e regressor %.1e\n", d_pin_tau, d_pin_M, d_pin_Y);
        else std::printf(" | Pinocchio: no results (bench_pinocchio not run)\n");
        model_free(m);
    }
    return 0;
}

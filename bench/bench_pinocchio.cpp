/* Pinocchio side of the dynamics benchmark (separate process, see bench_common.h).
 *   bench_pinocchio DIR ROBOT...   reads DIR/ROBOT.states, writes DIR/ROBOT.pin.txt (timings,
 *   joint names) and DIR/ROBOT.pin.bin (tau, M, regressor of the first AGREE states). */
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "bench_common.h"

int main(int argc, char **argv)
{
    if (argc < 3) { std::fprintf(stderr, "usage: bench_pinocchio DIR ROBOT...\n"); return 2; }
    const std::string dir = argv[1];
    const double over = bench::timer_overhead_ns();
    for (int a = 2; a < argc; ++a) {
        const std::string robot = argv[a];
        bench::States s;
        if (!bench::read_states(dir + "/" + robot + ".states", s)) { std::fprintf(stderr, "no states for %s\n", robot.c_str()); return 1; }
        pinocchio::Model model;
        pinocchio::urdf::buildModel("robots/" + robot + "/" + robot + ".urdf", model);
        model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
        pinocchio::Data data(model);
        if (model.nq != s.n || model.nv != s.n) { std::fprintf(stderr, "%s: nq %d nv %d, states n %d\n", robot.c_str(), model.nq, model.nv, s.n); return 1; }
        const int n = s.n;
        std::vector<Eigen::VectorXd> Q(s.count), V(s.count), A(s.count);
        for (long k = 0; k < s.count; ++k) {
            Q[k] = Eigen::Map<const Eigen::VectorXd>(&s.q[k * n], n);
            V[k] = Eigen::Map<const Eigen::VectorXd>(&s.qd[k * n], n);
            A[k] = Eigen::Map<const Eigen::VectorXd>(&s.qdd[k * n], n);
        }
        Eigen::VectorXd tau(n), acc(n);
        const bench::Stat rnea = bench::time_each(s.count, over, [&](long k) { pinocchio::rnea(model, data, Q[k], V[k], A[k]); });
        const bench::Stat crba = bench::time_each(s.count, over, [&](long k) { pinocchio::crba(model, data, Q[k]); });
        const bench::Stat reg = bench::time_each(s.count, over, [&](long k) {
            pinocchio::computeJointTorqueRegressor(model, data, Q[k], V[k], A[k]);
        });
        /* computed torque: tau = M(q) (qdd_d + Kv (qd_d - qd) + Kp (q_d - q)) + N(q, qd), with the
         * state as the desired one and q, qd offset by a fixed error */
        const bench::Stat ct = bench::time_each(s.count, over, [&](long k) {
            pinocchio::crba(model, data, Q[k]);
            pinocchio::nonLinearEffects(model, data, Q[k], V[k]);
            acc = A[k] + bench::KV * 0.01 * Eigen::VectorXd::Ones(n) + bench::KP * 0.001 * Eigen::VectorXd::Ones(n);
            tau.noalias() = data.M.selfadjointView<Eigen::Upper>() * acc;
            tau += data.nle;
        });
        FILE *t = std::fopen((dir + "/" + robot + ".pin.txt").c_str(), "w");
        std::fprintf(t, "rnea %.6f %.6f\nmass %.6f %.6f\nregressor %.6f %.6f\nct %.6f %.6f\njoints", rnea.median_us,
                     rnea.p99_us, crba.median_us, crba.p99_us, reg.median_us, reg.p99_us, ct.median_us, ct.p99_us);
        for (int j = 1; j < model.njoints; ++j) std::fprintf(t, " %s", model.names[j].c_str());
        std::fprintf(t, "\n");
        std::fclose(t);
        FILE *b = std::fopen((dir + "/" + robot + ".pin.bin").c_str(), "wb");
        const long m = std::min(s.count, bench::AGREE);
        for (long k = 0; k < m; ++k) {
            tau = pinocchio::rnea(model, data, Q[k], V[k], A[k]);
            std::fwrite(tau.data(), sizeof(double), n, b);
            pinocchio::crba(model, data, Q[k]);
            Eigen::MatrixXd M = data.M.selfadjointView<Eigen::Upper>();
            std::fwrite(M.data(), sizeof(double), (size_t)n * n, b);   /* symmetric: order irrelevant */
            const Eigen::MatrixXd &Y = pinocchio::computeJointTorqueRegressor(model, data, Q[k], V[k], A[k]);
            Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Yr = Y;
            std::fwrite(Yr.data(), sizeof(double), (size_t)n * 10 * n, b);
        }
        std::fclose(b);
        std::printf("pinocchio %-16s rnea %.3f us  mass %.3f us  regressor %.3f us  ct %.3f us\n", robot.c_str(),
                    rnea.median_us, crba.median_us, reg.median_us, ct.median_us);
    }
    return 0;
}

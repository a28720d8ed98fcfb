/* Shared by the dynamics benchmarks (bench/): the state file, per-call timing, statistics.
 * Ours and KDL run in bench_dynamics; Pinocchio runs in bench_pinocchio, a separate process,
 * because the PyPI build of Pinocchio ships its own urdfdom and console_bridge, which must not
 * share a process with Debian's (same symbols, different ABI). Both read the same states. */
#ifndef ARMCTL_BENCH_COMMON_H
#define ARMCTL_BENCH_COMMON_H

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace bench {

struct States {
    int n = 0;
    long count = 0;
    std::vector<double> q, qd, qdd;   /* count * n each */
};

inline bool write_states(const std::string &path, const States &s)
{
    FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) return false;
    std::fwrite(&s.n, sizeof s.n, 1, f);
    std::fwrite(&s.count, sizeof s.count, 1, f);
    std::fwrite(s.q.data(), sizeof(double), s.q.size(), f);
    std::fwrite(s.qd.data(), sizeof(double), s.qd.size(), f);
    std::fwrite(s.qdd.data(), sizeof(double), s.qdd.size(), f);
    return std::fclose(f) == 0;
}

inline bool read_states(const std::string &path, States &s)
{
    FILE *f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    bool ok = std::fread(&s.n, sizeof s.n, 1, f) == 1 && std::fread(&s.count, sizeof s.count, 1, f) == 1;
    if (ok) {
        const size_t m = (size_t)s.n * (size_t)s.count;
        s.q.resize(m); s.qd.resize(m); s.qdd.resize(m);
        ok = std::fread(s.q.data(), sizeof(double), m, f) == m && std::fread(s.qd.data(), sizeof(double), m, f) == m &&
             std::fread(s.qdd.data(), sizeof(double), m, f) == m;
    }
    std::fclose(f);
    return ok;
}

inline long long now_ns()
{
    timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

struct Stat { double median_us, p99_us; };

inline Stat stats(std::vector<double> &ns, double overhead_ns)
{
    std::sort(ns.begin(), ns.end());
    const double med = ns[ns.size() / 2] - overhead_ns, p99 = ns[(size_t)(0.99 * (double)(ns.size() - 1))] - overhead_ns;
    return Stat{std::max(0.0, med) * 1e-3, std::max(0.0, p99) * 1e-3};
}

/* Times f(k) for every state k, one call at a time; a warm-up pass first. */
template <class F>
Stat time_each(long count, double overhead_ns, F f)
{
    for (long k = 0; k < std::min(count, 2000L); ++k) f(k);
    std::vector<double> ns((size_t)count);
    for (long k = 0; k < count; ++k) {
        const long long t0 = now_ns();
        f(k);
        const long long t1 = now_ns();
        ns[(size_t)k] = (double)(t1 - t0);
    }
    return stats(ns, overhead_ns);
}

inline double timer_overhead_ns()
{
    std::vector<double> ns(100000);
    for (auto &x : ns) {
        const long long t0 = now_ns();
        const long long t1 = now_ns();
        x = (double)(t1 - t0);
    }
    std::sort(ns.begin(), ns.end());
    return ns[ns.size() / 2];
}

/* Computed-torque gains of the benchmark step (4.4.x): a = qdd_d + Kv (qd_d - qd) + Kp (q_d - q) */
constexpr double KP = 100.0, KV = 20.0;
constexpr long AGREE = 2000;   /* states whose outputs are compared across libraries */

}  // namespace bench

#endif

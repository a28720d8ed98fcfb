/* armsim physics plant: a fixed-base Bullet btMultiBody (double precision) built from a URDF.
 *
 * One multibody link per configured joint (revolute/continuous or prismatic), in the order the
 * caller names them (indices of every array below follow that order, whatever the tree order).
 * Fixed joints, and movable URDF joints the caller did not name (locked at 0, with a warning),
 * merge their child link's inertia into the parent. No collision shapes exist. Bullet's own
 * damping is off, so the model is the rigid-body M(q) q'' + V(q, q') + G(q) = tau of the URDF,
 * plus the URDF <dynamics> joint terms, which plant_step applies as joint torques:
 *     tau_damp = -damping * q'                       (viscous)
 *     tau_fric = -friction * sat(q' / band)          (Coulomb, linear within +-band, see below)
 * One plant_step = one Bullet stepSimulation of exactly dt (no sub-stepping, no interpolation),
 * integrated with one of Bullet's two multibody integrators (plant_integrator). Torques are held
 * constant over the step (zero-order hold, as a drive holds its output over a period).
 *
 * Plain C header: the implementation is C++ (plant.cpp), the tests are C. No function here
 * throws; plant_step and the state accessors do not allocate. */
#ifndef ARMSIM_PLANT_H
#define ARMSIM_PLANT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Coulomb friction needs sign(q'), which is discontinuous at rest; an explicit integrator then
 * chatters around q' = 0. Within +-band the friction torque is linear in q' (an equivalent
 * viscous gain friction/band), outside it is the full +-friction. 0.01 rad/s keeps that gain
 * (e.g. 0.1 Nm / 0.01 rad/s = 10 Nm s/rad) far below the explicit-Euler stability bound
 * 2 I / dt (2000 Nm s/rad for I = 1 kg m^2 at 1 kHz) for the shipped arms. */
#define PLANT_FRICTION_BAND_DEFAULT 0.01   /* [rad/s] (revolute) or [m/s] (prismatic) */

/* Bullet's semi-implicit Euler (its default: v += dt a(q, v); q += dt v) is first order, and
 * in joint velocities it is not symplectic for a configuration-dependent M(q): the free-swing
 * energy of the two-link arm wanders by ~3e-3 (relative) at 1 kHz. Bullet's RK4 path
 * (btMultiBody::useRK4Integration) evaluates the articulated-body algorithm four times per step
 * and holds the energy to ~1e-11 at the same rate; it costs ~4x the compute (still ~us for a
 * few joints) and Bullet allocates three small scratch arrays inside each RK4 step. */
typedef enum {
    PLANT_INTEGRATOR_RK4 = 0,         /* default */
    PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER
} plant_integrator;

typedef struct {
    double gravity_m_s2;      /* magnitude, along -z of the URDF root (world) frame */
    double dt_s;              /* physics step [s], > 0 */
    double friction_band;     /* Coulomb smoothing half-width; <= 0 selects the default */
    plant_integrator integrator;
} plant_params;

typedef struct plant plant;   /* opaque */

/* Builds the plant from a URDF file; names[0..n-1] are the joints to simulate (n >= 1, at
 * most ARMCTL_MAX_JOINTS). Returns NULL with a message naming the file or joint in err. */
plant *plant_create(const char *urdf_path, const char *const *names, size_t n,
                    const plant_params *p, char *err, size_t errlen);
/* Same from URDF text; source names it in messages. */
plant *plant_create_from_xml(const char *urdf_xml, const char *source, const char *const *names,
                             size_t n, const plant_params *p, char *err, size_t errlen);
void   plant_destroy(plant *pl);

size_t plant_n_joints(const plant *pl);
double plant_dt_s(const plant *pl);
uint64_t plant_steps(const plant *pl);      /* plant_step calls since create */

/* Joint i's URDF <dynamics>, and whether it is prismatic. */
double plant_joint_damping(const plant *pl, size_t i);   /* [Nm s/rad] or [N s/m] */
double plant_joint_friction(const plant *pl, size_t i);  /* [Nm] or [N] */
bool   plant_joint_prismatic(const plant *pl, size_t i);

/* Sets joint positions [rad|m] and velocities [rad/s|m/s] (qd may be NULL: zero). */
void plant_set_state(plant *pl, const double *q, const double *qd);
/* Reads them (either pointer may be NULL). */
void plant_get_state(const plant *pl, double *q, double *qd);

/* One physics step of dt with joint actuator torques tau [Nm|N] (NULL: zero) held over the
 * step; the URDF damping and friction torques, evaluated at the state at the start of the
 * step, are added on top and held likewise. If tau_joint_out is given it
 * receives the total joint torque applied (actuator + damping + friction). */
void plant_step(plant *pl, const double *tau, double *tau_joint_out);

#ifdef __cplusplus
}
#endif

#endif

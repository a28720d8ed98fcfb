/* Robot model: rigid-body dynamics of a fixed-base chain or tree built once from a URDF.
 *
 * Plain C11 interface to a C++17/Eigen implementation (model.cpp). model_build() is the only
 * function that allocates (once, at start-up); every other function works in the model's
 * fixed-capacity storage and the caller's arrays and never touches the heap (proved by
 * tests/model/test_model_alloc.cpp). Functions are re-entrant on distinct models; a model may
 * be shared by threads only for the const (query) functions below, which are all of them.
 *
 * Conventions
 *  - n = model_dof(m) joints, in the order given by model_extras.joint (or, without extras,
 *    depth-first from the base, children by joint name). Revolute joints in rad, prismatic in m;
 *    generalised forces in Nm or N; everything on the joint (link) side of any gear.
 *  - Matrices are dense row-major with leading dimension n (M: n*n, C: n*n) or n (J: 6*n).
 *  - Dynamics: tau = M(q) qdd + C(q,qd) qd + G(q) + F(qd)            (3.2.44), (C.1.1)
 *    with F(qd) = Fv qd + Fc sign(qd) per joint and M including the reflected rotor inertia
 *    gear_ratio^2 * rotor_inertia on its diagonal (3.6, actuator dynamics, rigid coupling).
 *  - C is the Christoffel-consistent Coriolis matrix: Mdot - 2C is skew-symmetric (3.3).
 *  - Jacobians are geometric, [linear velocity of the frame origin; angular velocity],
 *    both in base coordinates (A.3).
 */
#ifndef ARMCTL_MODEL_H
#define ARMCTL_MODEL_H

#include <stddef.h>

#include "armctl_limits.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MODEL_MAX_FRAMES   (4 * ARMCTL_MAX_JOINTS)  /* URDF links kept as named frames */
#define MODEL_PARAMS_PER_LINK  10                    /* m, mc(3), I about body origin (6) */
#define MODEL_PARAMS_PER_JOINT 3                     /* rotor inertia, viscous, Coulomb */
#define MODEL_MAX_PARAMS (ARMCTL_MAX_JOINTS * (MODEL_PARAMS_PER_LINK + MODEL_PARAMS_PER_JOINT))

typedef struct model model;   /* opaque; created by model_build, released by model_free */

/* Per-joint data the URDF does not carry (taken from the controller config). */
typedef struct {
    char   name[ARMCTL_NAME_LEN];     /* URDF joint name */
    double gear_ratio;                /* motor turns per joint turn (0 or 1: direct drive) */
    double rotor_inertia_kg_m2;       /* rotor inertia on the motor side [kg m^2] (or kg) */
    double viscous_Nm_s_rad;          /* Fv: viscous friction, joint side [Nm s/rad] or [N s/m]; NaN: the URDF's damping */
    double coulomb_Nm;                /* Fc: Coulomb friction, joint side [Nm] or [N]; NaN: the URDF's friction */
} model_joint_extra;

typedef struct {
    size_t n_joints;                  /* 0: URDF order and no extras; else = number of movable joints */
    model_joint_extra joint[ARMCTL_MAX_JOINTS];   /* joint order of the model; parents before children */
    int    gravity_set;               /* 0: gravity (0, 0, -9.81) m/s^2 in base coordinates */
    double gravity_m_s2[3];           /* gravity vector in base coordinates, if gravity_set */
} model_extras;

/* Result of the positive-definiteness guard (model_solve_spd). */
typedef enum {
    MODEL_PD_OK = 0,                  /* factorised, all pivots above the margin; x holds the solution */
    MODEL_PD_BELOW_MARGIN = 1,        /* positive definite but a pivot is below the margin: not inverted */
    MODEL_PD_NOT_PD = 2,              /* not positive definite (pivot <= 0 or not finite): not inverted */
} model_pd_status;

typedef struct {
    model_pd_status status;
    size_t pivot_index;               /* index of the smallest pivot (or of the failing one) */
    double min_pivot;                 /* smallest pivot d_k of M = L D L^T seen [kg m^2 or kg] */
    double margin;                    /* the margin it was compared with */
    size_t n;                         /* number of entries in q_rad */
    double q_rad[ARMCTL_MAX_JOINTS];  /* the configuration the matrix belongs to (copied) */
} model_pd_report;

/* Builds a model from the URDF file at urdf_path. extras may be NULL. Returns NULL on error
 * with a message naming the offending link or joint in err. Allocates; call at start-up only. */
model *model_build(const char *urdf_path, const model_extras *extras, char *err, size_t errlen);
/* Same, from URDF text in memory. */
model *model_build_string(const char *urdf_xml, const model_extras *extras, char *err, size_t errlen);
void   model_free(model *m);

size_t      model_dof(const model *m);
const char *model_joint_name(const model *m, size_t i);   /* NULL if i >= n */
int         model_joint_is_prismatic(const model *m, size_t i);
double      model_joint_lower(const model *m, size_t i);  /* URDF limits, -inf/+inf if none */
double      model_joint_upper(const model *m, size_t i);
double      model_body_mass_kg(const model *m, size_t i); /* mass moved by joint i's body (fixed links merged) */
double      model_total_mass_kg(const model *m);
size_t      model_frame_count(const model *m);
const char *model_frame_name(const model *m, size_t k);
int         model_frame_index(const model *m, const char *link_name);  /* -1 if unknown */

/* Inverse dynamics by recursive Newton-Euler (Featherstone's RNEA, textbook 3.2.44 with
 * F added): tau = M qdd + C qd + G + F(qd). qd or qdd may be NULL (= 0). */
void model_rnea(const model *m, const double *q, const double *qd, const double *qdd, double *tau);
/* G(q) (3.2.43). */
void model_gravity(const model *m, const double *q, double *g);
/* N(q,qd) = C qd + G + F(qd), the nonlinear terms of (C.1.1). */
void model_nonlinear(const model *m, const double *q, const double *qd, double *n);
/* M(q) by the composite-rigid-body algorithm (3.2.30), n*n row-major. */
void model_mass_matrix(const model *m, const double *q, double *M);
/* C(q,qd), n*n, with Mdot - 2C skew-symmetric (3.3, Property 2). */
void model_coriolis_matrix(const model *m, const double *q, const double *qd, double *C);
/* M(q) qdd_r + C(q,qd) qd_r + G(q) + F(qd): the Slotine-Li reference torque, O(n). */
void model_slotine_li(const model *m, const double *q, const double *qd, const double *qd_r,
                      const double *qdd_r, double *tau);

/* Regressor of the linear-in-the-parameters form Y(q,qd,qd_r,qdd_r) theta =
 * M qdd_r + C qd_r + G + F(qd) (3.3, Property 4). Y is n x model_param_count(), row-major.
 * theta = [pi_0 .. pi_{n-1}, phi_0 .. phi_{n-1}]: pi_i = [m, m cx, m cy, m cz, Ixx, Ixy, Ixz,
 * Iyy, Iyz, Izz] of body i (joint order) with the inertia tensor about the body frame origin
 * (on joint i's axis), in body i coordinates; phi_i = [reflected rotor inertia gear^2 J, Fv, Fc]
 * of joint i. Y has 10 n + 3 n columns. */
size_t model_param_count(const model *m);
void   model_params(const model *m, double *theta);
void   model_regressor(const model *m, const double *q, const double *qd, const double *qd_r,
                       const double *qdd_r, double *Y);
/* Identifiable (base) parameters, found at build time by QR with column pivoting of the
 * regressor stacked over random states: Y theta = Y_b theta_b with Y_b = the columns listed by
 * model_base_columns and theta_b = K theta. */
size_t model_base_param_count(const model *m);
const size_t *model_base_columns(const model *m);          /* model_base_param_count entries */
void   model_base_params(const model *m, const double *theta, double *theta_b);
void   model_base_regressor(const model *m, const double *q, const double *qd,
                            const double *qd_r, const double *qdd_r, double *Yb);

/* Kinetic energy 1/2 sum v_i^T I_i v_i + 1/2 sum armature qd^2 (from the body velocities, not
 * from M) and potential energy -sum m_i g^T c_i (3.2.35) [J]. Either pointer may be NULL. */
void model_energy(const model *m, const double *q, const double *qd, double *kinetic_J,
                  double *potential_J);

/* Forward kinematics of frame k: position [m] and rotation (row-major 3x3, frame -> base). */
void model_fk(const model *m, const double *q, int frame, double pos_m[3], double rot[9]);
/* Geometric Jacobian of frame k (origin), 6 x n row-major: rows 0-2 linear, 3-5 angular. */
void model_jacobian(const model *m, const double *q, int frame, double *J);

/* Positive-definiteness guard. Factorises the symmetric n x n matrix A (row-major, from
 * model_mass_matrix or elsewhere) as L D L^T into the caller's work array (n*n doubles) and,
 * only if every pivot d_k > margin, solves A x = b. Otherwise A is not inverted, x is left
 * untouched, and rep names the failing pivot and holds a copy of q_rad (may be NULL).
 * rep may be NULL. Never allocates. */
model_pd_status model_solve_spd(size_t n, const double *A, const double *b, double margin,
                                const double *q_rad, double *work, double *x,
                                model_pd_report *rep);

#ifdef __cplusplus
}
#endif

#endif

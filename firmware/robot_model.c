#include "robot_model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

model *robot_model_build(const armctl_config *c, char *err, size_t errlen)
{
    static model_extras ex;             /* start-up only; static keeps the stack small */
    memset(&ex, 0, sizeof ex);
    ex.n_joints = c->n_joints;
    for (size_t j = 0; j < c->n_joints; j++) {
        model_joint_extra *e = &ex.joint[j];
        snprintf(e->name, sizeof e->name, "%s", c->joints[j].name);
        e->gear_ratio = c->joints[j].gear_ratio;
        e->rotor_inertia_kg_m2 = c->joints[j].rotor_inertia_kg_m2;
        e->viscous_Nm_s_rad = NAN;      /* the URDF's <dynamics>: the same numbers armsim uses */
        e->coulomb_Nm = NAN;
    }
    ex.gravity_set = 1;
    ex.gravity_m_s2[2] = -c->gravity_m_s2;
    char why[384];
    model *m = model_build(c->urdf_path, &ex, why, sizeof why);
    if (m == NULL) {
        snprintf(err, errlen, "%s: robot.urdf '%s' and the joints of the config disagree: %s", c->path,
                 c->urdf_path, why);
        return NULL;
    }
    if (model_dof(m) != c->n_joints) {
        snprintf(err, errlen, "%s: robot.urdf '%s' has %zu movable joints, the config %zu", c->path,
                 c->urdf_path, model_dof(m), c->n_joints);
        model_free(m);
        return NULL;
    }
    return m;
}

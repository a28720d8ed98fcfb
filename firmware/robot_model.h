/* The robot model of a config: firmware/model built from the config's URDF, in the config's
 * joint order, with its gear ratios, rotor inertias and gravity (friction from the URDF).
 * Built at start-up, so a config whose joints the URDF does not have is refused before any
 * drive is touched; the model-based laws evaluate it on the RT thread (allocation-free). */
#ifndef ARMCTL_ROBOT_MODEL_H
#define ARMCTL_ROBOT_MODEL_H

#include <stddef.h>

#include "config.h"
#include "model.h"

/* NULL with err ("<urdf>: joint 'x': ...") when the URDF and the config disagree. */
model *robot_model_build(const armctl_config *c, char *err, size_t errlen);

#endif

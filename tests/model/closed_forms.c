/* See closed_forms.h. Equation numbers are the textbook's. */
#include "closed_forms.h"

#include <math.h>
#include <string.h>

void cf_planar_elbow(double m1, double m2, double a1, double a2, double g, const double *q,
                     const double *qd, double *M, double *V, double *G)
{
    const double c1 = cos(q[0]), c2 = cos(q[1]), s2 = sin(q[1]), c12 = cos(q[0] + q[1]);
    /* (16) */
    M[0] = (m1 + m2) * a1 * a1 + m2 * a2 * a2 + 2 * m2 * a1 * a2 * c2;
    M[1] = M[2] = m2 * a2 * a2 + m2 * a1 * a2 * c2;
    M[3] = m2 * a2 * a2;
    /* (15) */
    V[0] = -m2 * a1 * a2 * (2 * qd[0] * qd[1] + qd[1] * qd[1]) * s2;
    V[1] = m2 * a1 * a2 * qd[0] * qd[0] * s2;
    G[0] = (m1 + m2) * g * a1 * c1 + m2 * g * a2 * c12;
    G[1] = m2 * g * a2 * c12;
}

void cf_polar(double m, double J, double g, const double *q, const double *qd, double *M,
              double *V, double *G)
{
    const double th = q[0], r = q[1];
    /* (11), with J added to m11 */
    M[0] = J + m * r * r; M[1] = M[2] = 0; M[3] = m;
    V[0] = 2 * m * r * qd[1] * qd[0];
    V[1] = -m * r * qd[0] * qd[0];
    G[0] = m * g * r * cos(th);
    G[1] = m * g * sin(th);
}

void cf_cylindrical(double J, double m1, double m2, double g, const double *q, const double *qd,
                    double *M, double *V, double *G)
{
    const double r = q[2];
    memset(M, 0, 9 * sizeof *M);
    /* (2) */
    M[0] = J + m2 * r * r; M[4] = m1 + m2; M[8] = m2;
    V[0] = 2 * m2 * r * qd[2] * qd[0]; V[1] = 0; V[2] = -m2 * r * qd[0] * qd[0];
    G[0] = 0; G[1] = (m1 + m2) * g; G[2] = 0;
}

void cf_scara_printed(const cf_scara_params *p, const double *q, const double *qd, double *M,
                      double *V, double *G)
{
    const double C2 = cos(q[1]), S2 = sin(q[1]), L1 = p->L1, L2 = p->L2;
    const double m1 = p->m1, m2 = p->m2, m3 = p->m3, m4 = p->m4;
    memset(M, 0, 16 * sizeof *M);
    M[0] = (p->I1 + p->I2 + p->I3 + p->I4) + (m1 / 4 + 2 * m3 + m4) * L1 * L1 +
           (m2 / 2 + 3 * m3 + m4) * L1 * L2 * C2 + (m2 / 4 + m3 + m4) * L2 * L2;
    M[1] = M[4] = (p->I2 + p->I3 + p->I4) + (m2 / 4 + m3 + m4) * L2 * L2 + (2 * m3 + m4) * L1 * L2 * C2;
    M[3] = M[12] = p->I4;
    M[5] = (p->I2 + p->I3 + p->I4) + (m2 / 4 + m3 + m4) * L2 * L2;
    M[7] = M[13] = p->I4;
    M[10] = m3 * m4;   /* printed "m33 = m3 m4" */
    M[15] = p->I4;
    V[0] = (m2 / 2 - m3) * L1 * L2 * qd[0] * qd[0] - (4 * m3 + 2 * m4) * L1 * L2 * qd[0] * qd[1];
    V[1] = (m2 / 2 + m3 + m4) * L1 * L2 * S2 * qd[0] * qd[0];
    V[2] = 0; V[3] = 0;
    G[0] = 0; G[1] = 0; G[2] = (m3 + m4) * p->g; G[3] = 0;
}

void cf_scara(const cf_scara_params *p, const double *q, const double *qd, double *M, double *V,
              double *G)
{
    /* Lagrange (3.2.41) for links 1, 2 with centres of mass at mid-link, quill (3) and tool (4)
     * on the axis at the end of link 2, all axes vertical and parallel:
     *   K = 1/2 [I1 + m1 L1^2/4] w1^2 + 1/2 m2 |v_c2|^2 + 1/2 I2 w12^2
     *     + 1/2 (m3 + m4) (|v_e|^2 + qd3^2) + 1/2 I3 w12^2 + 1/2 I4 (w12 + qd4)^2 */
    const double C2 = cos(q[1]), S2 = sin(q[1]), L1 = p->L1, L2 = p->L2;
    const double m1 = p->m1, m2 = p->m2, m3 = p->m3, m4 = p->m4;
    const double Iw = p->I2 + p->I3 + p->I4;
    const double b = (m2 / 2 + m3 + m4) * L1 * L2;   /* coefficient of C2 in m12 */
    memset(M, 0, 16 * sizeof *M);
    M[0] = (p->I1 + Iw) + (m1 / 4 + m2 + m3 + m4) * L1 * L1 + (m2 / 4 + m3 + m4) * L2 * L2 + 2 * b * C2;
    M[1] = M[4] = Iw + (m2 / 4 + m3 + m4) * L2 * L2 + b * C2;
    M[3] = M[12] = p->I4;
    M[5] = Iw + (m2 / 4 + m3 + m4) * L2 * L2;
    M[7] = M[13] = p->I4;
    M[10] = m3 + m4;
    M[15] = p->I4;
    const double h = b * S2;
    V[0] = -h * (2 * qd[0] * qd[1] + qd[1] * qd[1]);
    V[1] = h * qd[0] * qd[0];
    V[2] = 0; V[3] = 0;
    G[0] = 0; G[1] = 0; G[2] = (m3 + m4) * p->g; G[3] = 0;
}

void cf_two_link(const cf_two_link_params *p, const double *q, const double *qd, double *M,
                 double *V, double *G)
{
    const double c1 = cos(q[0]), c2 = cos(q[1]), s2 = sin(q[1]), c12 = cos(q[0] + q[1]);
    const double m1 = p->m1, m2 = p->m2, l1 = p->l1, lg1 = p->lg1, lg2 = p->lg2;
    /* Lai (18): sigma1 T^2/2 = m1 lg1^2 + m2 l1^2 + m2 lg2^2 + I1 + I2, sigma2 = 2 m2 l1 lg2 ... */
    M[0] = m1 * lg1 * lg1 + m2 * (l1 * l1 + lg2 * lg2 + 2 * l1 * lg2 * c2) + p->I1 + p->I2;
    M[1] = M[2] = m2 * (lg2 * lg2 + l1 * lg2 * c2) + p->I2;
    M[3] = m2 * lg2 * lg2 + p->I2;
    const double h = m2 * l1 * lg2 * s2;
    V[0] = -h * (2 * qd[0] * qd[1] + qd[1] * qd[1]);
    V[1] = h * qd[0] * qd[0];
    G[0] = (m1 * lg1 + m2 * l1) * p->g * c1 + m2 * lg2 * p->g * c12;
    G[1] = m2 * lg2 * p->g * c12;
}

static void puma_common(const double *q, double *M, double *G, int printed)
{
    const double S2 = sin(q[1]), C2 = cos(q[1]), S3 = sin(q[2]), C3 = cos(q[2]);
    const double S4 = sin(q[3]), C4 = cos(q[3]), S5 = sin(q[4]), C5 = cos(q[4]);
    const double S23 = sin(q[1] + q[2]), C23 = cos(q[1] + q[2]);
    memset(M, 0, 36 * sizeof *M);
    M[0] = 2.57 + 1.38 * (printed ? C2 : C2 * C2) + 0.3 * S23 * S23 + 0.744 * C2 * S23;
    M[1] = M[6] = 0.69 * S2 - 0.134 * C23 + 0.0238 * C2;
    M[2] = M[12] = -0.134 * C23 - 0.00397 * S23;
    M[7] = 6.79 + 0.744 * S3;
    M[8] = M[13] = 0.333 + 0.372 * S3 - 0.011 * C3;
    M[14] = 1.16;
    M[15] = M[20] = -0.00125 * S4 * S5;
    M[16] = M[26] = -0.00125 * C4 * C5;
    M[21] = 0.2;
    M[28] = 0.18;
    M[35] = 0.19;
    G[0] = 0;
    G[1] = -37.2 * C2 - 8.4 * S23 + 1.02 * S2;
    G[2] = -8.4 * S23 + 0.25 * C23;
    G[3] = 0.028 * S23 * S4 * S5;
    G[4] = -0.028 * (C23 * S5 + S23 * C4 * C5);
    G[5] = 0;
}

void cf_puma_printed(const double *q, double *M, double *G) { puma_common(q, M, G, 1); }
void cf_puma(const double *q, double *M, double *G) { puma_common(q, M, G, 0); }

static void stanford_common(const double *q, double g, double *M, double *G, double sign_2734);

void cf_stanford_printed(const double *q, double g, double *M, double *G) { stanford_common(q, g, M, G, 1.0); }
void cf_stanford(const double *q, double g, double *M, double *G) { stanford_common(q, g, M, G, -1.0); }

static void stanford_common(const double *q, double g, double *M, double *G, double sign_2734)
{
    const double S2 = sin(q[1]), C2 = cos(q[1]), d3 = q[2], d2 = 0.154;
    const double S4 = sin(q[3]), C4 = cos(q[3]), S5 = sin(q[4]), C5 = cos(q[4]);
    memset(M, 0, 36 * sizeof *M);
    M[0] = 1.316 - 1.056108 * d2 + 11.48 * d2 * d2 + 2.51 * S2 * S2 - 5.47995 * S2 * S2 * d3 +
           6.47 * S2 * S2 * d3 * d3 + 0.23 * S2 * S2 * d3 * C5;
    M[1] = M[6] = -6.47 * C2 * d2 * d3;
    M[2] = M[12] = -6.47 * S2 * d2;
    M[7] = 4.721 - 5.47995 * d3 + 6.47 * d3 * d3 + 0.23 * d3 * C5;
    M[14] = 7.252;
    M[21] = 0.107 + 0.203 * S5 * S5;
    M[28] = 0.113;
    M[35] = 0.0203;
    G[0] = 0;
    G[1] = -(sign_2734 * 2.734 * S2 + 6.47 * S2 * d3 + 0.115 * (S2 * C5 + C2 * C4 * S5)) * g;
    G[2] = 6.47 * C2 * g;
    G[3] = 0.115 * (S2 * S4 * S5) * g;
    G[4] = 0.115 * (S2 * C4 * C5 - C2 * S5) * g;
    G[5] = 0;
}

/* The textbook's closed-form dynamics (Lewis, Dawson & Abdallah, ch. 3 and app. C), written out
 * term by term as independent checks of the general algorithms in firmware/model.
 * Each fills M (n*n row-major), V (Coriolis/centripetal vector V(q,qd) = C qd) and G.
 * Where the book is misprinted there are two versions: _printed (as in the book) and the
 * corrected one; tests/model/README.md says what was wrong and how it was found. */
#ifndef ARMCTL_TESTS_CLOSED_FORMS_H
#define ARMCTL_TESTS_CLOSED_FORMS_H

/* Example 3.2-2, (15)-(16): point masses m1, m2 at the ends of links a1, a2. */
void cf_planar_elbow(double m1, double m2, double a1, double a2, double g, const double *q,
                     const double *qd, double *M, double *V, double *G);
/* Example 3.2-1, (11), plus J (inertia of the rotating arm about joint 1) in m11. */
void cf_polar(double m, double J, double g, const double *q, const double *qd, double *M,
              double *V, double *G);
/* Exercise 3.2-3, (2). */
void cf_cylindrical(double J, double m1, double m2, double g, const double *q, const double *qd,
                    double *M, double *V, double *G);

typedef struct { double L1, L2, m1, m2, m3, m4, I1, I2, I3, I4, g; } cf_scara_params;
/* Appendix C.1 as printed (V carries the printed n1, n2; G the printed n3). */
void cf_scara_printed(const cf_scara_params *p, const double *q, const double *qd, double *M,
                      double *V, double *G);
/* Appendix C.1 re-derived with Lagrange's equation (3.2.41) for the same arm. */
void cf_scara(const cf_scara_params *p, const double *q, const double *qd, double *M, double *V,
              double *G);

/* Lai, Ohkawa & Jin two-link vertical arm: the standard two-link form with centres of mass at
 * lg1, lg2 and inertias I1, I2 about them (the sigma's of their (18) are its coefficients). */
typedef struct { double m1, m2, l1, lg1, lg2, I1, I2, g; } cf_two_link_params;
void cf_two_link(const cf_two_link_params *p, const double *q, const double *qd, double *M,
                 double *V, double *G);

/* Appendix C.3, PUMA 560 [Armstrong et al. 1986], M and the gravity part of N (g = 9.8 is
 * inside the printed numbers), as printed, and with m11's "1.38 C2" read as 1.38 C2^2 (the
 * Armstrong paper's term). */
void cf_puma_printed(const double *q, double *M, double *G);
void cf_puma(const double *q, double *M, double *G);

/* Appendix C.2, Stanford arm [Bejczy 1974], M and gravity as printed (d2, d3 in m), and with
 * n2's "+2.734 S2" read as -2.734 S2: the sign the printed m22 (-5.47995 d3 = -2 * 6.47 * 0.4235 d3,
 * the boom's centre of mass 0.4235 m behind the frame origin) requires. */
void cf_stanford_printed(const double *q, double g, double *M, double *G);
void cf_stanford(const double *q, double g, double *M, double *G);

#endif

// Deterministic elementary functions built from + - * / and IEEE sqrt only, so that results
// are bit-identical wherever the core runs (compiled with -ffp-contract=off). Accuracy is a
// few ulp, documented per function. Use these on every path whose output is hashed.
#pragma once

namespace xd {

// Natural log, x > 0 and finite. Relative error < 4e-16. Returns -inf for 0, NaN for x < 0.
double det_log(double x);
// e^x for |x| <= 700. Relative error < 4e-16. Saturates to 0 / +inf outside.
double det_exp(double x);
// Correctly rounded IEEE square root (hardware instruction where there is one).
double det_sqrt(double x);

}  // namespace xd

//! The reparameterised form of one channel's fuzzy PID (design §11): ordering-free quantities
//! (minima and non-negative spans, fractions of the integral-gain bound, center extents and
//! split fractions) and the physical values they stand for. Every form inside its bounds maps
//! to a valid configuration; [`crate::space::Space`] decides which quantities are free.

use quadform_model::control::{FuzzyConfig, KiLaw};

/// The integral-gain stability bound 0.5·kd_min²/kp_max (design §3).
pub fn alpha_bound(kd_min: f64, kp_max: f64) -> f64 {
    0.5 * kd_min * kd_min / kp_max
}

/// The gain quantities of `c` in the order kp_min, kp_span, kd_min, kd_span, a_hi, a_lo, e_max,
/// de_max, where (a_hi, a_lo) = (alpha_max_frac, alpha_min_frac) under the paper law and
/// (alpha_min, alpha_span) under zti.
pub fn gain_form(c: &FuzzyConfig, law: KiLaw) -> Vec<f64> {
    let (a_hi, a_lo) = match law {
        KiLaw::Paper => {
            let b = alpha_bound(c.kd_min, c.kp_max);
            let hi = c.alpha_max / b;
            let lo = if c.alpha_max > 0.0 {
                c.alpha_min / c.alpha_max
            } else {
                0.0
            };
            (hi, lo)
        }
        KiLaw::Zti => (c.alpha_min, c.alpha_max - c.alpha_min),
    };
    vec![
        c.kp_min,
        c.kp_max - c.kp_min,
        c.kd_min,
        c.kd_max - c.kd_min,
        a_hi,
        a_lo,
        c.e_max,
        c.de_max,
    ]
}

/// Symmetric centers [−s, −f s, 0, f s, s] → (extent s, split f); `None` when `c` is not of
/// that shape with s > 0.
pub fn symmetric_form(c: &[f64; 5]) -> Option<[f64; 2]> {
    let sym = c[2] == 0.0 && c[3] == -c[1] && c[4] == -c[0];
    (sym && c[4] > 0.0).then(|| [c[4], c[3] / c[4]])
}

/// Centers with c1 < 0 < c5 → (left extent, right extent, f_mid, f_low, f_high); `None`
/// otherwise.
pub fn free_form(c: &[f64; 5]) -> Option<[f64; 5]> {
    (c[0] < 0.0 && c[4] > 0.0).then(|| {
        [
            -c[0],
            c[4],
            (c[2] - c[0]) / (c[4] - c[0]),
            (c[1] - c[0]) / (c[2] - c[0]),
            (c[3] - c[2]) / (c[4] - c[2]),
        ]
    })
}

/// The inverse of [`symmetric_form`].
pub fn symmetric_centers(form: &[f64]) -> [f64; 5] {
    let (s, f) = (form[0], form[1]);
    [-s, -f * s, 0.0, f * s, s]
}

/// The inverse of [`free_form`]: strictly increasing for extents > 0 and fractions in (0, 1).
pub fn free_centers(form: &[f64]) -> [f64; 5] {
    let (c1, c5) = (-form[0], form[1]);
    let c3 = c1 + form[2] * (c5 - c1);
    let c2 = c1 + form[3] * (c3 - c1);
    let c4 = c3 + form[4] * (c5 - c3);
    [c1, c2, c3, c4, c5]
}

/// Writes the physical values that depend on a touched quantity (others stay exactly).
pub fn write_fuzzy(c: &mut FuzzyConfig, f: &[f64], touched: &[bool; 8], law: KiLaw) {
    if touched[0] {
        c.kp_min = f[0];
    }
    if touched[0] || touched[1] {
        c.kp_max = f[0] + f[1];
    }
    if touched[2] {
        c.kd_min = f[2];
    }
    if touched[2] || touched[3] {
        c.kd_max = f[2] + f[3];
    }
    match law {
        KiLaw::Paper => {
            if touched[0] || touched[1] || touched[2] || touched[4] || touched[5] {
                let amax = f[4] * alpha_bound(c.kd_min, c.kp_max);
                c.alpha_max = amax;
                c.alpha_min = f[5] * amax;
            }
        }
        KiLaw::Zti => {
            if touched[4] {
                c.alpha_min = f[4];
            }
            if touched[4] || touched[5] {
                c.alpha_max = f[4] + f[5];
            }
        }
    }
    if touched[6] {
        c.e_max = f[6];
    }
    if touched[7] {
        c.de_max = f[7];
    }
}

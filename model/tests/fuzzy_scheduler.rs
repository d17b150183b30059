//! `FuzzyScheduler::gains` (design §3.1 steps 1 and 6, the paper's Eq. 7–9) against values
//! computed by hand from the paper's equations.
//!
//! Oracle: at the vertices of the input partition (e_n, ė_n ∈ {−2, −1, 0, 1, 2}) exactly one
//! rule of Table 1 fires, with strength 1, and a lone full output triangle
//! trimf [c − 1, c, c + 1] has its centroid at c (symmetry), so y is the consequent's center
//! and K' = (y + 2)/4 ∈ {0, ¼, ½, ¾, 1}; Kp, Kd, α and Ki then follow from Eq. 9 and the Ki
//! law by arithmetic written out in each case. One off-vertex case has its centroid integrated
//! by hand piece by piece. The consequents are read from the paper's Table 1 (row = ė,
//! column = e), not from the crate's rule constant.

use quadform_model::control::fuzzy_pid::{default_fuzzy, FuzzyConfig, FuzzyScheduler, Gains};
use quadform_model::control::KiLaw;
use quadform_model::fuzzy::{RuleSet, Term};
use quadform_model::Channel;

/// The x channel's defaults (design §3): Kp ∈ [0.5, 1.5], Kd ∈ [0.8, 1.6], α ∈ [0.05, 0.20],
/// e_max = 1 m, de_max = 4 m/s. So e_n = 2e and ė_n = d/2.
fn x_config() -> FuzzyConfig {
    let c = default_fuzzy(Channel::X);
    assert_eq!(
        (c.kp_min, c.kp_max, c.kd_min, c.kd_max),
        (0.5, 1.5, 0.8, 1.6)
    );
    assert_eq!(
        (c.alpha_min, c.alpha_max, c.e_max, c.de_max),
        (0.05, 0.20, 1.0, 4.0)
    );
    c
}

fn close(got: f64, want: f64) -> bool {
    (got - want).abs() <= 1e-12 * want.abs().max(1.0)
}

fn assert_gains(g: Gains, kp: f64, ki: f64, kd: f64, what: &str) {
    assert!(
        close(g.kp, kp) && close(g.ki, ki) && close(g.kd, kd),
        "{what}: got {g:?}, hand-computed kp {kp} ki {ki} kd {kd}"
    );
}

#[test]
fn paper_law_at_rule_table_vertices() {
    let s = FuzzyScheduler::new(&x_config(), KiLaw::Paper).unwrap();
    // (e, d) → (e_n, ė_n) → Table 1 cell (row ė, column e) → y → K'.
    // Kp = 1.0 K' + 0.5, Kd = 0.8 K' + 0.8, α = 0.05 + 0.15 K', Ki = α Kp² / Kd (Eq. 8).
    let cases: [(f64, f64, f64, f64, f64, &str); 7] = [
        // (0, 0) → (Z, Z) → Z, y = 0, K' = ½: Kp = 1, Kd = 1.2, α = 0.125,
        // Ki = 0.125 · 1 / 1.2 = 0.10416̅.
        (0.0, 0.0, 1.0, 0.125 / 1.2, 1.2, "Z,Z"),
        // (1, 4) → (2, 2): row PL, column PL → PL, y = 2, K' = 1: Kp = 1.5, Kd = 1.6,
        // α = 0.2, Ki = 0.2 · 2.25 / 1.6 = 0.28125.
        (1.0, 4.0, 1.5, 0.28125, 1.6, "PL,PL"),
        // (−1, −4) → (−2, −2): row NL, column NL → NL, y = −2, K' = 0: Kp = 0.5, Kd = 0.8,
        // α = 0.05, Ki = 0.05 · 0.25 / 0.8 = 0.015625.
        (-1.0, -4.0, 0.5, 0.015625, 0.8, "NL,NL"),
        // (0.5, −2) → (1, −1): row NS, column PS → PS, y = 1, K' = ¾: Kp = 1.25, Kd = 1.4,
        // α = 0.1625, Ki = 0.1625 · 1.5625 / 1.4 = 0.25390625 / 1.4.
        (0.5, -2.0, 1.25, 0.25390625 / 1.4, 1.4, "NS,PS"),
        // (−1, 0) → (−2, 0): row Z, column NL → NS, y = −1, K' = ¼: Kp = 0.75, Kd = 1.0,
        // α = 0.0875, Ki = 0.0875 · 0.5625 / 1 = 0.04921875.
        (-1.0, 0.0, 0.75, 0.04921875, 1.0, "Z,NL"),
        // (−0.5, 4) → (−1, 2): row PL, column NS → PL (one of the cells that break the
        // mirror symmetry: its mirror (NL, PS) is Z), K' = 1: as "PL,PL".
        (-0.5, 4.0, 1.5, 0.28125, 1.6, "PL,NS"),
        // Inputs beyond the universe are clamped: (10, −100) → (2, −2): row NL, column PL →
        // PS, K' = ¾: as "NS,PS".
        (10.0, -100.0, 1.25, 0.25390625 / 1.4, 1.4, "NL,PL clamped"),
    ];
    for (e, d, kp, ki, kd, what) in cases {
        assert_gains(s.gains(e, d), kp, ki, kd, what);
    }
}

#[test]
fn zti_law_at_rule_table_vertices() {
    // Zhao–Tomizuka–Isaka's own range α ∈ [2, 5]; the gain bounds are the x channel's.
    let cfg = FuzzyConfig {
        alpha_min: 2.0,
        alpha_max: 5.0,
        ..x_config()
    };
    let s = FuzzyScheduler::new(&cfg, KiLaw::Zti).unwrap();
    // α = 5 − 3 K', Ki = Kp² / (α Kd).
    let cases: [(f64, f64, f64, f64, f64, &str); 4] = [
        // K' = ½: Kp = 1, Kd = 1.2, α = 3.5, Ki = 1 / (3.5 · 1.2) = 1 / 4.2.
        (0.0, 0.0, 1.0, 1.0 / 4.2, 1.2, "Z,Z"),
        // K' = 1: Kp = 1.5, Kd = 1.6, α = 2, Ki = 2.25 / 3.2 = 0.703125.
        (1.0, 4.0, 1.5, 0.703125, 1.6, "PL,PL"),
        // K' = 0: Kp = 0.5, Kd = 0.8, α = 5, Ki = 0.25 / 4 = 0.0625.
        (-1.0, -4.0, 0.5, 0.0625, 0.8, "NL,NL"),
        // K' = ¼: Kp = 0.75, Kd = 1.0, α = 4.25, Ki = 0.5625 / 4.25.
        (-1.0, 0.0, 0.75, 0.5625 / 4.25, 1.0, "Z,NL"),
    ];
    for (e, d, kp, ki, kd, what) in cases {
        assert_gains(s.gains(e, d), kp, ki, kd, what);
    }
    // In both laws a larger y_α means more integral action (design §3.1): here with Kp and
    // Kd held at their values by the same K', Ki grows from K' = 0 to K' = 1 (0.0625 → 0.703125).
}

#[test]
fn each_output_follows_its_own_table() {
    // Three different tables, so a swap of y_p, y_d and y_α cannot go unnoticed:
    // kp: Table 1; kd: every cell NS (y_d = −1, K'_d = ¼, Kd = 0.8 · ¼ + 0.8 = 1.0 always);
    // alpha: every cell PL (y_α = 2, K'_α = 1, α = α_max = 0.2 always; a lone clipped PL
    // triangle is symmetric about 2 whatever its height).
    let t1 = quadform_model::fuzzy::PAPER_RULES;
    let cfg = FuzzyConfig {
        rules: RuleSet {
            kp: t1,
            kd: [[Term::NS; 5]; 5],
            alpha: [[Term::PL; 5]; 5],
        },
        ..x_config()
    };
    let s = FuzzyScheduler::new(&cfg, KiLaw::Paper).unwrap();
    // (0.5, −2) → (NS row, PS column) → PS: K'_p = ¾, Kp = 1.25; Kd = 1.0; α = 0.2;
    // Ki = 0.2 · 1.5625 / 1.0 = 0.3125.
    assert_gains(
        s.gains(0.5, -2.0),
        1.25,
        0.3125,
        1.0,
        "kp PS, kd NS, alpha PL",
    );
    // (−1, −4) → NL: Kp = 0.5; Kd = 1.0; α = 0.2; Ki = 0.2 · 0.25 / 1.0 = 0.05.
    assert_gains(
        s.gains(-1.0, -4.0),
        0.5,
        0.05,
        1.0,
        "kp NL, kd NS, alpha PL",
    );
}

#[test]
fn off_vertex_centroid_integrated_by_hand() {
    // e = 0.625 → e_n = 1.25: μ_PS = 0.75, μ_PL = 0.25; d = 0 → ė_n = 0: μ_Z = 1.
    // Row Z fires (Z, PS) → Z at 0.75 and (Z, PL) → PS at 0.25. The aggregate
    // max(min(0.75, tri(−1, 0, 1)), min(0.25, tri(0, 1, 2))) is, piece by piece:
    //   [−1, −0.25]   x + 1      area 0.28125   moment −0.140625
    //   [−0.25, 0.25] 0.75       area 0.375     moment 0
    //   [0.25, 0.75]  1 − x      area 0.25      moment 11/96
    //   [0.75, 1.75]  0.25       area 0.25      moment 0.3125
    //   [1.75, 2]     2 − x      area 0.03125   moment 11/192
    // total area 19/16, moment 11/32, centroid y = 11/38; K' = (11/38 + 2)/4 = 87/152.
    let k = 87.0 / 152.0;
    let kp = 1.0 * k + 0.5;
    let kd = 0.8 * k + 0.8;
    let paper = FuzzyScheduler::new(&x_config(), KiLaw::Paper).unwrap();
    let alpha = 0.05 + 0.15 * k;
    assert_gains(
        paper.gains(0.625, 0.0),
        kp,
        alpha * kp * kp / kd,
        kd,
        "paper",
    );
    let cfg = FuzzyConfig {
        alpha_min: 2.0,
        alpha_max: 5.0,
        ..x_config()
    };
    let zti = FuzzyScheduler::new(&cfg, KiLaw::Zti).unwrap();
    let alpha = 5.0 - 3.0 * k;
    assert_gains(zti.gains(0.625, 0.0), kp, kp * kp / (alpha * kd), kd, "zti");
}

#[test]
fn normalisation_uses_each_channels_ranges() {
    // z channel (design §3): Kp ∈ [1, 2], Kd ∈ [2, 3], α ∈ [0.2, 0.5], e_max = 2 m,
    // de_max = 4 m/s. e = 1 → e_n = 1 (PS); d = 2 → ė_n = 1 (PS): row PS, column PS → PS,
    // K' = ¾: Kp = 1.75, Kd = 2.75, α = 0.2 + 0.3 · 0.75 = 0.425,
    // Ki = 0.425 · 3.0625 / 2.75 = 1.3015625 / 2.75.
    let s = FuzzyScheduler::new(&default_fuzzy(Channel::Z), KiLaw::Paper).unwrap();
    assert_gains(s.gains(1.0, 2.0), 1.75, 1.3015625 / 2.75, 2.75, "z PS,PS");
    // Attitude (Kp ∈ [4, 8], Kd ∈ [1.5, 2.5], α ∈ [0, 0.05], e_max = 0.6 rad, de_max = 10):
    // e = −0.3 → e_n = −1 (NS); d = 5 → ė_n = 1 (PS): row PS, column NS → PS, K' = ¾:
    // Kp = 7, Kd = 2.25, α = 0.0375, Ki = 0.0375 · 49 / 2.25 = 1.8375 / 2.25.
    let s = FuzzyScheduler::new(&default_fuzzy(Channel::Roll), KiLaw::Paper).unwrap();
    assert_gains(s.gains(-0.3, 5.0), 7.0, 1.8375 / 2.25, 2.25, "roll PS,NS");
}

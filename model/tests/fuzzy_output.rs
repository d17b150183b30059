//! Movable output term centers (design §3.1 item 3): the exact centroid against a sampled
//! integral and hand-computed triangles, the fast path against the generic evaluator, the
//! scheduler's gains by hand, and the `fuzzy.<ch>.out_mf` keys.

use quadform_model::control::fuzzy_pid::{default_fuzzy, FuzzyConfig, FuzzyScheduler};
use quadform_model::control::KiLaw;
use quadform_model::fuzzy::output::UNIT_CENTERS;
use quadform_model::fuzzy::{
    output_centroid, output_centroid_at, FuzzySystem, InputMf, OutputMfs, RuleSet, Term,
};
use quadform_model::{Channel, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// trimf [l, c, r] written out here (not the crate's shapes); l = c or c = r is a vertical edge.
fn tri(l: f64, c: f64, r: f64, y: f64) -> f64 {
    if y == c {
        1.0
    } else if y > l && y < c {
        (y - l) / (c - l)
    } else if y > c && y < r {
        (r - y) / (r - c)
    } else {
        0.0
    }
}

/// The centroid by brute force: the aggregate max_k min(h_k, T_k) sampled at 600 001 points on
/// [−3, 3], trapezoid rule, with T_k = trimf [c_{k−1}, c_k, c_{k+1}] and c_0 = −3, c_6 = 3.
fn sampled_centroid(h: &[f64; 5], c: &[f64; 5]) -> f64 {
    let v = [-3.0, c[0], c[1], c[2], c[3], c[4], 3.0];
    let n = 600_000;
    let (mut area, mut moment) = (0.0, 0.0);
    for i in 0..=n {
        let y = -3.0 + 6.0 * i as f64 / n as f64;
        let mu = (0..5)
            .map(|k| h[k].min(tri(v[k], v[k + 1], v[k + 2], y)))
            .fold(0.0, f64::max);
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        area += w * mu;
        moment += w * mu * y;
    }
    moment / area
}

fn random_levels(rng: &mut ChaCha8Rng) -> [f64; 5] {
    let mut h = [0.0; 5];
    for v in &mut h {
        *v = if rng.random_bool(0.3) {
            0.0
        } else {
            rng.random_range(0.05..1.0)
        };
    }
    if h.iter().all(|&v| v == 0.0) {
        h[2] = 0.5;
    }
    h
}

/// Oracle: brute-force sampling (step 1e-5; the trapezoid rule is exact on linear pieces and
/// each of the ≤ 40 kinks costs at most Δslope·step²/8 of area, slopes ≤ 1/0.2) for random
/// increasing centers with gaps ≥ 0.2 and random levels.
#[test]
fn centroid_at_any_centers_matches_a_sampled_integral() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..30 {
        let mut c = [0.0; 5];
        let mut x = rng.random_range(-3.0..-1.5);
        for v in &mut c {
            *v = x;
            x += rng.random_range(0.2..1.1);
        }
        let c = c.map(|v: f64| v.min(3.0));
        let h = random_levels(&mut rng);
        let exact = output_centroid_at(&h, &c);
        let sampled = sampled_centroid(&h, &c);
        assert!(
            (exact - sampled).abs() < 1e-7,
            "{c:?} {h:?}: {exact} vs {sampled}"
        );
    }
}

/// Oracle: a lone fully fired triangle [l, c, r] has its centroid at (l + c + r)/3; a lone
/// outer term against the universe edge likewise; an empty aggregate gives 0.
#[test]
fn lone_triangles_by_hand() {
    let c = [-2.5, -1.0, 0.0, 0.5, 2.0];
    let lone = |k: usize| {
        let mut h = [0.0; 5];
        h[k] = 1.0;
        output_centroid_at(&h, &c)
    };
    assert!((lone(3) - (0.0 + 0.5 + 2.0) / 3.0).abs() < 1e-15);
    assert!((lone(0) - (-3.0 - 2.5 - 1.0) / 3.0).abs() < 1e-15);
    assert!((lone(4) - (0.5 + 2.0 + 3.0) / 3.0).abs() < 1e-15);
    // A center on the universe edge: PL = [1, 3, 3], a right triangle, centroid 7/3.
    let edge = [-2.0, -1.0, 0.0, 1.0, 3.0];
    let mut h = [0.0; 5];
    h[4] = 1.0;
    assert!((output_centroid_at(&h, &edge) - 7.0 / 3.0).abs() < 1e-15);
    assert_eq!(output_centroid_at(&[0.0; 5], &c), 0.0);
}

/// Oracle: at the paper's centers the general integral and the inclusion–exclusion closed form
/// of design §3.1 are two derivations of one integral (agreement to rounding).
#[test]
fn centroid_at_the_papers_centers_is_the_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..2000 {
        let h = random_levels(&mut rng);
        let a = output_centroid_at(&h, &UNIT_CENTERS);
        let b = output_centroid(&h);
        assert!((a - b).abs() < 1e-14, "{h:?}: {a} vs {b}");
    }
}

/// Oracle: the generic Mamdani evaluator (piecewise-exact integration of the exported system,
/// an independent code path) on a grid, with three different sets of output centers and both
/// shared and separate rule tables.
#[test]
fn fast_path_with_moved_centers_equals_the_generic_evaluator() {
    let out = OutputMfs {
        kp: [-2.5, -1.2, 0.1, 0.7, 2.8],
        kd: [-3.0, -2.0, -0.5, 1.0, 1.5],
        alpha: [-1.0, -0.5, 0.0, 0.5, 1.0],
    };
    let e = InputMf {
        centers: [-2.0, -0.8, 0.1, 1.1, 2.0],
        ..InputMf::default()
    };
    for rules in [
        RuleSet::default(),
        RuleSet {
            kd: [[Term::NS; 5]; 5],
            ..RuleSet::default()
        },
    ] {
        let sys = FuzzySystem::new(&e, &InputMf::default(), &rules)
            .and_then(|s| s.with_outputs(&out))
            .expect("valid");
        let m = sys.to_mamdani();
        for i in 0..=80 {
            for j in 0..=80 {
                let (x, v) = (-2.0 + 0.05 * i as f64, -2.0 + 0.05 * j as f64);
                let fast = sys.eval(x, v);
                let slow = m.eval(&[x, v]).expect("two inputs");
                for k in 0..3 {
                    assert!(
                        (fast[k] - slow[k]).abs() < 1e-12,
                        "({x}, {v}) output {k}: {} vs {}",
                        fast[k],
                        slow[k]
                    );
                }
            }
        }
    }
}

/// Oracle: Eq. 9 by hand. Every kd rule concludes PL; at the vertices of the input partition
/// (e_n = 2e, ė_n = d/2 on x) one rule fires with strength 1, and with kd centers
/// [−2, −1, 0, 0.5, 1] the lone full PL triangle is [0.5, 1, 3], centroid 1.5, so
/// K'_d = (1.5 + 2)/4 = 0.875 and Kd = 0.8 + 0.8·0.875 = 1.5 (x: Kd ∈ [0.8, 1.6]).
#[test]
fn moved_kd_centers_move_the_scheduled_kd() {
    let cfg = FuzzyConfig {
        rules: RuleSet {
            kd: [[Term::PL; 5]; 5],
            ..RuleSet::default()
        },
        out_mf: OutputMfs {
            kd: [-2.0, -1.0, 0.0, 0.5, 1.0],
            ..OutputMfs::default()
        },
        ..default_fuzzy(Channel::X)
    };
    let s = FuzzyScheduler::new(&cfg, KiLaw::Paper).expect("valid");
    for (e, d) in [(0.0, 0.0), (0.5, -2.0), (-1.0, 4.0)] {
        assert!((s.gains(e, d).kd - 1.5).abs() < 1e-12);
    }
}

/// The keys: absent from the paper's configuration text (so its text and hashes are
/// unchanged), yet readable and settable; bad centers are refused naming the key, the value and
/// the allowed range.
#[test]
fn out_mf_keys_are_addressable_and_validated() {
    let s = Scenario::default();
    assert!(!s.to_toml().contains("out_mf"));
    let v = s.get("fuzzy.z.out_mf.kd").expect("a key");
    assert_eq!(v.to_string(), "[-2.0, -1.0, 0.0, 1.0, 2.0]");
    let mut t = s.clone();
    t.set("fuzzy.z.out_mf.kd[3]", "0.5").expect("valid");
    assert_eq!(
        t.fuzzy.get(Channel::Z).out_mf.kd,
        [-2.0, -1.0, 0.0, 0.5, 2.0]
    );
    assert!(t.to_toml().contains("out_mf"));
    let back = Scenario::from_toml_str(&t.to_toml()).expect("round trip");
    assert_eq!(back, t);
    let patched =
        Scenario::from_toml_str("[fuzzy.x.out_mf]\nalpha = [-3, -1, 0, 1, 3]\n").expect("valid");
    assert_eq!(
        patched.fuzzy.get(Channel::X).out_mf.alpha,
        [-3.0, -1.0, 0.0, 1.0, 3.0]
    );

    let mut bad = s.clone();
    let e = bad
        .set("fuzzy.z.out_mf.kp[1]", "-2.5")
        .expect_err("unordered");
    assert_eq!(e.field, "fuzzy.z.out_mf.kp");
    assert!(e.value.contains("-2.5"), "{}", e.value);
    assert!(e.allowed.contains("strictly increasing") && e.allowed.contains("[-3, 3]"));
    let e = bad
        .set("fuzzy.roll.out_mf.alpha[4]", "3.5")
        .expect_err("outside");
    assert_eq!(e.field, "fuzzy.roll.out_mf.alpha");
    let e = bad
        .set("fuzzy.x.out_mf.speed", "[1, 2]")
        .expect_err("unknown key");
    assert!(e.field.contains("out_mf"), "{}", e.field);
}

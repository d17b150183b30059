//! Speed of the fuzzy system: the closed-form fast path (three outputs, shared and separate
//! tables) and the generic exact path, per call.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use quadform_model::fuzzy::{FuzzySystem, InputMf, RuleSet, PAPER_RULES};

/// 64 fixed points spread over [−2.2, 2.2]², inputs cycle through them.
fn points() -> Vec<(f64, f64)> {
    (0..64)
        .map(|k| {
            (
                -2.2 + 4.4 * ((k * 37) % 64) as f64 / 63.0,
                -2.2 + 4.4 * ((k * 11) % 64) as f64 / 63.0,
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let pts = points();
    let paper = FuzzySystem::paper();
    let mut i = 0;
    c.bench_function("fuzzy closed form, shared table (3 outputs)", |b| {
        b.iter(|| {
            i = (i + 1) % pts.len();
            let (e, de) = pts[i];
            black_box(paper.eval(black_box(e), black_box(de)))
        })
    });

    let mut kd = PAPER_RULES;
    kd.reverse();
    let rules = RuleSet {
        kp: PAPER_RULES,
        kd,
        alpha: PAPER_RULES,
    };
    let mf = InputMf {
        width: 1.3,
        overlap: 0.6,
        shift: 0.2,
        ..InputMf::default()
    };
    let separate = FuzzySystem::new(&mf, &mf, &rules).expect("valid");
    c.bench_function("fuzzy closed form, separate tables (3 outputs)", |b| {
        b.iter(|| {
            i = (i + 1) % pts.len();
            let (e, de) = pts[i];
            black_box(separate.eval(black_box(e), black_box(de)))
        })
    });

    let generic = paper.to_mamdani();
    c.bench_function("fuzzy generic exact path (3 outputs)", |b| {
        b.iter(|| {
            i = (i + 1) % pts.len();
            let (e, de) = pts[i];
            black_box(generic.eval(&[black_box(e), black_box(de)]))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

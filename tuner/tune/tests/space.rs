//! The search space (design §11): every point of the box is a valid configuration with the
//! orderings and the integral-gain bound holding, and the start point is the base.

use proptest::prelude::*;
use quadform_model::Simulation;
use quadform_tune::job::Job;
use quadform_tune::search_base;

fn all_free_job() -> Job {
    Job::from_toml_str(
        r#"
[params.xy]
kp_min = [0.2, 2.0]
kp_span = [0.0, 2.0]
kd_min = [0.4, 3.0]
kd_span = [0.0, 2.0]
alpha_max_frac = [0.0, 0.95]
alpha_min_frac = [0.0, 1.0]
e_max = [0.25, 4.0]
de_max = [0.5, 12.0]
e_centers = "symmetric"
de_centers = "free"
center_extent = [0.3, 2.0]
center_split = [0.05, 0.95]
[params.z]
kp_min = [0.3, 4.0]
kp_span = [0.0, 3.0]
kd_min = [0.5, 5.0]
alpha_max_frac = [0.0, 0.95]
e_centers = "free"
center_extent = [0.3, 2.0]
center_split = [0.05, 0.95]
[params.attitude]
kp_min = [2.0, 12.0]
kp_span = [0.0, 8.0]
kd_min = [0.8, 4.0]
kd_span = [0.0, 3.0]
alpha_max_frac = [0.0, 0.95]
alpha_min_frac = [0.0, 1.0]
"#,
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Every point of the box (and beyond it: clamped) is a configuration the model accepts,
    /// with the orderings and the integral-gain bound α_max < 0.5·kd_min²/kp_max holding.
    #[test]
    fn every_point_of_the_box_is_a_valid_configuration(u in prop::collection::vec(-0.5f64..1.5, 30)) {
        let job = all_free_job();
        let base = search_base(&job).unwrap();
        let space = job.space(&base).unwrap();
        prop_assert_eq!(space.dim(), 30);
        let s = space.apply(&base, &u);
        prop_assert!(s.validate().is_ok(), "{:?}", s.validate());
        prop_assert!(Simulation::new(&s).is_ok());
        for c in [&s.fuzzy.x, &s.fuzzy.z, &s.fuzzy.roll, &s.fuzzy.yaw] {
            prop_assert!(c.kp_min <= c.kp_max && c.kd_min <= c.kd_max && c.alpha_min <= c.alpha_max);
            prop_assert!(c.alpha_max < 0.5 * c.kd_min * c.kd_min / c.kp_max);
        }
    }
}

#[test]
fn the_start_point_is_the_base_configuration() {
    let job = all_free_job();
    let base = search_base(&job).unwrap();
    let space = job.space(&base).unwrap();
    let s = space.apply(&base, &space.start());
    for key in space.scenario_keys() {
        let (a, b) = (s.get(&key).unwrap(), base.get(&key).unwrap());
        let nums = |v: &toml::Value| -> Vec<f64> {
            match v {
                toml::Value::Array(a) => a.iter().map(|x| x.as_float().unwrap()).collect(),
                x => vec![x.as_float().unwrap()],
            }
        };
        for (x, y) in nums(&a).iter().zip(nums(&b)) {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                "{key}: {x} vs {y}"
            );
        }
    }
    // Quantities that no free dimension touches stay bit-identical.
    assert_eq!(s.fuzzy.z.kd_max, base.fuzzy.z.kd_max);
    assert_eq!(s.fuzzy.z.de_max, base.fuzzy.z.de_max);
    assert_eq!(s.pid, base.pid);
}

proptest! {
    /// The center forms invert: any form inside its bounds gives strictly increasing centers
    /// that read back as the same form.
    #[test]
    fn center_forms_invert(
        left in 0.3f64..2.0,
        right in 0.3f64..2.0,
        splits in prop::collection::vec(0.05f64..0.95, 3),
    ) {
        use quadform_tune::form::{free_centers, free_form, symmetric_centers, symmetric_form};
        let free = [left, right, splits[0], splits[1], splits[2]];
        let c = free_centers(&free);
        prop_assert!(c.windows(2).all(|w| w[0] < w[1]), "{:?}", c);
        let back = free_form(&c).unwrap();
        for (a, b) in back.iter().zip(free) {
            prop_assert!((a - b).abs() <= 1e-12, "{:?} vs {:?}", back, free);
        }
        let c = symmetric_centers(&[right, splits[0]]);
        prop_assert!(c.windows(2).all(|w| w[0] < w[1]), "{:?}", c);
        let back = symmetric_form(&c).unwrap();
        prop_assert!((back[0] - right).abs() <= 1e-12 && (back[1] - splits[0]).abs() <= 1e-12);
    }
}

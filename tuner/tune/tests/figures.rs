//! Per-run figures (design §8, §11): the tuner's step-by-step error sampler against the
//! model's own recorder, and the integral inequalities that hold for any signal.

use quadform_model::disturbance::{DisturbanceConfig, DisturbanceKind};
use quadform_model::{Scenario, Simulation};
use quadform_tune::figures::error_integrals;

#[test]
fn sampled_error_integral_matches_the_model_mse() {
    // ISE from the tuner's step-by-step sampler against T·MSE from the model's own recorder.
    let s = Scenario {
        duration: 3.0,
        disturbance: DisturbanceConfig::preset(DisturbanceKind::Noise),
        ..Scenario::default()
    };
    let mut sim = Simulation::new(&s).unwrap();
    let ints = error_integrals(&mut sim).unwrap();
    let m = sim.metrics();
    let ise_model = m.aggregate.mse.mean() * s.duration;
    assert!(
        (ints.ise - ise_model).abs() <= 1e-9 * ise_model,
        "{} vs {}",
        ints.ise,
        ise_model
    );
    // |e| ≤ the RMS bound: (1/T)∫|e| ≤ sqrt((1/T)∫e²) per signal, so on average too.
    assert!(ints.iae / s.duration <= (ints.ise / s.duration).sqrt() + 1e-12);
    // t|e| ≤ T|e|.
    assert!(ints.itae <= s.duration * ints.iae);
    assert!(ints.iae > 0.0);
}

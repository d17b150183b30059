//! One closed-loop run for profilers: `cargo run --release --example profile_run -- KIND CONTROLLER SECONDS`
//! (e.g. `wind fuzzy 20`). Prints the vehicle-steps run; compare instruction counts of two
//! durations to get the cost per vehicle-step without the set-up.

use quadform_model::{Scenario, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [kind, controller, seconds] = args.as_slice() else {
        eprintln!("usage: profile_run KIND CONTROLLER SECONDS");
        std::process::exit(2);
    };
    let mut s = Scenario::default();
    s.set("disturbance.kind", kind).expect("disturbance kind");
    s.set("controller", controller).expect("controller");
    s.set("duration", seconds).expect("duration");
    let mut sim = Simulation::new(&s).expect("valid scenario");
    let m = sim.run().expect("run");
    let steps = (s.duration / s.sim.dt).round() as u64 * sim.vehicles() as u64;
    println!(
        "{steps} vehicle-steps, side rms error {} m",
        m.formation.side_rms_error
    );
}

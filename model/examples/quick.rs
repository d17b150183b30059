use quadform_model::{Scenario, Simulation};
fn main() {
    let mut s = Scenario::default();
    let args: Vec<String> = std::env::args().collect();
    for kv in &args[1..] {
        let (k, v) = kv.split_once('=').unwrap();
        s.set(k, v).unwrap();
    }
    let mut sim = Simulation::new(&s).unwrap();
    let names = sim.signal_names();
    let ids: Vec<_> = [
        "uav1.x",
        "uav1.y",
        "uav1.z",
        "uav1.yaw",
        "uav2.x",
        "uav2.z",
        "uav3.y",
        "formation.pair12",
    ]
    .iter()
    .map(|n| sim.signal_id(n).unwrap())
    .collect();
    let t0 = std::time::Instant::now();
    for k in 1..=12 {
        sim.step_to(k as f64 * 5.0).unwrap();
        let v: Vec<String> = ids
            .iter()
            .map(|&i| format!("{:.4}", sim.signal(i)))
            .collect();
        println!("t={:5.1} {}", sim.time(), v.join(" "));
    }
    println!("{} signals, {:?}", names.len(), t0.elapsed());
    println!("{:?}", sim.metrics());
}

//! The leader–follower link (`formation.link`): delay and sending period checked against the
//! ideal link's own view shifted in time, loss statistics against the binomial and Gilbert
//! closed forms, the other random streams untouched, and the validation messages.

use nalgebra::Vector3;
use quadform_model::control::cascade::Setpoint;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::formation::slot;
use quadform_model::link::{LinkConfig, LossProcess};
use quadform_model::{Scenario, Simulation};

/// A 2 s triangle run of `kind` at the default 500 Hz control rate, with `link`.
fn scenario(kind: DisturbanceKind, link: LinkConfig) -> Scenario {
    let mut s = Scenario {
        duration: 2.0,
        seed: 5,
        ..Default::default()
    };
    s.disturbance.kind = kind;
    s.formation.link = link;
    s.validate().unwrap();
    s
}

/// Per control update k (t_k = k·ctrl.period, k = 0..=duration/period): every follower's
/// setpoint and the leader's true (position, yaw).
#[allow(clippy::type_complexity)]
fn updates(s: &Scenario) -> (Vec<Vec<Setpoint>>, Vec<([f64; 3], f64)>) {
    let mut sim = Simulation::new(s).unwrap();
    let n = (s.duration / s.ctrl.period).round() as usize;
    let (mut sp, mut leader) = (Vec::new(), Vec::new());
    for k in 0..=n {
        sim.step_to(k as f64 * s.ctrl.period).unwrap();
        sp.push((1..3).map(|i| sim.vehicle(i).setpoint).collect());
        let p = &sim.vehicle(0).plant;
        leader.push(([p.position.x, p.position.y, p.position.z], p.euler.z));
    }
    (sp, leader)
}

/// Oracle: the definition. With delay d = D·ctrl.period and no loss, the follower's setpoint
/// at t_k is built from the leader measurement of t_{k−D}, so it equals bit for bit the ideal
/// link's setpoint at t_{k−D} (the leader flies the same path and draws the same sensor noise:
/// it does not depend on the followers), and the one of t = 0 before the first packet arrives.
/// In the nominal case the measurement is the true state, so the setpoint is also checked
/// against Eq. 10 evaluated on the recorded leader state D updates earlier.
#[test]
fn a_pure_delay_shifts_the_followers_view_by_exactly_d() {
    for kind in [DisturbanceKind::Nominal, DisturbanceKind::Noise] {
        let (ideal, ideal_leader) = updates(&scenario(kind, LinkConfig::default()));
        let d = 0.2;
        let delayed = scenario(
            kind,
            LinkConfig {
                delay: d,
                ..Default::default()
            },
        );
        let (late, late_leader) = updates(&delayed);
        let big_d = 100;
        assert_eq!(
            ideal_leader, late_leader,
            "{kind:?}: the leader is unaffected"
        );
        for (k, view) in late.iter().enumerate() {
            let j = k.saturating_sub(big_d);
            assert_eq!(view, &ideal[j], "{kind:?}: update {k}");
        }
        // The delay changed what the followers did (the test can fail).
        assert_ne!(late[big_d + 50], ideal[big_d + 50]);
        if kind == DisturbanceKind::Nominal {
            let offsets = delayed.formation.offsets();
            for k in big_d..late.len() {
                let (p, yaw) = late_leader[k - big_d];
                for f in 0..2 {
                    let want = slot(&Vector3::from(p), yaw, &offsets[f + 1]);
                    assert_eq!(late[k][f].position, want, "update {k}, follower {}", f + 2);
                    assert_eq!(late[k][f].yaw, yaw);
                }
            }
        }
    }
}

/// Oracle: the definition. With sending period P = 10 control periods and delay D = 5, the
/// follower at t_k holds the packet of the latest send time j·P ≤ t_k − d, i.e. the ideal
/// link's setpoint of update P·⌊(k − D)/P⌋ (and of t = 0 before that).
#[test]
fn a_sending_period_holds_the_last_packet_sent() {
    let kind = DisturbanceKind::Noise;
    let (ideal, _) = updates(&scenario(kind, LinkConfig::default()));
    let link = LinkConfig {
        delay: 0.01,
        period: 0.02,
        ..Default::default()
    };
    let (held, _) = updates(&scenario(kind, link));
    let (big_d, big_p) = (5, 10);
    for (k, view) in held.iter().enumerate() {
        let j = if k < big_d {
            0
        } else {
            (k - big_d) / big_p * big_p
        };
        assert_eq!(view, &ideal[j], "update {k}");
    }
}

/// Oracle: the binomial distribution. 10^5 independent packets at loss p = 0.2: the lost
/// count lies in its 99 % interval n p ± 2.5758 √(n p (1 − p)) (normal approximation; n p (1 − p)
/// = 16000). Followers' streams differ (their loss sequences are not the same).
#[test]
fn independent_losses_match_their_rate() {
    let cfg = LinkConfig {
        loss: 0.2,
        ..Default::default()
    };
    let n = 100_000;
    let draw = |vehicle| {
        let mut l = LossProcess::new(&cfg, 11, vehicle);
        (0..n).map(|_| !l.receive()).collect::<Vec<bool>>()
    };
    let (a, b) = (draw(1), draw(2));
    let lost = a.iter().filter(|&&x| x).count() as f64;
    let (nf, p) = (n as f64, cfg.loss);
    let half = 2.5758 * (nf * p * (1.0 - p)).sqrt();
    assert!(
        (lost - nf * p).abs() < half,
        "lost {lost} of {n}, want {} ± {half}",
        nf * p
    );
    assert_ne!(a, b);
    // Loss 0 draws nothing and receives everything.
    let mut l = LossProcess::new(&LinkConfig::default(), 11, 1);
    assert!((0..1000).all(|_| l.receive()));
}

/// Oracle: the Gilbert chain's closed forms. With loss π = 0.3 and mean burst L = 4, burst
/// lengths are geometric with mean L and standard deviation √(1 − 1/L)·L, so the mean of the m
/// bursts seen lies in L ± 2.5758 σ/√m (99 %); the loss fraction has mean π and, for a
/// two-state chain with eigenvalue λ = 1 − 1/L − π/(L(1 − π)), variance
/// π(1 − π)(1 + λ)/((1 − λ) n), and lies within 2.5758 of its standard deviations.
#[test]
fn burst_losses_match_their_mean_length_and_rate() {
    let cfg = LinkConfig {
        loss: 0.3,
        burst: 4.0,
        ..Default::default()
    };
    let n = 100_000;
    let mut l = LossProcess::new(&cfg, 3, 1);
    let lost: Vec<bool> = (0..n).map(|_| !l.receive()).collect();
    let mut bursts = Vec::new();
    let mut run = 0usize;
    for &x in &lost {
        if x {
            run += 1;
        } else if run > 0 {
            bursts.push(run as f64);
            run = 0;
        }
    }
    let m = bursts.len() as f64;
    let mean = bursts.iter().sum::<f64>() / m;
    let big_l = cfg.burst;
    let sd = (1.0 - 1.0 / big_l).sqrt() * big_l;
    let half = 2.5758 * sd / m.sqrt();
    assert!(
        (mean - big_l).abs() < half,
        "mean burst {mean}, want {big_l} ± {half}"
    );
    let (pi, nf) = (cfg.loss, n as f64);
    let lambda = 1.0 - 1.0 / big_l - pi / (big_l * (1.0 - pi));
    let sd_rate = (pi * (1.0 - pi) * (1.0 + lambda) / ((1.0 - lambda) * nf)).sqrt();
    let rate = lost.iter().filter(|&&x| x).count() as f64 / nf;
    assert!(
        (rate - pi).abs() < 2.5758 * sd_rate,
        "loss rate {rate}, want {pi} ± {}",
        2.5758 * sd_rate
    );
    // Bursty: the mean burst is far from the independent-loss value 1/(1 − π) = 1.43.
    assert!(mean > 3.0);
}

/// Oracle: stream independence by construction (design §7.1), checked directly. A lossy link
/// draws from the followers' link streams only: the disturbance generators (sensor, force,
/// turbulence) end in the same state as with the ideal link, and the leader flies the same
/// path bit for bit, while the followers' paths differ.
#[test]
fn a_lossy_link_shifts_no_other_stream() {
    let ideal = scenario(DisturbanceKind::Wind, LinkConfig::default());
    let lossy = scenario(
        DisturbanceKind::Wind,
        LinkConfig {
            loss: 0.3,
            burst: 3.0,
            period: 0.004,
            ..Default::default()
        },
    );
    let run = |s: &Scenario| {
        let mut sim = Simulation::new(s).unwrap();
        sim.run().unwrap();
        sim.snapshot()
    };
    let (a, b) = (run(&ideal), run(&lossy));
    assert_eq!(a.disturbances, b.disturbances);
    assert_eq!(a.vehicles[0], b.vehicles[0]);
    assert_ne!(a.vehicles[1].plant, b.vehicles[1].plant);
    assert_ne!(a.vehicles[2].plant, b.vehicles[2].plant);
}

/// Oracle: the definition of the ideal link. A link spelled out as its ideal values (period =
/// ctrl.period, no delay or loss) runs bit for bit the default run (whose traces the golden
/// outputs hold equal to the runs before the link existed), and a snapshot of one link does
/// not restore into a simulation with another.
#[test]
fn the_ideal_link_spelled_out_is_the_default_and_snapshots_keep_their_link() {
    let kind = DisturbanceKind::Noise;
    let spelled = LinkConfig {
        period: 0.002,
        ..Default::default()
    };
    let run = |s: &Scenario| {
        let mut sim = Simulation::new(s).unwrap();
        sim.run().unwrap();
        sim.snapshot()
    };
    let (a, b) = (
        run(&scenario(kind, LinkConfig::default())),
        run(&scenario(kind, spelled)),
    );
    assert_eq!(a.vehicles, b.vehicles);
    let delayed = scenario(
        kind,
        LinkConfig {
            delay: 0.01,
            ..Default::default()
        },
    );
    let mut sim = Simulation::new(&delayed).unwrap();
    let err = sim.restore(&a).unwrap_err();
    assert_eq!(err.field, "snapshot.link");
}

/// Oracle: the documented ranges. Each bad value is refused naming its full key, the value and
/// the allowed range.
#[test]
fn bad_link_settings_name_the_key_value_and_range() {
    let cases: [(&str, &str, &str, &str); 8] = [
        (
            "formation.link.delay",
            "0.003",
            "0.003",
            "multiple of ctrl.period = 0.002",
        ),
        (
            "formation.link.delay",
            "-0.002",
            "-0.002",
            "must be in [0, 10] s",
        ),
        ("formation.link.delay", "12", "12", "must be in [0, 10] s"),
        (
            "formation.link.period",
            "0.005",
            "0.005",
            "multiple of ctrl.period",
        ),
        ("formation.link.loss", "1", "1", "must be in [0, 1)"),
        ("formation.link.loss", "-0.1", "-0.1", "must be in [0, 1)"),
        (
            "formation.link.burst",
            "0.5",
            "0.5",
            "must be 0 (independent losses) or in [1,",
        ),
        (
            "formation.near_miss_distance",
            "-1",
            "-1",
            "must be in [0, 1000] m",
        ),
    ];
    for (key, text, value, allowed) in cases {
        let mut s = Scenario::default();
        let e = s.set(key, text).unwrap_err();
        assert_eq!(e.field, key, "{key} = {text}: {e}");
        assert_eq!(e.value, value, "{key} = {text}: {e}");
        assert!(e.allowed.contains(allowed), "{key} = {text}: {e}");
    }
    // A burst shorter than loss/(1 − loss) cannot give that loss rate.
    let mut s = Scenario::default();
    s.set("formation.link.loss", "0.75").unwrap();
    let e = s.set("formation.link.burst", "2").unwrap_err();
    assert!(e.allowed.contains("[3, 1000000]"), "{e}");
    // Followers of the reference receive nothing over the link.
    let mut s = Scenario::default();
    s.set("formation.follow", "reference").unwrap();
    let e = s.set("formation.link.delay", "0.2").unwrap_err();
    assert_eq!(e.field, "formation.link");
    assert!(e.allowed.contains("follow = \"reference\""), "{e}");
    // Good values pass, through the same path the CLI's --set uses.
    let mut s = Scenario::default();
    for (k, v) in [
        ("formation.link.delay", "0.5"),
        ("formation.link.period", "0.02"),
        ("formation.link.loss", "0.3"),
        ("formation.link.burst", "2"),
    ] {
        s.set(k, v).unwrap();
    }
    assert_eq!(s.formation.link.delay, 0.5);
}

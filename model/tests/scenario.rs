//! The configuration tree: defaults, TOML round trip, partial tables, errors naming fields.

use quadform_model::docs::describe;
use quadform_model::Scenario;

#[test]
fn defaults_validate_and_round_trip_through_toml() {
    let s = Scenario::default();
    s.validate().unwrap();
    let text = s.to_toml();
    let back = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(back, s);
    let empty = Scenario::from_toml_str("").unwrap();
    assert_eq!(empty, s);
}

#[test]
fn defaults_equal_spec() {
    let s = Scenario::default();
    assert_eq!(s.sim.dt, 0.001);
    assert_eq!(s.ctrl.period, 0.002);
    assert_eq!(s.duration, 60.0);
    assert_eq!(s.seed, 1);
    assert_eq!((s.pid.x.kp, s.pid.x.ki, s.pid.x.kd), (1.0, 0.3, 1.2));
    assert_eq!((s.pid.z.kp, s.pid.z.ki, s.pid.z.kd), (1.5, 0.3, 2.5));
    assert_eq!(
        (s.pid.roll.kp, s.pid.roll.ki, s.pid.roll.kd),
        (6.0, 0.0, 1.75)
    );
    assert!((s.pid.x.u_max - 9.81 * 35f64.to_radians().tan()).abs() < 1e-12);
    assert_eq!((s.pid.z.u_min, s.pid.z.u_max), (-0.8 * 9.81, 1.5 * 9.81));
    assert_eq!(
        (
            s.fuzzy.z.kp_min,
            s.fuzzy.z.kp_max,
            s.fuzzy.z.kd_min,
            s.fuzzy.z.kd_max
        ),
        (1.0, 2.0, 2.0, 3.0)
    );
    assert_eq!(
        (
            s.fuzzy.yaw.alpha_min,
            s.fuzzy.yaw.alpha_max,
            s.fuzzy.yaw.e_max,
            s.fuzzy.yaw.de_max
        ),
        (0.0, 0.05, 0.6, 10.0)
    );
    assert_eq!((s.pid.yaw.i_max, s.pid.yaw.tf), (0.5, 0.02));
    assert_eq!(s.reference.step, [1.0, 1.0, 2.0, 0.0]);
}

#[test]
fn partial_tables_keep_their_channel_defaults() {
    let s = Scenario::from_toml_str("[pid.z]\nkp = 2\n").unwrap();
    assert_eq!(s.pid.z.kp, 2.0);
    assert_eq!(s.pid.z.kd, 2.5, "z's own default, not a generic one");
    assert_eq!(s.pid.z.u_min, -0.8 * 9.81);
    assert_eq!(s.pid.x, Scenario::default().pid.x);
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    let e = Scenario::from_toml_str("[pid.z]\nkq = 1.0\n").unwrap_err();
    assert_eq!(e.field, "pid.z.kq", "{e}");
    let e = Scenario::from_toml_str("durration = 5.0\n").unwrap_err();
    assert_eq!(e.field, "durration", "{e}");
}

#[test]
fn wrong_types_name_the_field() {
    let e = Scenario::from_toml_str("duration = \"long\"\n").unwrap_err();
    assert_eq!(e.field, "duration");
    assert!(e.allowed.contains("number"), "{e}");
    let e = Scenario::from_toml_str("controller = \"lqr\"\n").unwrap_err();
    assert_eq!(e.field, "controller", "{e}");
}

#[test]
fn out_of_range_values_name_field_value_and_range() {
    let e = Scenario::from_toml_str("[plant]\nw_max = 50.0\n").unwrap_err();
    assert_eq!(e.field, "plant.w_max");
    assert_eq!(e.value, "50");
    let e = Scenario::from_toml_str("[sim]\ndt = -1.0\n").unwrap_err();
    assert_eq!(e.field, "sim.dt");
    assert!(e.allowed.contains('['), "{e}");
    let e = Scenario::from_toml_str("[ctrl]\nperiod = 0.0025\n").unwrap_err();
    assert_eq!(e.field, "ctrl.period", "{e}");
}

#[test]
fn integral_gain_bound_is_enforced() {
    // alpha_max must stay below 0.5 kd_min^2 / kp_max = 0.5 * 0.64 / 1.5 = 0.2133 for x.
    let mut s = Scenario::default();
    s.set("fuzzy.x.alpha_max", "0.21").unwrap();
    let e = s.set("fuzzy.x.alpha_max", "0.22").unwrap_err();
    assert_eq!(e.field, "fuzzy.x.alpha_max");
    assert_eq!(
        s.fuzzy.x.alpha_max, 0.21,
        "a rejected set leaves the scenario unchanged"
    );
    // The PID controller does not use the fuzzy bounds, so they are not checked then.
    let mut s = Scenario::default();
    s.set("controller", "pid").unwrap();
    s.set("fuzzy.x.alpha_max", "0.3").unwrap();
}

#[test]
fn set_handles_indices_words_and_errors() {
    let mut s = Scenario::default();
    s.set("reference.step[2]", "3").unwrap();
    assert_eq!(s.reference.step[2], 3.0);
    s.set("controller", "pid").unwrap();
    s.set("ctrl.channel.z", "fuzzy").unwrap();
    assert!(s.to_toml().contains("[ctrl.channel]"));
    let e = s.set("reference.step[9]", "1").unwrap_err();
    assert_eq!(e.field, "reference.step[9]");
    let e = s.set("nothing.here", "1").unwrap_err();
    assert_eq!(e.field, "nothing.here");
}

#[test]
fn scalar_settings_cover_every_scalar_and_set_back() {
    let s = Scenario::default();
    let all = s.scalar_settings();
    let keys: Vec<&str> = all.iter().map(|(k, _)| k.as_str()).collect();
    for k in [
        "seed",
        "duration",
        "controller",
        "plant.m",
        "pid.yaw.kd",
        "fuzzy.x.kp_min",
        "sim.dt",
        "ctrl.period",
        "formation.d",
        "reference.kind",
        "reference.step[0]",
    ] {
        assert!(keys.contains(&k), "missing {k}");
    }
    // Setting every scalar to its own value changes nothing.
    let mut t = s.clone();
    for (k, v) in &all {
        t.set_value(k, v.clone())
            .unwrap_or_else(|e| panic!("{k}: {e}"));
    }
    assert_eq!(t, s);
}

#[test]
fn json_out() {
    let s = Scenario::default();
    let j = serde_json::to_string(&s).unwrap();
    let back: Scenario = serde_json::from_str(&j).unwrap();
    assert_eq!(back, s);
}

#[test]
fn every_scalar_key_is_documented() {
    for (k, _) in Scenario::default().scalar_settings() {
        assert!(describe(&k).is_some(), "{k} has no documentation");
    }
}

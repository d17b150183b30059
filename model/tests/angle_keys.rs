//! Angles in rad, degrees only as the old names of two keys: `ctrl.max_tilt` and
//! `disturbance.wind.direction_from` are rad-valued; `ctrl.max_tilt_deg` and
//! `disturbance.wind.direction_from_deg` still read (TOML, `set`, `with_settings`, `get`),
//! converted once.
//!
//! Oracle for the conversions: the closed form rad = deg · π/180, the literals below computed
//! outside Rust (Python, `d * (math.pi / 180)`, which for these degrees equals
//! `math.radians(d)` and `d * math.pi / 180` to the bit).
// The literals are the oracle, written out as computed (some equal π/4, π/2, 2π).
#![allow(clippy::approx_constant)]

use quadform_model::alias::ALIASES;
use quadform_model::docs::describe;
use quadform_model::Scenario;

/// (degrees, the rad value of the closed form).
const DEG_RAD: [(f64, f64); 8] = [
    (1.0, 0.017453292519943295),
    (12.5, 0.2181661564992912),
    (30.0, 0.5235987755982988),
    (35.0, 0.6108652381980153),
    (45.0, 0.7853981633974483),
    (80.0, 1.3962634015954636),
    (-90.0, -1.5707963267948966),
    (360.0, 6.283185307179586),
];

/// `[table]\nname = value` for a dotted key `table.name` (tables may nest: `a.b.name`).
fn toml_of(key: &str, value: &str) -> String {
    let (table, name) = key.rsplit_once('.').unwrap();
    format!("[{table}]\n{name} = {value}\n")
}

fn angle(s: &Scenario, key: &str) -> f64 {
    s.get(key).and_then(|v| v.as_float()).unwrap()
}

#[test]
fn the_defaults_are_the_old_degree_defaults_converted() {
    let s = Scenario::default();
    // The bits the model computed before from 35 and 45 degrees (`to_radians`).
    assert_eq!(s.ctrl.max_tilt.to_bits(), 0.6108652381980153f64.to_bits());
    assert_eq!(
        s.disturbance.wind.direction_from.to_bits(),
        0.7853981633974483f64.to_bits()
    );
    let text = s.to_toml();
    assert!(text.contains("max_tilt = 0.6108652381980153\n"), "{text}");
    assert!(
        text.contains("direction_from = 0.7853981633974483\n"),
        "{text}"
    );
}

#[test]
fn an_old_name_and_its_key_give_the_same_scenario() {
    for a in ALIASES {
        for (deg, rad) in DEG_RAD {
            if !(a.range.lo_deg..=a.range.hi_deg).contains(&deg) {
                continue;
            }
            let old = Scenario::from_toml_str(&toml_of(a.name, &deg.to_string()))
                .unwrap_or_else(|e| panic!("{}: {e}", a.name));
            let new = Scenario::from_toml_str(&toml_of(a.key, &format!("{rad:?}")))
                .unwrap_or_else(|e| panic!("{}: {e}", a.key));
            assert_eq!(old, new, "{} = {deg}", a.name);
            assert_eq!(angle(&old, a.key).to_bits(), rad.to_bits(), "{}", a.name);
            // An integer number of degrees reads as well.
            if deg.fract() == 0.0 {
                let int =
                    Scenario::from_toml_str(&toml_of(a.name, &(deg as i64).to_string())).unwrap();
                assert_eq!(int, new, "{} = {}", a.name, deg as i64);
            }
            // `set`, `with_settings` and `get` take the old name too.
            let mut set = Scenario::default();
            set.set(a.name, &deg.to_string()).unwrap();
            assert_eq!(set, new, "set {}", a.name);
            let with = Scenario::default()
                .with_settings(&[(a.name.to_string(), toml::Value::Float(deg))])
                .unwrap();
            assert_eq!(with, new, "with_settings {}", a.name);
            assert!((angle(&new, a.name) - deg).abs() <= 1e-12 * deg.abs());
            // Written back, only the key appears.
            let text = old.to_toml();
            let short = a.name.rsplit_once('.').unwrap().1;
            assert!(!text.contains(short), "{short} written: {text}");
            assert_eq!(Scenario::from_toml_str(&text).unwrap(), new);
        }
    }
}

#[test]
fn an_old_name_given_with_its_key_is_refused_naming_both() {
    for a in ALIASES {
        let text = format!(
            "{}{}",
            toml_of(a.name, "30"),
            toml_of(a.key, "0.5").lines().nth(1).unwrap()
        );
        let e = Scenario::from_toml_str(&text).unwrap_err();
        assert_eq!(e.field, a.name, "{e}");
        assert!(e.to_string().contains(a.key), "{e}");
        let e = Scenario::default()
            .with_settings(&[
                (a.key.to_string(), toml::Value::Float(0.5)),
                (a.name.to_string(), toml::Value::Float(30.0)),
            ])
            .unwrap_err();
        assert_eq!(e.field, a.name, "{e}");
        assert!(e.to_string().contains(a.key), "{e}");
    }
}

#[test]
fn out_of_range_angles_name_field_value_and_range_in_the_unit_of_the_name() {
    // The old name: degrees.
    let e = Scenario::from_toml_str("[ctrl]\nmax_tilt_deg = 90\n").unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.value.as_str(), e.allowed.as_str()),
        ("ctrl.max_tilt_deg", "90", "must be in [1, 80] deg")
    );
    let e =
        Scenario::from_toml_str("[disturbance.wind]\ndirection_from_deg = -400.5\n").unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.value.as_str(), e.allowed.as_str()),
        (
            "disturbance.wind.direction_from_deg",
            "-400.5",
            "must be in [-360, 360] deg"
        )
    );
    let e = Scenario::from_toml_str("[ctrl]\nmax_tilt_deg = \"steep\"\n").unwrap_err();
    assert_eq!(e.field, "ctrl.max_tilt_deg", "{e}");
    assert!(e.allowed.contains("[1, 80]"), "{e}");
    // The key: rad, with the degrees beside.
    let e = Scenario::from_toml_str("[ctrl]\nmax_tilt = 1.5\n").unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.value.as_str(), e.allowed.as_str()),
        (
            "ctrl.max_tilt",
            "1.5",
            "must be in [0.017453292519943295, 1.3962634015954636] rad (1 to 80 deg)"
        )
    );
    let e = Scenario::default()
        .with_settings(&[(
            "disturbance.wind.direction_from".into(),
            toml::Value::Float(-7.0),
        )])
        .unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.value.as_str(), e.allowed.as_str()),
        (
            "disturbance.wind.direction_from",
            "-7",
            "must be in [-6.283185307179586, 6.283185307179586] rad (-360 to 360 deg)"
        )
    );
    // The ends themselves are allowed under both names.
    for deg in [1.0f64, 80.0] {
        let mut s = Scenario::default();
        s.set("ctrl.max_tilt_deg", &deg.to_string()).unwrap();
        s.set("ctrl.max_tilt", &format!("{:?}", deg.to_radians()))
            .unwrap();
    }
}

/// No key of the configuration tree is in degrees any more: no unit `deg`, no `_deg` name.
#[test]
fn no_configuration_key_is_in_degrees() {
    for (k, _) in Scenario::default().scalar_settings() {
        assert!(!k.ends_with("_deg"), "{k}");
        assert_ne!(describe(&k).map(|d| d.unit), Some("deg"), "{k}");
    }
    for a in ALIASES {
        assert_eq!(describe(a.key).map(|d| d.unit), Some("rad"), "{}", a.key);
        assert!(Scenario::default().get(a.key).is_some(), "{}", a.key);
    }
}

//! What modelDescription.xml declares, read from the built FMUs with an XML parser of its
//! own (roxmltree), against the FMI 2.0 standard's definitions.

mod common;

use common::*;

fn xml(fmu: &quadform_fmi_import::Fmu) -> String {
    std::fs::read_to_string(fmu.dir().join("modelDescription.xml")).unwrap()
}

/// Oracle: FMI 2.0.4 §2.2.2, a value in a display unit is `factor · value + offset`; one
/// radian is 180/π degrees (π from the standard library, not from the crate). Every Real in
/// rad (variables and declared types) names that display unit; no other unit has one.
#[test]
fn angles_are_in_rad_and_displayed_in_degrees() {
    // QuadWind's only angle is the wind azimuth (its parameter and the Angle type).
    for (fmu, fewest) in [
        (plant(), 3),
        (formation(), 3),
        (controller(), 3),
        (wind_fmu(), 2),
    ] {
        let text = xml(&fmu);
        let doc = roxmltree::Document::parse(&text).unwrap();
        let mut displays = std::collections::HashMap::new();
        for u in doc.descendants().filter(|n| n.has_tag_name("Unit")) {
            for d in u.children().filter(|n| n.has_tag_name("DisplayUnit")) {
                let factor: f64 = d.attribute("factor").unwrap().parse().unwrap();
                displays.insert(
                    (u.attribute("name").unwrap(), d.attribute("name").unwrap()),
                    factor,
                );
            }
        }
        assert_eq!(displays.len(), 1, "{displays:?}");
        let deg = displays[&("rad", "deg")];
        assert!((deg * std::f64::consts::PI - 180.0).abs() < 1e-12, "{deg}");
        let mut angles = 0;
        for r in doc.descendants().filter(|n| n.has_tag_name("Real")) {
            let name = r.parent().unwrap().attribute("name").unwrap();
            match r.attribute("unit") {
                Some("rad") => {
                    angles += 1;
                    assert_eq!(r.attribute("displayUnit"), Some("deg"), "{name}");
                }
                _ => assert_eq!(r.attribute("displayUnit"), None, "{name}"),
            }
        }
        assert!(
            angles >= fewest,
            "{}: {angles} angles",
            fmu.description.model_name
        );
    }
}

/// Oracle: the standard log categories of FMI 2.0.4 §2.2.4, listed here from the standard.
#[test]
fn the_standard_log_categories_are_declared() {
    for fmu in [plant(), formation(), controller(), wind_fmu()] {
        let declared: Vec<String> = fmu
            .description
            .log_categories
            .iter()
            .map(|c| c.to_string())
            .collect();
        for name in [
            "logEvents",
            "logSingularLinearSystems",
            "logNonlinearSystems",
            "logDynamicStateSelection",
            "logStatusWarning",
            "logStatusDiscard",
            "logStatusError",
            "logStatusFatal",
            "logStatusPending",
            "logAll",
        ] {
            assert!(declared.iter().any(|d| d == name), "{name}: {declared:?}");
        }
        // logAll switches every category on, as the standard names it.
        let mut i = fmu
            .instantiate("all", quadform_fmi_import::Interface::CoSimulation, false)
            .unwrap();
        assert_eq!(
            i.set_debug_logging(true, &["logAll"]),
            quadform_fmi_import::Status::Ok
        );
        assert_eq!(
            i.set_debug_logging(true, &["logNonlinearSystems", "logStatusFatal"]),
            quadform_fmi_import::Status::Ok
        );
    }
}

/// No description and no documentation page inside an FMU points to a document outside it. Oracle: the markers such pointers take in this project (design and
/// specification sections, equation and table numbers of the paper, the README, web links).
#[test]
fn no_text_inside_an_fmu_points_to_a_document_outside_it() {
    let markers = [
        "design §",
        "SPEC",
        "README",
        "docs/",
        "Eq. ",
        "Table ",
        "http://",
        "https://",
    ];
    for fmu in [plant(), formation(), controller(), wind_fmu()] {
        for file in ["modelDescription.xml", "documentation/index.html"] {
            let text = std::fs::read_to_string(fmu.dir().join(file)).unwrap();
            for m in markers {
                if let Some(at) = text.find(m) {
                    let from = text[..at]
                        .char_indices()
                        .rev()
                        .nth(60)
                        .map_or(0, |(i, _)| i);
                    panic!(
                        "{} {file}: '{m}' in …{}…",
                        fmu.description.model_name,
                        &text[from..(at + 20).min(text.len())]
                    );
                }
            }
        }
    }
}

/// The gains QuadFormation takes as parameters carry the units of the scheduled gains it
/// outputs (oracle: the outputs' units, declared separately from the parameters'), and the
/// normalisation ranges the unit of their channel's error (m or rad) and rate.
#[test]
fn gain_parameters_have_the_units_of_the_scheduled_gain_outputs() {
    let fmu = formation();
    let unit = |n: &str| {
        fmu.variable(n)
            .unwrap_or_else(|e| panic!("{e}"))
            .unit
            .clone()
            .unwrap_or_default()
    };
    for ch in ["x", "y", "z", "roll", "pitch", "yaw"] {
        for g in ["kp", "ki", "kd"] {
            assert_eq!(
                unit(&format!("pid.{ch}.{g}")),
                unit(&format!("uav1.gain.{ch}.{g}"))
            );
        }
        assert_eq!(
            unit(&format!("fuzzy.{ch}.kp_max")),
            unit(&format!("uav1.gain.{ch}.kp"))
        );
        assert_eq!(
            unit(&format!("fuzzy.{ch}.kd_min")),
            unit(&format!("uav1.gain.{ch}.kd"))
        );
        let angle = matches!(ch, "roll" | "pitch" | "yaw");
        assert_eq!(
            unit(&format!("fuzzy.{ch}.e_max")),
            if angle { "rad" } else { "m" }
        );
        assert_eq!(
            unit(&format!("fuzzy.{ch}.de_max")),
            if angle { "rad/s" } else { "m/s" }
        );
    }
}

/// The angle settings are parameters in rad shown in degrees, under their rad names only: the
/// degree-named keys (`ctrl.max_tilt_deg`, `disturbance.wind.direction_from_deg`) read in TOML
/// (the `config` parameter) but are no FMU variables, and no variable or unit is in degrees.
/// Oracle: the defaults 35° and 45° by the closed form deg · π/180 (values computed outside
/// Rust), and FMI 2.0.4 §2.2.2 for where unit and displayUnit are declared.
#[test]
#[allow(clippy::approx_constant)] // 45° as computed outside Rust, not FRAC_PI_4: the oracle
fn the_angle_settings_are_rad_parameters_displayed_in_degrees() {
    let wanted = [
        ("QuadFormation", "ctrl.max_tilt", 0.6108652381980153),
        (
            "QuadFormation",
            "disturbance.wind.direction_from",
            0.7853981633974483,
        ),
        ("QuadController", "ctrl.max_tilt", 0.6108652381980153),
        (
            "QuadWind",
            "disturbance.wind.direction_from",
            0.7853981633974483,
        ),
    ];
    for fmu in [formation(), controller(), wind_fmu()] {
        let text = xml(&fmu);
        let doc = roxmltree::Document::parse(&text).unwrap();
        let model = fmu.description.model_name.clone();
        assert!(
            !doc.descendants()
                .any(|n| n.has_tag_name("Unit") && n.attribute("name") == Some("deg")),
            "{model}: a unit deg"
        );
        for v in doc
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
        {
            let name = v.attribute("name").unwrap();
            assert!(!name.ends_with("_deg"), "{model}: {name}");
        }
        for (_, key, start) in wanted.iter().filter(|(m, _, _)| *m == model) {
            let v = doc
                .descendants()
                .find(|n| n.has_tag_name("ScalarVariable") && n.attribute("name") == Some(key))
                .unwrap_or_else(|| panic!("{model}: no {key}"));
            assert_eq!(v.attribute("causality"), Some("parameter"), "{model} {key}");
            let real = v.children().find(|n| n.has_tag_name("Real")).unwrap();
            assert_eq!(real.attribute("unit"), Some("rad"), "{model} {key}");
            assert_eq!(real.attribute("displayUnit"), Some("deg"), "{model} {key}");
            assert_eq!(start_real(&fmu, key), *start, "{model} {key}");
        }
        // The documentation page shows the unit and the start value in degrees as well.
        let page = std::fs::read_to_string(fmu.dir().join("documentation/index.html")).unwrap();
        for (_, key, _) in wanted.iter().filter(|(m, _, _)| *m == model) {
            let row = page
                .lines()
                .find(|l| l.contains(&format!("<code>{key}</code>")))
                .unwrap_or_else(|| panic!("{model}: {key} not documented"));
            assert!(row.contains("rad (displayed in deg)"), "{model}: {row}");
            let deg = if key.contains("tilt") { "35" } else { "45" };
            assert!(row.contains(&format!("(= {deg} deg)")), "{model}: {row}");
        }
    }
}

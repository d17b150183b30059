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
    for fmu in [plant(), formation()] {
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
            angles >= 3,
            "{}: {angles} angles",
            fmu.description.model_name
        );
    }
}

/// Oracle: the standard log categories of FMI 2.0.4 §2.2.4, listed here from the standard.
#[test]
fn the_standard_log_categories_are_declared() {
    for fmu in [plant(), formation()] {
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

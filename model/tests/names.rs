//! Named choices (model::names): every enum's name table agrees with its parser and with serde.

use std::fmt;

use quadform_model::control::{ControllerKind, KiLaw};
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::fuzzy::FisFormat;
use quadform_model::reference::ReferenceKind;
use quadform_model::{Channel, Named, Preset};

fn round_trip<T: Named + fmt::Debug + serde::Serialize>() {
    for c in T::CHOICES {
        assert_eq!(T::from_name(c.name), Some(c.value));
        assert_eq!(c.value.name(), c.name);
        assert!(!c.help.is_empty(), "{} has no help", c.name);
        // The serde name (files, reports) is the same name.
        if let Ok(serde_json::Value::String(s)) = serde_json::to_value(c.value) {
            assert_eq!(s, c.name);
        }
    }
    let e = T::parse_name("no-such-name").unwrap_err();
    assert!(e.to_string().contains(T::CHOICES[0].name), "{e}");
}

#[test]
fn every_named_enum_round_trips_and_agrees_with_serde() {
    round_trip::<Channel>();
    round_trip::<ControllerKind>();
    round_trip::<DisturbanceKind>();
    round_trip::<ReferenceKind>();
    round_trip::<KiLaw>();
    round_trip::<FisFormat>();
    for p in Preset::CHOICES {
        assert_eq!(Preset::from_name(p.name), Some(p.value));
    }
}

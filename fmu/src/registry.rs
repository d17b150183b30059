//! The one registration point of the FMU models (design §10): one [`ModelEntry`] per model.
//! fmi2Instantiate asks each entry in turn whether a GUID is its model's; `build-fmu`
//! packages every entry. A new model is a file under `models/` plus one line in [`MODELS`].

use serde::{Deserialize, Deserializer, Serialize};

use crate::models::{controller, formation, plant, wind};
use crate::runtime::{Found, ModelEntry};

/// Every model this library serves. A model's position is its [`ModelId`], which FMU states
/// record (design §10.4): append new models, never reorder.
pub const MODELS: &[ModelEntry] = &[
    plant::ENTRY,
    formation::ENTRY,
    controller::ENTRY,
    wind::ENTRY,
];

/// Which registered model an instance runs: its position in [`MODELS`]. Encoded as the
/// position (a postcard varint); decoding refuses positions past the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ModelId(u32);

impl ModelId {
    /// The model's registry entry.
    pub fn entry(self) -> &'static ModelEntry {
        &MODELS[self.0 as usize]
    }

    /// The id of a position in [`MODELS`], if there is a model there.
    pub fn at(position: u32) -> Option<ModelId> {
        ((position as usize) < MODELS.len()).then_some(ModelId(position))
    }
}

impl<'de> Deserialize<'de> for ModelId {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let position = u32::deserialize(d)?;
        ModelId::at(position).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "model {position}: this library registers {} models",
                MODELS.len()
            ))
        })
    }
}

/// The model a GUID names, with its table and base configuration; `Ok(None)` when no model
/// of this library has that GUID.
pub fn find(guid: &str, start: Option<&str>) -> Result<Option<(ModelId, Found)>, String> {
    for (position, entry) in MODELS.iter().enumerate() {
        if let Some(found) = (entry.find)(guid, start)? {
            return Ok(Some((ModelId(position as u32), found)));
        }
    }
    Ok(None)
}

/// What fmi2Instantiate says of a GUID no model has: every model it serves, with the GUID of
/// those that have only one.
pub fn unknown_guid(guid: &str) -> String {
    let served: Vec<String> = MODELS
        .iter()
        .map(|m| match m.fixed_guid {
            Some(g) => format!("{} ({})", m.name, g()),
            None => m.name.to_string(),
        })
        .collect();
    let alternatives = match served.as_slice() {
        [a, b] => format!("neither {a} nor {b}"),
        all => format!("none of {}", all.join(", ")),
    };
    format!(
        "fmuGUID {guid} matches {alternatives} as built by this library (version {})",
        env!("CARGO_PKG_VERSION")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_ids_stay_in_the_table() {
        let mut names: Vec<&str> = MODELS.iter().map(|m| m.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), MODELS.len());
        assert!(ModelId::at(MODELS.len() as u32).is_none());
        let bytes = postcard::to_allocvec(&(MODELS.len() as u32)).unwrap();
        assert!(postcard::from_bytes::<ModelId>(&bytes).is_err());
        let id = ModelId::at(1).unwrap();
        let bytes = postcard::to_allocvec(&id).unwrap();
        assert_eq!(bytes, [1]);
        assert_eq!(postcard::from_bytes::<ModelId>(&bytes).unwrap(), id);
    }

    #[test]
    fn every_model_finds_its_own_default_guid() {
        for (position, entry) in MODELS.iter().enumerate() {
            let Some(guid) = entry.fixed_guid else {
                continue;
            };
            let (id, found) = find(&guid(), None).unwrap().unwrap();
            assert_eq!(id, ModelId::at(position as u32).unwrap());
            assert_eq!(found.table.info.name, entry.name);
        }
        assert!(find("{nope}", None).unwrap().is_none());
        assert!(unknown_guid("{nope}").contains("QuadFormation"));
    }
}

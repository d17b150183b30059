//! The serialised form of FMU states (fmi2SerializeFMUstate, fmi2DeSerializeFMUstate); live
//! states are kept by `fmi2/handles.rs`.
//!
//! Serialised layout (little-endian), all of it checked on load:
//! ```text
//! 0..8    magic "QFMUSTAT"
//! 8..12   format version (u32) = 1
//! 12..50  GUID of the FMU (38 ASCII bytes)
//! 50..58  payload length n (u64)
//! 58..66  first 8 bytes of SHA-256(payload)
//! 66..    payload: the instance state, postcard-encoded (plain data)
//! ```
//!
//! The payload is the [`SavedInstance`] fields, then `Option<ModelId>` (whose snapshot
//! follows) and the snapshot in the model's own encoding (design §10.4). It is the postcard
//! encoding of the instance with the snapshot as an enum over the registered models.

use sha2::{Digest, Sha256};

use crate::instance::fmu_state::{SavedInstance, SavedModel};
use crate::registry::ModelId;

const FILE_MAGIC: &[u8; 8] = b"QFMUSTAT";
/// Version of the serialised layout.
pub const FORMAT_VERSION: u32 = 1;
const GUID_LEN: usize = 38;
const HEADER: usize = 8 + 4 + GUID_LEN + 8 + 8;

/// Errors decoding a serialised state.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StateError {
    #[error("serialized FMU state too short: {0} bytes, the header alone has {HEADER}")]
    TooShort(usize),
    #[error("not a quadform FMU state (bad magic)")]
    BadMagic,
    #[error(
        "serialized FMU state has format version {0}, this FMU reads version {FORMAT_VERSION}"
    )]
    Version(u32),
    #[error("serialized FMU state belongs to FMU {found}, this instance is {expected}")]
    WrongFmu { found: String, expected: String },
    #[error(
        "serialized FMU state length mismatch: header says {header} payload bytes, {actual} given"
    )]
    Length { header: u64, actual: usize },
    #[error("serialized FMU state checksum mismatch (corrupted bytes)")]
    Checksum,
    #[error("serialized FMU state payload does not decode: {0}")]
    Decode(String),
    #[error("FMU state does not encode: {0}")]
    Encode(String),
}

fn checksum(payload: &[u8]) -> [u8; 8] {
    let d = Sha256::digest(payload);
    let mut out = [0u8; 8];
    out.copy_from_slice(&d[..8]);
    out
}

/// The payload: the instance fields, the model of the snapshot (if any), the snapshot.
fn encode(state: &SavedInstance) -> Result<Vec<u8>, postcard::Error> {
    let out = postcard::to_allocvec(state)?;
    let saved = state.model_state.as_ref();
    let out = postcard::to_extend(&saved.map(|m| m.model), out)?;
    match saved {
        Some(m) => m.snapshot.encode(out),
        None => Ok(out),
    }
}

/// Decodes a payload written by [`encode`]; the model's entry decodes its snapshot.
fn decode(payload: &[u8]) -> Result<(SavedInstance, &[u8]), postcard::Error> {
    let (mut state, rest): (SavedInstance, &[u8]) = postcard::take_from_bytes(payload)?;
    let (model, rest): (Option<ModelId>, &[u8]) = postcard::take_from_bytes(rest)?;
    let Some(model) = model else {
        return Ok((state, rest));
    };
    let (snapshot, rest) = (model.entry().decode_snapshot)(rest)?;
    state.model_state = Some(SavedModel { model, snapshot });
    Ok((state, rest))
}

/// Serialises `state` for the FMU with `guid`.
pub fn serialize(state: &SavedInstance, guid: &str) -> Result<Vec<u8>, StateError> {
    let payload = encode(state).map_err(|e| StateError::Encode(e.to_string()))?;
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(FILE_MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    let mut g = [b' '; GUID_LEN];
    let gb = guid.as_bytes();
    g[..gb.len().min(GUID_LEN)].copy_from_slice(&gb[..gb.len().min(GUID_LEN)]);
    out.extend_from_slice(&g);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&checksum(&payload));
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Decodes bytes written by [`serialize`] for the FMU with `guid`.
pub fn deserialize(bytes: &[u8], guid: &str) -> Result<SavedInstance, StateError> {
    if bytes.len() < HEADER {
        return Err(StateError::TooShort(bytes.len()));
    }
    if &bytes[0..8] != FILE_MAGIC {
        return Err(StateError::BadMagic);
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(StateError::Version(version));
    }
    let found = String::from_utf8_lossy(&bytes[12..12 + GUID_LEN])
        .trim_end()
        .to_string();
    if found != guid {
        return Err(StateError::WrongFmu {
            found,
            expected: guid.to_string(),
        });
    }
    let len = u64::from_le_bytes(bytes[50..58].try_into().expect("8 bytes"));
    let payload = &bytes[HEADER..];
    if len != payload.len() as u64 {
        return Err(StateError::Length {
            header: len,
            actual: payload.len(),
        });
    }
    if bytes[58..66] != checksum(payload) {
        return Err(StateError::Checksum);
    }
    let (state, rest) = decode(payload).map_err(|e| StateError::Decode(e.to_string()))?;
    if !rest.is_empty() {
        return Err(StateError::Decode(format!("{} trailing bytes", rest.len())));
    }
    Ok(state)
}

#[cfg(test)]
mod tests {
    use serde::Serialize;

    use super::*;
    use crate::instance::Phase;
    use crate::models::formation::{self, QuadFormation};
    use crate::models::plant::{self, QuadPlant};
    use crate::runtime::{FmuModel, ModelSnapshot};
    use crate::variables::{ScalarValue, VariableTable};

    /// The payload as the library wrote it before models were registered: the model and its
    /// snapshot as enums of both models. States written then must still load.
    #[derive(Serialize)]
    enum EarlierModel {
        Plant,
        Formation,
    }

    #[derive(Serialize)]
    enum EarlierSnapshot<'a> {
        Plant(&'a QuadPlant),
        Formation(&'a quadform_model::sim::Snapshot),
    }

    #[derive(Serialize)]
    struct Earlier<'a> {
        model: EarlierModel,
        phase: Phase,
        values: &'a [ScalarValue],
        set_by_importer: &'a [bool],
        start_time: f64,
        stop_time: Option<f64>,
        terminated: bool,
        last_successful_time: f64,
        dirty: bool,
        runtime: Option<EarlierSnapshot<'a>>,
    }

    fn saved(
        position: u32,
        table: &VariableTable,
        snapshot: Option<Box<dyn ModelSnapshot>>,
    ) -> SavedInstance {
        let values = table.start_values();
        let n = values.len();
        let model = ModelId::at(position).unwrap();
        SavedInstance {
            model,
            phase: Phase::StepComplete,
            values,
            set_by_importer: (0..n).map(|i| i % 3 == 0).collect(),
            start_time: 0.5,
            stop_time: Some(9.0),
            terminated: false,
            last_successful_time: 0.75,
            dirty: false,
            model_state: snapshot.map(|snapshot| SavedModel { model, snapshot }),
        }
    }

    fn earlier<'a>(
        s: &'a SavedInstance,
        model: EarlierModel,
        runtime: Option<EarlierSnapshot<'a>>,
    ) -> Vec<u8> {
        postcard::to_allocvec(&Earlier {
            model,
            phase: s.phase,
            values: &s.values,
            set_by_importer: &s.set_by_importer,
            start_time: s.start_time,
            stop_time: s.stop_time,
            terminated: s.terminated,
            last_successful_time: s.last_successful_time,
            dirty: s.dirty,
            runtime,
        })
        .unwrap()
    }

    /// Serialises, checks the payload against `expected`, and round-trips.
    fn check(s: &SavedInstance, expected: &[u8]) {
        let guid = "{00000000-0000-0000-0000-000000000000}";
        let bytes = serialize(s, guid).unwrap();
        assert_eq!(&bytes[HEADER..], expected);
        let back = deserialize(&bytes, guid).unwrap();
        assert_eq!(serialize(&back, guid).unwrap(), bytes);
    }

    #[test]
    fn payload_is_the_earlier_encoding_byte_for_byte() {
        let table = plant::default_table();
        let mut p = QuadPlant::build(&table.start_values(), 0.5).unwrap();
        p.set_input(0, 700.0);
        p.step_to(0.75).unwrap();
        let s = saved(0, &table, Some(p.snapshot()));
        check(
            &s,
            &earlier(&s, EarlierModel::Plant, Some(EarlierSnapshot::Plant(&p))),
        );
        let s = saved(0, &table, None);
        check(&s, &earlier(&s, EarlierModel::Plant, None));

        let scenario = formation::canonical_scenario(2);
        let table = formation::table(2, &scenario).unwrap();
        let values = table.start_values();
        let set = vec![false; values.len()];
        let mut f = QuadFormation::build(&table, &values, &set, 0.5, &scenario.to_toml()).unwrap();
        f.step_to(0.75).unwrap();
        let snap = f.sim.snapshot();
        let s = saved(1, &table, Some(f.snapshot()));
        check(
            &s,
            &earlier(
                &s,
                EarlierModel::Formation,
                Some(EarlierSnapshot::Formation(&snap)),
            ),
        );
    }

    #[test]
    fn unknown_models_and_trailing_bytes_are_refused() {
        let table = plant::default_table();
        let s = saved(0, &table, None);
        let guid = "{00000000-0000-0000-0000-000000000000}";
        let bytes = serialize(&s, guid).unwrap();
        let mut payload = bytes[HEADER..].to_vec();
        // The model id is the payload's first byte; the snapshot tag its last.
        let frame = |payload: &[u8]| {
            let mut b = bytes[..50].to_vec();
            b.extend_from_slice(&(payload.len() as u64).to_le_bytes());
            b.extend_from_slice(&checksum(payload));
            b.extend_from_slice(payload);
            b
        };
        payload.push(0);
        assert_eq!(
            deserialize(&frame(&payload), guid).unwrap_err(),
            StateError::Decode("1 trailing bytes".into())
        );
        payload.pop();
        payload[0] = crate::registry::MODELS.len() as u8;
        assert!(matches!(
            deserialize(&frame(&payload), guid),
            Err(StateError::Decode(_))
        ));
    }
}

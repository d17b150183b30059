//! The handles this library hands out (design §10.1): the one piece of global state.
//!
//! An `fmi2Component` or `fmi2FMUstate` is not an address. It is an opaque number the library
//! made up, and the registry below maps it to the instance or state. Every entry point looks
//! its handles up there before using them, so a freed, foreign, garbage or NULL handle is
//! refused with fmi2Error and never read. A handle has bit 63 set (no user-space address
//! has), the page number of this copy of the library's registry in bits 39 to 62 (two FMUs of
//! this project loaded side by side are two copies of the library, with registries at
//! different addresses: their handles differ), a serial number in bits 4 to 38 and its kind
//! in bits 0 to 3. Serial numbers are never reused: they start at a random point (a copy
//! loaded again at the same address does not repeat its predecessor's) and count up; after
//! 2^35 handles a copy refuses to make more rather than wrap. So a handle kept after a free
//! never names a newer instance or state. The one limit: a handle of another loaded copy is
//! taken for ours only if the two registries lie an exact multiple of 64 GiB apart and the
//! serial numbers meet.
//!
//! An instance is shared (`Arc<Mutex<_>>`): a call locks it for its duration, and a call that
//! finds it locked (concurrent or re-entrant use of one instance, which FMI 2.0 forbids) is
//! refused rather than waited for. fmi2FreeInstance takes the instance out of the registry;
//! a call still running on it finishes on its own reference. FMU states are kept in the
//! registry itself, with the model they belong to and the instance that made them:
//! fmi2FreeInstance frees the states its instance made (FMI 2.0 §2.1.5: it frees all the
//! memory the instance allocated). When nothing is live the maps give their memory back, so
//! unloading the library after the last fmi2FreeInstance leaves nothing allocated.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, TryLockError};

use crate::ffi::{Fmi2Component, Fmi2FmuState};
use crate::instance::fmu_state::SavedInstance;
use crate::instance::ModelInstance;
use crate::registry::ModelId;

/// The layout of a handle (see the module documentation).
const TAG: u64 = 1 << 63;
const SALT_BITS: u32 = 24;
const SERIAL_BITS: u32 = 35;
const KIND_BITS: u32 = 4;
const INSTANCE: u64 = 0x1;
const STATE: u64 = 0x2;

/// A live instance as the registry holds it.
pub type Shared = Arc<Mutex<ModelInstance>>;

/// A live FMU state.
struct State {
    /// The instance that made it (freed with it).
    owner: u64,
    model: ModelId,
    saved: Arc<SavedInstance>,
}

struct Live {
    /// The serial number of the next handle (0: not drawn yet).
    next: u64,
    instances: BTreeMap<u64, Shared>,
    states: BTreeMap<u64, State>,
}

static LIVE: Mutex<Live> = Mutex::new(Live {
    next: 0,
    instances: BTreeMap::new(),
    states: BTreeMap::new(),
});

fn live() -> MutexGuard<'static, Live> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Live {
    /// A serial number never handed out before by this copy; `None` once all are used.
    fn number(&mut self) -> Option<u64> {
        if self.next == 0 {
            // A random start below 2^33, from the seed std draws from the system.
            use std::hash::{BuildHasher, Hasher};
            let seed = std::collections::hash_map::RandomState::new()
                .build_hasher()
                .finish();
            self.next = 1 + seed % (1 << (SERIAL_BITS - 2));
        }
        let n = self.next;
        if n >= 1 << SERIAL_BITS {
            return None;
        }
        self.next += 1;
        Some(n)
    }

    /// Gives the maps' memory back once they are empty.
    fn trim(&mut self) {
        if self.instances.is_empty() {
            self.instances = BTreeMap::new();
        }
        if self.states.is_empty() {
            self.states = BTreeMap::new();
        }
    }
}

/// This copy of the library's mark: the page number of its registry, low bits.
fn salt() -> u64 {
    ((&LIVE as *const Mutex<Live> as usize as u64) >> 12) & ((1 << SALT_BITS) - 1)
}

fn encode(number: u64, kind: u64) -> usize {
    (TAG | salt() << (SERIAL_BITS + KIND_BITS) | number << KIND_BITS | kind) as usize
}

/// The serial number of a handle of `kind`, if the value is one this copy could have made.
fn decode(handle: usize, kind: u64) -> Option<u64> {
    let h = handle as u64;
    let ours = h & TAG != 0
        && (h >> (SERIAL_BITS + KIND_BITS)) & ((1 << SALT_BITS) - 1) == salt()
        && h & ((1 << KIND_BITS) - 1) == kind;
    ours.then_some((h >> KIND_BITS) & ((1 << SERIAL_BITS) - 1))
}

/// Why no new handle could be made.
pub const EXHAUSTED: &str =
    "this copy of the library has handed out all 2^35 handles it can (they are never reused); load the FMU again";

/// Registers a new instance; returns its handle, NULL once no handle is left.
pub fn add_instance(mut inst: ModelInstance) -> Fmi2Component {
    let mut l = live();
    let Some(n) = l.number() else {
        drop(l);
        inst.fail("fmi2Instantiate", EXHAUSTED);
        return std::ptr::null_mut();
    };
    inst.handle = n;
    l.instances.insert(n, Arc::new(Mutex::new(inst)));
    encode(n, INSTANCE) as Fmi2Component
}

/// The live instance behind `c`.
pub fn instance(c: Fmi2Component) -> Option<Shared> {
    let n = decode(c as usize, INSTANCE)?;
    live().instances.get(&n).cloned()
}

/// Locks an instance for one call; `None` when another call holds it.
pub fn lock(shared: &Shared) -> Option<MutexGuard<'_, ModelInstance>> {
    match shared.try_lock() {
        Ok(g) => Some(g),
        // A panic is caught inside the lock, so this does not happen; the instance is
        // consistent anyway (it moved to the Error state).
        Err(TryLockError::Poisoned(p)) => Some(p.into_inner()),
        Err(TryLockError::WouldBlock) => None,
    }
}

/// Takes the instance behind `c` out of the registry, with the states it made.
pub fn remove_instance(c: Fmi2Component) -> Option<Shared> {
    let n = decode(c as usize, INSTANCE)?;
    let mut l = live();
    let inst = l.instances.remove(&n)?;
    let made: Vec<u64> = l
        .states
        .iter()
        .filter(|(_, s)| s.owner == n)
        .map(|(k, _)| *k)
        .collect();
    // Dropped after the lock is released: their models may be large.
    let gone: Vec<State> = made.iter().filter_map(|k| l.states.remove(k)).collect();
    l.trim();
    drop(l);
    drop(gone);
    Some(inst)
}

/// Why a state handle cannot be used for a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateProblem {
    /// Not a live state of this library: never made, freed, or another library's.
    Unknown,
    /// A live state of another model (the name of its model).
    OtherModel(&'static str),
}

impl std::fmt::Display for StateProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StateProblem::Unknown => write!(
                f,
                "not a live FMU state of this FMU (never made by it, freed, or made by another FMU's library)"
            ),
            StateProblem::OtherModel(m) => write!(f, "an FMU state of {m}, another model"),
        }
    }
}

fn number_of(s: Fmi2FmuState) -> Result<u64, StateProblem> {
    decode(s as usize, STATE).ok_or(StateProblem::Unknown)
}

fn checked(l: &Live, n: u64, model: ModelId) -> Result<&State, StateProblem> {
    let st = l.states.get(&n).ok_or(StateProblem::Unknown)?;
    if st.model != model {
        return Err(StateProblem::OtherModel(st.model.entry().name));
    }
    Ok(st)
}

/// A new FMU state of instance `owner`; returns its handle, NULL once no handle is left.
pub fn add_state(owner: u64, model: ModelId, saved: SavedInstance) -> Fmi2FmuState {
    let mut l = live();
    let Some(n) = l.number() else {
        return std::ptr::null_mut();
    };
    l.states.insert(
        n,
        State {
            owner,
            model,
            saved: Arc::new(saved),
        },
    );
    encode(n, STATE) as Fmi2FmuState
}

/// The saved instance behind a live state of `model`.
pub fn state(s: Fmi2FmuState, model: ModelId) -> Result<Arc<SavedInstance>, StateProblem> {
    let n = number_of(s)?;
    let l = live();
    checked(&l, n, model).map(|st| st.saved.clone())
}

/// Replaces the content of a live state of `model`.
pub fn replace_state(
    s: Fmi2FmuState,
    model: ModelId,
    saved: SavedInstance,
) -> Result<(), StateProblem> {
    let n = number_of(s)?;
    let mut l = live();
    checked(&l, n, model)?;
    let old = match l.states.get_mut(&n) {
        Some(st) => std::mem::replace(&mut st.saved, Arc::new(saved)),
        None => return Err(StateProblem::Unknown),
    };
    drop(l);
    drop(old);
    Ok(())
}

/// Frees a live state of `model`.
pub fn remove_state(s: Fmi2FmuState, model: ModelId) -> Result<(), StateProblem> {
    let n = number_of(s)?;
    let mut l = live();
    checked(&l, n, model)?;
    let gone = l.states.remove(&n);
    l.trim();
    drop(l);
    drop(gone);
    Ok(())
}

/// How many instances and FMU states are live (for tests: after everything is freed, none).
pub fn live_handles() -> (usize, usize) {
    let l = live();
    (l.instances.len(), l.states.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn handles_are_tagged_numbers_of_their_kind() {
        let c = encode(5, INSTANCE);
        assert_eq!(decode(c, INSTANCE), Some(5));
        assert_eq!(decode(c, STATE), None);
        assert_eq!(decode(encode(5, STATE), STATE), Some(5));
        let last = (1 << SERIAL_BITS) - 1;
        assert_eq!(decode(encode(last, STATE), STATE), Some(last));
        // No user-space address and no small integer looks like a handle.
        for p in [0usize, 0x10, 0x5555_5555_0000, 0x7fff_ffff_f000, usize::MAX] {
            assert_eq!(decode(p, INSTANCE), None, "{p:#x}");
            assert_eq!(decode(p, STATE), None, "{p:#x}");
        }
        // Another copy of the library (a registry on another page) makes other handles.
        let other = (c as u64) ^ (1 << (SERIAL_BITS + KIND_BITS));
        assert_eq!(decode(other as usize, INSTANCE), None);
    }

    #[test]
    fn serial_numbers_start_anywhere_and_never_wrap() {
        let mut l = Live {
            next: 0,
            instances: BTreeMap::new(),
            states: BTreeMap::new(),
        };
        let first = l.number().unwrap();
        assert!((1..=1 << (SERIAL_BITS - 2)).contains(&first));
        assert_eq!(l.number(), Some(first + 1));
        l.next = (1 << SERIAL_BITS) - 1;
        assert_eq!(l.number(), Some((1 << SERIAL_BITS) - 1));
        assert_eq!(l.number(), None);
        assert_eq!(l.number(), None);
    }
}

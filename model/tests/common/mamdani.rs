//! Shared by the `.fis`/`.fll` tests: the paper system as a generic Mamdani system and bitwise
//! equality of systems.

use quadform_model::fuzzy::generic::Mamdani;
use quadform_model::fuzzy::FuzzySystem;

/// The paper's system (Table 1, default terms) as a generic Mamdani system.
pub fn paper() -> Mamdani {
    FuzzySystem::paper().to_mamdani()
}

/// Bitwise equality of two systems (PartialEq would accept 0.0 == −0.0).
pub fn same_bits(a: &Mamdani, b: &Mamdani) -> bool {
    let bits = |m: &Mamdani| -> Vec<u64> {
        let mut v = Vec::new();
        for var in m.inputs.iter().chain(&m.outputs) {
            v.extend(var.range.iter().map(|x| x.to_bits()));
            for t in &var.terms {
                v.extend(t.shape.params().iter().map(|x| x.to_bits()));
            }
        }
        v.extend(m.rules.iter().map(|r| r.weight.to_bits()));
        v
    };
    a == b && bits(a) == bits(b)
}

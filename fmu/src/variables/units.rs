//! The units the FMUs use, with their SI base-unit exponents (a table).

/// A unit with its SI base-unit exponents (kg, m, s, rad).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// Unit name as it appears in the XML, e.g. `m/s2`.
    pub name: &'static str,
    /// Exponents of kg, m, s, rad.
    pub exponents: [i8; 4],
    /// The declared type (SimpleType) name and quantity using this unit.
    pub type_name: &'static str,
    pub quantity: &'static str,
}

/// Every unit the FMUs use.
pub const UNITS: &[Unit] = &[
    Unit {
        name: "m",
        exponents: [0, 1, 0, 0],
        type_name: "Length",
        quantity: "Length",
    },
    Unit {
        name: "s",
        exponents: [0, 0, 1, 0],
        type_name: "Time",
        quantity: "Time",
    },
    Unit {
        name: "rad",
        exponents: [0, 0, 0, 1],
        type_name: "Angle",
        quantity: "Angle",
    },
    Unit {
        name: "m/s",
        exponents: [0, 1, -1, 0],
        type_name: "Velocity",
        quantity: "Velocity",
    },
    Unit {
        name: "m/s2",
        exponents: [0, 1, -2, 0],
        type_name: "Acceleration",
        quantity: "Acceleration",
    },
    Unit {
        name: "rad/s",
        exponents: [0, 0, -1, 1],
        type_name: "AngularVelocity",
        quantity: "AngularVelocity",
    },
    Unit {
        name: "rad/s2",
        exponents: [0, 0, -2, 1],
        type_name: "AngularAcceleration",
        quantity: "AngularAcceleration",
    },
    Unit {
        name: "kg",
        exponents: [1, 0, 0, 0],
        type_name: "Mass",
        quantity: "Mass",
    },
    Unit {
        name: "N",
        exponents: [1, 1, -2, 0],
        type_name: "Force",
        quantity: "Force",
    },
    Unit {
        name: "N.m",
        exponents: [1, 2, -2, 0],
        type_name: "Torque",
        quantity: "Torque",
    },
    Unit {
        name: "kg.m2",
        exponents: [1, 2, 0, 0],
        type_name: "Inertia",
        quantity: "MomentOfInertia",
    },
    Unit {
        name: "N.s2",
        exponents: [1, 1, 0, 0],
        type_name: "ThrustCoefficient",
        quantity: "ThrustCoefficient",
    },
    Unit {
        name: "N.m.s2",
        exponents: [1, 2, 0, 0],
        type_name: "DragTorqueCoefficient",
        quantity: "DragTorqueCoefficient",
    },
    Unit {
        name: "kg/s",
        exponents: [1, 0, -1, 0],
        type_name: "LinearDamping",
        quantity: "LinearDamping",
    },
    Unit {
        name: "N.m.s/rad",
        exponents: [1, 2, -1, -1],
        type_name: "RotationalDamping",
        quantity: "RotationalDamping",
    },
    Unit {
        name: "m.s",
        exponents: [0, 1, 1, 0],
        type_name: "LengthTimeIntegral",
        quantity: "LengthTimeIntegral",
    },
    Unit {
        name: "rad.s",
        exponents: [0, 0, 1, 1],
        type_name: "AngleTimeIntegral",
        quantity: "AngleTimeIntegral",
    },
    Unit {
        name: "m2",
        exponents: [0, 2, 0, 0],
        type_name: "SquaredLength",
        quantity: "SquaredLength",
    },
    Unit {
        name: "Hz",
        exponents: [0, 0, -1, 0],
        type_name: "Frequency",
        quantity: "Frequency",
    },
    Unit {
        name: "1/s",
        exponents: [0, 0, -1, 0],
        type_name: "PerSecond",
        quantity: "DerivativeGain",
    },
    Unit {
        name: "1/s2",
        exponents: [0, 0, -2, 0],
        type_name: "PerSecondSquared",
        quantity: "ProportionalGain",
    },
    Unit {
        name: "1/s3",
        exponents: [0, 0, -3, 0],
        type_name: "PerSecondCubed",
        quantity: "IntegralGain",
    },
];

/// Looks a unit up by name.
pub fn unit(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

/// Degrees per radian: the display factor of the angle units (FMI 2.0 §2.2.2: a value in the
/// display unit is `factor` times the value in the unit).
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// The display unit under which a unit is shown, with its factor: angles stay in rad in every
/// interface and are displayed in degrees.
pub fn display_unit(name: &str) -> Option<(&'static str, f64)> {
    match name {
        "rad" => Some(("deg", DEG_PER_RAD)),
        _ => None,
    }
}

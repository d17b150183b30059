//! Named choices: enums whose values have one name in files, reports and on the command line.
//!
//! An enum lists its values once in [`Named::CHOICES`] (value, name, one-line help); its name,
//! its parsing and the command line's list of possible values all come from that table, so a
//! front end never re-declares a model enum.

use std::fmt;

/// One value of a named choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Choice<T: 'static> {
    pub value: T,
    /// The name in configuration files and on the command line.
    pub name: &'static str,
    /// One line for help texts.
    pub help: &'static str,
}

/// An enum with named values.
pub trait Named: Sized + Copy + PartialEq + 'static {
    /// What the choice is, for messages ("controller", "disturbance case").
    const WHAT: &'static str;
    /// Every value, in documentation order.
    const CHOICES: &'static [Choice<Self>];

    /// The value's name.
    fn name(self) -> &'static str {
        Self::CHOICES
            .iter()
            .find(|c| c.value == self)
            .map_or("?", |c| c.name)
    }

    /// The value of a name.
    fn from_name(name: &str) -> Option<Self> {
        Self::CHOICES
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.value)
    }

    /// Parses a name; the error lists the allowed names.
    fn parse_name(name: &str) -> Result<Self, UnknownName> {
        Self::from_name(name).ok_or_else(|| UnknownName {
            what: Self::WHAT,
            given: name.to_string(),
            allowed: Self::CHOICES.iter().map(|c| c.name).collect(),
        })
    }
}

/// A name that is not one of a choice's values.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownName {
    pub what: &'static str,
    pub given: String,
    pub allowed: Vec<&'static str>,
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} {:?}: must be one of {}",
            self.what,
            self.given,
            self.allowed.join(", ")
        )
    }
}

impl std::error::Error for UnknownName {}

/// Implements [`std::str::FromStr`] and [`fmt::Display`] through [`Named`].
#[macro_export]
macro_rules! named_str {
    ($t:ty) => {
        impl ::std::str::FromStr for $t {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                <$t as $crate::names::Named>::parse_name(s)
            }
        }
        impl ::std::fmt::Display for $t {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str($crate::names::Named::name(*self))
            }
        }
    };
}

//! quadform-tuner: the library behind the `quadform` command line: scenario setup from a
//! preset, a file and settings ([`setup`]), CSV traces of a run ([`trace`]) and the paper study
//! with its calibration ([`study`]). The command line itself (src/cli, in the binary) is the
//! only code that knows a flag.

pub mod error;
pub mod setup;
pub mod study;
pub mod trace;

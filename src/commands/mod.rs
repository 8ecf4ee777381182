//! The application layer behind the subcommands that are more than one run: each takes
//! parsed options, calls the library and writes its files. The binary only parses
//! arguments and maps errors to exit codes.
pub mod calibrate;
pub mod ground;
pub mod ground_impedance;
pub mod irregularity;
pub mod receptance;
